//! The farsight message types. Field order and types follow `msg/*.msg` exactly (checked by
//! `tests/msg_layout.rs`); every type can check itself, so a node rejects a malformed message with one error
//! that names what is wrong instead of indexing out of bounds.

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

use crate::{nav_msgs::msg::MapMetaData, sensor_msgs::msg::CameraInfo, std_msgs::msg::Header};

/// Why a farsight message cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeatureMapError {
    #[error("{msg}: {field} is {value}, expected {expected}")]
    Field {
        msg: &'static str,
        field: &'static str,
        value: String,
        expected: String,
    },
}

fn invalid(
    msg: &'static str,
    field: &'static str,
    value: impl ToString,
    expected: impl ToString,
) -> FeatureMapError {
    FeatureMapError::Field {
        msg,
        field,
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

/// Dense VFM features of one image (`farsight_msgs/msg/FeatureMap`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FeatureMap {
    pub header: Header,
    pub model_id: String,
    pub channels: u32,
    pub height: u32,
    pub width: u32,
    pub stride: u32,
    pub camera_info: CameraInfo,
    pub encoding: u8,
    pub data: Vec<f32>,
    pub data_f16: Vec<u16>,
}

impl FeatureMap {
    pub const ENCODING_FLOAT32: u8 = 0;
    pub const ENCODING_FLOAT16: u8 = 1;

    /// Number of values C·h·w that the dimensions promise; `usize::MAX` where that overflows (no payload is
    /// that long, so such a map never validates — a wrapped product could have matched an empty one).
    pub fn len(&self) -> usize {
        (self.channels as usize)
            .checked_mul(self.height as usize)
            .and_then(|n| n.checked_mul(self.width as usize))
            .unwrap_or(usize::MAX)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Re-encodes the values as IEEE half (halves the bytes on the wire; ~3 significant digits).
    pub fn into_f16(mut self) -> Self {
        if self.encoding == Self::ENCODING_FLOAT32 {
            self.data_f16 = self
                .data
                .iter()
                .map(|&v| half::f16::from_f32(v).to_bits())
                .collect();
            self.data = Vec::new();
            self.encoding = Self::ENCODING_FLOAT16;
        }
        self
    }

    /// Checks dimensions, encoding and payload length.
    pub fn validate(&self) -> Result<(), FeatureMapError> {
        const MSG: &str = "FeatureMap";
        for (field, value) in [
            ("channels", self.channels),
            ("height", self.height),
            ("width", self.width),
        ] {
            if value == 0 {
                return Err(invalid(MSG, field, 0, "at least 1"));
            }
        }
        if self.stride == 0 {
            return Err(invalid(
                MSG,
                "stride",
                0,
                "input pixels per cell, at least 1",
            ));
        }
        let (used, unused, used_name, unused_name) = match self.encoding {
            Self::ENCODING_FLOAT32 => (self.data.len(), self.data_f16.len(), "data", "data_f16"),
            Self::ENCODING_FLOAT16 => (self.data_f16.len(), self.data.len(), "data_f16", "data"),
            other => {
                return Err(invalid(
                    MSG,
                    "encoding",
                    other,
                    "0 (ENCODING_FLOAT32) or 1 (ENCODING_FLOAT16)",
                ));
            }
        };
        if used != self.len() {
            let dims = format!(
                "channels*height*width = {}*{}*{} = {}",
                self.channels,
                self.height,
                self.width,
                self.len()
            );
            return Err(invalid(MSG, used_name, format!("{used} values long"), dims));
        }
        if unused != 0 {
            return Err(invalid(
                MSG,
                unused_name,
                format!("{unused} values long"),
                "empty for this encoding",
            ));
        }
        Ok(())
    }

    /// The values as f32, CHW row-major, after [`validate`](Self::validate).
    pub fn values(&self) -> Result<Cow<'_, [f32]>, FeatureMapError> {
        self.validate()?;
        Ok(match self.encoding {
            Self::ENCODING_FLOAT16 => Cow::Owned(
                self.data_f16
                    .iter()
                    .map(|&b| half::f16::from_bits(b).to_f32())
                    .collect(),
            ),
            _ => Cow::Borrowed(&self.data),
        })
    }
}

/// One score per heading bin (`farsight_msgs/msg/HeadingScores`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct HeadingScores {
    pub header: Header,
    pub angle_min: f32,
    pub angle_increment: f32,
    pub scores: Vec<f32>,
}

impl HeadingScores {
    /// Heading of the centre of bin `k` in base_link [rad].
    pub fn bin_heading(&self, k: usize) -> f32 {
        self.angle_min + self.angle_increment * k as f32
    }

    /// Checks that the bins describe headings; NaN scores are allowed (bins outside the field of view).
    pub fn validate(&self) -> Result<(), FeatureMapError> {
        const MSG: &str = "HeadingScores";
        if !self.angle_min.is_finite() {
            return Err(invalid(
                MSG,
                "angle_min",
                self.angle_min,
                "a finite angle in rad",
            ));
        }
        if !(self.angle_increment.is_finite() && self.angle_increment > 0.0) {
            return Err(invalid(
                MSG,
                "angle_increment",
                self.angle_increment,
                "a finite angle > 0 rad",
            ));
        }
        if self.scores.is_empty() {
            return Err(invalid(MSG, "scores", "empty", "one score per bin"));
        }
        if let Some(bad) = self.scores.iter().find(|s| s.is_infinite()) {
            return Err(invalid(
                MSG,
                "scores",
                format!("holding {bad}"),
                "finite scores, or NaN outside the field of view",
            ));
        }
        Ok(())
    }
}

