//! viking_sim over real DDS: launched from its spec it publishes every topic at its rate (measured on the
//! message stamps, in simulated time), in lockstep a scripted commander gets bit-identical odometry on two
//! runs, and SIGINT ends it even when it runs behind its pace.

use farsight_graph_tests::{StopOnDrop, bin, ns};
use std::collections::BTreeMap;
use std::process::{Command, Stdio};
use std::time::Duration;

use farsight_msgs::{
    ackermann_msgs::msg::{AckermannDrive, AckermannDriveStamped},
    nav_msgs::msg::Odometry,
    rosgraph_msgs::msg::Clock,
    sensor_msgs::msg::{CameraInfo, Image, Imu, NavSatFix, PointCloud2},
};
use farsight_node::{NoParams, RosArgs, Shell, qos};
use futures::StreamExt;
use ros2_client::Subscription;

fn probe(name: &str) -> Shell<NoParams> {
    Shell::start(name, RosArgs::parse([name.to_owned()]).unwrap()).unwrap()
}

/// The stamps of the first `n` messages.
async fn stamps<T: 'static + serde::de::DeserializeOwned>(
    sub: &Subscription<T>,
    n: usize,
    stamp: fn(&T) -> i64,
) -> Vec<i64> {
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    let mut out = Vec::new();
    while out.len() < n {
        match tokio::time::timeout(Duration::from_secs(90), stream.next()).await {
            Ok(Some(Ok((msg, _)))) => out.push(stamp(&msg)),
            Ok(Some(Err(e))) => panic!("undecodable message: {e:?}"),
            _ => panic!("timed out after {} of {n} messages", out.len()),
        }
    }
    out
}

/// The smallest gap between consecutive stamps [ms]: the publishing period (best effort may drop a sample,
/// which only makes some gaps a multiple of it).
fn period_ms(stamps: &[i64]) -> i64 {
    stamps.windows(2).map(|w| w[1] - w[0]).min().unwrap() / 1_000_000
}

