//! Sensor readings as the ROS messages the real Viking's drivers publish.

use std::time::Duration;

use farsight_msgs::{
    builtin_interfaces::msg::Time,
    geometry_msgs::msg::{
        Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance,
        Vector3,
    },
    nav_msgs::msg::Odometry,
    sensor_msgs::msg::{Imu, NavSatFix, NavSatStatus},
    std_msgs::msg::Header,
};
use farsight_vehicle::{ImuReading, NavSatFixReading, OdometryReading};

/// Frame ids of the simulated Viking (REP 105: odom → base_link → sensors).
pub const MAP: &str = "map";
pub const ODOM: &str = "odom";
pub const BASE_LINK: &str = "base_link";
pub const IMU_LINK: &str = "imu_link";
pub const GPS_LINK: &str = "gps_link";
pub const CAMERA_OPTICAL: &str = "camera_optical";
pub const LIDAR_LINK: &str = "lidar_link";

pub fn time(t: Duration) -> Time {
    Time {
        sec: t.as_secs() as i32,
        nanosec: t.subsec_nanos(),
    }
}

pub fn header(t: Duration, frame: &str) -> Header {
    Header {
        stamp: time(t),
        frame_id: frame.to_owned(),
    }
}

fn quaternion([x, y, z, w]: [f64; 4]) -> Quaternion {
    Quaternion { x, y, z, w }
}

fn vector([x, y, z]: [f64; 3]) -> Vector3 {
    Vector3 { x, y, z }
}

pub fn imu(r: &ImuReading) -> Imu {
    Imu {
        header: header(r.stamp, IMU_LINK),
        orientation: quaternion(r.orientation),
        orientation_covariance: r.orientation_covariance,
        angular_velocity: vector(r.angular_velocity),
        angular_velocity_covariance: r.angular_velocity_covariance,
        linear_acceleration: vector(r.linear_acceleration),
        linear_acceleration_covariance: r.linear_acceleration_covariance,
    }
}

pub fn odometry(r: &OdometryReading) -> Odometry {
    let [x, y, z] = r.position;
    Odometry {
        header: header(r.stamp, ODOM),
        child_frame_id: BASE_LINK.to_owned(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point { x, y, z },
                orientation: quaternion(r.orientation),
            },
            covariance: r.pose_covariance,
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: vector(r.linear_velocity),
                angular: vector(r.angular_velocity),
            },
            covariance: r.twist_covariance,
        },
    }
}

pub fn nav_sat_fix(r: &NavSatFixReading) -> NavSatFix {
    NavSatFix {
        header: header(r.stamp, GPS_LINK),
        status: NavSatStatus {
            status: r.status.ros_value(),
            service: r.service,
        },
        latitude: r.latitude_deg,
        longitude: r.longitude_deg,
        altitude: r.altitude_m,
        position_covariance: r.position_covariance,
        position_covariance_type: r.position_covariance_type,
    }
}

/// A course's goal as the operator gives it: a pose in `map` (which is `odom` in the simulator), facing east.
pub fn goal_pose([x, y]: [f64; 2], t: Duration) -> PoseStamped {
    PoseStamped {
        header: header(t, MAP),
        pose: Pose {
            position: Point { x, y, z: 0.0 },
            orientation: quaternion([0.0, 0.0, 0.0, 1.0]),
        },
    }
}
