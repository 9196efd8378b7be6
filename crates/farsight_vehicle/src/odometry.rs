//! Odometry (`nav_msgs/Odometry` content, odom → base_link). The simulator's odom frame is the world's ENU frame
//! (map → odom is the identity) and the pose is the true one: the covariances say how much a consumer should
//! trust it, as a real bridge's wheel odometry would.

use crate::params::{Checker, InvalidParams};
use crate::vehicle::VehicleState;
use serde::{Deserialize, Serialize};
use std::time::Duration;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OdometryParams {
    /// Variances of x, y, z [m²] and roll, pitch, yaw [rad²] (the diagonal of the 6×6 covariance).
    pub pose_variance: [f64; 6],
    /// Variances of the linear [m²/s²] and angular [rad²/s²] velocity components.
    pub twist_variance: [f64; 6],
}

impl Default for OdometryParams {
    fn default() -> Self {
        Self {
            pose_variance: [0.01, 0.01, 0.04, 1e-4, 1e-4, 4e-4],
            twist_variance: [0.01, 0.01, 0.01, 1e-4, 1e-4, 1e-4],
        }
    }
}

impl OdometryParams {
    pub fn validate(&self) -> Result<(), InvalidParams> {
        let mut c = Checker::default();
        let ok = |v: &[f64; 6]| v.iter().all(|x| x.is_finite() && *x >= 0.0);
        c.check(ok(&self.pose_variance), "pose_variance", || {
            format!("{:?} must all be finite and >= 0", self.pose_variance)
        });
        c.check(ok(&self.twist_variance), "twist_variance", || {
            format!("{:?} must all be finite and >= 0", self.twist_variance)
        });
        c.finish()
    }

    /// The odometry of the vehicle in `state`.
    pub fn reading(&self, state: &VehicleState) -> OdometryReading {
        let q = state.orientation().coords;
        OdometryReading {
            stamp: state.time,
            position: [state.x, state.y, state.z],
            orientation: [q.x, q.y, q.z, q.w],
            pose_covariance: diagonal(&self.pose_variance),
            // No side slip in a kinematic bicycle: base_link moves along its x axis.
            linear_velocity: [state.speed, 0.0, 0.0],
            angular_velocity: state.angular_velocity().into(),
            twist_covariance: diagonal(&self.twist_variance),
        }
    }
}

/// `nav_msgs/Odometry` content: pose in odom, twist in base_link; quaternions x, y, z, w.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryReading {
    pub stamp: Duration,
    pub position: [f64; 3],
    pub orientation: [f64; 4],
    /// Row-major 6×6.
    pub pose_covariance: [f64; 36],
    pub linear_velocity: [f64; 3],
    pub angular_velocity: [f64; 3],
    pub twist_covariance: [f64; 36],
}

fn diagonal(d: &[f64; 6]) -> [f64; 36] {
    std::array::from_fn(|i| if i % 7 == 0 { d[i / 7] } else { 0.0 })
}
