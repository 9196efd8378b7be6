//! Typed node parameters from ROS 2 parameter files and `-p name:=value`, with one clear error per bad key.
//!
//! A node's parameters are a plain struct (`Serialize + Deserialize + Default`) whose `Default` is the
//! documented default of every parameter; nested structs become dotted names (`camera.fx`), as in ROS 2.
//! Loading checks each given key against those defaults (unknown key, wrong type) and then the struct's own
//! [`NodeParams::validate`] (ranges, consistency), naming the key, where its value came from and what is allowed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ros2_client::ParameterValue;
use serde::{Serialize, de::DeserializeOwned};
use serde_json::Value;
use yaml_rust2::{Yaml, YamlLoader};

/// A node's typed parameters.
pub trait NodeParams:
    Serialize + DeserializeOwned + Default + Clone + Send + Sync + 'static
{
    /// Checks ranges and consistency; an error names the offending key and what is allowed.
    fn validate(&self) -> Result<(), Invalid>;

    /// Whether the running node applies a changed value (it follows `Shell::params`). Most nodes read their
    /// parameters once at start, and a `set_parameters` request to them is refused: a change that is
    /// acknowledged and then ignored would mislead whoever sent it.
    const APPLIED_LIVE: bool = false;
}

/// The parameters of a node that has none of its own (only `use_sim_time`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct NoParams {}

impl NodeParams for NoParams {
    fn validate(&self) -> Result<(), Invalid> {
        Ok(())
    }
}

/// A value that [`NodeParams::validate`] rejects.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    pub key: String,
    pub allowed: String,
}

/// `Ok` when `ok`, else an [`Invalid`] for `key` saying what is allowed.
pub fn ensure(ok: bool, key: &str, allowed: impl Into<String>) -> Result<(), Invalid> {
    if ok {
        Ok(())
    } else {
        Err(Invalid {
            key: key.to_owned(),
            allowed: allowed.into(),
        })
    }
}

/// Where a parameter's value came from, for error messages.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    Default,
    File(PathBuf),
    CommandLine,
    Service,
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Default => write!(f, "the default"),
            Source::File(path) => write!(f, "{}", path.display()),
            Source::CommandLine => write!(f, "the command line (-p)"),
            Source::Service => write!(f, "a set_parameters request"),
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ParamError {
    #[error("parameter file {file}: {problem}")]
    File { file: PathBuf, problem: String },
    #[error("unknown parameter `{key}` in {origin} for node {node}; known parameters: {known}")]
    Unknown {
        key: String,
        origin: Source,
        node: String,
        known: String,
    },
    #[error("parameter `{key}` in {origin} is {given}, expected {expected}")]
    Type {
        key: String,
        origin: Source,
        given: String,
        expected: String,
    },
    #[error("parameter `{key}` = {value} (from {origin}): allowed is {allowed}")]
    Range {
        key: String,
        value: String,
        origin: Source,
        allowed: String,
    },
}

/// Flat `dotted.name -> value` view of a parameter struct, with where each value came from.
#[derive(Debug, Clone)]
pub struct ParamTable {
    values: BTreeMap<String, (ParameterValue, Source)>,
}

/// `use_sim_time` is every node's: with it true, `Shell::now_ns` reads `/clock` instead of the system clock.
pub const USE_SIM_TIME: &str = "use_sim_time";

impl ParamTable {
    /// The defaults of `P` (plus `use_sim_time = false`).
    pub fn defaults<P: NodeParams>() -> Self {
        let json = serde_json::to_value(P::default()).expect("parameter structs serialise to JSON");
        let mut flat = BTreeMap::new();
        flatten("", &json, &mut flat);
        let mut values: BTreeMap<_, _> = flat
            .into_iter()
            .map(|(key, value)| (key, (json_to_param(&value), Source::Default)))
            .collect();
        values.insert(
            USE_SIM_TIME.to_owned(),
            (ParameterValue::Boolean(false), Source::Default),
        );
        Self { values }
    }

