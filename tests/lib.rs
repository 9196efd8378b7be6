//! Shared pieces of the graph tests: one sample of every message type the nodes use, filled with values
//! that exercise CDR alignment (odd-length strings before 8-byte fields), NaN, non-ASCII text and large arrays.

use std::process::{Child, Command};

use farsight_msgs::sensor_msgs::msg::{CameraInfo, Image};
use farsight_msgs::std_msgs::msg::Header;
use farsight_msgs::{
    CostMap, FeatureMap, HeadingScores, RosMessage, ackermann_msgs, builtin_interfaces,
    diagnostic_msgs, geometry_msgs, nav_msgs, rosgraph_msgs, sensor_msgs, std_msgs,
};

/// A node process under test, stopped with SIGINT (as the launcher would) and reaped when dropped.
pub struct StopOnDrop(pub Child);

impl Drop for StopOnDrop {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-INT", &self.0.id().to_string()])
            .status();
        let _ = self.0.wait();
    }
}

/// Drives `course` (a file under the repository) with `launch_specs/sim.launch.yaml` and `args` (NAME:=VALUE)
/// until viking_sim ends the launch; the episode report and the wall time. Panics, naming the course, if the
/// launch fails or outlasts `limit`.
pub fn drive_course(
    course: &str,
    args: &[&str],
    limit: std::time::Duration,
) -> (farsight_courses::EpisodeReport, std::time::Duration) {
    let started = std::time::Instant::now();
    let mut graph = LaunchedGraph::start(course, args);
    let status = graph.wait_for_exit(limit);
    assert!(
        status.success(),
        "{course} {args:?}: the launch ended with {status}"
    );
    let name = std::path::Path::new(course)
        .file_stem()
        .expect("a course file")
        .to_string_lossy()
        .into_owned();
    (graph.report(&name), started.elapsed())
}

/// `launch_specs/sim.launch.yaml` running on a course, its launcher's stderr (every node's log, prefixed)
/// collected line by line; stopped with SIGINT when dropped, unless it ended on its own.
pub struct LaunchedGraph {
    launch: Child,
    lines: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
    ended: Option<std::process::ExitStatus>,
    reports: tempfile::TempDir,
}

impl LaunchedGraph {
    /// Launches the graph on `course` (a file under the repository) with `args` (NAME:=VALUE).
    pub fn start(course: &str, args: &[&str]) -> Self {
        Self::start_via(Command::new(bin("farsight")), course, args)
    }

    /// As [`LaunchedGraph::start`], with `farsight` run by `launcher` (the binary itself, or e.g. `nsenter …
    /// farsight` for another network namespace).
    pub fn start_via(mut launcher: Command, course: &str, args: &[&str]) -> Self {
        use std::io::BufRead;
        let reports = tempfile::tempdir().expect("a report folder");
        let mut launch = launcher
            .current_dir(farsight_testkit::repo_root())
            .args(["launch", "launch_specs/sim.launch.yaml"])
            .arg(format!("course:={course}"))
            .arg(format!("report_dir:={}", reports.path().display()))
            .args(args)
            .arg("--bin-dir")
            .arg(bin("farsight").parent().expect("target/<profile>"))
            .env("ORT_DYLIB_PATH", farsight_testkit::onnxruntime_library())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("farsight launch starts");
        let lines = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let sink = lines.clone();
        let stderr = launch.stderr.take().expect("the launcher's stderr");
        // Echoed, so that a failing test shows the graph's log.
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stderr)
                .lines()
                .map_while(Result::ok)
            {
                eprintln!("{line}");
                sink.lock().expect("log lines").push(line);
            }
        });
        Self {
            launch,
            lines,
            ended: None,
            reports,
        }
    }

    /// Whether any line of the log so far satisfies `what`.
    pub fn seen(&self, what: impl Fn(&str) -> bool) -> bool {
        self.lines
            .lock()
            .expect("log lines")
            .iter()
            .any(|l| what(l))
    }

    /// How many lines of the log so far satisfy `what`.
    pub fn count(&self, what: impl Fn(&str) -> bool) -> usize {
        self.lines
            .lock()
            .expect("log lines")
            .iter()
            .filter(|l| what(l))
            .count()
    }

    /// The pid of each start of `node` so far (more than one: it was respawned), from the launcher's
    /// `started … node="NAME" pid=N` lines.
    pub fn pids(&self, node: &str) -> Vec<u32> {
        self.lines
            .lock()
            .expect("log lines")
            .iter()
            .filter_map(|l| started(l))
            .filter(|(n, _)| n == node)
            .map(|(_, pid)| pid)
            .collect()
    }

    /// Waits until `done`, panicking with `what` after `limit`.
    pub fn wait_for(&self, what: &str, limit: std::time::Duration, done: impl Fn() -> bool) {
        let start = std::time::Instant::now();
        while !done() {
            assert!(start.elapsed() < limit, "waited {limit:?} for {what}");
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    }

    /// Waits for the launch to end by itself (viking_sim ends it with the episode); its exit status.
    pub fn wait_for_exit(&mut self, limit: std::time::Duration) -> std::process::ExitStatus {
        let start = std::time::Instant::now();
        loop {
            if let Some(status) = self.launch.try_wait().expect("the launch's status") {
                self.ended = Some(status);
                return status;
            }
            assert!(
                start.elapsed() < limit,
                "the launch did not end within {limit:?}"
            );
            std::thread::sleep(std::time::Duration::from_millis(200));
        }
    }

    /// The episode report viking_sim wrote for `course_name` (the course file's stem).
    pub fn report(&self, course_name: &str) -> farsight_courses::EpisodeReport {
        let file = self.reports.path().join(format!("{course_name}.json"));
        let text = std::fs::read_to_string(&file)
            .unwrap_or_else(|e| panic!("no episode report {}: {e}", file.display()));
        farsight_courses::EpisodeReport::from_json(&text).expect("an episode report")
    }
}