#[tokio::test(flavor = "multi_thread")]
async fn launched_sim_publishes_every_topic_at_its_rate() {
    farsight_testkit::isolated_dds_domain();
    let mut shell = probe("rate_probe");
    let clock = shell
        .subscription::<Clock>("/clock", qos::sensor_data())
        .unwrap();
    let imu = shell
        .subscription::<Imu>("/imu/data", qos::sensor_data())
        .unwrap();
    let odom = shell
        .subscription::<Odometry>("/odom", qos::sensor_data())
        .unwrap();
    let gps = shell
        .subscription::<NavSatFix>("/gps/fix", qos::sensor_data())
        .unwrap();
    let image = shell
        .subscription::<Image>("/camera/image_raw", qos::sensor_data())
        .unwrap();
    let info = shell
        .subscription::<CameraInfo>("/camera/camera_info", qos::sensor_data())
        .unwrap();
    let lidar = shell
        .subscription::<PointCloud2>("/lidar/points", qos::sensor_data())
        .unwrap();
    let _sim = StopOnDrop(
        Command::new(bin("farsight"))
            .current_dir(farsight_testkit::repo_root())
            .args([
                "launch",
                "launch_specs/viking_sim.launch.yaml",
                "camera:=256x136",
                "--bin-dir",
            ])
            .arg(bin("farsight").parent().unwrap())
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let (clock, imu, odom, gps, image, info, lidar) = tokio::join!(
        stamps(&clock, 60, |m| ns(&m.clock)),
        stamps(&imu, 60, |m| ns(&m.header.stamp)),
        stamps(&odom, 30, |m| ns(&m.header.stamp)),
        stamps(&gps, 8, |m| ns(&m.header.stamp)),
        stamps(&image, 8, |m| ns(&m.header.stamp)),
        stamps(&info, 8, |m| ns(&m.header.stamp)),
        stamps(&lidar, 8, |m| ns(&m.header.stamp)),
    );
    let periods = [&clock, &imu, &odom, &gps, &image, &info, &lidar].map(|s| period_ms(s));
    assert_eq!(
        periods,
        [10, 10, 20, 100, 100, 100, 100],
        "/clock /imu/data /odom /gps/fix /camera/image_raw /camera/camera_info /lidar/points"
    );
}

/// Runs the simulator in lockstep, answering each camera frame stamped t with the scripted command for t,
/// and returns the odometry of the first 3 simulated seconds by stamp.
async fn lockstep_run(run: &str) -> BTreeMap<i64, [u64; 6]> {
    let mut shell = probe(&format!("commander_{run}"));
    let frames = shell
        .subscription::<Image>("/camera/image_raw", qos::sensor_data())
        .unwrap();
    let odom = shell
        .subscription::<Odometry>("/odom", qos::sensor_data())
        .unwrap();
    let commands = shell
        .publisher::<AckermannDriveStamped>("/viking/cmd", qos::commands())
        .unwrap();
    let _sim = StopOnDrop(
        Command::new(bin("viking_sim"))
            .args([
                "--ros-args",
                "-p",
                "time_mode:=lockstep",
                "-p",
                "camera:=256x136",
                "-p",
                "lockstep_timeout_s:=60.0",
            ])
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let answer = async {
        let stream = frames.async_stream();
        futures::pin_mut!(stream);
        while let Some(Ok((frame, _))) = stream.next().await {
            let t = ns(&frame.header.stamp) as f32 * 1e-9;
            let drive = AckermannDrive {
                speed: 3.0,
                steering_angle: 0.3 * (1.3 * t).sin(),
                ..Default::default()
            };
            commands
                .async_publish(AckermannDriveStamped {
                    header: frame.header.clone(),
                    drive,
                })
                .await
                .unwrap();
        }
    };
    let record = async {
        let mut poses = BTreeMap::new();
        let stream = odom.async_stream();
        futures::pin_mut!(stream);
        while let Ok(Some(Ok((o, _)))) =
            tokio::time::timeout(Duration::from_secs(90), stream.next()).await
        {
            let p = &o.pose.pose;
            let stamp = ns(&o.header.stamp);
            poses.insert(
                stamp,
                [
                    p.position.x,
                    p.position.y,
                    p.position.z,
                    p.orientation.z,
                    p.orientation.w,
                    o.twist.twist.linear.x,
                ]
                .map(f64::to_bits),
            );
            if stamp >= 3_000_000_000 {
                break;
            }
        }
        poses
    };
    tokio::select! {
        poses = record => poses,
        () = answer => panic!("the camera stream ended"),
    }
}

#[tokio::test(flavor = "multi_thread")]
async fn lockstep_gives_bit_identical_odometry_twice() {
    farsight_testkit::isolated_dds_domain();
    let first = lockstep_run("a").await;
    let second = lockstep_run("b").await;
    let common: Vec<_> = first.keys().filter(|k| second.contains_key(k)).collect();
    assert!(
        common.len() >= 120,
        "odometry samples seen by both runs: {} of 150",
        common.len()
    );
    for stamp in common {
        assert_eq!(
            first[stamp], second[stamp],
            "odometry differs at {stamp} ns"
        );
    }
    let last = first.values().next_back().unwrap();
    assert!(
        f64::from_bits(last[5]) > 2.0,
        "the vehicle was driving at the end: {} m/s",
        f64::from_bits(last[5])
    );
}

/// A world that cannot keep its pace (fast mode at 1000× real time) never sleeps between steps: it must still
/// hear SIGINT and end, writing nothing it should not (the procedural world has no episode to end it).
#[test]
fn sigint_stops_a_world_behind_its_pace() {
    farsight_testkit::isolated_dds_domain();
    let mut sim = Command::new(bin("viking_sim"))
        .args([
            "--ros-args",
            "-p",
            "time_mode:=fast",
            "-p",
            "speed_factor:=1000.0",
        ])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(5));
    assert!(sim.try_wait().unwrap().is_none(), "viking_sim ended early");
    Command::new("kill")
        .args(["-INT", &sim.id().to_string()])
        .status()
        .unwrap();
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = sim.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(10) {
            let _ = sim.kill();
            panic!("viking_sim did not stop within 10 s of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status}");
}
