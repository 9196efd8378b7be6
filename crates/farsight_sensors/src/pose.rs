//! Poses as the simulator and the launch files state them: a translation and fixed-axis roll, pitch, yaw.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// A rigid pose `parent → child` in REP 103 axes (x forward, y left, z up), angles in radians applied as
/// roll about x, then pitch about y, then yaw about z (ROS fixed-axis RPY). Positive pitch tilts x down.
///
/// The same type states the vehicle in the world (parent ENU, child `base_link`) and a sensor mount in
/// `base_link` (child the sensor's body frame).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, z: f64, roll: f64, pitch: f64, yaw: f64) -> Self {
        Self {
            x,
            y,
            z,
            roll,
            pitch,
            yaw,
        }
    }

    /// The transform taking child coordinates to parent coordinates.
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, self.z),
            UnitQuaternion::from_euler_angles(self.roll, self.pitch, self.yaw),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Vector3};

    #[test]
    fn rpy_follows_rep_103() {
        // Yaw 90° turns forward (x) into left (y); pitch +90° turns forward into down.
        let yaw = Pose::new(1.0, 2.0, 3.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2).isometry();
        let p = yaw * Point3::new(1.0, 0.0, 0.0);
        assert!((p - Point3::new(1.0, 3.0, 3.0)).norm() < 1e-12, "{p}");
        let pitch = Pose::new(0.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0).isometry();
        let d = pitch * Vector3::x();
        assert!((d - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12, "{d}");
    }
}
