//! `load`: what a launch file turns into, and one located error for each kind of mistake.

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::time::Duration;

use farsight_launch::{LaunchArg, LaunchError, LaunchPlan, LoadOptions, NodeSpec, Position, load};
use tempfile::TempDir;

/// A repository in miniature: `launch_specs/`, `params/talker.yaml` and an executable `bin/talker`.
struct Repo {
    dir: TempDir,
}

impl Repo {
    fn new() -> Repo {
        let dir = tempfile::tempdir().unwrap();
        for sub in ["launch_specs", "params", "bin"] {
            std::fs::create_dir(dir.path().join(sub)).unwrap();
        }
        std::fs::write(
            dir.path().join("params/talker.yaml"),
            "talker:\n  ros__parameters: {}\n",
        )
        .unwrap();
        let exe = dir.path().join("bin/talker");
        std::fs::write(&exe, "#!/bin/sh\nexit 0\n").unwrap();
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).unwrap();
        Repo { dir }
    }

    fn root(&self) -> PathBuf {
        self.dir.path().canonicalize().unwrap()
    }

    fn file(&self) -> PathBuf {
        self.dir.path().join("launch_specs/test.launch.yaml")
    }

    fn load(&self, yaml: &str, args: &[&str]) -> Result<LaunchPlan, LaunchError> {
        std::fs::write(self.file(), yaml).unwrap();
        let options = LoadOptions {
            args: args.iter().map(|a| a.parse().unwrap()).collect(),
            bin_dir: Some(self.dir.path().join("bin")),
            share_root: None,
        };
        load(&self.file(), &options)
    }

    /// Loads `yaml`, expects a validation error at `line` (and `column` when given), returns the message.
    fn error_at(&self, yaml: &str, args: &[&str], line: u64, column: Option<u64>) -> String {
        let err = self.load(yaml, args).expect_err("the file is invalid");
        let message = err.to_string();
        let position = err
            .position()
            .unwrap_or_else(|| panic!("no position in `{message}`"));
        assert_eq!(position.line, line, "wrong line in `{message}`");
        if let Some(column) = column {
            assert_eq!(position.column, column, "wrong column in `{message}`");
        }
        let prefix = format!("{}:{line}:", self.file().display());
        assert!(
            message.starts_with(&prefix),
            "`{message}` does not start with `{prefix}`"
        );
        message
    }
}

const EXAMPLE: &str = r#"launch:
- arg: {name: "talker_rate", default: "10.0", description: "publish rate, Hz"}
- node:
    pkg: "farsight_demo"
    exec: "talker"
    name: "talker"
    namespace: "demo"
    respawn: "true"
    respawn_delay: 1.5
    param:
    - {from: "$(find-pkg-share farsight_demo)/params/talker.yaml"}
    - {name: "rate_hz", value: "$(var talker_rate)"}
    remap:
    - {from: "/features", to: "/radio/features"}
    - {from: "image", to: "/camera/image_raw"}
    output: screen
"#;

