//! The three inputs, checked: frame, finite fields, grid sizes. Each problem is one error that names the
//! message and the field.

use farsight_msgs::{
    CostMap, FeatureMapError,
    builtin_interfaces::msg::Time,
    geometry_msgs::msg::{Pose, PoseStamped},
    nav_msgs::msg::Odometry,
    std_msgs::msg::Header,
};

use crate::grid::Grid;
use farsight_msgs::yaw_of;

/// Why an input message was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("{msg}: header.frame_id is {got:?}, expected {expected:?}")]
    Frame {
        msg: &'static str,
        got: String,
        expected: String,
    },
    #[error("{msg}: {field} is {value}, expected a finite number")]
    NonFinite {
        msg: &'static str,
        field: &'static str,
        value: f64,
    },
    #[error("{msg}: {field} is a zero quaternion, expected a rotation")]
    NoRotation {
        msg: &'static str,
        field: &'static str,
    },
    #[error("{0}")]
    Malformed(#[from] FeatureMapError),
}

/// The vehicle as odometry reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Odom {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
    /// Along base_link x [m/s].
    pub speed: f64,
    /// About base_link z [rad/s].
    pub yaw_rate: f64,
}

/// The waypoint: where to go and which way to face there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

pub fn stamp_ns(t: &Time) -> i64 {
    farsight_msgs::ns_of_time(t)
}

fn frame(msg: &'static str, header: &Header, expected: &str) -> Result<(), InputError> {
    if header.frame_id.trim_start_matches('/') == expected {
        Ok(())
    } else {
        Err(InputError::Frame {
            msg,
            got: header.frame_id.clone(),
            expected: expected.to_owned(),
        })
    }
}

fn finite(msg: &'static str, fields: &[(&'static str, f64)]) -> Result<(), InputError> {
    match fields.iter().find(|(_, v)| !v.is_finite()) {
        Some(&(field, value)) => Err(InputError::NonFinite { msg, field, value }),
        None => Ok(()),
    }
}

/// Names of a pose's fields in one message: position x, y, z, orientation x, y, z, w, orientation.
type PoseFields = [&'static str; 8];

const ODOMETRY_POSE: PoseFields = [
    "pose.pose.position.x",
    "pose.pose.position.y",
    "pose.pose.position.z",
    "pose.pose.orientation.x",
    "pose.pose.orientation.y",
    "pose.pose.orientation.z",
    "pose.pose.orientation.w",
    "pose.pose.orientation",
];
const WAYPOINT_POSE: PoseFields = [
    "pose.position.x",
    "pose.position.y",
    "pose.position.z",
    "pose.orientation.x",
    "pose.orientation.y",
    "pose.orientation.z",
    "pose.orientation.w",
    "pose.orientation",
];
const ORIGIN_POSE: PoseFields = [
    "info.origin.position.x",
    "info.origin.position.y",
    "info.origin.position.z",
    "info.origin.orientation.x",
    "info.origin.orientation.y",
    "info.origin.orientation.z",
    "info.origin.orientation.w",
    "info.origin.orientation",
];

/// The pose's position and yaw, every field finite and the orientation a rotation.
fn planar_pose(
    msg: &'static str,
    names: &PoseFields,
    pose: &Pose,
) -> Result<(f64, f64, f64), InputError> {
    let (p, q) = (&pose.position, &pose.orientation);
    let values = [p.x, p.y, p.z, q.x, q.y, q.z, q.w];
    let fields: [(&'static str, f64); 7] = std::array::from_fn(|i| (names[i], values[i]));
    finite(msg, &fields)?;
    if [q.x, q.y, q.z, q.w].iter().all(|&v| v == 0.0) {
        return Err(InputError::NoRotation {
            msg,
            field: names[7],
        });
    }
    Ok((p.x, p.y, yaw_of(q)))
}

pub fn odometry(msg: &Odometry, odom_frame: &str) -> Result<Odom, InputError> {
    const MSG: &str = "Odometry";
    frame(MSG, &msg.header, odom_frame)?;
    let (x, y, yaw) = planar_pose(MSG, &ODOMETRY_POSE, &msg.pose.pose)?;
    let twist = &msg.twist.twist;
    finite(
        MSG,
        &[
            ("twist.twist.linear.x", twist.linear.x),
            ("twist.twist.angular.z", twist.angular.z),
        ],
    )?;
    Ok(Odom {
        x,
        y,
        yaw,
        speed: twist.linear.x,
        yaw_rate: twist.angular.z,
    })
}

pub fn waypoint(msg: &PoseStamped, odom_frame: &str) -> Result<Goal, InputError> {
    const MSG: &str = "waypoint PoseStamped";
    frame(MSG, &msg.header, odom_frame)?;
    let (x, y, yaw) = planar_pose(MSG, &WAYPOINT_POSE, &msg.pose)?;
    Ok(Goal { x, y, yaw })
}

pub fn costmap(msg: &CostMap, odom_frame: &str) -> Result<Grid, InputError> {
    const MSG: &str = "CostMap";
    frame(MSG, &msg.header, odom_frame)?;
    msg.validate()?;
    planar_pose(MSG, &ORIGIN_POSE, &msg.info.origin)?;
    Ok(Grid::from_message(msg))
}
