//! The topics the viewer shows and their messages, from a bag or from DDS alike.

use farsight_bag::BagMessage;
use farsight_msgs::{
    CostMap, HeadingScores, RosMessage,
    ackermann_msgs::msg::AckermannDriveStamped,
    geometry_msgs::msg::PoseStamped,
    nav_msgs::msg::{Odometry, Path},
    sensor_msgs::msg::{CameraInfo, Image},
};

pub const ODOM: &str = "/odom";
pub const IMAGE: &str = "/camera/image_raw";
pub const CAMERA_INFO: &str = "/camera/camera_info";
pub const HEATMAP: &str = "/affordance/heatmap";
pub const COSTMAP: &str = "/salon/costmap";
pub const HEADING_SCORES: &str = "/affordance/heading_scores";
pub const FRONTIER_VALUES: &str = "/frontier/values";
pub const WAYPOINT: &str = "/frontier/waypoint";
pub const MPPI_PATH: &str = "/mppi/path";
pub const CMD: &str = "/viking/cmd";

/// One message on one of the viewer's topics.
#[derive(Debug, Clone)]
pub enum Input {
    // Boxed: with their covariances and matrices these two are several times the size of the others.
    Odom(Box<Odometry>),
    Image(Image),
    CameraInfo(Box<CameraInfo>),
    Heatmap(Image),
    CostMap(CostMap),
    HeadingScores(HeadingScores),
    FrontierValues(HeadingScores),
    Waypoint(PoseStamped),
    Path(Path),
    Cmd(AckermannDriveStamped),
}

/// Decodes a bag message on one of the viewer's topics; `None` for a topic the viewer does not show.
pub fn decode(msg: &BagMessage) -> Option<Result<Input, String>> {
    fn as_input<T: RosMessage>(msg: &BagMessage, wrap: fn(T) -> Input) -> Result<Input, String> {
        msg.decode::<T>().map(wrap).map_err(|e| e.to_string())
    }
    Some(match msg.topic.name.as_str() {
        ODOM => as_input(msg, |o| Input::Odom(Box::new(o))),
        IMAGE => as_input(msg, Input::Image),
        CAMERA_INFO => as_input(msg, |c| Input::CameraInfo(Box::new(c))),
        HEATMAP => as_input(msg, Input::Heatmap),
        COSTMAP => as_input(msg, Input::CostMap),
        HEADING_SCORES => as_input(msg, Input::HeadingScores),
        FRONTIER_VALUES => as_input(msg, Input::FrontierValues),
        WAYPOINT => as_input(msg, Input::Waypoint),
        MPPI_PATH => as_input(msg, Input::Path),
        CMD => as_input(msg, Input::Cmd),
        _ => return None,
    })
}
