//! farsight_msgs for rclpy: `msgs/` built as it is, with ROS 2 Jazzy's own rosidl generators and ament_cmake
//! from their PyPI wheels (in `.venv`, `tests/peers/requirements.txt`), installed into `.cache/farsight_msgs/`.
//! Nothing is written outside the checkout: the wheels' CMake exports name the wheel builder's Python include
//! directories (`/opt/python/cp311-cp311/...`), which are patched to this venv's instead of created.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result};

use crate::{root, run, venv_python};

/// Where the package is installed; `farsight_testkit::peer` puts it on the peers' paths.
fn install_prefix() -> PathBuf {
    root().join(".cache/farsight_msgs")
}

/// Points the venv's CMake exports at this Python's include directories (idempotent).
const PATCH_EXPORTS: &str = r#"
import glob, sys, sysconfig, numpy
venv = sys.argv[1]
builder = '/opt/python/cp311-cp311'
ours = {builder + '/include/python3.11': sysconfig.get_paths()['include'],
        builder + '/lib/python3.11/site-packages/numpy/_core/include': numpy.get_include()}
for path in glob.glob(venv + '/share/*/cmake/*.cmake'):
    text = open(path).read()
    if builder not in text:
        continue
    for theirs, mine in ours.items():
        text = text.replace(theirs, mine)
    open(path, 'w').write(text)
"#;

/// What the build depends on, so that it is redone only when one changes.
fn inputs() -> Result<String> {
    let msgs = root().join("msgs");
    let mut files = vec![msgs.join("CMakeLists.txt"), msgs.join("package.xml")];
    let mut defs: Vec<PathBuf> = std::fs::read_dir(msgs.join("msg"))?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    defs.sort();
    files.extend(defs);
    files.push(root().join("tests/peers/requirements.txt"));
    let mut text = String::new();
    for file in files {
        text.push_str(&format!("== {}\n", file.display()));
        text.push_str(&std::fs::read_to_string(&file).with_context(|| file.display().to_string())?);
    }
    Ok(text)
}

/// Builds and installs farsight_msgs for rclpy unless the installed one was built from the same files (~30 s).
pub fn setup() -> Result<()> {
    let prefix = install_prefix();
    let stamp = prefix.join("farsight-inputs.txt");
    let wanted = inputs()?;
    if std::fs::read_to_string(&stamp).is_ok_and(|had| had == wanted) {
        return Ok(());
    }
    eprintln!(
        "xtask: building farsight_msgs for rclpy with ROS 2's rosidl into {}",
        prefix.display()
    );
    let venv = root().join(".venv");
    run(Command::new(venv_python())
        .arg("-c")
        .arg(PATCH_EXPORTS)
        .arg(&venv))?;
    let build = prefix.join("build");
    let _ = std::fs::remove_dir_all(&prefix);
    std::fs::create_dir_all(&build)?;
    let cmake = |command: &mut Command| -> Result<()> {
        run(command
            .env("AMENT_PREFIX_PATH", &venv)
            .stdout(std::process::Stdio::null()))
    };
    cmake(
        Command::new(venv.join("bin/cmake"))
            .arg("-S")
            .arg(root().join("msgs"))
            .arg("-B")
            .arg(&build)
            .arg(define("CMAKE_PREFIX_PATH", &venv))
            .arg(define("Python3_EXECUTABLE", &venv_python()))
            .arg(define("CMAKE_INSTALL_PREFIX", &prefix))
            .args(["-DBUILD_TESTING=OFF", "-Wno-dev", "-Wno-deprecated"]),
    )?;
    cmake(
        Command::new(venv.join("bin/cmake"))
            .arg("--build")
            .arg(&build)
            .args(["--target", "install", "--parallel", "2"]),
    )?;
    std::fs::write(stamp, wanted)?;
    Ok(())
}

fn define(name: &str, value: &Path) -> String {
    format!("-D{name}={}", value.display())
}
