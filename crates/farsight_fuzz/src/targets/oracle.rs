//! oracle_frontiers: odometry, CameraInfo and images into the core, each followed by `answer` as in the
//! shell (the true frontiers of a frame once its pose is known), on the recording's world.

use std::sync::Arc;

use farsight_world::WorldParams;
use oracle_frontiers::{OracleFrontiers, OracleParams, TrueMap};

use super::{Node, NodeTarget};
use crate::harness::Target;
use crate::recording::Recording;
use crate::topics::{Msg, Topic};

pub const TOPICS: [Topic; 3] = [Topic::Odometry, Topic::CameraInfo, Topic::Image];

/// The defaults with a 10 m goal circle and 16 goals (a frame's Fast Marching takes a tenth of a
/// millisecond, not a tenth of a second) and the fuzzed radio_features' model input, 56×28 (a camera's field of view is
/// worked out on a sixteenth of the pixels).
pub fn params() -> OracleParams {
    let model = super::radio::params(String::new());
    OracleParams {
        course: "the recording's world".into(),
        radius_m: 10.0,
        goals: 16,
        input_width: model.input_width,
        input_height: model.input_height,
        ..OracleParams::default()
    }
}

/// The truth of the recording's world (procedural: the generator's lethal slope).
pub fn truth(recording: &Recording) -> TrueMap {
    TrueMap::new(
        &recording.scenario.world,
        WorldParams::default().lethal_slope_rad,
    )
}

pub struct Oracle(OracleFrontiers);

impl Node for Oracle {
    const NAME: &'static str = "oracle_frontiers";

    fn feed(&mut self, msg: &Msg, _now_ns: i64) -> Option<bool> {
        let core = &mut self.0;
        let taken = match msg {
            Msg::Odometry(m) => core.on_odometry(m).is_ok(),
            Msg::CameraInfo(m) => core.on_camera_info(m).is_ok(),
            Msg::Image(m) => core.on_image(m).is_ok(),
            _ => return None,
        };
        core.answer();
        Some(taken)
    }
}

pub fn target(topic: Topic, recording: &Arc<Recording>, truth: &TrueMap) -> Box<dyn Target> {
    let truth = truth.clone();
    Box::new(NodeTarget::new(topic, recording, move || {
        Oracle(OracleFrontiers::new(&params(), truth.clone()))
    }))
}
