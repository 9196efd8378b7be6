//! viking_sim: drive commands into the simulator's core, each followed by the step the shell's loop takes
//! (the messages due, then the world advanced 10 ms), so a taken command reaches the vehicle model.

use std::sync::Arc;

use viking_sim::{Sim, SimParams};

use super::{Node, NodeTarget};
use crate::harness::Target;
use crate::recording::Recording;
use crate::topics::{Msg, Topic};

pub const TOPICS: [Topic; 1] = [Topic::Command];

/// The defaults with camera and LiDAR off: a step then takes microseconds.
pub fn params() -> SimParams {
    SimParams {
        camera_hz: 0,
        lidar_hz: 0,
        ..SimParams::default()
    }
}

pub struct Viking(Sim);

impl Node for Viking {
    const NAME: &'static str = "viking_sim";

    fn feed(&mut self, msg: &Msg, _now_ns: i64) -> Option<bool> {
        let Msg::Command(cmd) = msg else { return None };
        let taken = self.0.command(cmd).is_ok();
        self.0.outputs();
        self.0.advance();
        Some(taken)
    }
}

pub fn target(topic: Topic, recording: &Arc<Recording>) -> Box<dyn Target> {
    let scenario = recording.scenario.clone();
    Box::new(NodeTarget::new(topic, recording, move || {
        Viking(Sim::new(&params(), &scenario).expect("a valid simulator"))
    }))
}
