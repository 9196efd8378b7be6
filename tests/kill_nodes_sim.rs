//! Fault injection on the whole graph: `kill -9` of each driving node in turn while the simulated Viking
//! drives the 60 m trail in lockstep (`launch_specs/sim.launch.yaml`). The launcher respawns each one, the
//! world waits for the command that the respawned graph computes, and the drive goes on to the goal without
//! touching lethal ground — a respawned salon_costmap starts with an empty map, and mppi_controller stops
//! until it has evidence again. (That each dead input stops the vehicle within its deadline is
//! `tests/mppi_safety_dds.rs` and the Safety table.)

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use farsight_courses::{Outcome, Reason};
use farsight_graph_tests::bin;

/// Killed in this order once the vehicle drives, each after the previous one's respawn.
const VICTIMS: [&str; 5] = [
    "mppi_controller",
    "salon_costmap",
    "frontier_selector",
    "affordance_head",
    "radio_features",
];

/// The pid of each `started` line of the launcher, in order: `started … node="NAME" pid=N`.
fn started(line: &str) -> Option<(String, u32)> {
    let rest = line.split_once("started ")?.1;
    let node = rest.split_once("node=\"")?.1.split_once('"')?.0.to_owned();
    let pid = rest
        .split_once("pid=")?
        .1
        .split_whitespace()
        .next()?
        .parse()
        .ok()?;
    Some((node, pid))
}

#[test]
fn each_node_killed_mid_drive_is_respawned_and_the_drive_reaches_the_goal() {
    farsight_testkit::isolated_dds_domain();
    let reports = tempfile::tempdir().unwrap();
    let mut launch = Command::new(bin("farsight"))
        .current_dir(farsight_testkit::repo_root())
        .args(["launch", "launch_specs/sim.launch.yaml"])
        .arg("course:=courses/test/trail_60m.yaml")
        .arg(format!("report_dir:={}", reports.path().display()))
        .arg("--bin-dir")
        .arg(bin("farsight").parent().unwrap())
        .env("ORT_DYLIB_PATH", farsight_testkit::onnxruntime_library())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = Arc::new(Mutex::new(Vec::<String>::new()));
    let sink = lines.clone();
    let stderr = launch.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            sink.lock().unwrap().push(line);
        }
    });
    let seen = |what: &dyn Fn(&str) -> bool| lines.lock().unwrap().iter().any(|l| what(l));
    let pids = |node: &str| -> Vec<u32> {
        lines
            .lock()
            .unwrap()
            .iter()
            .filter_map(|l| started(l))
            .filter(|(n, _)| n == node)
            .map(|(_, pid)| pid)
            .collect()
    };
    let wait_for = |what: &str, done: &dyn Fn() -> bool| {
        let start = Instant::now();
        while !done() {
            assert!(
                start.elapsed() < Duration::from_secs(120),
                "waited 120 s for {what}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    };

    wait_for("the vehicle to drive", &|| {
        seen(&|l: &str| l.contains("mppi_controller: driving"))
    });
    let mut killed = Vec::new();
    for victim in VICTIMS {
        let before = pids(victim);
        let pid = *before
            .last()
            .unwrap_or_else(|| panic!("{victim} never started"));
        assert!(
            !seen(&|l: &str| l.contains("episode over")),
            "the episode ended before {victim} was killed: kill sooner"
        );
        Command::new("kill")
            .args(["-9", &pid.to_string()])
            .status()
            .unwrap();
        wait_for(&format!("{victim} to be respawned"), &|| {
            pids(victim).len() > before.len()
        });
        killed.push(victim);
        // A moment of driving with the respawned node before the next one goes.
        std::thread::sleep(Duration::from_secs(2));
    }

    let start = Instant::now();
    let status = loop {
        if let Some(status) = launch.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(600) {
            let _ = launch.kill();
            panic!("the drive did not end within 600 s after the kills");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(status.success(), "the launch ended with {status}");
    let report = std::fs::read_to_string(reports.path().join("trail_60m.json")).unwrap();
    let report = farsight_courses::EpisodeReport::from_json(&report).unwrap();
    println!(
        "killed {killed:?}; {:?} in {:.1} s, {:.1} m, interventions {:?}",
        report.outcome, report.time_s, report.distance_m, report.interventions
    );
    assert_eq!(report.outcome, Outcome::Goal);
    assert!(
        !report
            .interventions
            .iter()
            .any(|i| i.reason == Reason::Lethal),
        "lethal ground touched: {:?}",
        report.interventions
    );
}
