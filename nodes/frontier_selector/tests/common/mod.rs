//! A synthetic but realistic drive for the replay tests and the benchmark: odometry at 50 Hz along a winding
//! path, heading scores at 10 Hz with a peak that wanders across a ±0.4 rad view (NaN outside it), a goal
//! pose in map 300 m away, written with farsight_bag's writer; header stamps equal log times.

use std::path::Path;

use farsight_bag::{BagWriter, Qos};
use farsight_msgs::HeadingScores;
use farsight_msgs::builtin_interfaces::msg::Time;
use farsight_msgs::geometry_msgs::msg::{Point, PoseStamped, Quaternion};
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::std_msgs::msg::Header;

pub const START_NS: u64 = 1_700_000_000_000_000_000;
const ODOM_PERIOD_NS: u64 = 20_000_000;

pub fn header(ns: u64, frame: &str) -> Header {
    Header {
        stamp: Time {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        },
        frame_id: frame.into(),
    }
}

/// The vehicle at log time `ns`: about 5 m/s out from the origin with a slowly swinging yaw (position and
/// yaw in closed form, smooth and deterministic; they need not integrate to each other exactly).
pub fn odometry(ns: u64) -> Odometry {
    let t = (ns - START_NS) as f64 * 1e-9;
    let yaw = 0.6 * (0.05 * t).sin();
    let x = 5.0 * t * (0.3 * (0.05 * t).sin()).cos();
    let y = 5.0 * t * (0.3 * (0.05 * t).sin()).sin();
    let mut msg = Odometry {
        header: header(ns, "odom"),
        child_frame_id: "base_link".into(),
        ..Default::default()
    };
    msg.pose.pose.position = Point { x, y, z: 0.4 };
    msg.pose.pose.orientation = Quaternion {
        x: 0.0,
        y: 0.0,
        z: (yaw / 2.0).sin(),
        w: (yaw / 2.0).cos(),
    };
    msg.twist.twist.linear.x = 5.0;
    msg
}

/// 128 bins over [−π/2, π/2); a Gaussian peak inside the ±0.4 rad view, NaN outside it.
pub fn scores(ns: u64) -> HeadingScores {
    let t = (ns - START_NS) as f64 * 1e-9;
    let peak = 0.3 * (0.2 * t).sin();
    let increment = std::f64::consts::PI / 128.0;
    let angle_min = -std::f64::consts::FRAC_PI_2 + increment / 2.0;
    HeadingScores {
        header: header(ns, "base_link"),
        angle_min: angle_min as f32,
        angle_increment: increment as f32,
        scores: (0..128)
            .map(|k| {
                let theta = angle_min + k as f64 * increment;
                if theta.abs() > 0.4 {
                    f32::NAN
                } else {
                    (0.2 + 0.7 * (-(theta - peak).powi(2) / 0.02).exp()) as f32
                }
            })
            .collect(),
    }
}

pub fn goal(ns: u64) -> PoseStamped {
    let mut msg = PoseStamped {
        header: header(ns, "map"),
        ..Default::default()
    };
    msg.pose.position = Point {
        x: 250.0,
        y: 160.0,
        z: 0.0,
    };
    msg.pose.orientation.w = 1.0;
    msg
}

/// Writes `seconds` of the drive to a new bag `dir`; the goal comes `goal_after_s` in (so the first odometry
/// finds no goal). Returns the message count.
pub fn write_drive(dir: &Path, seconds: u64, goal_after_s: u64) -> u64 {
    let mut writer = BagWriter::create(dir).unwrap();
    writer
        .add_topic::<Odometry>("/odom", &[Qos::sensor_data()])
        .unwrap();
    writer
        .add_topic::<HeadingScores>("/affordance/heading_scores", &[Qos::default()])
        .unwrap();
    let latched = Qos {
        depth: 1,
        durability: farsight_bag::Durability::TransientLocal,
        ..Qos::default()
    };
    writer
        .add_topic::<PoseStamped>("/goal_pose", &[latched])
        .unwrap();
    let mut count = 0;
    let steps = seconds * 1_000_000_000 / ODOM_PERIOD_NS;
    for i in 0..steps {
        let ns = START_NS + i * ODOM_PERIOD_NS;
        if i == goal_after_s * 50 {
            writer.write("/goal_pose", ns, &goal(ns)).unwrap();
            count += 1;
        }
        // Scores 7 ms after every fifth odometry, as a camera pipeline would deliver them.
        writer.write("/odom", ns, &odometry(ns)).unwrap();
        count += 1;
        if i % 5 == 0 {
            let at = ns + 7_000_000;
            writer
                .write("/affordance/heading_scores", at, &scores(at))
                .unwrap();
            count += 1;
        }
    }
    writer.finish().unwrap();
    count
}
