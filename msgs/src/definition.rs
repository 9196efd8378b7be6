//! The `.msg` definitions of every known type: a small parser (enough to list fields and dependencies) and
//! the dependency-concatenated schema text that rosbag2 stores for a `ros2msg` schema.

use crate::DEFINITIONS;

#[derive(Debug, thiserror::Error)]
pub enum MsgDefError {
    #[error("no .msg definition is known for `{0}` (farsight_msgs lists the types it knows)")]
    Unknown(String),
    #[error("{type_name}: line {line} `{text}` is not `<type> <name>`")]
    Syntax {
        type_name: String,
        line: usize,
        text: String,
    },
}

/// The element type of a field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FieldType {
    /// `bool`, `uint8`, `float32`, `string`, ... (`byte` and `char` are reported as `uint8`).
    Primitive(String),
    /// Another message, as `package/Name`.
    Message(String),
}

/// How many elements a field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Multiplicity {
    One,
    Array(usize),
    Sequence,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldDef {
    pub name: String,
    pub element: FieldType,
    pub multiplicity: Multiplicity,
}

/// `pkg/Name` from `pkg/msg/Name` or `pkg/Name`.
fn short_name(type_name: &str) -> String {
    type_name.replace("/msg/", "/")
}

/// The `.msg` text of a known type (`sensor_msgs/Image` or `sensor_msgs/msg/Image`).
pub fn definition_of(type_name: &str) -> Result<&'static str, MsgDefError> {
    let wanted = short_name(type_name);
    DEFINITIONS
        .iter()
        .find(|(name, _)| *name == wanted)
        .map(|(_, text)| *text)
        .ok_or(MsgDefError::Unknown(wanted))
}

fn element_type(token: &str, own_package: &str) -> FieldType {
    let base = token.split("<=").next().unwrap_or(token);
    match base {
        "bool" | "float32" | "float64" | "int8" | "uint8" | "int16" | "uint16" | "int32"
        | "uint32" | "int64" | "uint64" | "string" | "wstring" => {
            FieldType::Primitive(base.to_owned())
        }
        "byte" | "char" => FieldType::Primitive("uint8".to_owned()),
        "time" => FieldType::Message("builtin_interfaces/Time".to_owned()),
        "duration" => FieldType::Message("builtin_interfaces/Duration".to_owned()),
        named if named.contains('/') => FieldType::Message(short_name(named)),
        local => FieldType::Message(format!("{own_package}/{local}")),
    }
}

/// The fields of a known type, in order (constants are skipped).
pub fn parse_fields(type_name: &str) -> Result<Vec<FieldDef>, MsgDefError> {
    let type_name = short_name(type_name);
    let own_package = type_name.split('/').next().unwrap_or_default();
    let mut fields = Vec::new();
    for (index, raw) in definition_of(&type_name)?.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let mut tokens = line.split_whitespace();
        let (Some(type_token), Some(name)) = (tokens.next(), tokens.next()) else {
            return Err(MsgDefError::Syntax {
                type_name,
                line: index + 1,
                text: raw.to_owned(),
            });
        };
        if line.contains('=') && !name.contains("<=") && !type_token.contains("<=") {
            continue; // `TYPE NAME=value` is a constant
        }
        let (base, multiplicity) = match type_token.split_once('[') {
            None => (type_token, Multiplicity::One),
            Some((base, rest)) => {
                let bound = rest.trim_end_matches(']');
                match bound.parse::<usize>() {
                    Ok(n) => (base, Multiplicity::Array(n)),
                    Err(_) => (base, Multiplicity::Sequence), // `[]` and bounded `[<=N]`
                }
            }
        };
        fields.push(FieldDef {
            name: name.to_owned(),
            element: element_type(base, own_package),
            multiplicity,
        });
    }
    Ok(fields)
}

/// The schema text rosbag2 writes for a `ros2msg` schema: the type's own definition, then every message it
/// depends on (depth first, each once) after a line of 80 `=` and `MSG: pkg/Name`.
pub fn schema_text(type_name: &str) -> Result<String, MsgDefError> {
    let root = short_name(type_name);
    let mut text = definition_of(&root)?.to_owned();
    let mut seen = vec![root.clone()];
    let mut stack = dependencies(&root)?;
    stack.reverse();
    while let Some(dep) = stack.pop() {
        if seen.contains(&dep) {
            continue;
        }
        text.push_str(&"=".repeat(80));
        text.push_str("\nMSG: ");
        text.push_str(&dep);
        text.push('\n');
        text.push_str(definition_of(&dep)?);
        let mut nested = dependencies(&dep)?;
        nested.reverse();
        stack.extend(nested);
        seen.push(dep);
    }
    Ok(text)
}

fn dependencies(type_name: &str) -> Result<Vec<String>, MsgDefError> {
    Ok(parse_fields(type_name)?
        .into_iter()
        .filter_map(|field| match field.element {
            FieldType::Message(name) => Some(name),
            FieldType::Primitive(_) => None,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_arrays_sequences_and_skips_constants() {
        let fields = parse_fields("sensor_msgs/msg/CameraInfo").unwrap();
        let names: Vec<_> = fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "header",
                "height",
                "width",
                "distortion_model",
                "d",
                "k",
                "r",
                "p",
                "binning_x",
                "binning_y",
                "roi"
            ]
        );
        assert_eq!(fields[4].multiplicity, Multiplicity::Sequence);
        assert_eq!(fields[7].multiplicity, Multiplicity::Array(12));
        assert_eq!(
            fields[10].element,
            FieldType::Message("sensor_msgs/RegionOfInterest".into())
        );
        let status = parse_fields("sensor_msgs/NavSatStatus").unwrap();
        assert_eq!(status.len(), 2, "the ten constants are not fields");
    }

    #[test]
    fn schema_lists_each_dependency_once_depth_first() {
        let text = schema_text("nav_msgs/msg/Odometry").unwrap();
        let deps: Vec<_> = text
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        assert_eq!(
            deps,
            [
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/PoseWithCovariance",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
                "geometry_msgs/TwistWithCovariance",
                "geometry_msgs/Twist",
                "geometry_msgs/Vector3",
            ]
        );
    }

    #[test]
    fn unknown_type_is_named() {
        let err = definition_of("foo_msgs/msg/Bar").unwrap_err();
        assert!(err.to_string().contains("foo_msgs/Bar"), "{err}");
    }
}
