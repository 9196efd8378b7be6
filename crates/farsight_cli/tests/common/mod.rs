//! Running the `farsight` binary from the repository root, as a researcher would.

use std::process::Command;

use farsight_testkit::{onnxruntime_library, repo_root};

/// Runs `farsight ARGS`, panics with its stderr unless it succeeded, and returns its stdout.
pub fn farsight(args: &[&str]) -> String {
    let output = Command::new(env!("CARGO_BIN_EXE_farsight"))
        .args(args)
        .current_dir(repo_root())
        .env("ORT_DYLIB_PATH", onnxruntime_library())
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "farsight {args:?}:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}