impl Drop for LaunchedGraph {
    fn drop(&mut self) {
        if self.ended.is_none() {
            let _ = Command::new("kill")
                .args(["-INT", &self.launch.id().to_string()])
                .status();
            let _ = self.launch.wait();
        }
    }
}

/// A launcher's `started … node="NAME" pid=N` line: the node and its pid.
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

/// One odometry message as a test keeps it: sim time [ns], forward speed [m/s], position in odom [m].
pub type OdometrySample = (i64, f64, [f64; 2]);

/// The vehicle's `/odom` as a probe node sees it, every message kept. Start it inside a tokio runtime.
pub struct OdometryTrack {
    samples: std::sync::Arc<std::sync::Mutex<Vec<OdometrySample>>>,
    _probe: farsight_node::Shell<farsight_node::NoParams>,
}

impl OdometryTrack {
    pub fn start(probe_name: &str) -> Self {
        use futures::StreamExt;
        let mut probe = farsight_node::Shell::start(
            probe_name,
            farsight_node::RosArgs::parse([probe_name.to_owned()]).expect("arguments"),
        )
        .expect("a probe node");
        let odom = probe
            .subscription::<nav_msgs::msg::Odometry>("/odom", farsight_node::qos::sensor_data())
            .expect("/odom");
        let samples = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let sink = samples.clone();
        tokio::spawn(async move {
            let stream = odom.async_stream();
            futures::pin_mut!(stream);
            while let Some(Ok((o, _))) = stream.next().await {
                let p = &o.pose.pose.position;
                sink.lock().expect("odometry").push((
                    ns(&o.header.stamp),
                    o.twist.twist.linear.x,
                    [p.x, p.y],
                ));
            }
        });
        Self {
            samples,
            _probe: probe,
        }
    }

    pub fn newest(&self) -> Option<OdometrySample> {
        self.samples.lock().expect("odometry").last().copied()
    }

    /// Every sample stamped at or after `t_ns`.
    pub fn since(&self, t_ns: i64) -> Vec<OdometrySample> {
        let samples = self.samples.lock().expect("odometry");
        samples.iter().filter(|s| s.0 >= t_ns).copied().collect()
    }

    /// Waits (wall time, `limit`) until the newest sample's speed satisfies `done`; that sample's sim time.
    pub async fn wait_for(
        &self,
        what: &str,
        limit: std::time::Duration,
        done: impl Fn(f64) -> bool,
    ) -> i64 {
        let start = std::time::Instant::now();
        loop {
            if let Some((t, v, _)) = self.newest()
                && done(v)
            {
                return t;
            }
            assert!(
                start.elapsed() < limit,
                "waited {limit:?} for {what}; newest odometry {:?}",
                self.newest()
            );
            tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        }
    }
}

