//! affordance_head's parameters (`params/affordance_head.yaml`).

use farsight_heading::{HeadingBins, Mount};
use farsight_node::{Invalid, NodeParams, ensure};
use serde::{Deserialize, Serialize};

/// Orientation of camera_link (x forward, y left, z up) in base_link [rad], as a static transform's rpy.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraMount {
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

impl CameraMount {
    pub fn mount(&self) -> Mount {
        Mount::from_rpy(self.roll, self.pitch, self.yaw)
    }
}

/// K heading bins over [min, max) in base_link and the camera mount, checked as affordance_head checks its
/// own; oracle_frontiers, which stands in for it, publishes on the same bins.
pub fn validate_heading_bins(
    count: i64,
    min: f64,
    max: f64,
    mount: &CameraMount,
) -> Result<HeadingBins, Invalid> {
    ensure((1..=4096).contains(&count), "heading_bins", "1..=4096")?;
    ensure(
        min.is_finite() && min >= -std::f64::consts::PI,
        "heading_min",
        "a finite angle >= -π rad",
    )?;
    ensure(
        max > min && max - min <= std::f64::consts::TAU,
        "heading_max",
        "an angle above heading_min, at most 2π rad beyond it",
    )?;
    for (key, angle) in [
        ("camera_mount.roll", mount.roll),
        ("camera_mount.pitch", mount.pitch),
        ("camera_mount.yaw", mount.yaw),
    ] {
        ensure(angle.is_finite(), key, "a finite angle in rad")?;
    }
    Ok(HeadingBins {
        count: count as usize,
        min,
        max,
    })
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeadParams {
    /// The decoder ONNX file (`features` [1,C,h,w] → `logits` [1,1,H',W']).
    pub decoder_path: String,
    /// libonnxruntime to load; empty = `$ORT_DYLIB_PATH`.
    pub onnxruntime_library: String,
    /// Intra-op threads of the decoder.
    pub threads: i64,
    /// K heading bins of equal width over [heading_min, heading_max) in base_link [rad].
    pub heading_bins: i64,
    pub heading_min: f64,
    pub heading_max: f64,
    pub camera_mount: CameraMount,
    /// Frame of the heading scores.
    pub base_frame: String,
}

impl Default for HeadParams {
    fn default() -> Self {
        Self {
            decoder_path: "crates/farsight_decoder/trained/affordance_decoder_dinov2_vits14.onnx"
                .into(),
            onnxruntime_library: String::new(),
            threads: 1,
            heading_bins: 128,
            heading_min: -std::f64::consts::FRAC_PI_2,
            heading_max: std::f64::consts::FRAC_PI_2,
            camera_mount: CameraMount::default(),
            base_frame: "base_link".into(),
        }
    }
}

impl HeadParams {
    /// The heading bins, or what is wrong with them or the mount.
    pub fn bins(&self) -> Result<HeadingBins, Invalid> {
        validate_heading_bins(
            self.heading_bins,
            self.heading_min,
            self.heading_max,
            &self.camera_mount,
        )
    }
}

impl NodeParams for HeadParams {
    fn validate(&self) -> Result<(), Invalid> {
        ensure(
            !self.decoder_path.is_empty(),
            "decoder_path",
            "a path to an ONNX file",
        )?;
        ensure((1..=64).contains(&self.threads), "threads", "1..=64")?;
        self.bins()?;
        ensure(!self.base_frame.is_empty(), "base_frame", "a frame id")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_node::params::{ParamTable, Source, read_param_file};

    #[test]
    fn defaults_are_valid_and_an_empty_range_is_refused() {
        HeadParams::default().validate().unwrap();
        let bad = HeadParams {
            heading_max: -2.0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "heading_max");
    }

    #[test]
    fn the_shipped_parameter_file_holds_the_defaults() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../params/affordance_head.yaml");
        let mut table = ParamTable::defaults::<HeadParams>();
        for (key, value) in read_param_file(&file, "/affordance_head").unwrap() {
            table
                .set("/affordance_head", &key, value, Source::File(file.clone()))
                .unwrap();
        }
        assert_eq!(table.build::<HeadParams>().unwrap(), HeadParams::default());
    }
}
