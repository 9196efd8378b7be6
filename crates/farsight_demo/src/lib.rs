//! Pure cores of the demo talker and listener: what they send and how they judge what they receive.
//! The binaries in `src/bin/` are their ROS shells.

use farsight_msgs::{FeatureMap, std_msgs::msg::Header};
use farsight_node::{Invalid, NodeParams, ensure};
use serde::{Deserialize, Serialize};

/// Parameters of `featuremap_listener`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ListenerParams {
    /// Fault injection for the graph tests: after this many FeatureMaps the listener's core hangs for good
    /// (a stand-in for a deadlock or an endless loop) while its DDS and the rest of the node live on; 0 never.
    pub hang_after: i64,
}

impl NodeParams for ListenerParams {
    fn validate(&self) -> Result<(), Invalid> {
        ensure(self.hang_after >= 0, "hang_after", "0 (never) or a count")
    }
}

/// Parameters of `featuremap_talker`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TalkerParams {
    /// Publish rate [Hz].
    pub rate_hz: f64,
    pub channels: i64,
    pub height: i64,
    pub width: i64,
    /// Send IEEE half values (half the bandwidth).
    pub half: bool,
    pub model_id: String,
}

impl Default for TalkerParams {
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            channels: 384,
            height: 16,
            width: 16,
            half: false,
            model_id: "demo_pattern".into(),
        }
    }
}

impl NodeParams for TalkerParams {
    // The talker reads its parameters again for every message it sends.
    const APPLIED_LIVE: bool = true;

    fn validate(&self) -> Result<(), Invalid> {
        ensure(
            self.rate_hz > 0.0 && self.rate_hz <= 100.0,
            "rate_hz",
            "(0, 100] Hz",
        )?;
        for (key, value) in [
            ("channels", self.channels),
            ("height", self.height),
            ("width", self.width),
        ] {
            ensure((1..=4096).contains(&value), key, "1..=4096")?;
        }
        ensure(
            self.channels * self.height * self.width <= 16 << 20,
            "channels",
            "channels*height*width at most 16 Mi values",
        )
    }
}

/// The `seq`-th FeatureMap: a pattern whose first value is `seq`, so a listener can tell frames apart.
pub fn demo_features(params: &TalkerParams, header: Header, seq: u64) -> FeatureMap {
    let len = (params.channels * params.height * params.width) as usize;
    let mut data: Vec<f32> = (0..len).map(|i| ((i % 251) as f32) / 251.0).collect();
    data[0] = seq as f32;
    let map = FeatureMap {
        header,
        model_id: params.model_id.clone(),
        channels: params.channels as u32,
        height: params.height as u32,
        width: params.width as u32,
        stride: 14,
        data,
        ..Default::default()
    };
    if params.half { map.into_f16() } else { map }
}

/// What the listener makes of one message: a summary line, or why the message is unusable.
pub fn describe(map: &FeatureMap) -> Result<String, String> {
    let values = map.values().map_err(|e| e.to_string())?;
    let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len() as f64;
    Ok(format!(
        "FeatureMap #{} from {}: {}x{}x{} ({}), mean {mean:.4}",
        values[0],
        map.model_id,
        map.channels,
        map.height,
        map.width,
        if map.encoding == FeatureMap::ENCODING_FLOAT16 {
            "float16"
        } else {
            "float32"
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_carry_their_number_in_both_encodings() {
        for half in [false, true] {
            let params = TalkerParams {
                channels: 2,
                height: 3,
                width: 4,
                half,
                ..Default::default()
            };
            let map = demo_features(&params, Header::default(), 7);
            map.validate().unwrap();
            let line = describe(&map).unwrap();
            assert!(
                line.starts_with("FeatureMap #7 from demo_pattern: 2x3x4"),
                "{line}"
            );
        }
    }

    #[test]
    fn malformed_maps_are_described_not_indexed() {
        let mut map = demo_features(&TalkerParams::default(), Header::default(), 1);
        map.width += 1;
        assert!(
            describe(&map)
                .unwrap_err()
                .contains("channels*height*width")
        );
    }

    #[test]
    fn limits() {
        let p = TalkerParams {
            rate_hz: 0.0,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().key, "rate_hz");
    }
}
