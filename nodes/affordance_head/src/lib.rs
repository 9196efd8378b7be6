//! affordance_head's pure core: a FeatureMap goes through the decoder f^A_θ to heatmap logits, their sigmoid
//! is the affordance heatmap I_A, and eq. 8 folds it into K heading scores A_k (`farsight_heading`).
//! `src/main.rs` is the ROS shell; the core knows no DDS, clock or files (the decoder is a trait object).

pub mod decoder;
pub mod params;

use farsight_heading::{HeadingBins, HeadingTable, Intrinsics, Mount, ProjectionError};
use farsight_msgs::{
    FeatureMap, FeatureMapError, HeadingScores, sensor_msgs::msg::Image, std_msgs::msg::Header,
};

pub use decoder::OrtDecoder;
pub use params::{CameraMount, HeadParams};

/// Heatmap logits of one frame, [H', W'] row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Logits {
    pub height: usize,
    pub width: usize,
    pub values: Vec<f32>,
}

/// The decoder f^A_θ: features [C, h, w] (CHW row-major) to heatmap logits.
pub trait Decoder {
    /// Feature channels C it takes.
    fn channels(&self) -> usize;
    fn logits(&mut self, features: &[f32], height: usize, width: usize) -> Result<Logits, String>;
}

/// Why a frame was skipped; the message names what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    #[error("{0}")]
    Malformed(#[from] FeatureMapError),
    #[error("FeatureMap has {got} channels, the decoder takes {expected}")]
    Channels { got: u32, expected: usize },
    #[error("FeatureMap camera_info: {0}")]
    Camera(#[from] ProjectionError),
    #[error("decoder: {0}")]
    Decoder(String),
}

/// What one FeatureMap gives: A_k in the base frame and I_A (32FC1 probabilities) in the camera frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    pub scores: HeadingScores,
    pub heatmap: Image,
}

/// The camera a table was built for: the model input's intrinsics and the heatmap size.
type TableKey = (Intrinsics, u32, u32);

pub struct AffordanceHead<D: Decoder> {
    decoder: D,
    mount: Mount,
    bins: HeadingBins,
    base_frame: String,
    table: Option<(TableKey, HeadingTable)>,
    table_builds: u64,
}

impl<D: Decoder> AffordanceHead<D> {
    pub fn new(params: &HeadParams, decoder: D) -> Self {
        Self {
            decoder,
            mount: params.camera_mount.mount(),
            bins: params.bins().expect("validated parameters"),
            base_frame: params.base_frame.clone(),
            table: None,
            table_builds: 0,
        }
    }

    /// How many pixel → bin tables were built (one per distinct camera and heatmap size).
    pub fn table_builds(&self) -> u64 {
        self.table_builds
    }

    /// Decodes one FeatureMap and folds its heatmap into heading scores; both carry the image's stamp.
    pub fn on_features(&mut self, map: &FeatureMap) -> Result<Outputs, FrameError> {
        let values = map.values()?;
        let expected = self.decoder.channels();
        if map.channels as usize != expected {
            return Err(FrameError::Channels {
                got: map.channels,
                expected,
            });
        }
        let info = &map.camera_info;
        let camera = Intrinsics::from_k(&info.k, info.width, info.height);
        // Checked before decoding, so a bad camera costs no inference.
        camera.validate()?;
        let logits = self
            .decoder
            .logits(&values, map.height as usize, map.width as usize)
            .map_err(FrameError::Decoder)?;
        let probabilities: Vec<f32> = logits.values.iter().map(|&x| sigmoid(x)).collect();
        let scores = self
            .table_for(camera, logits.width as u32, logits.height as u32)?
            .fold(&probabilities);
        let scores = HeadingScores {
            header: Header {
                stamp: map.header.stamp.clone(),
                frame_id: self.base_frame.clone(),
            },
            angle_min: self.bins.centre(0) as f32,
            angle_increment: self.bins.increment() as f32,
            scores,
        };
        let heatmap = Image {
            header: map.header.clone(),
            height: logits.height as u32,
            width: logits.width as u32,
            encoding: "32FC1".into(),
            is_bigendian: 0,
            step: 4 * logits.width as u32,
            data: probabilities.iter().flat_map(|p| p.to_le_bytes()).collect(),
        };
        Ok(Outputs { scores, heatmap })
    }

    /// The cached table when the camera and heatmap size are unchanged, else a new one.
    fn table_for(
        &mut self,
        camera: Intrinsics,
        width: u32,
        height: u32,
    ) -> Result<&HeadingTable, ProjectionError> {
        let key = (camera, width, height);
        if self.table.as_ref().is_none_or(|(k, _)| *k != key) {
            let table = HeadingTable::new(camera.rescaled(width, height), &self.mount, self.bins)?;
            self.table_builds += 1;
            self.table = Some((key, table));
        }
        Ok(&self.table.as_ref().expect("just built").1)
    }
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}
