//! The topics the nodes subscribe, each with its message type: what an input is decoded as.

use farsight_msgs::{
    CdrError, CostMap, FeatureMap, HeadingScores,
    ackermann_msgs::msg::AckermannDriveStamped,
    from_cdr,
    geometry_msgs::msg::PoseStamped,
    nav_msgs::msg::Odometry,
    sensor_msgs::msg::{CameraInfo, CompressedImage, Image, Imu, NavSatFix, PointCloud2},
    to_cdr,
};

/// Declares each topic with its ROS name and type once; the enums and their matches follow from it. The
/// largest messages are boxed, as the shells' channels hold them.
macro_rules! topics {
    ($($variant:ident: $ty:ty => $name:literal;)*) => {
        /// A subscribed topic (two topics may share a type: a goal pose and a waypoint).
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Topic {
            $($variant,)*
        }

        /// One message of a [`Topic`].
        #[derive(Debug, Clone)]
        pub enum Msg {
            $($variant($ty),)*
        }

        impl Topic {
            /// The topic's name as the nodes subscribe it.
            pub fn name(self) -> &'static str {
                match self {
                    $(Topic::$variant => $name,)*
                }
            }

            /// Decodes a CDR payload (with its encapsulation header) as this topic's type, as the
            /// subscription does before the shell sees the message.
            pub fn decode(self, bytes: &[u8]) -> Result<Msg, CdrError> {
                match self {
                    $(Topic::$variant => from_cdr::<$ty>(bytes).map(Msg::$variant),)*
                }
            }
        }

        impl Msg {
            pub fn topic(&self) -> Topic {
                match self {
                    $(Msg::$variant(_) => Topic::$variant,)*
                }
            }

            /// The message as DDS and bags carry it.
            pub fn to_cdr(&self) -> Vec<u8> {
                match self {
                    $(Msg::$variant(m) => to_cdr(m),)*
                }
                .expect("every farsight message encodes")
            }
        }
    };
}

topics! {
    Image: Image => "/camera/image_raw";
    Compressed: CompressedImage => "/camera/image_raw/compressed";
    CameraInfo: Box<CameraInfo> => "/camera/camera_info";
    Points: PointCloud2 => "/lidar/points";
    Imu: Imu => "/imu/data";
    Odometry: Box<Odometry> => "/odom";
    GoalPose: PoseStamped => "/goal_pose";
    GoalFix: NavSatFix => "/goal_fix";
    Features: FeatureMap => "/radio/features";
    Scores: HeadingScores => "/affordance/heading_scores";
    CostMap: CostMap => "/salon/costmap";
    Waypoint: PoseStamped => "/frontier/waypoint";
    Command: AckermannDriveStamped => "/viking/cmd";
}
