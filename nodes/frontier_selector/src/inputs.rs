//! The selector's input messages, checked field by field: an invalid message is refused with the name of
//! the field and what is wrong, and never reaches the decision.

use std::f64::consts::TAU;

use farsight_msgs::HeadingScores;
use farsight_msgs::builtin_interfaces::msg::Time;
use farsight_msgs::geometry_msgs::msg::PoseStamped;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::{NavSatFix, NavSatStatus};

use crate::geometry::{Pose2, yaw_of};
use crate::values::Layout;

/// Why a message was refused: the field and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct InputError {
    pub field: String,
    pub problem: String,
}

fn refuse(field: impl Into<String>, problem: impl Into<String>) -> InputError {
    InputError {
        field: field.into(),
        problem: problem.into(),
    }
}

pub fn stamp_ns(t: &Time) -> i64 {
    farsight_msgs::ns_of_time(t)
}

/// A frame id as tf2 compares them: without a leading slash.
fn frame(id: &str) -> &str {
    id.trim_start_matches('/')
}

fn expect_frame(field: &str, got: &str, expected: &str) -> Result<(), InputError> {
    if frame(got) == frame(expected) {
        Ok(())
    } else {
        Err(refuse(field, format!("is `{got}`, expected `{expected}`")))
    }
}

fn finite(field: &str, value: f64) -> Result<f64, InputError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(refuse(
            field,
            format!("is {value}, expected a finite number"),
        ))
    }
}

/// Heading scores A_k that passed the checks.
#[derive(Debug, Clone, PartialEq)]
pub struct Scores {
    pub stamp_ns: i64,
    pub layout: Layout,
    pub values: Vec<f32>,
}

pub fn scores(msg: &HeadingScores, base_frame: &str) -> Result<Scores, InputError> {
    expect_frame("header.frame_id", &msg.header.frame_id, base_frame)?;
    finite("angle_min", msg.angle_min.into())?;
    let increment = finite("angle_increment", msg.angle_increment.into())?;
    let count = msg.scores.len();
    if count == 0 {
        return Err(refuse(
            "scores",
            "is empty, expected one score per heading bin",
        ));
    }
    if count > 1 && (increment <= 0.0 || increment * count as f64 > TAU + 1e-4) {
        return Err(refuse(
            "angle_increment",
            format!(
                "is {increment} for {count} bins, expected > 0 with the bins spanning at most 2π"
            ),
        ));
    }
    if let Some((k, a)) = msg
        .scores
        .iter()
        .enumerate()
        .find(|(_, a)| !(a.is_nan() || (a.is_finite() && **a >= 0.0)))
    {
        return Err(refuse(
            format!("scores[{k}]"),
            format!("is {a}, expected a finite score >= 0 (or NaN: no data)"),
        ));
    }
    Ok(Scores {
        stamp_ns: stamp_ns(&msg.header.stamp),
        layout: Layout {
            angle_min: msg.angle_min,
            angle_increment: msg.angle_increment,
            count,
        },
        values: msg.scores.clone(),
    })
}

/// The vehicle in odom: its planar pose and height, at the odometry's stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    pub stamp_ns: i64,
    pub pose: Pose2,
    pub z: f64,
}

pub fn odometry(msg: &Odometry, odom_frame: &str, base_frame: &str) -> Result<Vehicle, InputError> {
    expect_frame("header.frame_id", &msg.header.frame_id, odom_frame)?;
    expect_frame("child_frame_id", &msg.child_frame_id, base_frame)?;
    let pose = &msg.pose.pose;
    let x = finite("pose.pose.position.x", pose.position.x)?;
    let y = finite("pose.pose.position.y", pose.position.y)?;
    let z = finite("pose.pose.position.z", pose.position.z)?;
    let q = &pose.orientation;
    let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !(norm.is_finite() && norm > 1e-6) {
        return Err(refuse(
            "pose.pose.orientation",
            format!("has norm {norm}, expected a rotation (a non-zero finite quaternion)"),
        ));
    }
    Ok(Vehicle {
        stamp_ns: stamp_ns(&msg.header.stamp),
        pose: Pose2 {
            x,
            y,
            yaw: yaw_of(q),
        },
        z,
    })
}

/// Where a goal was given; converted to odom when used, so that a parameter change applies to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    Odom([f64; 3]),
    Map([f64; 3]),
    /// A GPS goal: WGS84 latitude, longitude [deg] and height [m] (NaN: at the ENU origin's height).
    Fix {
        latitude_deg: f64,
        longitude_deg: f64,
        altitude_m: f64,
    },
}

/// A goal pose in `odom_frame` or `map_frame`; its orientation is not used.
pub fn goal_pose(msg: &PoseStamped, odom_frame: &str, map_frame: &str) -> Result<Goal, InputError> {
    let p = &msg.pose.position;
    let point = [
        finite("pose.position.x", p.x)?,
        finite("pose.position.y", p.y)?,
        finite("pose.position.z", p.z)?,
    ];
    let id = frame(&msg.header.frame_id);
    if id == frame(odom_frame) {
        Ok(Goal::Odom(point))
    } else if id == frame(map_frame) {
        Ok(Goal::Map(point))
    } else {
        Err(refuse(
            "header.frame_id",
            format!(
                "is `{}`, expected `{map_frame}` or `{odom_frame}`",
                msg.header.frame_id
            ),
        ))
    }
}

/// A GPS goal. Only STATUS_NO_FIX is refused (a goal typed in by an operator often leaves the status at
/// its default, STATUS_UNKNOWN). A NaN altitude (sensor_msgs' "no altitude") puts the goal at the ENU
/// origin's height.
pub fn goal_fix(msg: &NavSatFix) -> Result<Goal, InputError> {
    if msg.status.status == NavSatStatus::STATUS_NO_FIX {
        return Err(refuse(
            "status.status",
            format!("is {} (no fix), expected a fix", msg.status.status),
        ));
    }
    let latitude_deg = finite("latitude", msg.latitude)?;
    let longitude_deg = finite("longitude", msg.longitude)?;
    if !(-90.0..=90.0).contains(&latitude_deg) {
        return Err(refuse(
            "latitude",
            format!("is {latitude_deg}, expected [-90, 90] degrees"),
        ));
    }
    if !(-180.0..=180.0).contains(&longitude_deg) {
        return Err(refuse(
            "longitude",
            format!("is {longitude_deg}, expected [-180, 180] degrees"),
        ));
    }
    if msg.altitude.is_infinite() {
        return Err(refuse(
            "altitude",
            "is infinite, expected metres or NaN (unknown)",
        ));
    }
    Ok(Goal::Fix {
        latitude_deg,
        longitude_deg,
        altitude_m: msg.altitude,
    })
}
