//! Fault injection on the whole graph: `kill -9` of each driving node in turn while the simulated Viking
//! drives the 60 m trail in lockstep (`launch_specs/sim.launch.yaml`). The launcher respawns each one, the
//! world waits for the command that the respawned graph computes, and the drive goes on to the goal without
//! touching lethal ground — a respawned salon_costmap starts with an empty map, and mppi_controller stops
//! until it has evidence again. (That each dead input stops the vehicle within its deadline is
//! `tests/mppi_safety_dds.rs` and the Safety table.)

use std::process::Command;
use std::time::Duration;

use farsight_courses::{Outcome, Reason};
use farsight_graph_tests::LaunchedGraph;

/// Killed in this order once the vehicle drives, each after the previous one's respawn.
const VICTIMS: [&str; 5] = [
    "mppi_controller",
    "salon_costmap",
    "frontier_selector",
    "affordance_head",
    "radio_features",
];

#[test]
fn each_node_killed_mid_drive_is_respawned_and_the_drive_reaches_the_goal() {
    farsight_testkit::isolated_dds_domain();
    let mut graph = LaunchedGraph::start("courses/test/trail_60m.yaml", &[]);
    let limit = Duration::from_secs(120);
    graph.wait_for("the vehicle to drive", limit, || {
        graph.seen(|l| l.contains("mppi_controller: driving"))
    });
    let mut killed = Vec::new();
    for victim in VICTIMS {
        let before = graph.pids(victim);
        let pid = *before
            .last()
            .unwrap_or_else(|| panic!("{victim} never started"));
        assert!(
            !graph.seen(|l| l.contains("episode over")),
            "the episode ended before {victim} was killed: kill sooner"
        );
        Command::new("kill")
            .args(["-9", &pid.to_string()])
            .status()
            .unwrap();
        graph.wait_for(&format!("{victim} to be respawned"), limit, || {
            graph.pids(victim).len() > before.len()
        });
        killed.push(victim);
        // A moment of driving with the respawned node before the next one goes.
        std::thread::sleep(Duration::from_secs(2));
    }

    let status = graph.wait_for_exit(Duration::from_secs(600));
    assert!(status.success(), "the launch ended with {status}");
    let report = graph.report("trail_60m");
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
