//! `cargo xtask fuzz`: the bench run of `crates/farsight_fuzz` (issue 13). Builds it in release, which
//! builds the nodes' cores but no node binary, and runs every target (or those named) `--inputs` times
//! from `--seed` behind a progress bar; prints the table of what each handler made of its inputs. A
//! panicking input is saved under `target/fuzz-findings/` with the arguments that replay it, and fails the
//! task.

use std::path::Path;
use std::process::Command;

use anyhow::Result;

use crate::{root, run};

/// `args` go to farsight_fuzz, which defines them (`--inputs`, `--seed`, `--target`, `--list`).
pub fn fuzz(ort: &Path, args: &[String]) -> Result<()> {
    run(Command::new("cargo").current_dir(root()).args([
        "build",
        "--release",
        "-p",
        "farsight_fuzz",
    ]))?;
    run(Command::new(root().join("target/release/farsight_fuzz"))
        .current_dir(root())
        .env("ORT_DYLIB_PATH", ort)
        .args(args))
}
