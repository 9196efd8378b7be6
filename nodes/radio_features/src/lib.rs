//! radio_features' core: camera image (+ its CameraInfo) in, FeatureMap out, through any VFM exported to
//! ONNX. No DDS here; the shell (main.rs) keeps only the newest frame and runs this on a blocking thread.

pub mod params;

use std::time::Instant;

use farsight_msgs::{
    FeatureMap,
    diagnostic_msgs::msg::{DiagnosticStatus, KeyValue},
    sensor_msgs::msg::{CameraInfo, CompressedImage, Image},
    std_msgs::msg::Header,
};
use farsight_vision::{Frame, FrameError, Model, ModelError, Placement, Preprocessor};

pub use params::{Layout, RadioParams};

/// A camera message as it arrived.
#[derive(Debug, Clone)]
pub enum Input {
    Raw(Image),
    Compressed(CompressedImage),
}

impl Input {
    pub fn header(&self) -> &Header {
        match self {
            Input::Raw(m) => &m.header,
            Input::Compressed(m) => &m.header,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RadioError {
    #[error(transparent)]
    Frame(#[from] FrameError),
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error("model output {shape:?} does not hold {what}")]
    Output { shape: Vec<usize>, what: String },
}

/// One frame's result.
#[derive(Debug, Clone)]
pub struct Processed {
    pub map: FeatureMap,
    pub timing: Timing,
    /// Why the FeatureMap's CameraInfo is uncalibrated (K all zero), when it is.
    pub uncalibrated: Option<String>,
}

/// Time spent on one frame [s].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timing {
    pub decode_resize_s: f64,
    pub inference_s: f64,
}

/// Feature values CHW from the model's output, whichever layout it has. `grid` is [h, w] = input / patch.
pub fn features_chw(
    shape: &[usize],
    values: Vec<f32>,
    layout: Layout,
    grid: [usize; 2],
) -> Result<(usize, Vec<f32>), RadioError> {
    let [h, w] = grid;
    let wrong = |what: String| RadioError::Output {
        shape: shape.to_vec(),
        what,
    };
    // A channel-less output, or one whose values are not as many as its shape says, holds no features
    // (and would panic the token transpose below).
    if shape.last() == Some(&0) || (layout == Layout::Bchw && shape.get(1) == Some(&0)) {
        return Err(wrong("at least one channel".into()));
    }
    if shape.iter().product::<usize>() != values.len() {
        return Err(wrong(format!("its {} values", values.len())));
    }
    match (layout, shape) {
        (Layout::Bchw, &[1, c, sh, sw]) if [sh, sw] == grid => Ok((c, values)),
        (Layout::Bchw, _) => Err(wrong(format!("[1, C, {h}, {w}] (bchw)"))),
        (Layout::Bnc { prefix_tokens }, &[1, n, c]) if n == prefix_tokens + h * w => {
            // Tokens are row-major over the grid: [N, C] → [C, h·w].
            let tokens = &values[prefix_tokens * c..];
            let cells = h * w;
            let mut chw = vec![0.0; c * cells];
            for (i, token) in tokens.chunks_exact(c).enumerate() {
                for (ch, &v) in token.iter().enumerate() {
                    chw[ch * cells + i] = v;
                }
            }
            Ok((c, chw))
        }
        (Layout::Bnc { prefix_tokens }, _) => Err(wrong(format!(
            "[1, {prefix_tokens} + {h}·{w}, C] (bnc with {prefix_tokens} prefix tokens)"
        ))),
    }
}

/// The node's state: the model, the resize buffers and the newest CameraInfo.
pub struct RadioFeatures {
    params: RadioParams,
    preprocessor: Preprocessor,
    model: Model,
    camera_info: Option<CameraInfo>,
    tensor: Vec<f32>,
}

impl RadioFeatures {
    /// Loads the model (seconds for a ViT).
    pub fn new(params: RadioParams) -> Result<Self, RadioError> {
        let model = Model::load(
            params.model_path.as_ref(),
            params.threads as usize,
            &params.providers(),
            &params.input_name,
            &params.output_name,
        )?;
        Ok(Self {
            preprocessor: Preprocessor::new(params.input(), params.fit(), params.normalization()),
            model,
            camera_info: None,
            tensor: Vec::new(),
            params,
        })
    }

    pub fn on_camera_info(&mut self, info: CameraInfo) {
        self.camera_info = Some(info);
    }

    /// The model's input tensor for a frame (1×3×H×W) and where the image went in it.
    pub fn preprocess(&mut self, input: &Input) -> Result<(&[f32], Placement), RadioError> {
        let placement = match input {
            Input::Raw(image) => {
                let frame = Frame::from_image(image)?;
                self.preprocessor.run(&frame, &mut self.tensor)
            }
            Input::Compressed(image) => {
                let frame = Frame::from_compressed(image)?;
                self.preprocessor.run(&frame, &mut self.tensor)
            }
        };
        Ok((&self.tensor, placement))
    }

    /// The FeatureMap of one frame, stamped and framed as the image, with the CameraInfo of what the model
    /// saw. Its K is all zero (how ROS marks an uncalibrated camera) until a CameraInfo of the image's size
    /// arrived: intrinsics of another resolution would put every ray in the wrong place.
    pub fn process(&mut self, input: &Input) -> Result<Processed, RadioError> {
        let started = Instant::now();
        let placement = self.preprocess(input)?.1;
        let resized = Instant::now();
        let [iw, ih] = self.preprocessor.input().map(|v| v as usize);
        let (shape, values) = self.model.run(&[1, 3, ih, iw], &self.tensor)?;
        let patch = self.params.patch_size as usize;
        let grid = [ih / patch, iw / patch];
        let (channels, data) = features_chw(&shape, values, self.params.layout(), grid)?;
        let timing = Timing {
            decode_resize_s: (resized - started).as_secs_f64(),
            inference_s: resized.elapsed().as_secs_f64(),
        };
        let header = input.header().clone();
        let (source, uncalibrated) = match &self.camera_info {
            None => (
                CameraInfo::default(),
                Some("no CameraInfo received yet".to_owned()),
            ),
            Some(info) if [info.width, info.height] != placement.image => (
                CameraInfo::default(),
                Some(format!(
                    "CameraInfo is for {}×{} images but the image is {}×{}",
                    info.width, info.height, placement.image[0], placement.image[1]
                )),
            ),
            Some(info) => (info.clone(), None),
        };
        let mut camera_info = placement.camera_info(&source);
        camera_info.header = header.clone();
        let map = FeatureMap {
            header,
            model_id: self.params.model_id.clone(),
            channels: channels as u32,
            height: grid[0] as u32,
            width: grid[1] as u32,
            stride: patch as u32,
            camera_info,
            encoding: FeatureMap::ENCODING_FLOAT32,
            data,
            data_f16: Vec::new(),
        };
        Ok(Processed {
            map: if self.params.half {
                map.into_f16()
            } else {
                map
            },
            timing,
            uncalibrated,
        })
    }
}

/// Per-frame latency for /diagnostics: the last frame's and the worst over the last report period, plus the
/// frames dropped because a newer one arrived while the model was busy.
#[derive(Debug, Default)]
pub struct Latency {
    last: Option<(Timing, f64)>,
    worst_s: f64,
    frames: u64,
    dropped: u64,
}

impl Latency {
    /// A frame published `total_s` after it was received.
    pub fn record(&mut self, timing: Timing, total_s: f64) {
        self.last = Some((timing, total_s));
        self.worst_s = self.worst_s.max(total_s);
        self.frames += 1;
    }

    pub fn dropped(&mut self) {
        self.dropped += 1;
    }

    /// The status for this period; the worst case starts over.
    pub fn report(&mut self, node: &str) -> DiagnosticStatus {
        let kv = |key: &str, value: String| KeyValue {
            key: key.to_owned(),
            value,
        };
        let ms = |s: f64| format!("{:.1}", s * 1e3);
        let mut values = vec![
            kv("frames", self.frames.to_string()),
            kv("dropped_stale", self.dropped.to_string()),
        ];
        let message = match self.last {
            Some((t, total)) => {
                values.extend([
                    kv("decode_resize_ms", ms(t.decode_resize_s)),
                    kv("inference_ms", ms(t.inference_s)),
                    kv("latency_ms", ms(total)),
                    kv("latency_max_ms", ms(self.worst_s)),
                ]);
                format!("{} ms per frame", ms(total))
            }
            None => "no frame processed yet".to_owned(),
        };
        self.worst_s = 0.0;
        DiagnosticStatus {
            level: 0,
            name: format!("{node}: latency"),
            message,
            hardware_id: node.to_owned(),
            values,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_become_chw_after_the_prefix_and_shapes_are_checked() {
        // 1 class token (value 99) then a 2×3 grid of tokens with C = 2: token i = [i, 10 + i].
        let mut values = vec![99.0, 99.0];
        values.extend((0..6).flat_map(|i| [i as f32, 10.0 + i as f32]));
        let layout = Layout::Bnc { prefix_tokens: 1 };
        let (c, chw) = features_chw(&[1, 7, 2], values.clone(), layout, [2, 3]).unwrap();
        assert_eq!(c, 2);
        assert_eq!(chw, [0., 1., 2., 3., 4., 5., 10., 11., 12., 13., 14., 15.]);
        let e = features_chw(&[1, 7, 2], values, Layout::Bnc { prefix_tokens: 0 }, [2, 3]);
        assert!(e.unwrap_err().to_string().contains("0 prefix tokens"));
        // No channels, or fewer values than the shape says: errors, not a panic.
        let e = features_chw(&[1, 7, 0], vec![], layout, [2, 3]).unwrap_err();
        assert!(e.to_string().contains("at least one channel"), "{e}");
        let e = features_chw(&[1, 7, 2], vec![0.0; 5], layout, [2, 3]).unwrap_err();
        assert!(e.to_string().contains("its 5 values"), "{e}");
        let e = features_chw(&[1, 0, 16, 16], vec![], Layout::Bchw, [16, 16]).unwrap_err();
        assert!(e.to_string().contains("at least one channel"), "{e}");
        let e = features_chw(
            &[1, 384, 16, 22],
            vec![0.0; 384 * 16 * 22],
            Layout::Bchw,
            [16, 16],
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "model output [1, 384, 16, 22] does not hold [1, C, 16, 16] (bchw)"
        );
    }

    #[test]
    fn latency_reports_last_and_worst_then_starts_over() {
        let mut l = Latency::default();
        assert_eq!(l.report("/rf").message, "no frame processed yet");
        let t = Timing {
            decode_resize_s: 0.002,
            inference_s: 0.1,
        };
        l.record(t, 0.25);
        l.record(t, 0.11);
        l.dropped();
        let s = l.report("/rf");
        assert_eq!(s.message, "110.0 ms per frame");
        let get = |s: &DiagnosticStatus, k: &str| {
            s.values.iter().find(|v| v.key == k).unwrap().value.clone()
        };
        assert_eq!(
            (
                get(&s, "latency_max_ms"),
                get(&s, "dropped_stale"),
                get(&s, "frames")
            ),
            ("250.0".into(), "1".into(), "2".into())
        );
        assert_eq!(get(&l.report("/rf"), "latency_max_ms"), "0.0");
    }
}
