//! The MCAP format's official conformance files read, record for record, as their `.json` expectations say.
//!
//! This checks the record-level reading that BagReader is built on (the mcap crate's sans-io LinearReader,
//! with chunks decompressed and CRCs validated). It follows foxglove's "streamed" reader convention
//! (`rust/examples/conformance_reader.rs` upstream): every record in file order, the records inside chunks
//! in place of the chunks, MessageIndex records skipped. Every numeric field is a decimal string, byte
//! arrays are lists of decimal strings, maps have string values. The one field the JSON lacks is an
//! Attachment's CRC (newer upstream expectations carry it; these do not), so it is not compared.

use std::path::Path;

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde_json::{Value, json};

fn bytes(data: &[u8]) -> Value {
    data.iter().map(|b| Value::String(b.to_string())).collect()
}

fn map<K: ToString, V: ToString>(items: impl IntoIterator<Item = (K, V)>) -> Value {
    Value::Object(
        items
            .into_iter()
            .map(|(k, v)| (k.to_string(), Value::String(v.to_string())))
            .collect(),
    )
}

/// A record as the conformance JSON writes it: `{"type", "fields": [[name, value], ...]}`, fields sorted.
fn as_json(record: &Record<'_>) -> Value {
    let s = |v: &dyn ToString| Value::String(v.to_string());
    let (kind, fields): (&str, Vec<(&str, Value)>) = match record {
        Record::Header(h) => (
            "Header",
            vec![("library", s(&h.library)), ("profile", s(&h.profile))],
        ),
        Record::Footer(f) => (
            "Footer",
            vec![
                ("summary_crc", s(&f.summary_crc)),
                ("summary_offset_start", s(&f.summary_offset_start)),
                ("summary_start", s(&f.summary_start)),
            ],
        ),
        Record::Schema { header, data } => (
            "Schema",
            vec![
                ("data", bytes(data)),
                ("encoding", s(&header.encoding)),
                ("id", s(&header.id)),
                ("name", s(&header.name)),
            ],
        ),
        Record::Channel(c) => (
            "Channel",
            vec![
                ("id", s(&c.id)),
                ("message_encoding", s(&c.message_encoding)),
                ("metadata", map(c.metadata.iter())),
                ("schema_id", s(&c.schema_id)),
                ("topic", s(&c.topic)),
            ],
        ),
        Record::Message { header, data } => (
            "Message",
            vec![
                ("channel_id", s(&header.channel_id)),
                ("data", bytes(data)),
                ("log_time", s(&header.log_time)),
                ("publish_time", s(&header.publish_time)),
                ("sequence", s(&header.sequence)),
            ],
        ),
        Record::ChunkIndex(i) => (
            "ChunkIndex",
            vec![
                ("chunk_length", s(&i.chunk_length)),
                ("chunk_start_offset", s(&i.chunk_start_offset)),
                ("compressed_size", s(&i.compressed_size)),
                ("compression", s(&i.compression)),
                ("message_end_time", s(&i.message_end_time)),
                ("message_index_length", s(&i.message_index_length)),
                ("message_index_offsets", map(i.message_index_offsets.iter())),
                ("message_start_time", s(&i.message_start_time)),
                ("uncompressed_size", s(&i.uncompressed_size)),
            ],
        ),
        Record::Attachment { header, data, .. } => (
            "Attachment",
            vec![
                ("create_time", s(&header.create_time)),
                ("data", bytes(data)),
                ("log_time", s(&header.log_time)),
                ("media_type", s(&header.media_type)),
                ("name", s(&header.name)),
            ],
        ),
        Record::AttachmentIndex(i) => (
            "AttachmentIndex",
            vec![
                ("create_time", s(&i.create_time)),
                ("data_size", s(&i.data_size)),
                ("length", s(&i.length)),
                ("log_time", s(&i.log_time)),
                ("media_type", s(&i.media_type)),
                ("name", s(&i.name)),
                ("offset", s(&i.offset)),
            ],
        ),
        Record::Statistics(st) => (
            "Statistics",
            vec![
                ("attachment_count", s(&st.attachment_count)),
                ("channel_count", s(&st.channel_count)),
                (
                    "channel_message_counts",
                    map(st.channel_message_counts.iter()),
                ),
                ("chunk_count", s(&st.chunk_count)),
                ("message_count", s(&st.message_count)),
                ("message_end_time", s(&st.message_end_time)),
                ("message_start_time", s(&st.message_start_time)),
                ("metadata_count", s(&st.metadata_count)),
                ("schema_count", s(&st.schema_count)),
            ],
        ),
        Record::Metadata(m) => (
            "Metadata",
            vec![("metadata", map(m.metadata.iter())), ("name", s(&m.name))],
        ),
        Record::MetadataIndex(i) => (
            "MetadataIndex",
            vec![
                ("length", s(&i.length)),
                ("name", s(&i.name)),
                ("offset", s(&i.offset)),
            ],
        ),
        Record::SummaryOffset(o) => (
            "SummaryOffset",
            vec![
                ("group_length", s(&o.group_length)),
                ("group_opcode", s(&o.group_opcode)),
                ("group_start", s(&o.group_start)),
            ],
        ),
        Record::DataEnd(d) => (
            "DataEnd",
            vec![("data_section_crc", s(&d.data_section_crc))],
        ),
        Record::Chunk { .. } | Record::MessageIndex(_) | Record::Unknown { .. } => {
            unreachable!(
                "chunks are flattened, indexes skipped, unknown records reported by the caller"
            )
        }
    };
    json!({"type": kind, "fields": fields.into_iter().map(|(k, v)| json!([k, v])).collect::<Vec<_>>()})
}

