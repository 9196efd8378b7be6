//! mppi_controller's pure core: MPPI (Williams et al., information-theoretic MPC) on the Viking's kinematic
//! bicycle, driving to the frontier waypoint over the local traversability cost map. `src/main.rs` is the
//! ROS shell; the core knows no DDS, clock or files: messages and times in, messages out.
//!
//! - [`model`]: the bicycle with the actuators' limits and lags, stepped for a whole batch (f32, SoA).
//! - [`noise`]: seeded Gaussian control noise, independent of the thread count.
//! - [`critics`]: the cost terms, each a small struct that adds into the batch's cost array.
//! - [`mppi`]: sampling, softmax weighting, the warm start.
//! - [`controller`]: input checks, deadlines, stops, and the messages out.

pub mod controller;
pub mod critics;
pub mod grid;
pub mod inputs;
pub mod model;
pub mod mppi;
pub mod noise;
pub mod params;

pub use controller::{Controller, Input, Output, Status, StopReason, stop_command};
pub use inputs::InputError;
pub use params::{MppiParams, RecoveryParams};
