//! Demonstration drives in the simulator, logged as a vehicle logs them (issue 7's data step): an expert that
//! follows the optimal path on the true cost with noise, the sensors TartanDrive 2.0 records (camera, odometry,
//! GPS, IMU, LiDAR) and, as the live graph would put them in the same bag, the features of `radio_features`
//! and the cost maps of `salon_costmap`, computed by those nodes' cores in process.
//!
//! The true cost steers only the expert; what the label pipeline reads from the bag is what a real vehicle
//! would have logged.

pub mod drives;
pub mod expert;
pub mod record;

pub use drives::{Drive, DriveError, pick_drives};
pub use expert::{Expert, ExpertNoise};
pub use record::{Perception, RecordError, RecordParams, RecordSummary, record_drive};
