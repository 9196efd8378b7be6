//! Turns a launch file into a [`LaunchPlan`]: every check that can be made without starting a process is made
//! here, so that a bad file fails with one located error before anything runs.

use std::collections::{BTreeMap, HashMap};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;

use serde_saphyr::{DefaultMessageFormatter, MessageFormatter, Spanned};

use crate::error::{LaunchError, Position};
use crate::schema::{
    ArgDecl, BoolOrText, Entity, LaunchFile, NodeDecl, NumberOrText, ParamDecl, ParamValue,
};
use crate::subst::{Scope, substitute};

/// A `name:=value` launch argument, the form `ros2 launch` takes on its command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LaunchArg {
    pub name: String,
    pub value: String,
}

impl FromStr for LaunchArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.split_once(":=") {
            Some((name, value)) if !name.is_empty() => Ok(LaunchArg {
                name: name.to_owned(),
                value: value.to_owned(),
            }),
            _ => Err(format!(
                "`{s}` is not a launch argument of the form name:=value"
            )),
        }
    }
}

/// How to read a launch file.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Launch arguments from the command line; they override `default`s, and a later one wins over an earlier
    /// one with the same name. An argument the file does not declare is an error (ros2 launch would silently
    /// ignore it, which hides typos).
    pub args: Vec<LaunchArg>,
    /// The directory searched first for node executables. `None`: the directory of the running executable,
    /// because cargo puts every workspace binary (the launcher and all nodes) in `target/<profile>/`.
    /// `PATH` is searched after it.
    pub bin_dir: Option<PathBuf>,
    /// What `$(find-pkg-share <pkg>)` expands to, for every package, and what relative parameter file paths are
    /// resolved against. All farsight packages live in one repository and the launcher runs from a checkout,
    /// not from a colcon install, so one directory serves them all. `None`: the repository root, i.e. the
    /// parent of the launch file's directory when that directory is `launch_specs/`, otherwise the launch
    /// file's own directory.
    pub share_root: Option<PathBuf>,
}

/// A validated launch file: what to run, nothing left to resolve.
#[derive(Debug, Clone, PartialEq)]
pub struct LaunchPlan {
    pub file: PathBuf,
    pub nodes: Vec<NodeSpec>,
}

/// One node process.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeSpec {
    /// The node name, also the `[name] ` prefix of its output.
    pub name: String,
    /// Normalised to a leading `/` (`demo` → `/demo`); `None` when the file gives none, so the node keeps the
    /// namespace it would get from ROS by default.
    pub namespace: Option<String>,
    pub executable: PathBuf,
    /// Everything after the executable: `--ros-args -r __node:=<name> [-r __ns:=/<ns>]`, then the parameters
    /// in file order (`--params-file <file>` or `-p <name>:=<value>`, so a later one overrides an earlier one
    /// as in ros2 launch), then `-r <from>:=<to>` for each remap.
    pub arguments: Vec<String>,
    pub respawn: bool,
    pub respawn_delay: Duration,
    /// `on_exit: shutdown`: the launch stops when this node ends for good.
    pub shutdown_on_exit: bool,
}

impl NodeSpec {
    /// `/namespace/name`, the identity that must be unique in one launch.
    pub fn fully_qualified_name(&self) -> String {
        match &self.namespace {
            Some(ns) if ns != "/" => format!("{ns}/{}", self.name),
            _ => format!("/{}", self.name),
        }
    }
}