fn strings(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

#[test]
fn the_example_becomes_the_command_line_ros2_launch_would_pass() {
    let repo = Repo::new();
    let plan = repo.load(EXAMPLE, &[]).unwrap();
    let params = repo.root().join("params/talker.yaml");
    assert_eq!(
        plan.nodes,
        [NodeSpec {
            name: "talker".into(),
            namespace: Some("/demo".into()),
            executable: repo.dir.path().join("bin/talker"),
            arguments: strings(&[
                "--ros-args",
                "-r",
                "__node:=talker",
                "-r",
                "__ns:=/demo",
                "--params-file",
                params.to_str().unwrap(),
                "-p",
                "rate_hz:=10.0",
                "-r",
                "/features:=/radio/features",
                "-r",
                "image:=/camera/image_raw",
            ]),
            respawn: true,
            respawn_delay: Duration::from_millis(1500),
            shutdown_on_exit: false,
        }]
    );
    assert_eq!(plan.nodes[0].fully_qualified_name(), "/demo/talker");
}

#[test]
fn command_line_arguments_override_defaults() {
    let repo = Repo::new();
    let plan = repo.load(EXAMPLE, &["talker_rate:=2.5"]).unwrap();
    assert!(plan.nodes[0].arguments.contains(&"rate_hz:=2.5".to_owned()));
    // ros2 launch semantics: the last of two assignments wins.
    let plan = repo
        .load(EXAMPLE, &["talker_rate:=1", "talker_rate:=3"])
        .unwrap();
    assert!(plan.nodes[0].arguments.contains(&"rate_hz:=3".to_owned()));
}

#[test]
fn a_minimal_node_gets_no_namespace_and_no_respawn() {
    let repo = Repo::new();
    let plan = repo
        .load("launch:\n- node: {pkg: p, exec: talker, name: solo}\n", &[])
        .unwrap();
    let node = &plan.nodes[0];
    assert_eq!(
        node.arguments,
        strings(&["--ros-args", "-r", "__node:=solo"])
    );
    assert_eq!((node.namespace.as_deref(), node.respawn), (None, false));
    assert_eq!(node.respawn_delay, Duration::ZERO);
    assert_eq!(node.fully_qualified_name(), "/solo");
}

/// ros2 launch's `if`/`unless` on a node: only the nodes whose conditions hold are launched; a condition
/// that is not a boolean is an error naming it.
#[test]
fn if_and_unless_choose_the_nodes_launched() {
    let repo = Repo::new();
    let yaml = r#"launch:
- arg: {name: oracle, default: "false"}
- node: {pkg: p, exec: talker, name: always}
- node: {pkg: p, exec: talker, name: with_oracle, if: $(var oracle)}
- node: {pkg: p, exec: talker, name: without_oracle, unless: $(var oracle)}
- node: {pkg: p, exec: talker, name: never, if: false}
"#;
    let names = |args: &[&str]| -> Vec<String> {
        repo.load(yaml, args)
            .unwrap()
            .nodes
            .iter()
            .map(|n| n.name.clone())
            .collect()
    };
    assert_eq!(names(&[]), ["always", "without_oracle"]);
    assert_eq!(names(&["oracle:=true"]), ["always", "with_oracle"]);
    assert_eq!(names(&["oracle:=1"]), ["always", "with_oracle"]);
    let message = repo.error_at(yaml, &["oracle:=maybe"], 4, None);
    assert!(
        message.contains("if must be true or false, not `maybe`"),
        "{message}"
    );
}

#[test]
fn typed_values_relative_files_and_order_are_kept() {
    let repo = Repo::new();
    let yaml = r#"launch:
- arg: {name: ns, default: "/robot/$(env FARSIGHT_SURELY_UNSET_42 front)"}
- node:
    pkg: p
    exec: talker
    name: typed
    namespace: "$(var ns)"
    respawn: false
    param:
    - {name: count, value: 3}
    - {name: enabled, value: true}
    - {name: gain, value: 2.0}
    - {name: frame, value: base_link}
    - {name: sizes, value: [1, 2]}
    - {name: names, value: ["a", "b c"]}
    - {from: params/talker.yaml}
    - {name: count, value: 4}
"#;
    let plan = repo.load(yaml, &[]).unwrap();
    let node = &plan.nodes[0];
    let params = repo.root().join("params/talker.yaml");
    assert_eq!(node.namespace.as_deref(), Some("/robot/front"));
    assert_eq!(
        node.arguments[5..],
        strings(&[
            "-p",
            "count:=3",
            "-p",
            "enabled:=true",
            "-p",
            "gain:=2.0",
            "-p",
            "frame:=base_link",
            "-p",
            "sizes:=[1, 2]",
            "-p",
            r#"names:=["a", "b c"]"#,
            "--params-file",
            params.to_str().unwrap(),
            "-p",
            "count:=4",
        ])[..]
    );
}

#[test]
fn the_same_name_in_two_namespaces_is_fine() {
    let repo = Repo::new();
    let yaml = "launch:\n- node: {pkg: p, exec: talker, name: a, namespace: left}\n- node: {pkg: p, exec: talker, name: a, namespace: /right}\n";
    let plan = repo.load(yaml, &[]).unwrap();
    let names: Vec<_> = plan
        .nodes
        .iter()
        .map(NodeSpec::fully_qualified_name)
        .collect();
    assert_eq!(names, ["/left/a", "/right/a"]);
}

#[test]
fn yaml_syntax_error() {
    let yaml = "launch:\n- node: {pkg: p, exec: talker, name: a}\n- node: {pkg: p, exec: [talker, name: b}\n";
    Repo::new().error_at(yaml, &[], 3, None);
}

#[test]
fn unknown_key_names_the_key_line_and_column() {
    let yaml = EXAMPLE.replace("    output: screen", "    outptu: screen");
    let message = Repo::new().error_at(&yaml, &[], 16, Some(5));
    assert!(message.contains("unknown field `outptu`"), "{message}");
}

#[test]
fn unknown_key_in_a_param_and_an_unsupported_entity() {
    let repo = Repo::new();
    let yaml = EXAMPLE.replace(r#"{name: "rate_hz", value:"#, r#"{nmae: "rate_hz", value:"#);
    let message = repo.error_at(&yaml, &[], 12, None);
    assert!(message.contains("unknown field `nmae`"), "{message}");
    let yaml =
        "launch:\n- node: {pkg: p, exec: talker, name: a}\n- include: {file: other.launch.yaml}\n";
    let message = repo.error_at(yaml, &[], 3, Some(3));
    assert!(message.contains("unknown variant `include`"), "{message}");
    let yaml = EXAMPLE.replace(
        r#"{name: "rate_hz", value:"#,
        r#"{from: params/talker.yaml, name: "rate_hz", value:"#,
    );
    let message = repo.error_at(&yaml, &[], 12, Some(7));
    assert!(message.contains("a param entry is either"), "{message}");
    let message = repo.error_at("lunch: []\n", &[], 1, Some(1));
    assert!(message.contains("unknown field `lunch`"), "{message}");
}

#[test]
fn missing_required_key() {
    let yaml = EXAMPLE.replace("    exec: \"talker\"\n", "");
    let message = Repo::new().error_at(&yaml, &[], 4, None);
    assert!(
        message.contains("node is missing the required key `exec`"),
        "{message}"
    );
    let yaml = "launch:\n- arg: {default: x}\n";
    let message = Repo::new().error_at(yaml, &[], 2, None);
    assert!(
        message.contains("arg is missing the required key `name`"),
        "{message}"
    );
    let yaml = EXAMPLE.replace(r#"{from: "image", to"#, r#"{frm: "image", to"#);
    Repo::new().error_at(&yaml, &[], 15, None);
}

#[test]
fn wrong_types() {
    let repo = Repo::new();
    let yaml = EXAMPLE.replace("respawn_delay: 1.5", "respawn_delay: soon");
    let message = repo.error_at(&yaml, &[], 9, Some(20));
    assert!(
        message.contains("respawn_delay must be a number of seconds, not `soon`"),
        "{message}"
    );
    let yaml = EXAMPLE.replace(r#"exec: "talker""#, "exec: [talker]");
    repo.error_at(&yaml, &[], 5, Some(11));
    let yaml = EXAMPLE.replace(r#"respawn: "true""#, "respawn: sometimes");
    let message = repo.error_at(&yaml, &[], 8, None);
    assert!(
        message.contains("respawn must be true or false"),
        "{message}"
    );
    let yaml = EXAMPLE.replace("remap:\n    - {from: \"/features\", to: \"/radio/features\"}\n    - {from: \"image\", to: \"/camera/image_raw\"}", "remap: /features");
    repo.error_at(&yaml, &[], 13, None);
    let yaml = EXAMPLE.replace(r#"name: "talker""#, r#"name: "1talker""#);
    let message = repo.error_at(&yaml, &[], 6, Some(11));
    assert!(message.contains("must not start with a digit"), "{message}");
}

#[test]
fn unknown_var_and_unsupported_substitution() {
    let repo = Repo::new();
    let yaml = EXAMPLE.replace("$(var talker_rate)", "$(var talker_rat)");
    let message = repo.error_at(&yaml, &[], 12, None);
    assert!(
        message.contains("unknown launch argument `talker_rat`"),
        "{message}"
    );
    assert!(message.contains("[talker_rate]"), "{message}");
    // Arguments are evaluated in order, as ros2 launch does: a use before the declaration is unknown.
    let yaml = "launch:\n- node: {pkg: p, exec: talker, name: \"$(var n)\"}\n- arg: {name: n, default: a}\n";
    repo.error_at(yaml, &[], 2, None);
    let yaml = EXAMPLE.replace(
        "$(find-pkg-share farsight_demo)",
        "$(find-pkg-prefix farsight_demo)",
    );
    let message = repo.error_at(&yaml, &[], 11, None);
    assert!(message.contains("unsupported substitution"), "{message}");
}

#[test]
fn required_argument_and_undeclared_argument() {
    let repo = Repo::new();
    let yaml = EXAMPLE.replace(r#"default: "10.0", "#, "");
    let message = repo.error_at(&yaml, &[], 2, Some(15));
    assert!(
        message.contains("`talker_rate` (publish rate, Hz) has no default"),
        "{message}"
    );
    let plan = repo.load(&yaml, &["talker_rate:=7"]).unwrap();
    assert!(plan.nodes[0].arguments.contains(&"rate_hz:=7".to_owned()));

    let err = repo.load(EXAMPLE, &["talker_rat:=7"]).unwrap_err();
    assert_eq!(err.position(), None);
    let message = err.to_string();
    assert!(
        message.starts_with(&format!("{}: ", repo.file().display())),
        "{message}"
    );
    assert!(
        message.contains("`talker_rat` is given on the command line but not declared"),
        "{message}"
    );
}

#[test]
fn missing_params_file() {
    let yaml = EXAMPLE.replace("params/talker.yaml", "params/listener.yaml");
    let message = Repo::new().error_at(&yaml, &[], 11, Some(14));
    assert!(message.contains("parameter file `"), "{message}");
    assert!(
        message.contains("params/listener.yaml` does not exist"),
        "{message}"
    );
}

#[test]
fn missing_executable() {
    let repo = Repo::new();
    let yaml = EXAMPLE.replace(r#"exec: "talker""#, r#"exec: "talkr""#);
    let message = repo.error_at(&yaml, &[], 5, Some(11));
    assert!(
        message.contains("executable `talkr` not found in"),
        "{message}"
    );
    // Not executable is the same as not there.
    std::fs::write(repo.dir.path().join("bin/talkr"), "#!/bin/sh\n").unwrap();
    repo.error_at(&yaml, &[], 5, Some(11));
}

#[test]
fn executables_are_found_on_path_after_the_bin_dir() {
    // `sh` is on every PATH and not in the bin dir.
    let plan = Repo::new()
        .load("launch:\n- node: {pkg: p, exec: sh, name: a}\n", &[])
        .unwrap();
    assert!(plan.nodes[0].executable.ends_with("sh"));
    assert!(plan.nodes[0].executable.is_absolute());
}

#[test]
fn duplicate_node_name_in_one_namespace() {
    let yaml = "launch:\n- node: {pkg: p, exec: talker, name: a, namespace: demo}\n- node:\n    pkg: p\n    exec: talker\n    name: a\n    namespace: /demo\n";
    let message = Repo::new().error_at(yaml, &[], 6, Some(11));
    assert!(
        message.contains("duplicate node `/demo/a` (first declared at line 2)"),
        "{message}"
    );
}

#[test]
fn launch_argument_syntax() {
    assert_eq!(
        "a:=b:=c".parse::<LaunchArg>().unwrap(),
        LaunchArg {
            name: "a".into(),
            value: "b:=c".into()
        }
    );
    assert!("a=b".parse::<LaunchArg>().is_err());
    assert!(":=b".parse::<LaunchArg>().is_err());
}

#[test]
fn an_unreadable_file_is_an_error_naming_it() {
    let missing = Path::new("/nonexistent/x.launch.yaml");
    let err = load(missing, &LoadOptions::default()).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("/nonexistent/x.launch.yaml: cannot read"),
        "{err}"
    );
    assert_eq!(err.position(), None::<Position>);
}

#[test]
fn parameter_names_follow_ros_rules() {
    let repo = Repo::new();
    let yaml = |name: &str| {
        format!(
            "launch:\n- node:\n    pkg: p\n    exec: talker\n    name: a\n    param:\n    - {{name: \"{name}\", value: 1}}\n"
        )
    };
    let plan = repo
        .load(&yaml("qos_overrides./tf.publisher.depth"), &[])
        .unwrap();
    assert_eq!(
        plan.nodes[0].arguments.last().unwrap(),
        "qos_overrides./tf.publisher.depth:=1"
    );
    let message = repo.error_at(&yaml("rate hz"), &[], 7, Some(14));
    assert!(
        message.contains("parameter name `rate hz` must be"),
        "{message}"
    );
}

/// The nodes parse their command line with `ros2args`; it must read back what the file says.
#[test]
fn ros2args_reads_the_command_line_back() {
    let repo = Repo::new();
    let yaml = r#"launch:
- node:
    pkg: p
    exec: talker
    name: talker
    namespace: demo
    param:
    - {from: params/talker.yaml}
    - {name: count, value: 3}
    - {name: enabled, value: true}
    - {name: rate_hz, value: "10.0"}
    - {name: frame, value: base_link}
    - {name: course, value: ""}
    - {name: names, value: ["a", "b c"]}
    remap:
    - {from: /features, to: /radio/features}
"#;
    let node = repo.load(yaml, &[]).unwrap().nodes.remove(0);
    let argv = std::iter::once("talker".to_owned()).chain(node.arguments);
    let (parsed, user_args) = ros2args::Ros2Args::from_args(argv).unwrap();
    assert_eq!(user_args, ["talker"]);
    let remaps: Vec<_> = parsed
        .remap_rules
        .iter()
        .map(|r| (r.from.as_str(), r.to.as_str()))
        .collect();
    assert_eq!(
        remaps,
        [
            ("__node", "talker"),
            ("__ns", "/demo"),
            ("/features", "/radio/features")
        ]
    );
    assert_eq!(parsed.param_files, [repo.root().join("params/talker.yaml")]);
    let param = |name: &str| {
        parsed
            .param_assignments
            .iter()
            .find(|p| p.name == name)
            .unwrap()
    };
    assert_eq!(param("count").as_i64(), Some(3));
    assert_eq!(param("enabled").as_bool(), Some(true));
    assert_eq!(param("rate_hz").as_f64(), Some(10.0));
    assert_eq!(param("frame").as_str(), Some("base_link"));
    assert_eq!(
        param("course").as_str(),
        Some(""),
        "an empty string stays a string"
    );
    let names: Vec<_> = param("names")
        .as_vec()
        .unwrap()
        .iter()
        .map(|y| y.as_str().unwrap())
        .collect();
    assert_eq!(names, ["a", "b c"]);
}
