//! Bag mode end to end: a bag holding every topic the viewer shows (and malformed messages on two of them)
//! goes through `farsight_viewer --bag B --save x.rrd`; Rerun's own Python SDK (rerun-sdk 0.36.3 in the
//! venv) then verifies the file (`rerun rrd verify`) and lists its entities (`tests/peers/rrd_entities.py`),
//! which must be the frame tree with the right archetypes, values and `ros_time` stamps.

use std::path::Path;
use std::process::Command;

use farsight_bag::BagWriter;
use farsight_msgs::{
    CostMap, HeadingScores,
    ackermann_msgs::msg::AckermannDriveStamped,
    builtin_interfaces::msg::Time,
    geometry_msgs::msg::{Point, PoseStamped},
    nav_msgs::msg::{Odometry, Path as NavPath},
    sensor_msgs::msg::{CameraInfo, Image},
    std_msgs::msg::Header,
};
use farsight_testkit::{peer, python, run_ok};
use farsight_viewer::input;
use serde_json::Value;

const S: u64 = 1_000_000_000;
const MS: u64 = 1_000_000;

fn header(ns: u64, frame: &str) -> Header {
    Header {
        stamp: Time {
            sec: (ns / S) as i32,
            nanosec: (ns % S) as u32,
        },
        frame_id: frame.into(),
    }
}

fn image(ns: u64, encoding: &str, channels: u32) -> Image {
    let (width, height) = (8, 6);
    Image {
        header: header(ns, "camera_optical"),
        height,
        width,
        encoding: encoding.into(),
        is_bigendian: 0,
        step: width * channels,
        data: (0..width * height * channels).map(|i| i as u8).collect(),
    }
}

fn scores(ns: u64, values: Vec<f32>) -> HeadingScores {
    HeadingScores {
        header: header(ns, "base_link"),
        angle_min: -0.4,
        angle_increment: 0.2,
        scores: values,
    }
}

fn pose(ns: u64, x: f64, y: f64) -> PoseStamped {
    let mut p = PoseStamped {
        header: header(ns, "odom"),
        ..Default::default()
    };
    p.pose.position = Point { x, y, z: 0.0 };
    p.pose.orientation.w = 1.0;
    p
}

fn write_bag(dir: &Path) {
    let mut bag = BagWriter::create(dir).unwrap();
    let at = |ms: u64| S + ms * MS;
    for (i, (x, y)) in [(0.0, 0.0), (1.0, 0.0), (2.0, 0.5)].into_iter().enumerate() {
        let t = at(100 * i as u64);
        let mut odom = Odometry {
            header: header(t, "odom"),
            child_frame_id: "base_link".into(),
            ..Default::default()
        };
        odom.pose.pose = pose(t, x, y).pose;
        bag.write(input::ODOM, t, &odom).unwrap();
    }
    let mut info = CameraInfo {
        header: header(at(0), "camera_optical"),
        width: 8,
        height: 6,
        ..Default::default()
    };
    info.k = [8.0, 0.0, 3.5, 0.0, 8.0, 2.5, 0.0, 0.0, 1.0];
    bag.write(input::CAMERA_INFO, at(0), &info).unwrap();
    for (ms, encoding, channels) in [(50, "rgb8", 3), (150, "bgr8", 3), (250, "mono8", 1)] {
        let frame = image(at(ms), encoding, channels);
        bag.write(input::IMAGE, at(ms), &frame).unwrap();
    }
    // Two frames in an encoding the viewer does not know: skipped, with one warning.
    for ms in [300, 350] {
        bag.write(input::IMAGE, at(ms), &image(at(ms), "yuv422", 2))
            .unwrap();
    }
    let mut heatmap = image(at(50), "32FC1", 4);
    heatmap.data = (0..48u32)
        .flat_map(|i| (i as f32 / 47.0).to_le_bytes())
        .collect();
    bag.write(input::HEATMAP, at(50), &heatmap).unwrap();

    let mut costmap = CostMap {
        header: header(at(100), "odom"),
        cost: vec![0.0, 0.5, 1.0, f32::NAN, 0.2, 0.9],
        ..Default::default()
    };
    costmap.info.width = 3;
    costmap.info.height = 2;
    costmap.info.resolution = 0.25;
    costmap.info.origin = pose(0, -1.0, -0.5).pose;
    bag.write(input::COSTMAP, at(100), &costmap).unwrap();
    // Two costmaps one cell short: skipped, with one warning.
    for ms in [200, 300] {
        let short = CostMap {
            header: header(at(ms), "odom"),
            cost: vec![0.0; 5],
            ..costmap.clone()
        };
        bag.write(input::COSTMAP, at(ms), &short).unwrap();
    }

    let heading = scores(at(50), vec![0.2, f32::NAN, 0.9, 0.4, 0.0]);
    bag.write(input::HEADING_SCORES, at(50), &heading).unwrap();
    let frontier = scores(at(60), vec![0.1, 0.3, 0.5, 0.7, 0.6]);
    bag.write(input::FRONTIER_VALUES, at(60), &frontier)
        .unwrap();
    bag.write(input::WAYPOINT, at(70), &pose(at(70), 5.0, 1.0))
        .unwrap();

    let path = NavPath {
        header: header(at(80), "odom"),
        poses: vec![pose(0, 0.0, 0.0), pose(0, 1.0, 0.2), pose(0, 2.0, 0.6)],
    };
    bag.write(input::MPPI_PATH, at(80), &path).unwrap();

    let mut cmd = AckermannDriveStamped {
        header: header(at(90), "base_link"),
        ..Default::default()
    };
    cmd.drive.speed = 2.5;
    cmd.drive.steering_angle = 0.1;
    bag.write(input::CMD, at(90), &cmd).unwrap();
    // An unstamped command is shown at its log time.
    cmd.header = Header::default();
    cmd.drive.speed = 3.0;
    cmd.drive.steering_angle = -0.2;
    bag.write(input::CMD, at(190), &cmd).unwrap();
    bag.finish().unwrap();
}