/// Reads, parses and validates a launch file. Nothing is started.
pub fn load(path: &Path, options: &LoadOptions) -> Result<LaunchPlan, LaunchError> {
    let text = std::fs::read_to_string(path).map_err(|source| LaunchError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let invalid = |position: Position, message: String| LaunchError::Invalid {
        file: path.to_path_buf(),
        position,
        message,
    };
    let file: LaunchFile = serde_saphyr::from_str(&text).map_err(|e| {
        let position = e.location().map_or(Position::UNKNOWN, |l| Position::of(&l));
        invalid(
            position,
            DefaultMessageFormatter
                .format_message(e.without_snippet())
                .into_owned(),
        )
    })?;

    // Absolute, so that parameter file arguments do not depend on the node's working directory.
    let share_root = options
        .share_root
        .clone()
        .unwrap_or_else(|| default_share_root(path));
    let share_root = std::fs::canonicalize(&share_root).unwrap_or(share_root);
    let bin_dir = options.bin_dir.clone().or_else(|| {
        std::env::current_exe()
            .ok()
            .and_then(|exe| exe.parent().map(Path::to_path_buf))
    });
    let cli: BTreeMap<&str, &str> = options
        .args
        .iter()
        .map(|a| (a.name.as_str(), a.value.as_str()))
        .collect();

    let mut ctx = Context {
        share_root: &share_root,
        bin_dir: bin_dir.as_deref(),
        cli: &cli,
        vars: BTreeMap::new(),
        arg_lines: HashMap::new(),
        node_lines: HashMap::new(),
        nodes: Vec::new(),
    };
    for entity in &file.launch {
        match entity {
            Entity::Arg(arg) => ctx.declare_arg(arg),
            Entity::Node(node) => ctx.add_node(node),
        }
        .map_err(|(position, message)| invalid(position, message))?;
    }
    if let Some(name) = cli.keys().find(|name| !ctx.arg_lines.contains_key(**name)) {
        let declared = ctx.arg_lines.keys().cloned().collect::<Vec<_>>().join(", ");
        return Err(invalid(
            Position::UNKNOWN,
            format!(
                "launch argument `{name}` is given on the command line but not declared (declared: [{declared}])"
            ),
        ));
    }
    Ok(LaunchPlan {
        file: path.to_path_buf(),
        nodes: ctx.nodes,
    })
}

fn default_share_root(launch_file: &Path) -> PathBuf {
    let dir = match launch_file.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match (dir.file_name(), dir.parent()) {
        (Some(name), Some(root)) if name == "launch_specs" => {
            if root.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                root.to_path_buf()
            }
        }
        _ => dir,
    }
}

type Problem = (Position, String);

struct Context<'a> {
    share_root: &'a Path,
    bin_dir: Option<&'a Path>,
    cli: &'a BTreeMap<&'a str, &'a str>,
    /// Arguments declared so far, with their values.
    vars: BTreeMap<String, String>,
    arg_lines: HashMap<String, u64>,
    node_lines: HashMap<String, u64>,
    nodes: Vec<NodeSpec>,
}

fn at<T>(spanned: &Spanned<T>) -> Position {
    Position::of(&spanned.referenced)
}

/// A key that must be present; the error points at the mapping that lacks it.
fn required<'s, T>(
    value: &'s Option<Spanned<T>>,
    key: &str,
    entity: &str,
    whole: Position,
) -> Result<&'s Spanned<T>, Problem> {
    value.as_ref().ok_or_else(|| {
        (
            whole,
            format!("{entity} is missing the required key `{key}`"),
        )
    })
}

