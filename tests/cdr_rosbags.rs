//! CDR proof: every message farsight encodes decodes in the Python `rosbags` typestore built from our own
//! `.msg` text (the schema a bag would carry), to the same values, and re-encodes to identical bytes.

use farsight_graph_tests::{all_samples, json_difference};

#[test]
fn rosbags_decodes_and_reencodes_identically() {
    let samples = all_samples();
    let request = serde_json::json!({
        "samples": samples.iter().map(|s| serde_json::json!({
            "type": s.type_name, "schema": s.schema, "cdr": hex(&s.cdr),
        })).collect::<Vec<_>>()
    });
    let output =
        farsight_testkit::peer_exchange("cdr_check.py", &[], request.to_string().as_bytes());
    let results: Vec<serde_json::Value> = serde_json::from_slice(&output).unwrap();
    assert_eq!(results.len(), samples.len());
    let mut problems = Vec::new();
    for (sample, result) in samples.iter().zip(&results) {
        if result["identical"] != true {
            problems.push(format!(
                "{}: rosbags re-encodes to other bytes\n  ours:    {}\n  rosbags: {}",
                sample.type_name,
                hex(&sample.cdr),
                result["reencoded"]
            ));
        }
        if let Some(diff) = json_difference(&sample.json, &result["value"], &sample.type_name) {
            problems.push(diff);
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
