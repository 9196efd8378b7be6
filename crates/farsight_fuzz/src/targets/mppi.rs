//! mppi_controller: odometry, cost maps and waypoints into the controller at their (wall-clock) arrival,
//! and the timer's control step (`tick`, the optimizer) with the diagnostic the shell logs.

use std::sync::Arc;

use mppi_controller::{Controller, MppiParams};

use super::{Node, NodeTarget};
use crate::harness::Target;
use crate::recording::{Recording, wall_ns};
use crate::topics::{Msg, Topic};

pub const TOPICS: [Topic; 3] = [Topic::Odometry, Topic::CostMap, Topic::Waypoint];

/// The defaults with 256 samples instead of 2048: the same optimizer, an eighth of the time per step.
pub fn params() -> MppiParams {
    MppiParams {
        samples: 256,
        ..MppiParams::default()
    }
}

pub struct Mppi(Controller);

impl Node for Mppi {
    const NAME: &'static str = "mppi_controller";

    fn feed(&mut self, msg: &Msg, now_ns: i64) -> Option<bool> {
        let (core, received) = (&mut self.0, wall_ns(now_ns));
        Some(match msg {
            Msg::Odometry(m) => core.on_odometry(m, received).is_ok(),
            Msg::CostMap(m) => core.on_costmap(m, received).is_ok(),
            Msg::Waypoint(m) => core.on_waypoint(m, received).is_ok(),
            _ => return None,
        })
    }

    fn step(&mut self, now_ns: i64) {
        self.0.tick(now_ns, wall_ns(now_ns));
        self.0
            .diagnostic(Self::NAME, now_ns, |input| input.to_string());
    }
}

pub fn target(topic: Topic, recording: &Arc<Recording>) -> Box<dyn Target> {
    Box::new(NodeTarget::new(topic, recording, || {
        Mppi(Controller::new(&params()))
    }))
}