impl Context<'_> {
    fn scope(&self) -> Scope<'_> {
        Scope {
            vars: &self.vars,
            share_root: self.share_root,
        }
    }

    fn subst(&self, text: &Spanned<String>) -> Result<String, Problem> {
        self.expand(&text.value, at(text))
    }

    fn expand(&self, text: &str, position: Position) -> Result<String, Problem> {
        substitute(text, &self.scope()).map_err(|message| (position, message))
    }

    fn declare_arg(&mut self, arg: &Spanned<ArgDecl>) -> Result<(), Problem> {
        let ArgDecl {
            name,
            default,
            description,
        } = &arg.value;
        let name = required(name, "name", "arg", at(arg))?;
        if let Some(first) = self.arg_lines.get(&name.value) {
            return Err((
                at(name),
                format!(
                    "launch argument `{}` is declared twice (first at line {first})",
                    name.value
                ),
            ));
        }
        let value = match (self.cli.get(name.value.as_str()), default) {
            (Some(given), _) => (*given).to_owned(),
            (None, Some(default)) => self.subst(default)?,
            (None, None) => {
                let about = description
                    .as_deref()
                    .map(|d| format!(" ({d})"))
                    .unwrap_or_default();
                return Err((
                    at(name),
                    format!(
                        "launch argument `{0}`{about} has no default and is not given: pass `{0}:=<value>`",
                        name.value
                    ),
                ));
            }
        };
        self.arg_lines.insert(name.value.clone(), at(name).line);
        self.vars.insert(name.value.clone(), value);
        Ok(())
    }

    /// A `respawn`, `if` or `unless` value: a YAML bool, or text that substitutes to one.
    fn boolean(&self, spanned: &Spanned<BoolOrText>, key: &str) -> Result<bool, Problem> {
        match &spanned.value {
            BoolOrText::Bool(b) => Ok(*b),
            BoolOrText::Text(text) => {
                let text = self.expand(text, at(spanned))?;
                parse_bool(&text).ok_or_else(|| {
                    (
                        at(spanned),
                        format!("{key} must be true or false, not `{text}`"),
                    )
                })
            }
        }
    }

    fn add_node(&mut self, node: &Spanned<NodeDecl>) -> Result<(), Problem> {
        let decl = &node.value;
        let whole = at(node);
        // As ros2 launch, a node whose condition fails is not looked at further.
        let wanted = match &decl.if_ {
            Some(c) => self.boolean(c, "if")?,
            None => true,
        };
        let unwanted = match &decl.unless {
            Some(c) => self.boolean(c, "unless")?,
            None => false,
        };
        if !wanted || unwanted {
            return Ok(());
        }
        // `pkg` only says where ros2 launch would look for `exec`; it is required so the file stays valid there.
        self.subst(required(&decl.pkg, "pkg", "node", whole)?)?;
        let exec_decl = required(&decl.exec, "exec", "node", whole)?;
        let name_decl = required(&decl.name, "name", "node", whole)?;

        let exec = self.subst(exec_decl)?;
        let executable = self
            .find_executable(&exec)
            .map_err(|message| (at(exec_decl), message))?;
        let name = self.subst(name_decl)?;
        check_ros_name(&name).map_err(|m| (at(name_decl), format!("node name `{name}` {m}")))?;
        let namespace = match &decl.namespace {
            Some(ns_decl) => {
                let ns = self.subst(ns_decl)?;
                Some(
                    normalise_namespace(&ns)
                        .map_err(|m| (at(ns_decl), format!("namespace `{ns}` {m}")))?,
                )
            }
            None => None,
        };

        let mut arguments = vec![
            "--ros-args".to_owned(),
            "-r".to_owned(),
            format!("__node:={name}"),
        ];
        if let Some(ns) = &namespace {
            arguments.extend(["-r".to_owned(), format!("__ns:={ns}")]);
        }
        for param in &decl.param {
            arguments.extend(self.param_arguments(param)?);
        }
        for remap in &decl.remap {
            let (from, to) = (self.subst(&remap.value.from)?, self.subst(&remap.value.to)?);
            for (text, decl) in [(&from, &remap.value.from), (&to, &remap.value.to)] {
                if text.is_empty() || text.contains(":=") || text.contains(char::is_whitespace) {
                    return Err((
                        at(decl),
                        format!("`{text}` is not a topic or service name to remap"),
                    ));
                }
            }
            arguments.extend(["-r".to_owned(), format!("{from}:={to}")]);
        }

        let respawn = match &decl.respawn {
            None => false,
            Some(spanned) => self.boolean(spanned, "respawn")?,
        };
        let respawn_delay = match &decl.respawn_delay {
            None => Duration::ZERO,
            Some(spanned) => {
                let seconds = match &spanned.value {
                    NumberOrText::Number(n) => Ok(*n),
                    NumberOrText::Text(text) => {
                        let text = self.expand(text, at(spanned))?;
                        text.trim().parse::<f64>().map_err(|_| text)
                    }
                };
                match seconds {
                    Ok(s) if s.is_finite() && s >= 0.0 => Duration::from_secs_f64(s),
                    Ok(s) => {
                        return Err((
                            at(spanned),
                            format!("respawn_delay must be >= 0 seconds, not {s}"),
                        ));
                    }
                    Err(text) => {
                        return Err((
                            at(spanned),
                            format!("respawn_delay must be a number of seconds, not `{text}`"),
                        ));
                    }
                }
            }
        };

        let shutdown_on_exit = match &decl.on_exit {
            None => false,
            Some(spanned) => match self.expand(&spanned.value, at(spanned))?.as_str() {
                "shutdown" => true,
                other => {
                    return Err((
                        at(spanned),
                        format!("on_exit must be `shutdown`, not `{other}`"),
                    ));
                }
            },
        };

        let spec = NodeSpec {
            name,
            namespace,
            executable,
            arguments,
            respawn,
            respawn_delay,
            shutdown_on_exit,
        };
        let fqn = spec.fully_qualified_name();
        if let Some(first) = self.node_lines.get(&fqn) {
            return Err((
                at(name_decl),
                format!("duplicate node `{fqn}` (first declared at line {first})"),
            ));
        }
        self.node_lines.insert(fqn, at(name_decl).line);
        self.nodes.push(spec);
        Ok(())
    }

    fn param_arguments(&self, param: &Spanned<ParamDecl>) -> Result<[String; 2], Problem> {
        let p = &param.value;
        match (&p.from, &p.name, &p.value) {
            (Some(from), None, None) => {
                let given = self.subst(from)?;
                let file = self.share_root.join(&given);
                if !file.is_file() {
                    return Err((
                        at(from),
                        format!(
                            "parameter file `{given}` does not exist (looked for {})",
                            file.display()
                        ),
                    ));
                }
                Ok(["--params-file".to_owned(), file.display().to_string()])
            }
            (None, Some(name), Some(value)) => {
                let key = self.subst(name)?;
                check_param_name(&key)
                    .map_err(|m| (at(name), format!("parameter name `{key}` {m}")))?;
                let text = self
                    .render(&value.value, true)
                    .map_err(|m| (at(value), m))?;
                Ok(["-p".to_owned(), format!("{key}:={text}")])
            }
            _ => Err((
                at(param),
                "a param entry is either `{from: <file>}` or `{name: <name>, value: <value>}`"
                    .to_owned(),
            )),
        }
    }

    /// Renders a value the way `-p name:=value` must spell it: rcl reads it as YAML, so `10.0` arrives as a
    /// double and `[1, 2]` as an integer array, just as ros2 launch types substituted strings.
    fn render(&self, value: &ParamValue, top_level: bool) -> Result<String, String> {
        let scope = self.scope();
        Ok(match value {
            ParamValue::Bool(b) => b.to_string(),
            ParamValue::Int(i) => i.to_string(),
            ParamValue::Float(f) => format!("{f:?}"),
            // An empty string must still arrive as a string: bare `name:=` is not YAML at all.
            ParamValue::Text(t) if top_level => match substitute(t, &scope)? {
                empty if empty.is_empty() => "''".to_owned(),
                text => text,
            },
            ParamValue::Text(t) => {
                let t = substitute(t, &scope)?;
                format!("\"{}\"", t.replace('\\', "\\\\").replace('"', "\\\""))
            }
            ParamValue::List(items) if top_level => {
                let items = items
                    .iter()
                    .map(|i| self.render(i, false))
                    .collect::<Result<Vec<_>, _>>()?;
                format!("[{}]", items.join(", "))
            }
            ParamValue::List(_) => {
                return Err("a parameter value cannot be a list of lists".to_owned());
            }
        })
    }

    /// Looks in the bin directory first, then `PATH`; only regular files with an execute bit count.
    fn find_executable(&self, exec: &str) -> Result<PathBuf, String> {
        if exec.is_empty() || exec.contains('/') {
            return Err(format!(
                "exec must be the name of an executable, not `{exec}`"
            ));
        }
        let path_dirs = std::env::var_os("PATH")
            .map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
            .unwrap_or_default();
        self.bin_dir
            .into_iter()
            .map(Path::to_path_buf)
            .chain(path_dirs)
            .map(|dir| dir.join(exec))
            .find(|candidate| {
                candidate
                    .metadata()
                    .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
            })
            .ok_or_else(|| {
                let bin = self
                    .bin_dir
                    .map(|d| format!("{} or ", d.display()))
                    .unwrap_or_default();
                format!("executable `{exec}` not found in {bin}PATH")
            })
    }
}

