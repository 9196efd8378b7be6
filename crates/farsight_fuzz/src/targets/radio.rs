//! radio_features: raw and compressed images into the core's `process` (decode, resize and crop,
//! normalisation, the model through ONNX Runtime, the output's layout checks, the FeatureMap with the
//! rescaled CameraInfo) and CameraInfos into `on_camera_info`. The model is a seeded patch embedding
//! ([`crate::tiny_vfm`]) at 56×28, so inference takes microseconds.

use std::sync::Arc;

use farsight_msgs::sensor_msgs::msg::CameraInfo;
use radio_features::{Input, RadioFeatures, RadioParams};

use super::{Node, NodeTarget, onnxruntime};
use crate::harness::Target;
use crate::recording::Recording;
use crate::tiny_vfm;
use crate::topics::{Msg, Topic};

pub const TOPICS: [Topic; 3] = [Topic::Image, Topic::Compressed, Topic::CameraInfo];

/// The defaults with the stand-in model at 56×28 on one thread.
pub fn params(model_path: String) -> RadioParams {
    RadioParams {
        model_path,
        model_id: "fuzz_patch_embedding".into(),
        input_width: 56,
        input_height: 28,
        output_name: tiny_vfm::OUTPUT.into(),
        threads: 1,
        ..RadioParams::default()
    }
}

pub struct Radio(RadioFeatures);

impl Node for Radio {
    const NAME: &'static str = "radio_features";

    fn feed(&mut self, msg: &Msg, _now_ns: i64) -> Option<bool> {
        let core = &mut self.0;
        Some(match msg {
            Msg::Image(m) => core.process(&Input::Raw(m.clone())).is_ok(),
            Msg::Compressed(m) => core.process(&Input::Compressed(m.clone())).is_ok(),
            Msg::CameraInfo(m) => {
                core.on_camera_info(CameraInfo::clone(m));
                true
            }
            _ => return None,
        })
    }
}

pub fn target(topic: Topic, recording: &Arc<Recording>) -> Result<Box<dyn Target>, String> {
    onnxruntime()?;
    let file = tempfile::Builder::new()
        .suffix(".onnx")
        .tempfile()
        .map_err(|e| e.to_string())?;
    let patch = params(String::new()).patch_size as usize;
    std::fs::write(file.path(), tiny_vfm::patch_embedding(16, patch, 1))
        .map_err(|e| e.to_string())?;
    let core = move || RadioFeatures::new(params(file.path().display().to_string()));
    core().map_err(|e| e.to_string())?;
    Ok(Box::new(NodeTarget::new(topic, recording, move || {
        Radio(core().expect("loaded once already"))
    })))
}