fn entity<'a>(entities: &'a Value, path: &str) -> &'a Value {
    entities
        .get(path)
        .unwrap_or_else(|| panic!("no entity {path} in {:?}", keys(entities)))
}

fn keys(v: &Value) -> Vec<&String> {
    v.as_object().unwrap().keys().collect()
}

fn has(e: &Value, archetype: &str) -> bool {
    e["archetypes"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a == archetype)
}

/// The component's value in each row.
fn rows<'a>(e: &'a Value, component: &str) -> &'a Vec<Value> {
    e["components"][component]
        .as_array()
        .unwrap_or_else(|| panic!("no {component} in {e}"))
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn close(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-5, "{got:?} vs {want:?}");
    }
}

#[test]
fn a_bag_becomes_a_recording_of_the_frame_tree() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    write_bag(&bag);
    let rrd = dir.path().join("out.rrd");
    let out = run_ok(
        Command::new(env!("CARGO_BIN_EXE_farsight_viewer"))
            .arg("--bag")
            .arg(&bag)
            .arg("--save")
            .arg(&rrd)
            .env("RUST_LOG", "info"),
    );
    let log = String::from_utf8_lossy(&out.stderr);
    for topic in [input::IMAGE, input::COSTMAP] {
        let warnings = log
            .lines()
            .filter(|l| l.contains("WARN") && l.contains(&format!("on {topic}:")))
            .count();
        assert_eq!(
            warnings, 1,
            "one warning for {topic}'s two bad messages:\n{log}"
        );
    }
    assert!(log.contains("15 messages shown, 4 skipped"), "{log}");

    let rerun = python().with_file_name("rerun");
    run_ok(Command::new(rerun).args(["rrd", "verify"]).arg(&rrd));
    let listed = run_ok(peer("rrd_entities.py").arg(&rrd));
    let listed: Value = serde_json::from_slice(&listed.stdout).unwrap();
    let entities = &listed["entities"];

    // The static frame tree: z up, map = odom, the camera mount from the default flags.
    let map = entity(entities, "/map");
    assert!(has(map, "ViewCoordinates") && map["static"] == true);
    let odom = entity(entities, "/map/odom");
    assert!(has(odom, "Transform3D") && odom["static"] == true);
    let mount = entity(entities, "/map/odom/base_link/camera");
    assert!(mount["static"] == true);
    close(
        &f64s(&rows(mount, "Transform3D:translation")[0][0]),
        &[1.5, 0.0, 1.6],
    );

    // Everything else is on ros_time, at its header stamps.
    let temporal = [
        ("/map/odom/base_link", "Transform3D"),
        ("/map/odom/trajectory", "LineStrips3D"),
        ("/map/odom/base_link/camera/image", "Image"),
        ("/map/odom/base_link/camera/image", "Pinhole"),
        ("/map/odom/base_link/affordance/heatmap", "DepthImage"),
        ("/map/odom/costmap", "GridMap"),
        ("/map/odom/base_link/heading_scores", "LineStrips3D"),
        ("/map/odom/base_link/heading_scores/best", "Scalars"),
        ("/map/odom/base_link/frontier_values", "LineStrips3D"),
        ("/map/odom/base_link/frontier_values/best", "Scalars"),
        ("/map/odom/waypoint", "Points3D"),
        ("/map/odom/mppi/path", "LineStrips3D"),
        ("/cmd/speed", "Scalars"),
        ("/cmd/steering_angle", "Scalars"),
    ];
    for (path, archetype) in temporal {
        let e = entity(entities, path);
        assert!(has(e, archetype), "{path} has no {archetype}: {e}");
        let timelines = e["timelines"].as_array().unwrap();
        assert!(timelines.iter().any(|t| t == "ros_time"), "{path}: {e}");
    }

    let s = S as f64;
    let ros_time = |e: &Value| -> Vec<f64> { f64s(&e["ros_time"]).iter().map(|t| t / s).collect() };
    let base = entity(entities, "/map/odom/base_link");
    close(&ros_time(base), &[1.0, 1.1, 1.2]);
    let positions: Vec<Vec<f64>> = rows(base, "Transform3D:translation")
        .iter()
        .map(|r| f64s(&r[0]))
        .collect();
    assert_eq!(
        positions,
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.5, 0.0]]
    );
    // Each odometry message moved ≥ 0.5 m, so the trail grew each time.
    let trail = rows(
        entity(entities, "/map/odom/trajectory"),
        "LineStrips3D:strips",
    );
    assert_eq!(trail.last().unwrap()[0].as_array().unwrap().len(), 3);

    // Three good frames of the five (yuv422 skipped), one pinhole: K with Rerun's half-pixel shift.
    let camera = entity(entities, "/map/odom/base_link/camera/image");
    close(&ros_time(camera), &[1.0, 1.05, 1.15, 1.25]);
    let k = f64s(&rows(camera, "Pinhole:image_from_camera")[0][0]);
    close(&k, &[8.0, 0.0, 0.0, 0.0, 8.0, 0.0, 4.0, 3.0, 1.0]);

    // One costmap of three (two short ones skipped), at its origin and cell size.
    let costmap = entity(entities, "/map/odom/costmap");
    close(&ros_time(costmap), &[1.1]);
    close(&f64s(&rows(costmap, "GridMap:cell_size")[0]), &[0.25]);
    close(
        &f64s(&rows(costmap, "GridMap:translation")[0][0]),
        &[-1.0, -0.5, 0.0],
    );

    // Rays: one per bin with data, score × 10 m long; the best heading is bin 2's (0.0 rad).
    let rays = &rows(
        entity(entities, "/map/odom/base_link/heading_scores"),
        "LineStrips3D:strips",
    )[0];
    let lengths: Vec<f64> = rays
        .as_array()
        .unwrap()
        .iter()
        .map(|strip| {
            let end = f64s(&strip[1]);
            end[0].hypot(end[1])
        })
        .collect();
    close(&lengths, &[2.0, 9.0, 4.0, 0.0]);
    let best = entity(entities, "/map/odom/base_link/heading_scores/best");
    close(&f64s(&rows(best, "Scalars:scalars")[0]), &[0.0]);
    let best = entity(entities, "/map/odom/base_link/frontier_values/best");
    close(&f64s(&rows(best, "Scalars:scalars")[0]), &[0.2]);

    let waypoint = entity(entities, "/map/odom/waypoint");
    close(
        &f64s(&rows(waypoint, "Points3D:positions")[0][0]),
        &[5.0, 1.0, 0.0],
    );
    let path = &rows(
        entity(entities, "/map/odom/mppi/path"),
        "LineStrips3D:strips",
    )[0][0];
    assert_eq!(path.as_array().unwrap().len(), 3);

    let speed = entity(entities, "/cmd/speed");
    close(&ros_time(speed), &[1.09, 1.19]);
    let speeds: Vec<f64> = rows(speed, "Scalars:scalars")
        .iter()
        .map(|r| r[0].as_f64().unwrap())
        .collect();
    close(&speeds, &[2.5, 3.0]);
    let steering = entity(entities, "/cmd/steering_angle");
    let angles: Vec<f64> = rows(steering, "Scalars:scalars")
        .iter()
        .map(|r| r[0].as_f64().unwrap())
        .collect();
    close(&angles, &[0.1, -0.2]);
}