/// Driving, as the tests judge it from odometry.
pub fn moving(speed: f64) -> bool {
    speed > 0.5
}

pub fn at_rest(speed: f64) -> bool {
    speed.abs() < 0.05
}

/// A workspace binary, from target/<profile>/ next to the running test's deps/ folder.
pub fn bin(name: &str) -> std::path::PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    let path = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("target/<profile>/deps")
        .join(name);
    assert!(
        path.exists(),
        "{} is not built: run `cargo xtask test` (it builds all binaries first)",
        path.display()
    );
    path
}

/// A ROS time in nanoseconds.
pub fn ns(t: &builtin_interfaces::msg::Time) -> i64 {
    farsight_msgs::ns_of_time(t)
}

/// The six real ORFD frames with their CameraInfo, in time order, or `None` (after a SKIP message) without
/// ../shared/data.
pub fn orfd_frames() -> Option<Vec<(Image, CameraInfo)>> {
    let dir = farsight_testkit::shared_data("camera/orfd_offroad/y0613_1242/image_data")?;
    let mut pngs: Vec<_> = std::fs::read_dir(&dir)
        .ok()?
        .map(|e| e.expect("directory entry").path())
        .collect();
    pngs.sort();
    let frames: Vec<_> = pngs.iter().map(|p| orfd_frame(p)).collect();
    assert_eq!(frames.len(), 6, "the ORFD sample has six frames");
    Some(frames)
}

/// One ORFD frame: its image and its CameraInfo (`cam_K` from calib/<stamp>.txt), stamped by its file name
/// (milliseconds).
pub fn orfd_frame(png: &std::path::Path) -> (Image, CameraInfo) {
    let ms: i64 = png.file_stem().unwrap().to_str().unwrap().parse().unwrap();
    let header = Header {
        stamp: builtin_interfaces::msg::Time {
            sec: (ms / 1000) as i32,
            nanosec: (ms % 1000) as u32 * 1_000_000,
        },
        frame_id: "camera_optical".into(),
    };
    let calib = png
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("calib")
        .join(format!("{ms}.txt"));
    let text = std::fs::read_to_string(calib).unwrap();
    let k: Vec<f64> = text
        .lines()
        .find_map(|l| l.strip_prefix("cam_K:"))
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let rgb = image::open(png).unwrap().into_rgb8();
    let (width, height) = rgb.dimensions();
    let info = CameraInfo {
        header: header.clone(),
        width,
        height,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: k.clone().try_into().unwrap(),
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            k[0], 0.0, k[2], 0.0, 0.0, k[4], k[5], 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        ..Default::default()
    };
    let image = Image {
        header,
        width,
        height,
        encoding: "rgb8".into(),
        step: width * 3,
        data: rgb.into_raw(),
        ..Default::default()
    };
    (image, info)
}

/// A message encoded by farsight, with what a peer needs to decode it on its own.
pub struct Sample {
    /// `pkg/msg/Name`.
    pub type_name: String,
    /// The ros2msg schema text (own definition plus dependencies).
    pub schema: String,
    pub cdr: Vec<u8>,
    /// The message as JSON (NaN becomes null), to compare with what the peer decoded.
    pub json: serde_json::Value,
}

pub fn sample<T: RosMessage>(msg: &T) -> Sample {
    Sample {
        type_name: T::full_name(),
        schema: farsight_msgs::schema_text(&T::full_name()).expect("known type"),
        cdr: farsight_msgs::to_cdr(msg).expect("encodes"),
        json: serde_json::to_value(msg).expect("serialises"),
    }
}

pub fn header(frame: &str, sec: i32) -> std_msgs::msg::Header {
    std_msgs::msg::Header {
        stamp: builtin_interfaces::msg::Time {
            sec,
            nanosec: 123_456_789,
        },
        frame_id: frame.to_owned(),
    }
}

/// A header in `frame` stamped `ns` of ROS time.
pub fn header_at(frame: &str, ns: i64) -> Header {
    Header {
        stamp: farsight_msgs::time_of_ns(ns),
        frame_id: frame.to_owned(),
    }
}

/// The vehicle at rest at the origin of odom, at `ns`.
pub fn odometry_at_rest(ns: i64) -> nav_msgs::msg::Odometry {
    let mut odom = nav_msgs::msg::Odometry {
        header: header_at("odom", ns),
        child_frame_id: "base_link".into(),
        ..Default::default()
    };
    odom.pose.pose.orientation.w = 1.0;
    odom
}

