//! Replay throughput: `frontier_selector replay` (the release binary, as a field engineer runs it) over a
//! bag of 3400 s of driving: odometry at 50 Hz, heading scores (128 bins) at 10 Hz, one goal: 204k
//! messages, read, decoded, run through the core, copied and written with 2×10 Hz outputs.
//! `cargo bench -p frontier_selector`; target ≥ 100k messages/s.

#[path = "../tests/common/mod.rs"]
mod common;

use std::process::Command;
use std::time::Instant;

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("drive");
    let messages = common::write_drive(&input, 3400, 1);
    assert!(messages >= 200_000);
    let bytes: u64 = std::fs::read_dir(&input)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum();
    for run in 0..3 {
        let output = dir.path().join(format!("out_{run}"));
        let start = Instant::now();
        let result = Command::new(env!("CARGO_BIN_EXE_frontier_selector"))
            .arg("replay")
            .arg(&input)
            .arg("-o")
            .arg(&output)
            .output()
            .unwrap();
        let s = start.elapsed().as_secs_f64();
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
        println!(
            "replay of {messages} messages ({:.1} MB): {s:.3} s, {:.0} messages/s (target >= 100000)",
            bytes as f64 / 1e6,
            messages as f64 / s
        );
    }
}