/// The file's records in streamed order, or the error that stopped the read.
fn stream_records(path: &Path) -> Result<Vec<Value>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let options = LinearReaderOptions::default()
        .with_validate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true);
    let mut reader = LinearReader::new_with_options(options);
    let mut input = bytes.as_slice();
    let mut records = Vec::new();
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| e.to_string())? {
            LinearReadEvent::ReadRequest(n) => {
                let n = n.min(input.len());
                reader.insert(n).copy_from_slice(&input[..n]);
                input = &input[n..];
                reader.notify_read(n);
            }
            LinearReadEvent::Record { opcode, data } => {
                match mcap::parse_record(opcode, data).map_err(|e| e.to_string())? {
                    Record::MessageIndex(_) => {}
                    Record::Unknown { opcode, .. } => {
                        return Err(format!("unknown record opcode {opcode:#04x}"));
                    }
                    record => records.push(as_json(&record)),
                }
            }
        }
    }
    Ok(records)
}

#[test]
fn all_conformance_files_read_as_expected() {
    let Some(root) = farsight_testkit::shared_data("mcap-conformance") else {
        return;
    };
    let mut mcaps: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .flat_map(|case| {
            std::fs::read_dir(case.unwrap().path())
                .into_iter()
                .flatten()
        })
        .map(|entry| entry.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap") && p.is_file())
        .collect();
    mcaps.sort();
    let mut mismatches = Vec::new();
    let (mut files, mut records) = (0, 0);
    for mcap in &mcaps {
        let expected_path = mcap.with_extension("json");
        files += 1;
        let Ok(text) = std::fs::read_to_string(&expected_path) else {
            mismatches.push(format!(
                "{}: no {}",
                mcap.display(),
                expected_path.display()
            ));
            continue;
        };
        let expected: Value = serde_json::from_str(&text).unwrap();
        let expected = expected["records"].as_array().unwrap();
        let actual = match stream_records(mcap) {
            Ok(actual) => actual,
            Err(e) => {
                mismatches.push(format!("{}: read failed: {e}", mcap.display()));
                continue;
            }
        };
        records += actual.len();
        let name = mcap.strip_prefix(&root).unwrap().display();
        if actual.len() != expected.len() {
            mismatches.push(format!(
                "{name}: {} records read, {} expected",
                actual.len(),
                expected.len()
            ));
        }
        for (i, (a, e)) in actual.iter().zip(expected).enumerate() {
            if a["type"] != e["type"] {
                mismatches.push(format!(
                    "{name} record {i}: {} read, {} expected",
                    a["type"], e["type"]
                ));
                continue;
            }
            let (a_fields, e_fields) = (
                a["fields"].as_array().unwrap(),
                e["fields"].as_array().unwrap(),
            );
            if a_fields.len() != e_fields.len() {
                mismatches.push(format!(
                    "{name} record {i} ({}): fields {a_fields:?} vs expected {e_fields:?}",
                    a["type"]
                ));
            }
            for (af, ef) in a_fields.iter().zip(e_fields) {
                if af != ef {
                    mismatches.push(format!(
                        "{name} record {i} ({}): {af} read, {ef} expected",
                        a["type"]
                    ));
                }
            }
        }
    }
    assert_eq!(
        files, 416,
        "the conformance set has 416 .mcap files, each with its .json"
    );
    assert!(
        mismatches.is_empty(),
        "{} mismatches:\n{}",
        mismatches.len(),
        mismatches.join("\n")
    );
    eprintln!("{files} conformance files, {records} records, all as expected");
}
