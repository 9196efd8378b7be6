//! radio_features' parameters (`params/radio_features.yaml`).

use farsight_node::{Invalid, NodeParams, ensure};
use farsight_vision::{Fit, Normalize, Provider};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RadioParams {
    /// The VFM as ONNX: an f32 image tensor [1, 3, H, W] in, one feature tensor out.
    pub model_path: String,
    /// Written into every FeatureMap so consumers know whose features they read.
    pub model_id: String,
    /// The model's input [px]; both multiples of `patch_size`.
    pub input_width: i64,
    pub input_height: i64,
    pub patch_size: i64,
    /// `crop`: the centred region of the input's aspect fills the input; `pad`: the whole image fits inside.
    pub fit: String,
    /// `(x/255 − mean)/std` per RGB channel; false feeds x/255 in [0, 1] (models that normalise inside).
    pub normalize: bool,
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
    /// Tensor names; empty = the model's first input / output.
    pub input_name: String,
    pub output_name: String,
    /// `bchw` ([1, C, h, w]) or `bnc` (tokens [1, N, C], the first `prefix_tokens` of them dropped: class
    /// and register tokens).
    pub output_layout: String,
    pub prefix_tokens: i64,
    /// ONNX Runtime intra-op threads.
    pub threads: i64,
    /// Tried in order (`cpu`, `cuda`, `tensorrt`); a provider the runtime lacks is skipped with a warning.
    pub execution_providers: Vec<String>,
    /// Publish IEEE half values (half the bytes on the wire, ~3 significant digits).
    pub half: bool,
}

impl Default for RadioParams {
    fn default() -> Self {
        Self {
            model_path: ".cache/models/dinov2_vits14_backbone.onnx".into(),
            model_id: "dinov2_vits14".into(),
            input_width: 448,
            input_height: 252,
            patch_size: 14,
            fit: "crop".into(),
            normalize: true,
            mean: Normalize::IMAGENET.mean.map(f64::from).to_vec(),
            std: Normalize::IMAGENET.std.map(f64::from).to_vec(),
            input_name: String::new(),
            output_name: "features".into(),
            output_layout: "bchw".into(),
            prefix_tokens: 0,
            threads: 2,
            execution_providers: vec!["cpu".into()],
            half: false,
        }
    }
}

/// Where the features are in the model's output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    Bchw,
    Bnc { prefix_tokens: usize },
}

impl RadioParams {
    pub fn input(&self) -> [u32; 2] {
        [self.input_width as u32, self.input_height as u32]
    }

    pub fn fit(&self) -> Fit {
        self.fit.parse().expect("validated")
    }

    pub fn normalization(&self) -> Option<Normalize> {
        let three = |v: &[f64]| std::array::from_fn(|i| v[i] as f32);
        self.normalize.then(|| Normalize {
            mean: three(&self.mean),
            std: three(&self.std),
        })
    }

    pub fn layout(&self) -> Layout {
        match self.output_layout.as_str() {
            "bnc" => Layout::Bnc {
                prefix_tokens: self.prefix_tokens as usize,
            },
            _ => Layout::Bchw,
        }
    }

    pub fn providers(&self) -> Vec<Provider> {
        self.execution_providers
            .iter()
            .map(|p| p.parse().expect("validated"))
            .collect()
    }
}

impl NodeParams for RadioParams {
    fn validate(&self) -> Result<(), Invalid> {
        ensure(
            !self.model_path.is_empty(),
            "model_path",
            "a path to an .onnx file",
        )?;
        ensure(
            (1..=64).contains(&self.patch_size),
            "patch_size",
            "1..=64 px",
        )?;
        for (key, v) in [
            ("input_width", self.input_width),
            ("input_height", self.input_height),
        ] {
            ensure(
                (1..=4096).contains(&v) && v % self.patch_size == 0,
                key,
                format!(
                    "a multiple of patch_size = {} in 1..=4096 px",
                    self.patch_size
                ),
            )?;
        }
        ensure(self.fit.parse::<Fit>().is_ok(), "fit", "crop or pad")?;
        ensure(
            self.mean.len() == 3 && self.mean.iter().all(|m| m.is_finite()),
            "mean",
            "3 finite values (R, G, B)",
        )?;
        ensure(
            self.std.len() == 3 && self.std.iter().all(|s| s.is_finite() && *s > 0.0),
            "std",
            "3 values > 0 (R, G, B)",
        )?;
        ensure(
            ["bchw", "bnc"].contains(&self.output_layout.as_str()),
            "output_layout",
            "bchw or bnc",
        )?;
        ensure(
            (0..=64).contains(&self.prefix_tokens),
            "prefix_tokens",
            "0..=64 tokens",
        )?;
        ensure((1..=64).contains(&self.threads), "threads", "1..=64")?;
        ensure(
            !self.execution_providers.is_empty()
                && self
                    .execution_providers
                    .iter()
                    .all(|p| p.parse::<Provider>().is_ok()),
            "execution_providers",
            "a list of cpu, cuda, tensorrt",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_sizes_must_be_patch_multiples() {
        RadioParams::default().validate().unwrap();
        let bad = RadioParams {
            input_width: 450,
            ..Default::default()
        };
        let e = bad.validate().unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.allowed.as_str()),
            (
                "input_width",
                "a multiple of patch_size = 14 in 1..=4096 px"
            )
        );
        let bad = RadioParams {
            execution_providers: vec!["cuda".into(), "rocm".into()],
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "execution_providers");
        let bad = RadioParams {
            std: vec![0.2, 0.0, 0.2],
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "std");
    }
}
