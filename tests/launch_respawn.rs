//! The launcher runs the two-node demo spec over real DDS: traffic flows, a `kill -9`ed node comes back and
//! traffic resumes, and SIGINT stops everything cleanly with no process left behind; a node whose core hangs
//! while its DDS lives on ends itself and is restarted.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// target/<profile>/, where cargo put the workspace binaries next to this test's deps/ folder.
fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap().to_owned();
    for bin in ["farsight", "featuremap_talker", "featuremap_listener"] {
        assert!(
            dir.join(bin).exists(),
            "{} is not built: run `cargo xtask test` (it builds all binaries first)",
            dir.join(bin).display()
        );
    }
    dir
}

/// Children of `parent` whose command name starts with `name` (from /proc; the pid namespace is shared,
/// so matching by name alone could find another test's processes).
fn children_named(parent: u32, name: &str) -> Vec<u32> {
    let mut pids = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // pid (comm) state ppid ...
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let comm = &stat[open + 1..close];
        let ppid: u32 = stat[close + 2..]
            .split(' ')
            .nth(1)
            .and_then(|p| p.parse().ok())
            .unwrap_or(0);
        if ppid == parent && name.starts_with(comm) {
            pids.push(pid);
        }
    }
    pids
}

fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| !s.contains(") Z "))
}

/// Waits for a line matching `want`, returning it; panics after `timeout` with what was seen.
fn expect_line(
    lines: &mpsc::Receiver<String>,
    timeout: Duration,
    what: &str,
    want: impl Fn(&str) -> bool,
) -> String {
    let deadline = Instant::now() + timeout;
    let mut seen = Vec::new();
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        match lines.recv_timeout(left) {
            Ok(line) if want(&line) => return line,
            Ok(line) => seen.push(line),
            Err(_) => break,
        }
    }
    panic!(
        "no {what} within {timeout:?}; last output:\n{}",
        seen[seen.len().saturating_sub(30)..].join("\n")
    );
}

/// `FeatureMap #n` in a listener line.
fn frame_number(line: &str) -> Option<f64> {
    line.split("FeatureMap #")
        .nth(1)?
        .split(' ')
        .next()?
        .parse()
        .ok()
}

/// The demo spec under the launcher with `args`, and every line the launch prints.
fn launch_demo(args: &[&str]) -> (std::process::Child, mpsc::Receiver<String>) {
    let bin = bin_dir();
    let mut launcher = Command::new(bin.join("farsight"))
        .current_dir(farsight_testkit::repo_root())
        .args(["launch", "launch_specs/feature_demo.launch.yaml"])
        .args(args)
        .arg("--bin-dir")
        .arg(&bin)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, lines) = mpsc::channel();
    for stream in [
        Box::new(launcher.stdout.take().unwrap()) as Box<dyn std::io::Read + Send>,
        Box::new(launcher.stderr.take().unwrap()),
    ] {
        let tx = tx.clone();
        std::thread::spawn(move || {
            BufReader::new(stream)
                .lines()
                .map_while(Result::ok)
                .for_each(|l| drop(tx.send(l)))
        });
    }
    (launcher, lines)
}

#[test]
fn demo_spec_survives_kill_9_and_stops_on_sigint() {
    farsight_testkit::isolated_dds_domain();
    let (mut launcher, lines) = launch_demo(&["rate_hz:=20.0"]);
    let launcher_pid = launcher.id();
    let is_frame = |l: &str| l.contains("[listener]") && frame_number(l).is_some();

    let first = expect_line(
        &lines,
        Duration::from_secs(30),
        "FeatureMap at the listener",
        is_frame,
    );
    println!("traffic: {first}");
    let talkers = children_named(launcher_pid, "featuremap_talker");
    assert_eq!(talkers.len(), 1, "one talker process under the launcher");
    let before = frame_number(&expect_line(
        &lines,
        Duration::from_secs(10),
        "a later frame",
        |l| is_frame(l) && frame_number(l) >= Some(10.0),
    ))
    .unwrap();

    Command::new("kill")
        .args(["-9", &talkers[0].to_string()])
        .status()
        .unwrap();
    // The new talker counts from 0 again: a small frame number after a large one is the new process's traffic.
    let resumed = expect_line(
        &lines,
        Duration::from_secs(30),
        "traffic from the respawned talker",
        |l| is_frame(l) && frame_number(l).is_some_and(|n| n < before),
    );
    println!("resumed: {resumed}");
    let respawned = children_named(launcher_pid, "featuremap_talker");
    assert_eq!(respawned.len(), 1);
    assert_ne!(respawned[0], talkers[0], "a new process");
    let nodes: Vec<u32> = respawned
        .iter()
        .copied()
        .chain(children_named(launcher_pid, "featuremap_listener"))
        .collect();
    assert_eq!(nodes.len(), 2);

    Command::new("kill")
        .args(["-INT", &launcher_pid.to_string()])
        .status()
        .unwrap();
    let stopped = Instant::now();
    let status = loop {
        if let Some(status) = launcher.try_wait().unwrap() {
            break status;
        }
        assert!(
            stopped.elapsed() < Duration::from_secs(15),
            "launcher did not stop within 15 s of SIGINT"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "launcher exit after SIGINT: {status}");
    for pid in nodes {
        assert!(!alive(pid), "node process {pid} outlived the launcher");
    }
    println!("stopped cleanly in {:?}", stopped.elapsed());
}

/// The listener's core hangs after 20 FeatureMaps while its DDS participant, heartbeat and /diagnostics live
/// on (before, nothing noticed). Its self-check ends it once one input has kept the core busy for
/// `STUCK_WORK_DEADLINE`, the launcher respawns it, and the new process receives again.
#[test]
fn a_node_whose_core_hangs_ends_itself_and_is_restarted() {
    farsight_testkit::isolated_dds_domain();
    let (mut launcher, lines) = launch_demo(&["rate_hz:=20.0", "listener_hang_after:=20"]);
    let launcher_pid = launcher.id();
    let hung = expect_line(
        &lines,
        Duration::from_secs(30),
        "the listener hanging",
        |l| l.contains("[listener]") && l.contains("hanging after 20"),
    );
    let hung_at = Instant::now();
    println!("{hung}");
    let listener = children_named(launcher_pid, "featuremap_listener");
    assert_eq!(listener.len(), 1);
    let deadline = farsight_node::STUCK_WORK_DEADLINE;
    let ended = expect_line(
        &lines,
        deadline + Duration::from_secs(10),
        "the listener ending itself",
        |l| l.contains("[listener]") && l.contains("its core has been busy"),
    );
    let after = hung_at.elapsed();
    println!("{ended} ({after:?} after it hung)");
    assert!(
        after >= deadline - Duration::from_millis(500)
            && after <= deadline + Duration::from_secs(3),
        "ended {after:?} after hanging, the deadline is {deadline:?}"
    );
    let resumed = expect_line(
        &lines,
        Duration::from_secs(30),
        "FeatureMaps at the respawned listener",
        |l| l.contains("[listener]") && frame_number(l).is_some(),
    );
    println!("resumed: {resumed}");
    let respawned = children_named(launcher_pid, "featuremap_listener");
    assert_eq!(respawned.len(), 1);
    assert_ne!(respawned, listener, "a new process");
    Command::new("kill")
        .args(["-INT", &launcher_pid.to_string()])
        .status()
        .unwrap();
    assert!(launcher.wait().unwrap().success());
}
