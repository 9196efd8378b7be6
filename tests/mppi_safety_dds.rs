//! mppi_controller over real DDS: with fresh odometry, cost map and waypoint it drives towards the waypoint
//! at ≥ 20 Hz; when the cost map's evidence stops (the map still published, as salon_costmap's is when its
//! LiDAR died) and when the cost map stops, it commands a stop within its deadline and names why in
//! /diagnostics; with every input gone it keeps commanding a stop; and stopped by SIGINT while driving, its last
//! command is a stop.

use std::process::{Command, Stdio};
use std::time::Duration;

use farsight_graph_tests::{StopOnDrop, bin};
use farsight_msgs::{
    CostMap,
    ackermann_msgs::msg::AckermannDriveStamped,
    builtin_interfaces::msg::Time,
    diagnostic_msgs::msg::DiagnosticArray,
    geometry_msgs::msg::{Point, Pose, PoseStamped, Quaternion},
    nav_msgs::msg::{MapMetaData, Odometry},
    std_msgs::msg::Header,
};
use farsight_node::{NoParams, RosArgs, Shell, qos, system_now_ns};
use ros2_client::{Publisher, Subscription};
use tokio::time::Instant;

fn header(frame: &str) -> Header {
    let ns = system_now_ns();
    Header {
        stamp: Time {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        },
        frame_id: frame.into(),
    }
}

fn pose(x: f64, y: f64) -> Pose {
    Pose {
        position: Point { x, y, z: 0.0 },
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        },
    }
}

/// The vehicle at the origin facing +x.
fn odometry() -> Odometry {
    let mut odom = Odometry {
        header: header("odom"),
        child_frame_id: "base_link".into(),
        ..Default::default()
    };
    odom.pose.pose = pose(0.0, 0.0);
    odom
}

/// Free ground, 100 × 100 m at 0.5 m, centred on the vehicle, its evidence stamped `evidence`.
fn costmap(evidence: Time) -> CostMap {
    CostMap {
        header: header("odom"),
        info: MapMetaData {
            map_load_time: evidence,
            resolution: 0.5,
            width: 200,
            height: 200,
            origin: pose(-50.0, -50.0),
        },
        cost: vec![0.1; 200 * 200],
    }
}

fn waypoint() -> PoseStamped {
    PoseStamped {
        header: header("odom"),
        pose: pose(20.0, 5.0),
    }
}

/// The controller's inputs and its commands, on a node of the test's own.
struct Peer {
    shell: Shell<NoParams>,
    odom: Publisher<Odometry>,
    costmaps: Publisher<CostMap>,
    waypoints: Publisher<PoseStamped>,
    commands: Subscription<AckermannDriveStamped>,
}

impl Peer {
    fn start() -> Self {
        let mut shell =
            Shell::<NoParams>::start("inputs", RosArgs::parse(["inputs".to_owned()]).unwrap())
                .unwrap();
        Self {
            odom: shell.publisher("/odom", qos::sensor_data()).unwrap(),
            costmaps: shell
                .publisher("/salon/costmap", qos::sensor_data())
                .unwrap(),
            waypoints: shell
                .publisher("/frontier/waypoint", qos::commands())
                .unwrap(),
            commands: shell.subscription("/viking/cmd", qos::commands()).unwrap(),
            shell,
        }
    }
}