    /// Sets `key` from `source`, refusing keys that `P` does not have and values of another type.
    pub fn set(
        &mut self,
        node: &str,
        key: &str,
        value: ParameterValue,
        source: Source,
    ) -> Result<(), ParamError> {
        let Some((current, _)) = self.values.get(key) else {
            let known = self.values.keys().cloned().collect::<Vec<_>>().join(", ");
            return Err(ParamError::Unknown {
                key: key.to_owned(),
                origin: source,
                node: node.to_owned(),
                known,
            });
        };
        let value = coerce(current, value).map_err(|given| ParamError::Type {
            key: key.to_owned(),
            origin: source.clone(),
            given,
            expected: type_name(current).to_owned(),
        })?;
        self.values.insert(key.to_owned(), (value, source));
        Ok(())
    }

    pub fn get(&self, key: &str) -> Option<&ParameterValue> {
        self.values.get(key).map(|(value, _)| value)
    }

    pub fn iter(&self) -> impl Iterator<Item = (&str, &ParameterValue)> {
        self.values.iter().map(|(k, (v, _))| (k.as_str(), v))
    }

    /// Builds and validates the typed struct.
    pub fn build<P: NodeParams>(&self) -> Result<P, ParamError> {
        let mut root = Value::Object(Default::default());
        for (key, (value, _)) in self
            .values
            .iter()
            .filter(|(k, _)| k.as_str() != USE_SIM_TIME)
        {
            insert_dotted(&mut root, key, param_to_json(value));
        }
        let params: P = serde_json::from_value(root).map_err(|e| ParamError::Type {
            key: "?".into(),
            origin: Source::Default,
            given: e.to_string(),
            expected: "the parameter struct's layout".into(),
        })?;
        params.validate().map_err(|Invalid { key, allowed }| {
            let (value, source) = self
                .values
                .get(&key)
                .cloned()
                .unwrap_or((ParameterValue::NotSet, Source::Default));
            ParamError::Range {
                value: display(&value),
                key,
                origin: source,
                allowed,
            }
        })?;
        Ok(params)
    }
}

/// Loads `P` for the node `node_fqn` (e.g. `/demo/talker`): defaults, then each parameter file in order
/// (sections `/**`, `node`, `/ns/node`, wildcards), then `-p` overrides; unknown keys, wrong types and
/// invalid values are errors.
pub fn load<P: NodeParams>(
    node_fqn: &str,
    ros_args: &ros2args::Ros2Args,
) -> Result<(P, ParamTable), ParamError> {
    let mut table = ParamTable::defaults::<P>();
    for file in &ros_args.param_files {
        for (key, value) in read_param_file(file, node_fqn)? {
            table.set(node_fqn, &key, value, Source::File(file.clone()))?;
        }
    }
    let node_name = node_fqn.rsplit('/').next().unwrap_or(node_fqn);
    for assignment in ros_args
        .param_assignments
        .iter()
        .filter(|p| p.applies_to_node(node_name))
    {
        let mut flat = BTreeMap::new();
        flatten_yaml(&assignment.name, assignment.value(), &mut flat).map_err(|problem| {
            ParamError::Type {
                key: assignment.name.clone(),
                origin: Source::CommandLine,
                given: problem,
                expected: "a ROS parameter value".into(),
            }
        })?;
        for (key, value) in flat {
            table.set(node_fqn, &key, value, Source::CommandLine)?;
        }
    }
    let params = table.build::<P>()?;
    Ok((params, table))
}

/// The parameters a ROS 2 parameter file gives the node `node_fqn`, flattened to dotted names.
pub fn read_param_file(
    path: &Path,
    node_fqn: &str,
) -> Result<Vec<(String, ParameterValue)>, ParamError> {
    let fail = |problem: String| ParamError::File {
        file: path.to_owned(),
        problem,
    };
    let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot be read: {e}")))?;
    let docs = YamlLoader::load_from_str(&text).map_err(|e| fail(format!("is not YAML: {e}")))?;
    let Some(doc) = docs.first() else {
        return Ok(Vec::new());
    };
    let sections = doc
        .as_hash()
        .ok_or_else(|| fail("must map node names to `ros__parameters`".into()))?;
    let mut out = BTreeMap::new();
    for (section, body) in sections {
        let section = section
            .as_str()
            .ok_or_else(|| fail("node names must be strings".into()))?;
        if !section_matches(section, node_fqn) {
            continue;
        }
        let params = body
            .as_hash()
            .and_then(|h| h.get(&Yaml::String("ros__parameters".into())))
            .ok_or_else(|| {
                fail(format!(
                    "section `{section}` has no `ros__parameters` mapping"
                ))
            })?;
        if !matches!(params, Yaml::Hash(_)) {
            return Err(fail(format!(
                "`{section}.ros__parameters` must be a mapping"
            )));
        }
        flatten_yaml("", params, &mut out)
            .map_err(|problem| fail(format!("in `{section}`: {problem}")))?;
    }
    Ok(out.into_iter().collect())
}

