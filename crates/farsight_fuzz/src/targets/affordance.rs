//! affordance_head: FeatureMaps into the core (`on_features`: checks, the decoder through ONNX Runtime,
//! the heatmap, eq. 8's heading table and fold). The decoder is farsight_decoder's architecture, seeded, for
//! the recording's 16 channels with hidden widths 8 and 8: the trained one takes 384 channels and a
//! millisecond a frame.

use std::path::Path;
use std::sync::Arc;

use affordance_head::{AffordanceHead, HeadParams, OrtDecoder};
use farsight_decoder::Decoder;

use super::{Node, NodeTarget, onnxruntime};
use crate::harness::Target;
use crate::recording::Recording;
use crate::topics::{Msg, Topic};

pub const TOPICS: [Topic; 1] = [Topic::Features];

pub struct Affordance(AffordanceHead<OrtDecoder>);

impl Node for Affordance {
    const NAME: &'static str = "affordance_head";

    fn feed(&mut self, msg: &Msg, _now_ns: i64) -> Option<bool> {
        let Msg::Features(m) = msg else { return None };
        Some(self.0.on_features(m).is_ok())
    }
}

pub fn target(topic: Topic, recording: &Arc<Recording>) -> Result<Box<dyn Target>, String> {
    let library = onnxruntime()?;
    let channels = recording
        .of(Topic::Features)
        .find_map(|e| match &e.msg {
            Msg::Features(m) => Some(m.channels as usize),
            _ => None,
        })
        .expect("the recording has FeatureMaps");
    let file = tempfile::Builder::new()
        .suffix(".onnx")
        .tempfile()
        .map_err(|e| e.to_string())?;
    std::fs::write(file.path(), Decoder::seeded(channels, [8, 8], 1).to_onnx())
        .map_err(|e| e.to_string())?;
    let load = move |path: &Path| OrtDecoder::load(path, 1, &library);
    load(file.path())?;
    Ok(Box::new(NodeTarget::new(topic, recording, move || {
        let decoder = load(file.path()).expect("loaded once already");
        Affordance(AffordanceHead::new(&HeadParams::default(), decoder))
    })))
}
