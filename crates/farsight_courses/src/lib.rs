//! Evaluation for `viking_sim`: course files, the privileged optimal planner on the true cost map, baseline
//! drivers, and the paper's protocol (interventions, reports, top-down figures).
//!
//! Everything here reads the true cost map, so nothing in the deployed graph or the label pipeline may use it.

pub mod agreement;
pub mod course;
pub mod drivers;
pub mod evaluate;
pub mod planner;
pub mod protocol;
pub mod render;

#[cfg(test)]
mod fixtures;

pub use course::{Course, CourseError, Point2, Pose2, WorldSource};
pub use evaluate::Evaluation;
pub use planner::{CostToGo, Path, PlanError};
pub use protocol::{
    EpisodeRecorder, EpisodeReport, Intervention, Latency, Outcome, ProtocolParams, Reason,
    Referee, Step,
};