/// Whether a parameter-file section applies to the node, as rcl decides: the section is a fully-qualified
/// node name (a missing leading `/` is implied) or a wildcard pattern (`/**`, `/**/talker`, `/demo/*`).
fn section_matches(section: &str, node_fqn: &str) -> bool {
    let pattern = if section.starts_with('/') {
        section.to_owned()
    } else {
        format!("/{section}")
    };
    if pattern.contains('*') {
        ros2args::match_wildcard_pattern(&pattern, node_fqn)
    } else {
        pattern == node_fqn
    }
}

fn flatten_yaml(
    prefix: &str,
    yaml: &Yaml,
    out: &mut BTreeMap<String, ParameterValue>,
) -> Result<(), String> {
    let value = match yaml {
        Yaml::Hash(map) => {
            for (k, v) in map {
                let k = k.as_str().ok_or("parameter names must be strings")?;
                let key = if prefix.is_empty() {
                    k.to_owned()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten_yaml(&key, v, out)?;
            }
            return Ok(());
        }
        Yaml::Boolean(b) => ParameterValue::Boolean(*b),
        Yaml::Integer(i) => ParameterValue::Integer(*i),
        Yaml::Real(_) => {
            ParameterValue::Double(yaml.as_f64().ok_or(format!("`{prefix}` is not a number"))?)
        }
        Yaml::String(s) => ParameterValue::String(s.clone()),
        Yaml::Array(items) => yaml_array(prefix, items)?,
        other => return Err(format!("`{prefix}` has an unsupported value {other:?}")),
    };
    out.insert(prefix.to_owned(), value);
    Ok(())
}

fn yaml_array(key: &str, items: &[Yaml]) -> Result<ParameterValue, String> {
    let mixed = || format!("`{key}` mixes types; ROS arrays hold one type");
    Ok(match items.first() {
        None => ParameterValue::StringArray(Vec::new()),
        Some(Yaml::Boolean(_)) => ParameterValue::BooleanArray(
            items
                .iter()
                .map(|v| v.as_bool().ok_or_else(mixed))
                .collect::<Result<_, _>>()?,
        ),
        Some(Yaml::Integer(_)) => ParameterValue::IntegerArray(
            items
                .iter()
                .map(|v| v.as_i64().ok_or_else(mixed))
                .collect::<Result<_, _>>()?,
        ),
        Some(Yaml::Real(_)) => ParameterValue::DoubleArray(
            items
                .iter()
                .map(|v| {
                    v.as_f64()
                        .or_else(|| v.as_i64().map(|i| i as f64))
                        .ok_or_else(mixed)
                })
                .collect::<Result<_, _>>()?,
        ),
        Some(Yaml::String(_)) => ParameterValue::StringArray(
            items
                .iter()
                .map(|v| v.as_str().map(str::to_owned).ok_or_else(mixed))
                .collect::<Result<_, _>>()?,
        ),
        Some(other) => {
            return Err(format!(
                "`{key}` holds {other:?}; ROS arrays hold bools, integers, doubles or strings"
            ));
        }
    })
}

/// `value` as the type of `current`, where ROS 2 would accept it (an integer for a double, an empty array
/// for any array); `Err` describes what was given.
fn coerce(current: &ParameterValue, value: ParameterValue) -> Result<ParameterValue, String> {
    use ParameterValue as V;
    match (current, value) {
        (V::Double(_), V::Integer(i)) => Ok(V::Double(i as f64)),
        (V::DoubleArray(_), V::IntegerArray(a)) => {
            Ok(V::DoubleArray(a.into_iter().map(|i| i as f64).collect()))
        }
        (V::BooleanArray(_) | V::IntegerArray(_) | V::DoubleArray(_), V::StringArray(a))
            if a.is_empty() =>
        {
            Ok(empty_like(current))
        }
        (c, v) if std::mem::discriminant(c) == std::mem::discriminant(&v) => Ok(v),
        (_, v) => Err(format!("{} {}", type_name(&v), display(&v))),
    }
}

fn empty_like(value: &ParameterValue) -> ParameterValue {
    match value {
        ParameterValue::BooleanArray(_) => ParameterValue::BooleanArray(Vec::new()),
        ParameterValue::IntegerArray(_) => ParameterValue::IntegerArray(Vec::new()),
        ParameterValue::DoubleArray(_) => ParameterValue::DoubleArray(Vec::new()),
        _ => ParameterValue::StringArray(Vec::new()),
    }
}

/// ROS 2's own words for parameter types (as `ros2 param describe` prints them).
pub fn type_name(value: &ParameterValue) -> &'static str {
    match value {
        ParameterValue::NotSet => "not set",
        ParameterValue::Boolean(_) => "a bool",
        ParameterValue::Integer(_) => "an integer",
        ParameterValue::Double(_) => "a double",
        ParameterValue::String(_) => "a string",
        ParameterValue::ByteArray(_) => "a byte array",
        ParameterValue::BooleanArray(_) => "a bool array",
        ParameterValue::IntegerArray(_) => "an integer array",
        ParameterValue::DoubleArray(_) => "a double array",
        ParameterValue::StringArray(_) => "a string array",
    }
}

