//! What the node costs on course 1 with the default parameters: building the true map once, then one camera
//! frame's true frontiers through the core (as the node runs it, 10 Hz in lockstep); beside it the same with
//! one goal (the crop and the Fast Marching, little tracing) and the crop alone. `cargo bench -p
//! oracle_frontiers`.

use std::path::Path;
use std::time::Instant;

use farsight_courses::Course;
use farsight_msgs::builtin_interfaces::msg::Time;
use farsight_msgs::geometry_msgs::msg::Quaternion;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::{CameraInfo, Image};
use farsight_sensors::Intrinsics;
use farsight_world::Pose2;
use oracle_frontiers::{OracleFrontiers, OracleParams, TrueMap};

const FRAMES: i32 = 20;

/// Mean time [ms] of a frame's answer over `FRAMES` frames along the start heading, 0.4 m apart (4 m/s).
fn per_frame_ms(params: &OracleParams, truth: TrueMap, start: Pose2) -> f64 {
    let mut core = OracleFrontiers::new(params, truth);
    let camera = Intrinsics::tartan_drive().downscaled(2);
    let mut info = CameraInfo {
        width: camera.width,
        height: camera.height,
        k: camera.k(),
        ..Default::default()
    };
    info.header.frame_id = "camera_optical".into();
    core.on_camera_info(&info).unwrap();
    let (s, c) = (0.5 * start.yaw).sin_cos();
    let mut total = 0.0;
    for i in 0..FRAMES {
        let d = 0.4 * f64::from(i);
        let stamp = Time { sec: i, nanosec: 0 };
        let mut odom = Odometry::default();
        odom.header.stamp = stamp.clone();
        odom.header.frame_id = "odom".into();
        odom.child_frame_id = "base_link".into();
        odom.pose.pose.position.x = start.x + d * start.yaw.cos();
        odom.pose.pose.position.y = start.y + d * start.yaw.sin();
        odom.pose.pose.orientation = Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        };
        let mut image = Image::default();
        image.header.stamp = stamp;
        image.header.frame_id = "camera_optical".into();
        let t = Instant::now();
        core.on_odometry(&odom).unwrap();
        core.on_image(&image).unwrap();
        core.answer().unwrap().unwrap();
        total += t.elapsed().as_secs_f64();
    }
    total * 1e3 / f64::from(FRAMES)
}

fn main() {
    let course = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../courses/course_1.yaml");
    let params = OracleParams {
        course: course.display().to_string(),
        ..Default::default()
    };
    let t = Instant::now();
    let truth = TrueMap::of_course(&course).unwrap();
    println!(
        "course_1 true map built in {:.2} s",
        t.elapsed().as_secs_f64()
    );
    let start = Course::load(&course).unwrap().start;
    let here = truth.pixel([start.x, start.y]);
    let t = Instant::now();
    for _ in 0..FRAMES {
        std::hint::black_box(truth.view().crop(here, params.radius_m, params.cell_m));
    }
    let crop_ms = t.elapsed().as_secs_f64() * 1e3 / f64::from(FRAMES);
    let one_goal = OracleParams {
        goals: 1,
        ..params.clone()
    };
    let planned_ms = per_frame_ms(&one_goal, truth.clone(), start);
    let frame_ms = per_frame_ms(&params, truth, start);
    println!(
        "one frame (R = {} m at {} m, {} goals): {frame_ms:.1} ms; with 1 goal {planned_ms:.1} ms; the crop alone {crop_ms:.1} ms",
        params.radius_m, params.cell_m, params.goals
    );
}