fn parse_bool(text: &str) -> Option<bool> {
    match text.trim() {
        "true" | "True" | "TRUE" | "1" => Some(true),
        "false" | "False" | "FALSE" | "0" => Some(false),
        _ => None,
    }
}

/// A ROS name token: letters, digits and `_`, not starting with a digit.
fn check_ros_name(token: &str) -> Result<(), String> {
    let mut chars = token.chars();
    match chars.next() {
        None => Err("is empty".to_owned()),
        Some(c) if c.is_ascii_digit() => Err("must not start with a digit".to_owned()),
        _ if token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') => Ok(()),
        _ => Err("may contain only letters, digits and `_`".to_owned()),
    }
}

fn normalise_namespace(ns: &str) -> Result<String, String> {
    let inner = ns.strip_prefix('/').unwrap_or(ns);
    if inner.is_empty() {
        return Ok("/".to_owned());
    }
    for token in inner.split('/') {
        check_ros_name(token).map_err(|m| format!("has a part `{token}` that {m}"))?;
    }
    Ok(format!("/{inner}"))
}

/// Parameter names are name tokens joined by `.`, and may hold `/` (`qos_overrides./tf.publisher.depth`);
/// anything else (spaces, `:=`) would change what `-p name:=value` means.
fn check_param_name(name: &str) -> Result<(), String> {
    let token = |t: &str| {
        !t.is_empty()
            && t.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_/".contains(c))
    };
    if name.split('.').all(token) {
        Ok(())
    } else {
        Err("must be letters, digits, `_` and `/`, in parts joined by `.`".to_owned())
    }
}