pub fn camera_info() -> sensor_msgs::msg::CameraInfo {
    sensor_msgs::msg::CameraInfo {
        header: header("cam", 7),
        height: 544,
        width: 1024,
        distortion_model: "plumb_bob".into(),
        d: vec![0.1, -0.05, 0.001, 0.0, 0.0],
        k: [477.6, 0.0, 499.5, 0.0, 477.6, 252.0, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            477.6, 0.0, 499.5, 0.0, 0.0, 477.6, 252.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        binning_x: 0,
        binning_y: 0,
        roi: sensor_msgs::msg::RegionOfInterest {
            x_offset: 1,
            y_offset: 2,
            height: 3,
            width: 4,
            do_rectify: true,
        },
    }
}

/// A FeatureMap of `channels`×`height`×`width` with values that differ per cell.
pub fn feature_map(channels: u32, height: u32, width: u32) -> FeatureMap {
    let len = (channels * height * width) as usize;
    FeatureMap {
        header: header("camera_optical", 1_700_000_000),
        model_id: "dinov2_vits14".into(),
        channels,
        height,
        width,
        stride: 14,
        camera_info: camera_info(),
        encoding: FeatureMap::ENCODING_FLOAT32,
        data: (0..len)
            .map(|i| ((i % 977) as f32 - 488.0) / 97.0)
            .collect(),
        data_f16: Vec::new(),
    }
}

fn quaternion() -> geometry_msgs::msg::Quaternion {
    geometry_msgs::msg::Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.3826834323650898,
        w: 0.9238795325112867,
    }
}

fn pose() -> geometry_msgs::msg::Pose {
    geometry_msgs::msg::Pose {
        position: geometry_msgs::msg::Point {
            x: 12.5,
            y: -3.25,
            z: 0.75,
        },
        orientation: quaternion(),
    }
}

fn covariance() -> [f64; 36] {
    std::array::from_fn(|i| {
        if i % 7 == 0 {
            0.01 * (i + 1) as f64
        } else {
            0.0
        }
    })
}

