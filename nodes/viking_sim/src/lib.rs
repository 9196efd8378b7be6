//! viking_sim's pure core: the world, the vehicle and its sensors stepped in integer simulation time,
//! producing exactly the messages of the real bridge and sensors. `main.rs` is its ROS shell.

pub mod episode;
pub mod messages;
pub mod params;
pub mod scenario;
pub mod schedule;
pub mod sim;

pub use params::SimParams;
pub use scenario::Scenario;
pub use sim::{Output, Sim, SimError, SimEvent};
