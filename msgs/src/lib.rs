//! farsight's ROS 2 messages.
//!
//! The `.msg` files in `msg/` are the single source of truth for the farsight types; the structs in
//! [`farsight`](crate::FeatureMap) mirror them field for field, and `tests/msg_layout.rs` proves it for every
//! type here, standard ones included. Standard types come from `ros2-interfaces-jazzy-serde` and are
//! re-exported so that every crate names them through this one place.

mod cdr;
mod definition;
mod farsight;

pub use cdr::{CdrError, from_cdr, to_cdr};
pub use definition::{
    FieldDef, FieldType, MsgDefError, Multiplicity, definition_of, parse_fields, schema_text,
};
pub use farsight::{CostMap, FeatureMap, FeatureMapError, HeadingScores};
pub use ros2_interfaces_jazzy_serde::{
    ackermann_msgs, builtin_interfaces, diagnostic_msgs, geometry_msgs, nav_msgs, rosgraph_msgs,
    sensor_msgs, std_msgs,
};

/// Yaw [rad] of a rotation about z (counter-clockwise from x, REP 103), for the planar poses of odometry,
/// maps and goals; exact for a quaternion of any non-zero scale.
pub fn yaw_of(q: &geometry_msgs::msg::Quaternion) -> f64 {
    (2.0 * (q.w * q.z + q.x * q.y)).atan2(q.w * q.w + q.x * q.x - q.y * q.y - q.z * q.z)
}

/// ROS time in nanoseconds as a message stamp (seconds rounded down, so a negative time keeps
/// `nanosec` in 0..10⁹).
pub fn time_of_ns(ns: i64) -> builtin_interfaces::msg::Time {
    builtin_interfaces::msg::Time {
        sec: ns.div_euclid(1_000_000_000) as i32,
        nanosec: ns.rem_euclid(1_000_000_000) as u32,
    }
}

/// A message stamp as ROS time in nanoseconds (the inverse of [`time_of_ns`]).
pub fn ns_of_time(t: &builtin_interfaces::msg::Time) -> i64 {
    i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec)
}

/// A message type that farsight puts on the wire or in a bag: its ROS name and its `.msg` definition.
pub trait RosMessage:
    ros2_client::Message + Clone + std::fmt::Debug + Send + Sync + 'static
{
    /// Interface package, e.g. `sensor_msgs`.
    const PACKAGE: &'static str;
    /// Type name inside the package, e.g. `Image`.
    const NAME: &'static str;
    /// This type's own `.msg` text (without its dependencies).
    const DEFINITION: &'static str;

    /// The name ros2-client needs; on the wire it becomes `<pkg>::msg::dds_::<Name>_`.
    fn type_name() -> ros2_client::MessageTypeName {
        ros2_client::MessageTypeName::new(Self::PACKAGE, Self::NAME)
    }

    /// The name rosbag2 and `ros2 topic` use, e.g. `sensor_msgs/msg/Image`.
    fn full_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }
}

/// Something done for each message type in turn (see [`visit_all_messages`]).
pub trait MessageVisitor {
    fn visit<T: RosMessage>(&mut self);
}

/// Declares the message types farsight knows, with where their `.msg` text lives; builds both the
/// [`RosMessage`] impls and the definition table that [`definition_of`] searches.
macro_rules! ros_messages {
    ($($dir:literal $pkg:literal $name:literal => $ty:ty;)*) => {
        $(impl RosMessage for $ty {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
            const DEFINITION: &'static str = include_str!(concat!("../", $dir, $name, ".msg"));
        })*
        /// `(package/Name, definition)` for every known type.
        pub(crate) const DEFINITIONS: &[(&str, &str)] = &[
            $((concat!($pkg, "/", $name), <$ty as RosMessage>::DEFINITION),)*
        ];

        /// Calls the visitor once for every known message type, so that tools and tests can cover them all.
        pub fn visit_all_messages(visitor: &mut impl MessageVisitor) {
            $(visitor.visit::<$ty>();)*
        }
    };
}

