//! farsight_viewer: the graph's topics (live over DDS, or from a rosbag2 bag) drawn in Rerun.
//!
//! [`convert`] is the pure core (messages in, entity paths and plain visuals out); [`sink`] logs those to a
//! Rerun recording on the `ros_time` timeline; [`bag`] replays a bag through them; `main.rs` is the command
//! line and the live ROS shell. Only this crate compiles Rerun.

pub mod bag;
pub mod colour;
pub mod convert;
pub mod input;
pub mod sink;

pub use convert::{Converter, ViewerConfig};
pub use input::Input;
pub use sink::Viewer;
