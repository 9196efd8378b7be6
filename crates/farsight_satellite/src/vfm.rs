//! What turns one tile into features: any [`TileModel`]; [`Vfm`] is an ONNX vision foundation model.

use std::path::Path;

use farsight_vision::{Model, ModelError, Normalize, Provider};
use image::RgbImage;

use crate::FeatureError;

/// One square tile as the model sees it.
pub struct Tile<'a> {
    /// `tile × tile` patches of pixels.
    pub rgb: &'a RgbImage,
    /// The tile's top-left patch in the map's patch grid, `[col, row]`.
    pub start: [usize; 2],
}

/// Features of tiles: one vector per patch.
pub trait TileModel {
    /// Side of a patch (one output cell) in pixels.
    fn patch_px(&self) -> usize;
    /// The tile's features, channel-major (`[channels][rows][cols]` over its patches), and the channel count.
    fn features(&mut self, tile: &Tile) -> Result<(usize, Vec<f32>), FeatureError>;
}

/// An ONNX VFM with input `[1, 3, H, W]` and output `[1, C, H/patch, W/patch]`, through ONNX Runtime.
pub struct Vfm {
    model: Model,
    patch: usize,
    /// Input value of each 8-bit level, per channel.
    lut: [[f32; 256]; 3],
    tensor: Vec<f32>,
}

impl Vfm {
    /// A model fed `(x/255 − mean)/std` per channel (`None`: x/255, for models that normalise inside).
    pub fn new(model: Model, patch_px: usize, normalize: Option<Normalize>) -> Self {
        Self {
            model,
            patch: patch_px,
            lut: Normalize::table(normalize),
            tensor: Vec::new(),
        }
    }

    /// DINOv2 (14-pixel patches, ImageNet normalisation) on the CPU with `threads` intra-op threads, as
    /// `cargo xtask setup` exports it to `.cache/models/dinov2_vits14_backbone.onnx`.
    pub fn dinov2(path: &Path, threads: usize) -> Result<Self, ModelError> {
        let model = Model::load(path, threads, &[Provider::Cpu], "", "")?;
        Ok(Self::new(model, 14, Some(Normalize::IMAGENET)))
    }
}

impl TileModel for Vfm {
    fn patch_px(&self) -> usize {
        self.patch
    }

    fn features(&mut self, tile: &Tile) -> Result<(usize, Vec<f32>), FeatureError> {
        let (w, h) = (tile.rgb.width() as usize, tile.rgb.height() as usize);
        let plane = w * h;
        self.tensor.resize(3 * plane, 0.0);
        for (i, p) in tile.rgb.pixels().enumerate() {
            for c in 0..3 {
                self.tensor[c * plane + i] = self.lut[c][usize::from(p.0[c])];
            }
        }
        let (shape, values) = self.model.run(&[1, 3, h, w], &self.tensor)?;
        match shape[..] {
            [1, c, rows, cols] if [rows * self.patch, cols * self.patch] == [h, w] => {
                Ok((c, values))
            }
            _ => Err(FeatureError::Output(format!(
                "model output {shape:?} for a {w}×{h} tile; want [1, C, {}, {}]",
                h / self.patch,
                w / self.patch
            ))),
        }
    }
}