#[tokio::test(flavor = "multi_thread")]
async fn drives_on_fresh_inputs_and_stops_on_stale_ones() {
    farsight_testkit::isolated_dds_domain();
    let Peer {
        mut shell,
        odom,
        costmaps,
        waypoints,
        commands,
    } = Peer::start();
    let diagnostics = shell
        .subscription::<DiagnosticArray>("/diagnostics", qos::default())
        .unwrap();
    let _controller = StopOnDrop(
        Command::new(bin("mppi_controller"))
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );

    // Phase 1, 6 s: every input fresh at 20 Hz. Phase 2, 3 s: cost maps go on, their evidence frozen at 6 s.
    // Phase 3, 3 s: no more cost maps. Phase 4, 3 s: nothing.
    let start = Instant::now();
    let mut tick = tokio::time::interval(Duration::from_millis(50));
    let mut received: Vec<(f64, AckermannDriveStamped)> = Vec::new();
    let (mut stale_evidence_named, mut stale_costmap_named) = (false, false);
    let mut frozen = None;
    while start.elapsed() < Duration::from_secs(15) {
        tick.tick().await;
        let t = start.elapsed().as_secs_f64();
        if t < 12.0 {
            odom.async_publish(odometry()).await.unwrap();
            waypoints.async_publish(waypoint()).await.unwrap();
        }
        if t < 9.0 {
            let now = header("odom").stamp;
            let evidence = if t < 6.0 {
                now
            } else {
                frozen.get_or_insert(now).clone()
            };
            costmaps.async_publish(costmap(evidence)).await.unwrap();
        }
        while let Ok(Some((cmd, _))) = commands.take() {
            received.push((t, cmd));
        }
        while let Ok(Some((array, _))) = diagnostics.take() {
            let named = |what: &str| {
                array.status.iter().any(|s| {
                    s.hardware_id.contains("mppi_controller")
                        && s.level > 0
                        && s.message.contains(what)
                        && s.message.contains("/salon/costmap")
                })
            };
            stale_evidence_named |= (6.0..9.0).contains(&t) && named("evidence");
            stale_costmap_named |= t > 9.0 && named("old");
        }
    }
    let speeds = |from: f64, to: f64| -> Vec<f32> {
        received
            .iter()
            .filter(|(t, _)| (from..to).contains(t))
            .map(|(_, c)| c.drive.speed)
            .collect()
    };
    assert!(
        received.iter().all(|(_, c)| c.drive.speed.is_finite()
            && c.drive.steering_angle.is_finite()
            && c.header.frame_id == "base_link"),
        "commands are finite"
    );
    // Once the controller has started (a second or two), it commands at 20 Hz and drives; a tenth is allowed
    // for a CI machine whose other tests load both cores.
    let driving = speeds(3.0, 6.0);
    println!(
        "{:.1} Hz of commands with fresh inputs",
        driving.len() as f64 / 3.0
    );
    assert!(
        driving.len() >= 54,
        "{} commands in 3 s of fresh inputs",
        driving.len()
    );
    assert!(
        driving.iter().all(|&s| s > 0.5),
        "drives towards the waypoint: {driving:?}"
    );
    // The steering turns left, towards the waypoint at (20, 5).
    let last_fresh = received.iter().rfind(|(t, _)| *t < 6.0).unwrap();
    assert!(last_fresh.1.drive.steering_angle > 0.0);
    // The evidence's deadline is 1.0 s: from 7.1 s on every command is a stop, though the maps keep coming.
    let frozen = speeds(7.1, 9.0);
    assert!(
        frozen.len() >= 30 && frozen.iter().all(|&s| s == 0.0),
        "{frozen:?}"
    );
    assert!(
        stale_evidence_named,
        "/diagnostics names the cost map's stale evidence"
    );
    // The cost map's deadline is 0.5 s: from 9.6 s on every command is a stop.
    let stale = speeds(9.6, 12.0);
    assert!(
        stale.len() >= 40 && stale.iter().all(|&s| s == 0.0),
        "{stale:?}"
    );
    assert!(stale_costmap_named, "/diagnostics names the stale cost map");
    // With no input at all it still commands, and it commands a stop.
    let silent = speeds(12.6, 15.0);
    assert!(
        silent.len() >= 40 && silent.iter().all(|&s| s == 0.0),
        "{silent:?}"
    );
}

#[tokio::test(flavor = "multi_thread")]
async fn its_last_command_before_it_exits_is_a_stop() {
    farsight_testkit::isolated_dds_domain();
    let Peer {
        // Kept: the node's participant carries the publishers.
        shell: _shell,
        odom,
        costmaps,
        waypoints,
        commands,
    } = Peer::start();
    let mut controller = Command::new(bin("mppi_controller"))
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // Driving on fresh inputs for 4 s, then SIGINT while the inputs go on.
    let start = Instant::now();
    let mut tick = tokio::time::interval(Duration::from_millis(50));
    let mut received: Vec<(f64, f32)> = Vec::new();
    let mut interrupted_at = None;
    while start.elapsed() < Duration::from_secs(6) {
        tick.tick().await;
        let t = start.elapsed().as_secs_f64();
        odom.async_publish(odometry()).await.unwrap();
        waypoints.async_publish(waypoint()).await.unwrap();
        costmaps
            .async_publish(costmap(header("odom").stamp))
            .await
            .unwrap();
        if t > 4.0 && interrupted_at.is_none() {
            Command::new("kill")
                .args(["-INT", &controller.id().to_string()])
                .status()
                .unwrap();
            interrupted_at = Some(t);
        }
        while let Ok(Some((cmd, _))) = commands.take() {
            received.push((t, cmd.drive.speed));
        }
    }
    let status = controller.wait().unwrap();
    assert!(status.success(), "mppi_controller ended with {status}");
    let interrupted_at = interrupted_at.unwrap();
    let before: Vec<f32> = received
        .iter()
        .filter(|(t, _)| (3.0..interrupted_at).contains(t))
        .map(|&(_, v)| v)
        .collect();
    assert!(
        !before.is_empty() && before.iter().all(|&v| v > 0.5),
        "it was driving: {before:?}"
    );
    let last = received.last().unwrap();
    assert!(
        last.0 >= interrupted_at && last.1 == 0.0,
        "the last command ({:.2} m/s at {:.2} s, SIGINT at {interrupted_at:.2} s) is a stop",
        last.1,
        last.0
    );
}