fn display(value: &ParameterValue) -> String {
    param_to_json(value).to_string()
}

fn flatten(prefix: &str, json: &Value, out: &mut BTreeMap<String, Value>) {
    match json {
        Value::Object(map) => {
            for (k, v) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        other => {
            out.insert(prefix.to_owned(), other.clone());
        }
    }
}

fn insert_dotted(root: &mut Value, key: &str, value: Value) {
    let mut node = root;
    let mut parts = key.split('.').peekable();
    while let Some(part) = parts.next() {
        let map = node.as_object_mut().expect("parameter groups are objects");
        if parts.peek().is_none() {
            map.insert(part.to_owned(), value);
            return;
        }
        node = map
            .entry(part.to_owned())
            .or_insert_with(|| Value::Object(Default::default()));
    }
}

fn json_to_param(value: &Value) -> ParameterValue {
    match value {
        Value::Bool(b) => ParameterValue::Boolean(*b),
        Value::Number(n) if n.is_f64() => ParameterValue::Double(n.as_f64().unwrap_or_default()),
        Value::Number(n) => ParameterValue::Integer(n.as_i64().unwrap_or_default()),
        Value::String(s) => ParameterValue::String(s.clone()),
        Value::Array(items) => match items.first() {
            Some(Value::Bool(_)) => {
                ParameterValue::BooleanArray(items.iter().filter_map(Value::as_bool).collect())
            }
            Some(Value::Number(n)) if n.is_f64() => {
                ParameterValue::DoubleArray(items.iter().filter_map(Value::as_f64).collect())
            }
            Some(Value::Number(_)) => {
                ParameterValue::IntegerArray(items.iter().filter_map(Value::as_i64).collect())
            }
            _ => ParameterValue::StringArray(
                items
                    .iter()
                    .filter_map(|v| v.as_str().map(str::to_owned))
                    .collect(),
            ),
        },
        Value::Null | Value::Object(_) => {
            panic!("parameter defaults must be values, not {value}: give every field a default")
        }
    }
}

fn param_to_json(value: &ParameterValue) -> Value {
    match value {
        ParameterValue::NotSet => Value::Null,
        ParameterValue::Boolean(b) => Value::from(*b),
        ParameterValue::Integer(i) => Value::from(*i),
        ParameterValue::Double(d) => Value::from(*d),
        ParameterValue::String(s) => Value::from(s.clone()),
        ParameterValue::ByteArray(a) => Value::from(a.clone()),
        ParameterValue::BooleanArray(a) => Value::from(a.clone()),
        ParameterValue::IntegerArray(a) => Value::from(a.clone()),
        ParameterValue::DoubleArray(a) => Value::from(a.clone()),
        ParameterValue::StringArray(a) => Value::from(a.clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Camera {
        fx: f64,
        frame: String,
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Talker {
        rate_hz: f64,
        channels: i64,
        half: bool,
        camera: Camera,
        bins: Vec<f64>,
    }

    impl Default for Talker {
        fn default() -> Self {
            Self {
                rate_hz: 10.0,
                channels: 384,
                half: false,
                camera: Camera {
                    fx: 477.6,
                    frame: "cam".into(),
                },
                bins: vec![0.5],
            }
        }
    }

    impl NodeParams for Talker {
        fn validate(&self) -> Result<(), Invalid> {
            ensure(
                self.rate_hz > 0.0 && self.rate_hz <= 100.0,
                "rate_hz",
                "(0, 100] Hz",
            )?;
            ensure(self.channels >= 1, "channels", "at least 1")
        }
    }

    fn args(list: &[&str]) -> ros2args::Ros2Args {
        let argv: Vec<String> = ["node", "--ros-args"]
            .iter()
            .chain(list)
            .map(|s| s.to_string())
            .collect();
        ros2args::parse_ros2_args(&argv).unwrap().0
    }

    fn file(text: &str) -> tempfile::NamedTempFile {
        let f = tempfile::Builder::new().suffix(".yaml").tempfile().unwrap();
        std::fs::write(f.path(), text).unwrap();
        f
    }

    #[test]
    fn file_sections_wildcards_nesting_and_overrides() {
        let f = file(
            "/**:\n  ros__parameters:\n    rate_hz: 5\n    use_sim_time: true\n\
             /demo/talker:\n  ros__parameters:\n    camera:\n      fx: 500.5\n    bins: [1, 2]\n\
             other:\n  ros__parameters:\n    rate_hz: 99.0\n\
             talker:\n  ros__parameters:\n    rate_hz: 98.0\n",
        );
        let path = f.path().display().to_string();
        let (p, table) = load::<Talker>(
            "/demo/talker",
            &args(&[
                "--params-file",
                &path,
                "-p",
                "channels:=768",
                "-p",
                "camera.frame:=left",
            ]),
        )
        .unwrap();
        assert_eq!(p.rate_hz, 5.0, "an integer is accepted for a double");
        assert_eq!(p.channels, 768);
        assert_eq!(
            p.camera,
            Camera {
                fx: 500.5,
                frame: "left".into()
            }
        );
        assert_eq!(p.bins, vec![1.0, 2.0]);
        assert_eq!(
            table.get(USE_SIM_TIME),
            Some(&ParameterValue::Boolean(true))
        );
    }

    #[test]
    fn unknown_key_names_key_file_and_known_keys() {
        let f = file("talker:\n  ros__parameters:\n    rat_hz: 5.0\n");
        let path = f.path().display().to_string();
        let err = load::<Talker>("/talker", &args(&["--params-file", &path]))
            .unwrap_err()
            .to_string();
        assert!(err.starts_with(&format!("unknown parameter `rat_hz` in {path} for node /talker; known parameters: bins, camera.frame, camera.fx, channels")), "{err}");
    }

    #[test]
    fn wrong_type_names_given_and_expected() {
        let err = load::<Talker>("/talker", &args(&["-p", "half:=yes_please"]))
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "parameter `half` in the command line (-p) is a string \"yes_please\", expected a bool"
        );
    }

    #[test]
    fn out_of_range_names_value_source_and_allowed() {
        let f = file("/**:\n  ros__parameters:\n    rate_hz: -2.5\n");
        let path = f.path().display().to_string();
        let err = load::<Talker>("/talker", &args(&["--params-file", &path]))
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            format!("parameter `rate_hz` = -2.5 (from {path}): allowed is (0, 100] Hz")
        );
    }

    #[test]
    fn missing_and_malformed_files() {
        let err = load::<Talker>("/talker", &args(&["--params-file", "/nonexistent/p.yaml"]))
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("parameter file /nonexistent/p.yaml: cannot be read"),
            "{err}"
        );
        let f = file("talker:\n  rate_hz: 3.0\n");
        let err = load::<Talker>(
            "/talker",
            &args(&["--params-file", &f.path().display().to_string()]),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.ends_with("section `talker` has no `ros__parameters` mapping"),
            "{err}"
        );
    }

    #[test]
    fn defaults_are_valid_and_flattened() {
        let table = ParamTable::defaults::<Talker>();
        let keys: Vec<_> = table.iter().map(|(k, _)| k).collect();
        assert_eq!(
            keys,
            [
                "bins",
                "camera.frame",
                "camera.fx",
                "channels",
                "half",
                "rate_hz",
                "use_sim_time"
            ]
        );
        assert_eq!(table.build::<Talker>().unwrap(), Talker::default());
    }
}
