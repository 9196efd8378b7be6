//! A node that hangs — alive but silent — on the way to a command: SIGSTOP of each one in turn while the
//! whole graph drives course 1 in real time. The vehicle stops on mppi_controller's input deadlines, or on
//! the bridge's watchdog when mppi_controller itself hangs, and stays stopped while the node is hung. After
//! SIGCONT the node's RustDDS event loop is dead (epoll_wait fails with EINTR and the loop ends): its
//! self-check sees it deaf, ends it, the launcher respawns it, and the drive resumes. Before the self-check
//! the vehicle stood still for good.
//! (A hung affordance_head is not a stop: frontier_selector falls back to the goal heading,
//! `tests/frontier_fallback_dds.rs`.)

use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use farsight_graph_tests::{LaunchedGraph, OdometryTrack, at_rest, moving, ns};
use farsight_msgs::ackermann_msgs::msg::AckermannDriveStamped;
use farsight_node::{NoParams, RosArgs, Shell, qos};
use futures::StreamExt;

/// Each victim and the deadline that must stop the vehicle [s].
const VICTIMS: [(&str, f64); 4] = [
    ("mppi_controller", 0.25),
    ("salon_costmap", 0.5),
    ("frontier_selector", 1.0),
    ("radio_features", 1.0),
];

/// From a stop command (or the watchdog) to standing still, from the trail speeds of course 1 (≤ 3 m/s):
/// the Viking's speed loop follows a commanded 0 at its own deceleration (measured: at rest 2.1 s after
/// the command from 1.8 m/s), the watchdog brakes harder (0.55 s from 2.0 m/s).
const BRAKING_S: f64 = 3.0;

/// mppi_controller checks its inputs at `control_hz` (20): one period, and as much again for a loaded
/// machine.
const CONTROL_PERIODS_S: f64 = 0.1;

fn signal(signal: &str, pid: u32) {
    let status = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .unwrap();
    assert!(status.success(), "kill {signal} {pid}");
}

#[tokio::test(flavor = "multi_thread")]
async fn a_hung_node_stops_the_vehicle_within_its_deadline_and_the_drive_resumes() {
    farsight_testkit::isolated_dds_domain();
    let graph = LaunchedGraph::start(
        "courses/course_1.yaml",
        &["time_mode:=realtime", "lockstep:=false"],
    );
    let track = OdometryTrack::start("hung_node_probe");
    // Every command's stamp and speed, as the bridge gets them.
    let commands: Arc<Mutex<Vec<(i64, f32)>>> = Arc::default();
    let mut probe =
        Shell::<NoParams>::start("hung_node_commands", RosArgs::parse(["c".into()]).unwrap())
            .unwrap();
    let cmd = probe
        .subscription::<AckermannDriveStamped>("/viking/cmd", qos::commands())
        .unwrap();
    let sink = commands.clone();
    tokio::spawn(async move {
        let stream = cmd.async_stream();
        futures::pin_mut!(stream);
        while let Some(Ok((c, _))) = stream.next().await {
            sink.lock()
                .unwrap()
                .push((ns(&c.header.stamp), c.drive.speed));
        }
    });
    for (victim, deadline_s) in VICTIMS {
        track
            .wait_for(
                &format!("the vehicle to drive before {victim} hangs"),
                Duration::from_secs(180),
                moving,
            )
            .await;
        tokio::time::sleep(Duration::from_secs(2)).await;
        let pid = *graph.pids(victim).last().expect("started");
        let (hung_at, speed, _) = track.newest().unwrap();
        signal("-STOP", pid);
        let rest_at = track
            .wait_for(
                &format!("the vehicle to stop with {victim} hung"),
                Duration::from_secs(20),
                at_rest,
            )
            .await;
        let rest_s = (rest_at - hung_at) as f64 * 1e-9;
        tokio::time::sleep(Duration::from_secs(3)).await;
        let still = track.since(rest_at);
        signal("-CONT", pid);
        // The first stop commanded after the hang; mppi_controller's own hang has none (the watchdog's).
        let stop_command_s = commands
            .lock()
            .unwrap()
            .iter()
            .find(|(t, speed)| *t > hung_at && *speed == 0.0)
            .map(|(t, _)| (t - hung_at) as f64 * 1e-9);
        println!(
            "{victim} hung at {speed:.2} m/s (deadline {deadline_s} s): stop commanded after {}, at rest after \
             {rest_s:.2} s (sim time)",
            stop_command_s.map_or("none (the watchdog's)".to_owned(), |s| format!("{s:.2} s"))
        );
        if victim != "mppi_controller" {
            let after = stop_command_s
                .unwrap_or_else(|| panic!("{victim} hung: mppi_controller never commanded a stop"));
            assert!(
                after < deadline_s + CONTROL_PERIODS_S,
                "{victim} hung: the stop came {after:.2} s later"
            );
        }
        assert!(
            rest_s < deadline_s + BRAKING_S,
            "{victim} hung: the vehicle took {rest_s:.2} s to stop"
        );
        assert!(
            still.iter().all(|(_, v, _)| !moving(*v)),
            "the vehicle drove on while {victim} was hung"
        );
    }
    track
        .wait_for(
            "the vehicle to drive after the last node resumed",
            Duration::from_secs(120),
            moving,
        )
        .await;
    for (victim, _) in VICTIMS {
        println!("{victim} started {} times", graph.pids(victim).len());
    }
}