ros_messages! {
    "msg/" "farsight_msgs" "FeatureMap" => FeatureMap;
    "msg/" "farsight_msgs" "HeadingScores" => HeadingScores;
    "msg/" "farsight_msgs" "CostMap" => CostMap;
    "std_defs/builtin_interfaces/" "builtin_interfaces" "Time" => builtin_interfaces::msg::Time;
    "std_defs/std_msgs/" "std_msgs" "Header" => std_msgs::msg::Header;
    "std_defs/std_msgs/" "std_msgs" "String" => std_msgs::msg::String;
    "std_defs/sensor_msgs/" "sensor_msgs" "Image" => sensor_msgs::msg::Image;
    "std_defs/sensor_msgs/" "sensor_msgs" "CompressedImage" => sensor_msgs::msg::CompressedImage;
    "std_defs/sensor_msgs/" "sensor_msgs" "CameraInfo" => sensor_msgs::msg::CameraInfo;
    "std_defs/sensor_msgs/" "sensor_msgs" "RegionOfInterest" => sensor_msgs::msg::RegionOfInterest;
    "std_defs/sensor_msgs/" "sensor_msgs" "PointCloud2" => sensor_msgs::msg::PointCloud2;
    "std_defs/sensor_msgs/" "sensor_msgs" "PointField" => sensor_msgs::msg::PointField;
    "std_defs/sensor_msgs/" "sensor_msgs" "Imu" => sensor_msgs::msg::Imu;
    "std_defs/sensor_msgs/" "sensor_msgs" "NavSatFix" => sensor_msgs::msg::NavSatFix;
    "std_defs/sensor_msgs/" "sensor_msgs" "NavSatStatus" => sensor_msgs::msg::NavSatStatus;
    "std_defs/geometry_msgs/" "geometry_msgs" "Point" => geometry_msgs::msg::Point;
    "std_defs/geometry_msgs/" "geometry_msgs" "Quaternion" => geometry_msgs::msg::Quaternion;
    "std_defs/geometry_msgs/" "geometry_msgs" "Vector3" => geometry_msgs::msg::Vector3;
    "std_defs/geometry_msgs/" "geometry_msgs" "Pose" => geometry_msgs::msg::Pose;
    "std_defs/geometry_msgs/" "geometry_msgs" "PoseStamped" => geometry_msgs::msg::PoseStamped;
    "std_defs/geometry_msgs/" "geometry_msgs" "PoseWithCovariance" => geometry_msgs::msg::PoseWithCovariance;
    "std_defs/geometry_msgs/" "geometry_msgs" "Twist" => geometry_msgs::msg::Twist;
    "std_defs/geometry_msgs/" "geometry_msgs" "TwistWithCovariance" => geometry_msgs::msg::TwistWithCovariance;
    "std_defs/nav_msgs/" "nav_msgs" "Odometry" => nav_msgs::msg::Odometry;
    "std_defs/nav_msgs/" "nav_msgs" "MapMetaData" => nav_msgs::msg::MapMetaData;
    "std_defs/nav_msgs/" "nav_msgs" "OccupancyGrid" => nav_msgs::msg::OccupancyGrid;
    "std_defs/nav_msgs/" "nav_msgs" "Path" => nav_msgs::msg::Path;
    "std_defs/ackermann_msgs/" "ackermann_msgs" "AckermannDrive" => ackermann_msgs::msg::AckermannDrive;
    "std_defs/ackermann_msgs/" "ackermann_msgs" "AckermannDriveStamped" => ackermann_msgs::msg::AckermannDriveStamped;
    "std_defs/diagnostic_msgs/" "diagnostic_msgs" "KeyValue" => diagnostic_msgs::msg::KeyValue;
    "std_defs/diagnostic_msgs/" "diagnostic_msgs" "DiagnosticStatus" => diagnostic_msgs::msg::DiagnosticStatus;
    "std_defs/diagnostic_msgs/" "diagnostic_msgs" "DiagnosticArray" => diagnostic_msgs::msg::DiagnosticArray;
    "std_defs/rosgraph_msgs/" "rosgraph_msgs" "Clock" => rosgraph_msgs::msg::Clock;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_and_nanoseconds_convert_both_ways() {
        // 1.25 s before the epoch is sec −2 and 0.75 s: nanosec stays in 0..10⁹.
        let before = time_of_ns(-1_250_000_000);
        assert_eq!((before.sec, before.nanosec), (-2, 750_000_000));
        for ns in [0, 1, 999_999_999, 1_234_500_000_000, -1_250_000_000] {
            assert_eq!(ns_of_time(&time_of_ns(ns)), ns);
        }
    }
}
