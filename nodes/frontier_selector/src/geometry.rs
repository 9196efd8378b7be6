//! Planar geometry of the selector: angles, yaw ↔ quaternion, points between map, odom and base_link.
//! The vehicle's roll and pitch are ignored: headings are angles about odom's z axis.

use std::f64::consts::{PI, TAU};

use farsight_msgs::geometry_msgs::msg::Quaternion;

/// `a` wrapped to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

pub use farsight_msgs::yaw_of;

/// The unit quaternion of a rotation by `yaw` about z.
pub fn quaternion_from_yaw(yaw: f64) -> Quaternion {
    let (s, c) = (0.5 * yaw).sin_cos();
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

/// A planar pose: a frame's origin [m] and yaw [rad] in its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl Pose2 {
    /// A point given in the parent frame, expressed in this frame.
    pub fn to_local(&self, [x, y]: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (x - self.x, y - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// The point `distance` ahead along `heading` (relative to this pose's yaw), in the parent frame.
    pub fn ahead(&self, heading: f64, distance: f64) -> [f64; 2] {
        let (s, c) = (self.yaw + heading).sin_cos();
        [self.x + distance * c, self.y + distance * s]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_is_half_open_at_minus_pi() {
        assert_eq!(wrap(-PI), PI);
        assert_eq!(wrap(PI), PI);
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap(-5.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert_eq!(wrap(0.25), 0.25);
    }

    #[test]
    fn yaw_round_trips_through_quaternions_of_any_scale() {
        for yaw in [-3.0, -1.0, 0.0, 0.7, 3.1] {
            let q = quaternion_from_yaw(yaw);
            let scaled = Quaternion {
                x: 0.0,
                y: 0.0,
                z: 3.0 * q.z,
                w: 3.0 * q.w,
            };
            assert!((yaw_of(&scaled) - yaw).abs() < 1e-12, "{yaw}");
        }
    }

    #[test]
    fn to_local_inverts_ahead() {
        let pose = Pose2 {
            x: 3.0,
            y: -4.0,
            yaw: 2.0,
        };
        let p = pose.ahead(0.5, 10.0);
        let local = pose.to_local(p);
        assert!((local[0] - 10.0 * 0.5f64.cos()).abs() < 1e-12);
        assert!((local[1] - 10.0 * 0.5f64.sin()).abs() < 1e-12);
    }
}
