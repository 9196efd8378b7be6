//! The subset of the ros2 launch YAML format that farsight runs, as serde types.
//!
//! The parser is `serde-saphyr`: it deserialises straight into these types, reports line and column for syntax
//! errors, wrong types, unknown and missing keys, and its `Spanned<T>` keeps the position of every value that a
//! later check (substitutions, files, executables, duplicate names) may have to point at. `saphyr`'s node tree
//! would give the same positions but leave all the type checking to hand-written code.
//!
//! Every mapping is `deny_unknown_fields`, as ros2 launch rejects attributes it does not know; keys that ros2
//! launch knows but farsight does not run (`args`, `ros_args`, `env`, `launch-prefix`, ...) are rejected too,
//! so that a file never means less here than it does there.

use serde::Deserialize;
use serde::de::IgnoredAny;
use serde_saphyr::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LaunchFile {
    pub launch: Vec<Entity>,
}

/// One entry of the `launch:` list; a YAML mapping with one key, like ros2 launch's entities.
/// Boxed: a located declaration is hundreds of bytes.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum Entity {
    Arg(Box<Spanned<ArgDecl>>),
    Node(Box<Spanned<NodeDecl>>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ArgDecl {
    pub name: Option<Spanned<String>>,
    pub default: Option<Spanned<String>>,
    pub description: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct NodeDecl {
    pub pkg: Option<Spanned<String>>,
    pub exec: Option<Spanned<String>>,
    pub name: Option<Spanned<String>>,
    pub namespace: Option<Spanned<String>>,
    pub respawn: Option<Spanned<BoolOrText>>,
    pub respawn_delay: Option<Spanned<NumberOrText>>,
    #[serde(default)]
    pub param: Vec<Spanned<ParamDecl>>,
    #[serde(default)]
    pub remap: Vec<Spanned<RemapDecl>>,
    /// `shutdown`: when this node ends (and is not respawned), the whole launch stops, as ros2 launch's
    /// `on_exit="shutdown"`.
    pub on_exit: Option<Spanned<String>>,
    /// ros2 launch's conditions: the node is launched only if `if` is true and `unless` is false (`true`,
    /// `false`, `1`, `0`, after substitution), e.g. `if: $(var with_oracle)`.
    #[serde(rename = "if")]
    pub if_: Option<Spanned<BoolOrText>>,
    pub unless: Option<Spanned<BoolOrText>>,
    /// ros2 launch's `screen`/`log` choice; farsight always forwards output, prefixed, to its own stdout/stderr.
    #[serde(rename = "output")]
    pub _output: Option<IgnoredAny>,
}

/// `respawn: true` and `respawn: "$(var respawn)"` are both valid ros2 launch.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum BoolOrText {
    Bool(bool),
    Text(String),
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum NumberOrText {
    Number(f64),
    Text(String),
}

/// Either `{from: file}` or `{name: n, value: v}`; checked after parsing so the error can say which is wrong.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ParamDecl {
    pub from: Option<Spanned<String>>,
    pub name: Option<Spanned<String>>,
    pub value: Option<Spanned<ParamValue>>,
}

/// A parameter value as YAML typed it; strings may hold substitutions.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum ParamValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
    List(Vec<ParamValue>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RemapDecl {
    pub from: Spanned<String>,
    pub to: Spanned<String>,
}