/// Local traversability cost grid (`farsight_msgs/msg/CostMap`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CostMap {
    pub header: Header,
    pub info: MapMetaData,
    pub cost: Vec<f32>,
}

impl CostMap {
    /// Checks the grid size and that every cost is in [0,1] or NaN (unknown).
    pub fn validate(&self) -> Result<(), FeatureMapError> {
        const MSG: &str = "CostMap";
        let resolution = self.info.resolution;
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(invalid(
                MSG,
                "info.resolution",
                resolution,
                "a cell size > 0 m",
            ));
        }
        let cells = self.info.width as usize * self.info.height as usize;
        if cells == 0 || self.cost.len() != cells {
            let expected = format!(
                "info.width*info.height = {}*{} = {cells} (> 0)",
                self.info.width, self.info.height
            );
            return Err(invalid(
                MSG,
                "cost",
                format!("{} values long", self.cost.len()),
                expected,
            ));
        }
        if let Some(bad) = self
            .cost
            .iter()
            .find(|c| !c.is_nan() && !(0.0..=1.0).contains(*c))
        {
            return Err(invalid(
                MSG,
                "cost",
                format!("holding {bad}"),
                "costs in [0,1], NaN for unknown",
            ));
        }
        Ok(())
    }
}

impl ros2_client::Message for FeatureMap {}
impl ros2_client::Message for HeadingScores {}
impl ros2_client::Message for CostMap {}

#[cfg(test)]
mod tests {
    use super::*;

    fn feature_map() -> FeatureMap {
        FeatureMap {
            model_id: "test".into(),
            channels: 2,
            height: 3,
            width: 4,
            stride: 14,
            data: (0..24).map(|i| i as f32 * 0.25 - 3.0).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn half_encoding_round_trips_exactly_representable_values() {
        let full = feature_map();
        let half = full.clone().into_f16();
        assert_eq!(half.encoding, FeatureMap::ENCODING_FLOAT16);
        assert!(half.data.is_empty());
        assert_eq!(half.values().unwrap(), full.values().unwrap());
        // 1.0 in binary16 is 0x3C00 (IEEE 754), independent of the half crate.
        let one = FeatureMap {
            data: vec![1.0; 24],
            ..feature_map()
        }
        .into_f16();
        assert_eq!(one.data_f16[0], 0x3C00);
    }

    #[test]
    fn wrong_length_names_field_and_dimensions() {
        let mut map = feature_map();
        map.data.pop();
        let err = map.validate().unwrap_err().to_string();
        assert_eq!(
            err,
            "FeatureMap: data is 23 values long, expected channels*height*width = 2*3*4 = 24"
        );
    }

    #[test]
    fn dimensions_whose_product_overflows_are_rejected() {
        // 2^22 · 2^21 · 2^21 = 2^64: wrapped, it is 0 and an empty payload matched it.
        let map = FeatureMap {
            channels: 1 << 22,
            height: 1 << 21,
            width: 1 << 21,
            data: Vec::new(),
            ..feature_map()
        };
        let err = map.validate().unwrap_err().to_string();
        assert!(err.contains("data is 0 values long"), "{err}");
    }

    #[test]
    fn unknown_encoding_and_stray_payload_are_rejected() {
        let map = FeatureMap {
            encoding: 7,
            ..feature_map()
        };
        assert!(
            map.validate()
                .unwrap_err()
                .to_string()
                .contains("encoding is 7")
        );
        let map = FeatureMap {
            data_f16: vec![0; 3],
            ..feature_map()
        };
        assert!(
            map.validate()
                .unwrap_err()
                .to_string()
                .contains("data_f16 is 3 values long")
        );
    }

    #[test]
    fn costmap_range_and_size() {
        let mut map = CostMap {
            cost: vec![0.0, 0.5, 1.0, f32::NAN],
            ..Default::default()
        };
        map.info.width = 2;
        map.info.height = 2;
        map.info.resolution = 0.5;
        map.validate().unwrap();
        map.cost[1] = 1.5;
        assert!(
            map.validate()
                .unwrap_err()
                .to_string()
                .contains("holding 1.5")
        );
        map.cost.pop();
        assert!(
            map.validate()
                .unwrap_err()
                .to_string()
                .contains("cost is 3 values long")
        );
    }

    #[test]
    fn heading_scores_bins() {
        let scores = HeadingScores {
            angle_min: -1.0,
            angle_increment: 0.5,
            scores: vec![f32::NAN, 0.2, 0.3],
            ..Default::default()
        };
        scores.validate().unwrap();
        assert_eq!(scores.bin_heading(2), 0.0);
        let bad = HeadingScores {
            angle_increment: 0.0,
            ..scores
        };
        assert!(bad.validate().is_err());
    }
}
