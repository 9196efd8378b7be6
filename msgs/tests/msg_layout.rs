//! Every Rust message struct has exactly the fields of its `.msg` definition, in order and with the same
//! types, so that CDR (which carries no field names) means the same thing on both sides.

use farsight_msgs::{
    FieldDef, FieldType, MessageVisitor, Multiplicity, RosMessage, parse_fields, visit_all_messages,
};
use serde_reflection::{ContainerFormat, Format, Tracer, TracerConfig};

fn primitive_format(name: &str) -> Format {
    match name {
        "bool" => Format::Bool,
        "int8" => Format::I8,
        "uint8" => Format::U8,
        "int16" => Format::I16,
        "uint16" => Format::U16,
        "int32" => Format::I32,
        "uint32" => Format::U32,
        "int64" => Format::I64,
        "uint64" => Format::U64,
        "float32" => Format::F32,
        "float64" => Format::F64,
        "string" | "wstring" => Format::Str,
        other => panic!("no serde format for .msg primitive `{other}`"),
    }
}

fn expected_format(field: &FieldDef) -> Format {
    let element = match &field.element {
        FieldType::Primitive(name) => primitive_format(name),
        // serde-reflection names a struct by its Rust identifier, which is the message's short name.
        FieldType::Message(name) => Format::TypeName(name.rsplit('/').next().unwrap().to_owned()),
    };
    match field.multiplicity {
        Multiplicity::One => element,
        Multiplicity::Array(size) => Format::TupleArray {
            content: Box::new(element),
            size,
        },
        Multiplicity::Sequence => Format::Seq(Box::new(element)),
    }
}

#[derive(Default)]
struct LayoutCheck {
    checked: Vec<String>,
    mismatches: Vec<String>,
}

impl MessageVisitor for LayoutCheck {
    fn visit<T: RosMessage>(&mut self) {
        let full = T::full_name();
        let mut tracer = Tracer::new(TracerConfig::default());
        tracer
            .trace_simple_type::<T>()
            .unwrap_or_else(|e| panic!("tracing {full}: {e}"));
        let registry = tracer.registry().unwrap();
        let Some(ContainerFormat::Struct(fields)) = registry.get(T::NAME) else {
            self.mismatches.push(format!(
                "{full}: Rust type is not a struct named {}",
                T::NAME
            ));
            return;
        };
        let rust: Vec<(String, Format)> = fields
            .iter()
            .map(|f| (f.name.clone(), f.value.clone()))
            .collect();
        let msg: Vec<(String, Format)> = parse_fields(&full)
            .unwrap()
            .iter()
            .map(|f| (f.name.clone(), expected_format(f)))
            .collect();
        if rust != msg {
            self.mismatches
                .push(format!("{full}:\n  .msg: {msg:?}\n  Rust: {rust:?}"));
        }
        self.checked.push(full);
    }
}

#[test]
fn rust_structs_match_msg_definitions() {
    let mut check = LayoutCheck::default();
    visit_all_messages(&mut check);
    assert!(
        check.mismatches.is_empty(),
        "{}",
        check.mismatches.join("\n")
    );
    assert!(
        check.checked.len() >= 30,
        "checked only {:?}",
        check.checked
    );
    for ours in ["FeatureMap", "HeadingScores", "CostMap"] {
        assert!(check.checked.contains(&format!("farsight_msgs/msg/{ours}")));
    }
}

#[test]
fn every_std_definition_file_is_known() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for folder in ["msg", "std_defs"] {
        for entry in walk(&dir.join(folder)) {
            let package = if folder == "msg" {
                "farsight_msgs".to_owned()
            } else {
                entry
                    .parent()
                    .unwrap()
                    .file_name()
                    .unwrap()
                    .to_string_lossy()
                    .into_owned()
            };
            let name = entry.file_stem().unwrap().to_string_lossy();
            farsight_msgs::definition_of(&format!("{package}/{name}"))
                .unwrap_or_else(|e| panic!("{} is not listed in lib.rs: {e}", entry.display()));
        }
    }
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(walk(&path));
        } else if path.extension().is_some_and(|e| e == "msg") {
            files.push(path);
        }
    }
    files
}
