//! salon_costmap under a burst, over real DDS: a LiDAR driver that floods the node with scans (a replay at
//! full speed, a driver catching up after a stall) must not leave the published map describing old scans
//! while a backlog drains. Without lockstep the node takes everything waiting at once and maps only the
//! newest scan of it (`nodes/salon_costmap/src/latest.rs`), counting the rest on /diagnostics.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use farsight_graph_tests::{StopOnDrop, bin, feature_map, header_at, odometry_at_rest};
use farsight_msgs::FeatureMap;
use farsight_msgs::diagnostic_msgs::msg::DiagnosticArray;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::PointCloud2;
use farsight_node::{NoParams, RosArgs, Shell, qos, system_now_ns};
use farsight_sensors::{HitKind, LidarPoint, point_cloud2};
use farsight_testkit::repo_root;

/// Scans in the burst, and points per scan.
const BURST: usize = 400;
const POINTS: usize = 1_000;

/// Flat ground 2–12 m ahead, `POINTS` returns.
fn scan(ns: i64) -> PointCloud2 {
    let points: Vec<LidarPoint> = (0..POINTS)
        .map(|i| LidarPoint {
            x: 2.0 + (i % 100) as f32 * 0.1,
            y: -5.0 + (i / 100) as f32 * 1.0,
            z: -1.95,
            intensity: 50.0,
            ring: (i % 32) as u16,
            kind: HitKind::Ground,
        })
        .collect();
    point_cloud2(&points, header_at("lidar_link", ns))
}

fn features(ns: i64) -> FeatureMap {
    let mut map = feature_map(8, 4, 6);
    map.header = header_at("camera_optical", ns);
    map
}

#[tokio::test(flavor = "multi_thread")]
async fn after_a_burst_of_scans_the_map_carries_the_newest_scan_at_once() {
    farsight_testkit::isolated_dds_domain();
    let mut shell =
        Shell::<NoParams>::start("sensors", RosArgs::parse(["sensors".to_owned()]).unwrap())
            .unwrap();
    let odom = shell
        .publisher::<Odometry>("/odom", qos::sensor_stream())
        .unwrap();
    let lidar = shell
        .publisher::<PointCloud2>("/lidar/points", qos::sensor_data())
        .unwrap();
    let radio = shell
        .publisher::<FeatureMap>("/radio/features", qos::sensor_data())
        .unwrap();
    let diagnostics = shell
        .subscription::<DiagnosticArray>("/diagnostics", qos::default())
        .unwrap();
    let _salon = StopOnDrop(
        Command::new(bin("salon_costmap"))
            .current_dir(repo_root())
            // Updates due at 100 Hz, more often than a debug build makes them: inputs wait while the node is
            // busy, as they do behind SALON's GP refits on the vehicle.
            .args([
                "--ros-args",
                "--params-file",
                "params/salon_costmap.yaml",
                "-p",
                "publish_hz:=100.0",
            ])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );

    // Two seconds of a steady 10 Hz (odometry at 50 Hz), then the burst with odometry between its scans,
    // then odometry and features only.
    let send_odom = async |now| odom.async_publish(odometry_at_rest(now)).await.unwrap();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(2) {
        for _ in 0..5 {
            send_odom(system_now_ns()).await;
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        let now = system_now_ns();
        radio.async_publish(features(now)).await.unwrap();
        lidar.async_publish(scan(now)).await.unwrap();
    }
    let mut newest_scan = 0;
    let burst_start = Instant::now();
    for i in 0..BURST {
        newest_scan = system_now_ns();
        send_odom(newest_scan).await;
        lidar.async_publish(scan(newest_scan)).await.unwrap();
        if i % 20 == 0 {
            radio.async_publish(features(newest_scan)).await.unwrap();
        }
    }
    radio
        .async_publish(features(system_now_ns()))
        .await
        .unwrap();
    let burst_sent = Instant::now();

    // The first /diagnostics report whose map evidence is the burst's newest scan (its age subtracted from
    // when the report came), while odometry goes on. The maps themselves are not read: at 100 Hz their
    // transport would be what the test measures.
    let mut caught_up = None;
    let mut dropped = 0.0;
    while burst_sent.elapsed() < Duration::from_secs(20) && (caught_up.is_none() || dropped == 0.0)
    {
        send_odom(system_now_ns()).await;
        while let Ok(Some((array, _))) = diagnostics.take() {
            let now = system_now_ns();
            for status in array.status.iter().filter(|s| s.name.ends_with(": gp")) {
                let value = |key: &str| {
                    status
                        .values
                        .iter()
                        .find(|v| v.key == key)
                        .and_then(|v| v.value.parse::<f64>().ok())
                };
                if let Some(age) = value("evidence_age_s")
                    && caught_up.is_none()
                    && now - (age * 1e9) as i64 >= newest_scan - 50_000_000
                {
                    caught_up = Some(burst_sent.elapsed());
                }
                dropped = value("dropped_stale").unwrap_or(dropped);
            }
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    println!(
        "burst sent in {:?}; the map caught up {caught_up:?} after it; {dropped} stale inputs dropped",
        burst_sent - burst_start
    );
    let caught_up =
        caught_up.expect("no /diagnostics report says the map holds the burst's newest scan");
    assert!(
        caught_up < Duration::from_secs(4),
        "the map held the burst's newest scan only {caught_up:?} after it was sent"
    );
    assert!(dropped >= 1.0, "/diagnostics counts no stale input dropped");
}