/// One sample of each message type farsight publishes, subscribes to or records.
pub fn all_samples() -> Vec<Sample> {
    let vec3 = |x, y, z| geometry_msgs::msg::Vector3 { x, y, z };
    vec![
        sample(&feature_map(3, 5, 7)),
        sample(&feature_map(3, 5, 7).into_f16()),
        sample(&HeadingScores {
            header: header("base_link", 42),
            angle_min: -1.5585245,
            angle_increment: 0.024543693,
            scores: (0..128)
                .map(|k| if k < 20 { f32::NAN } else { k as f32 / 128.0 })
                .collect(),
        }),
        sample(&CostMap {
            header: header("odom", 43),
            info: nav_msgs::msg::MapMetaData {
                map_load_time: builtin_interfaces::msg::Time { sec: 1, nanosec: 2 },
                resolution: 0.4,
                width: 5,
                height: 3,
                origin: pose(),
            },
            cost: vec![
                0.0,
                0.25,
                0.5,
                1.0,
                f32::NAN,
                0.1,
                0.2,
                0.3,
                0.4,
                0.5,
                0.6,
                0.7,
                0.8,
                0.9,
                1.0,
            ],
        }),
        sample(&sensor_msgs::msg::Image {
            header: header("cam", 5),
            height: 2,
            width: 3,
            encoding: "rgb8".into(),
            is_bigendian: 0,
            step: 9,
            data: (0..18).collect(),
        }),
        sample(&sensor_msgs::msg::CompressedImage {
            header: header("cam", 6),
            format: "jpeg".into(),
            data: vec![0xFF, 0xD8, 0xFF, 0xD9, 7],
        }),
        sample(&camera_info()),
        sample(&sensor_msgs::msg::PointCloud2 {
            header: header("lidar", 8),
            height: 1,
            width: 2,
            fields: ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(|(i, name)| sensor_msgs::msg::PointField {
                    name: (*name).into(),
                    offset: 4 * i as u32,
                    datatype: 7,
                    count: 1,
                })
                .collect(),
            is_bigendian: false,
            point_step: 12,
            row_step: 24,
            data: (0..24).collect(),
            is_dense: true,
        }),
        sample(&sensor_msgs::msg::Imu {
            header: header("imu", 9),
            orientation: quaternion(),
            orientation_covariance: [0.1, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.1],
            angular_velocity: vec3(0.01, -0.02, 0.03),
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration: vec3(0.1, 0.2, 9.81),
            linear_acceleration_covariance: [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        }),
        sample(&sensor_msgs::msg::NavSatFix {
            header: header("gps", 10),
            status: sensor_msgs::msg::NavSatStatus {
                status: 2,
                service: 1,
            },
            latitude: 40.4442,
            longitude: -79.9436,
            altitude: 287.5,
            position_covariance: [0.5; 9],
            position_covariance_type: 2,
        }),
        sample(&geometry_msgs::msg::PoseStamped {
            header: header("map", 11),
            pose: pose(),
        }),
        sample(&nav_msgs::msg::Odometry {
            header: header("odom", 12),
            child_frame_id: "base_link".into(),
            pose: geometry_msgs::msg::PoseWithCovariance {
                pose: pose(),
                covariance: covariance(),
            },
            twist: geometry_msgs::msg::TwistWithCovariance {
                twist: geometry_msgs::msg::Twist {
                    linear: vec3(3.0, 0.0, 0.0),
                    angular: vec3(0.0, 0.0, 0.2),
                },
                covariance: covariance(),
            },
        }),
        sample(&nav_msgs::msg::OccupancyGrid {
            header: header("odom", 13),
            info: nav_msgs::msg::MapMetaData {
                map_load_time: builtin_interfaces::msg::Time { sec: 3, nanosec: 4 },
                resolution: 0.5,
                width: 2,
                height: 2,
                origin: pose(),
            },
            data: vec![-1, 0, 50, 100],
        }),
        sample(&nav_msgs::msg::Path {
            header: header("odom", 13),
            poses: vec![
                geometry_msgs::msg::PoseStamped {
                    header: header("odom", 13),
                    pose: pose(),
                };
                3
            ],
        }),
        sample(&ackermann_msgs::msg::AckermannDriveStamped {
            header: header("base_link", 14),
            drive: ackermann_msgs::msg::AckermannDrive {
                steering_angle: 0.3,
                steering_angle_velocity: 0.45,
                speed: 4.5,
                acceleration: 0.5,
                jerk: 0.0,
            },
        }),
        sample(&diagnostic_msgs::msg::DiagnosticArray {
            header: header("", 15),
            status: vec![diagnostic_msgs::msg::DiagnosticStatus {
                level: 1,
                name: "frontier_selector: heading scores".into(),
                message: "stale: 0.8 s old — falling back to the goal heading".into(),
                hardware_id: "viking".into(),
                values: vec![diagnostic_msgs::msg::KeyValue {
                    key: "rate_hz".into(),
                    value: "9.8".into(),
                }],
            }],
        }),
        sample(&rosgraph_msgs::msg::Clock {
            clock: builtin_interfaces::msg::Time {
                sec: 16,
                nanosec: 17,
            },
        }),
        sample(&std_msgs::msg::String { data: "a".into() }),
    ]
}

/// Compares what a peer decoded with what Rust encoded; NaN arrives as "NaN" from the peer and null from
/// serde_json. Returns the path of the first difference.
pub fn json_difference(
    rust: &serde_json::Value,
    peer: &serde_json::Value,
    path: &str,
) -> Option<String> {
    use serde_json::Value;
    match (rust, peer) {
        (Value::Null, Value::String(s)) if s == "NaN" => None,
        (Value::Number(a), Value::Number(b)) if a.as_f64() == b.as_f64() => None,
        (Value::Bool(a), Value::Number(b)) if Some(u64::from(*a)) == b.as_u64() => None,
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => a
            .iter()
            .zip(b)
            .enumerate()
            .find_map(|(i, (x, y))| json_difference(x, y, &format!("{path}[{i}]"))),
        (Value::Object(a), Value::Object(b)) if a.len() == b.len() => {
            a.iter().find_map(|(k, x)| match b.get(k) {
                Some(y) => json_difference(x, y, &format!("{path}.{k}")),
                None => Some(format!("{path}.{k}: missing in peer")),
            })
        }
        (a, b) if a == b => None,
        (a, b) => Some(format!("{path}: Rust {a} vs peer {b}")),
    }
}
