//! What tests need to stay honest and contained: DDS only inside a private network namespace, Python peers
//! from the project's pinned venv, and the real data in `../shared/data` read in place.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root (the folder holding the workspace Cargo.toml).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("repository root")
}

/// A file or folder under `../shared/data`, or `None` (with a message saying what is skipped) when the
/// shared data is not there, as on a machine without the project's shared folder.
pub fn shared_data(relative: &str) -> Option<PathBuf> {
    let path = repo_root().join("../shared/data").join(relative);
    if path.exists() {
        Some(path)
    } else {
        eprintln!(
            "SKIP: {} is absent; this test reads real data from ../shared/data",
            path.display()
        );
        None
    }
}

/// The ROS domain id of this test's private network namespace.
///
/// Panics (failing the test, never skipping it) when the process is not inside the namespace made by
/// `tests/netns-run`: a DDS test run outside it would send discovery traffic onto the host's network.
pub fn isolated_dds_domain() -> u16 {
    let interfaces = std::fs::read_to_string("/proc/self/net/dev").unwrap_or_default();
    let names: Vec<&str> = interfaces
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(str::trim)
        .collect();
    assert!(
        std::env::var("FARSIGHT_NETNS").as_deref() == Ok("isolated") && names == ["lo"],
        "this test opens DDS and must run in its own network namespace: run it with `cargo xtask test` \
         (or prefix the command with tests/netns-run); interfaces here: {names:?}"
    );
    let domain = std::env::var("ROS_DOMAIN_ID").expect("tests/netns-run sets ROS_DOMAIN_ID");
    domain
        .parse()
        .unwrap_or_else(|_| panic!("ROS_DOMAIN_ID={domain} is not a number"))
}

/// The ONNX Runtime shared library: `$ORT_DYLIB_PATH`, else the one `cargo xtask setup` unpacks into the
/// checkout.
pub fn onnxruntime_library() -> PathBuf {
    std::env::var_os("ORT_DYLIB_PATH")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join(".cache/onnxruntime/libonnxruntime.so.1.31.1"))
}

/// The Python interpreter of the project's venv (`FARSIGHT_PYTHON`, else `.venv/bin/python`).
pub fn python() -> PathBuf {
    let path = std::env::var_os("FARSIGHT_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join(".venv/bin/python"));
    assert!(
        path.exists(),
        "{} is missing: `cargo xtask test` creates the venv with the pinned test peers",
        path.display()
    );
    path
}

/// A Python peer script from `tests/peers/`, ready to run with the venv's interpreter. Tests run side by side,
/// so the peer's BLAS gets one thread (spinning threads made the peers several times slower). farsight_msgs for
/// rclpy (built by `cargo xtask setup` into `.cache/farsight_msgs`) is on its paths.
pub fn peer(script: &str) -> Command {
    let mut command = python_with_ros();
    command.arg(repo_root().join("tests/peers").join(script));
    command
}

/// The venv's interpreter with farsight_msgs for rclpy on its paths, as [`peer`] runs it, for a script that is
/// not a peer (the README's rclpy snippet). Fast DDS gets `tests/peers/fastdds_large_messages.xml`: with its
/// default socket buffers an rclpy subscriber drops most images, clouds and FeatureMaps.
pub fn python_with_ros() -> Command {
    let mut command = Command::new(python());
    command.env("OPENBLAS_NUM_THREADS", "1").env(
        "FASTRTPS_DEFAULT_PROFILES_FILE",
        repo_root().join("tests/peers/fastdds_large_messages.xml"),
    );
    let msgs = repo_root().join(".cache/farsight_msgs");
    let venv = python()
        .parent()
        .and_then(|bin| bin.parent())
        .map(Path::to_owned)
        .unwrap_or_default();
    let site_packages = std::fs::read_dir(msgs.join("lib"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path().join("site-packages"))
        .find(|p| p.is_dir());
    if let Some(site_packages) = site_packages {
        let joined = |a: &Path, b: &Path| format!("{}:{}", a.display(), b.display());
        command
            .env("PYTHONPATH", site_packages)
            .env(
                "LD_LIBRARY_PATH",
                joined(&msgs.join("lib"), &venv.join("lib")),
            )
            .env("AMENT_PREFIX_PATH", joined(&msgs, &venv));
    }
    command
}

/// Runs a peer with `args`, writes `request` to its stdin and returns its stdout; panics with its stderr unless
/// it succeeded.
pub fn peer_exchange(script: &str, args: &[&str], request: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut child = peer(script)
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start peer {script}: {e}"));
    child
        .stdin
        .take()
        .expect("piped stdin")
        .write_all(request)
        .unwrap_or_else(|e| panic!("peer {script} closed its input: {e}"));
    let output = child.wait_with_output().expect("peer output");
    assert!(
        output.status.success(),
        "peer {script} {args:?} failed ({}):\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    output.stdout
}

/// Runs a command to completion and panics with its stderr unless it succeeded.
pub fn run_ok(command: &mut Command) -> Output {
    let output = command
        .output()
        .unwrap_or_else(|e| panic!("cannot start {command:?}: {e}"));
    assert!(
        output.status.success(),
        "{command:?} failed ({}):\n{}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    output
}
