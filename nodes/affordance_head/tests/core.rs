//! The core with a stand-in decoder (constant logits, so every number is closed-form): outputs, stamps,
//! frames and sizes, the once-per-camera table, and errors that name what is wrong.

use affordance_head::{AffordanceHead, Decoder, FrameError, HeadParams, Logits};
use farsight_msgs::{FeatureMap, builtin_interfaces::msg::Time, sensor_msgs::msg::CameraInfo};

/// Logits `value` at 4× the feature grid, as the shipped decoder's shape.
struct Constant {
    channels: usize,
    value: f32,
}

impl Decoder for Constant {
    fn channels(&self) -> usize {
        self.channels
    }

    fn logits(&mut self, features: &[f32], height: usize, width: usize) -> Result<Logits, String> {
        assert_eq!(features.len(), self.channels * height * width);
        Ok(Logits {
            height: 4 * height,
            width: 4 * width,
            values: vec![self.value; 16 * height * width],
        })
    }
}

/// A 16×16 FeatureMap of a 224×224 model input with a 90° horizontal field of view.
fn features(channels: u32, fx: f64) -> FeatureMap {
    let mut info = CameraInfo {
        width: 224,
        height: 224,
        ..Default::default()
    };
    info.k = [fx, 0.0, 111.5, 0.0, fx, 111.5, 0.0, 0.0, 1.0];
    FeatureMap {
        header: farsight_msgs::std_msgs::msg::Header {
            stamp: Time {
                sec: 42,
                nanosec: 7,
            },
            frame_id: "camera_optical".into(),
        },
        channels,
        height: 16,
        width: 16,
        stride: 14,
        camera_info: info,
        data: vec![0.1; channels as usize * 256],
        ..Default::default()
    }
}

fn head(value: f32) -> AffordanceHead<Constant> {
    AffordanceHead::new(&HeadParams::default(), Constant { channels: 8, value })
}

#[test]
fn a_feature_map_gives_scores_and_a_heatmap_with_the_image_stamp() {
    let mut head = head(0.0);
    let out = head.on_features(&features(8, 112.0)).unwrap();
    let s = &out.scores;
    assert_eq!(
        (
            s.header.stamp.sec,
            s.header.stamp.nanosec,
            s.header.frame_id.as_str()
        ),
        (42, 7, "base_link")
    );
    assert_eq!(s.scores.len(), 128);
    let inc = std::f32::consts::PI / 128.0;
    assert!(
        (s.angle_increment - inc).abs() < 1e-7
            && (s.angle_min - (-std::f32::consts::FRAC_PI_2 + inc / 2.0)).abs() < 1e-6
    );
    // sigmoid(0) = 0.5 everywhere, so every bin holding pixels is 0.5. The view spans 90° of the 180° range;
    // near the image centre a 64-px heatmap pixel (1.8°) is wider than a bin (1.4°), so some inner bins are empty.
    let valid: Vec<usize> = (0..128).filter(|&k| !s.scores[k].is_nan()).collect();
    assert!(valid.iter().all(|&k| s.scores[k] == 0.5), "{:?}", s.scores);
    let span = valid.last().unwrap() - valid[0] + 1;
    assert!((62..=66).contains(&span), "bins {valid:?} in view");
    assert!(s.scores[0].is_nan() && s.scores[127].is_nan());
    s.validate().unwrap();

    let h = &out.heatmap;
    assert_eq!(
        h.header,
        features(8, 112.0).header,
        "the heatmap keeps the image's stamp and camera frame"
    );
    assert_eq!(
        (
            h.width,
            h.height,
            h.encoding.as_str(),
            h.step,
            h.is_bigendian
        ),
        (64, 64, "32FC1", 256, 0)
    );
    assert_eq!(h.data.len(), 64 * 64 * 4);
    assert_eq!(f32::from_le_bytes(h.data[..4].try_into().unwrap()), 0.5);
}

#[test]
fn the_pixel_table_is_built_once_per_camera() {
    let mut head = head(1.5);
    for _ in 0..3 {
        head.on_features(&features(8, 112.0)).unwrap();
    }
    assert_eq!(head.table_builds(), 1);
    head.on_features(&features(8, 80.0)).unwrap();
    head.on_features(&features(8, 80.0)).unwrap();
    assert_eq!(head.table_builds(), 2, "a new CameraInfo, one new table");
    let p = 1.0 / (1.0 + (-1.5f32).exp());
    let out = head.on_features(&features(8, 80.0)).unwrap();
    assert!(
        out.scores
            .scores
            .iter()
            .filter(|v| !v.is_nan())
            .all(|&v| (v - p).abs() < 1e-6)
    );
}

#[test]
fn malformed_inputs_are_errors_that_name_the_problem() {
    let mut head = head(0.0);
    let mut short = features(8, 112.0);
    short.data.pop();
    let err = head.on_features(&short).unwrap_err();
    assert_eq!(
        err.to_string(),
        "FeatureMap: data is 2047 values long, expected channels*height*width = 8*16*16 = 2048"
    );

    let err = head.on_features(&features(5, 112.0)).unwrap_err();
    assert_eq!(
        err,
        FrameError::Channels {
            got: 5,
            expected: 8
        }
    );
    assert_eq!(
        err.to_string(),
        "FeatureMap has 5 channels, the decoder takes 8"
    );

    let err = head.on_features(&features(8, 0.0)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "FeatureMap camera_info: focal length fx = 0, fy = 0: both must be finite and > 0 pixels"
    );
    let mut sizeless = features(8, 112.0);
    sizeless.camera_info.width = 0;
    assert!(
        head.on_features(&sizeless)
            .unwrap_err()
            .to_string()
            .contains("image size 0x224")
    );
    assert_eq!(head.table_builds(), 0, "no table for a bad camera");
}
