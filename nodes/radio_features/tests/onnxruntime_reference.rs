//! Our features against onnxruntime-Python (tests/peers/vfm_infer.py) on the same model and the same input
//! tensor (a real ORFD frame, preprocessed by us): max |diff| ≤ 1e-4. Also what the FeatureMap says about
//! itself: stamp, shape, stride, CameraInfo; and the same frame as bgr8, as a PNG CompressedImage and in
//! float16 gives the same features.

use farsight_msgs::{
    FeatureMap,
    sensor_msgs::msg::{CompressedImage, Image},
    std_msgs::msg::Header,
};
use farsight_testkit::{peer, repo_root, run_ok, shared_data};
use radio_features::{Input, RadioFeatures, RadioParams};

fn model() -> String {
    let path = repo_root().join(RadioParams::default().model_path);
    assert!(
        path.exists(),
        "{} is missing: `cargo xtask setup` makes it",
        path.display()
    );
    path.display().to_string()
}

fn write_f32(path: &std::path::Path, values: &[f32]) {
    std::fs::write(
        path,
        values
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
    .unwrap();
}

#[test]
fn features_equal_onnxruntime_python_on_an_orfd_frame() {
    let Some(png) = shared_data("camera/orfd_offroad/y0613_1242/image_data/1623721491895.png")
    else {
        return;
    };
    let rgb = image::open(&png).unwrap().into_rgb8();
    let (width, height) = rgb.dimensions();
    let header = Header {
        stamp: farsight_msgs::builtin_interfaces::msg::Time {
            sec: 1623721491,
            nanosec: 895_000_000,
        },
        frame_id: "camera_optical".into(),
    };
    let bgr: Vec<u8> = rgb.pixels().flat_map(|p| [p[2], p[1], p[0]]).collect();
    let raw = |encoding: &str, data: Vec<u8>| {
        Input::Raw(Image {
            header: header.clone(),
            width,
            height,
            encoding: encoding.into(),
            step: width * 3,
            data,
            ..Default::default()
        })
    };
    let input = raw("rgb8", rgb.as_raw().clone());
    let params = RadioParams {
        model_path: model(),
        ..Default::default()
    };
    let threads = params.threads.to_string();
    let mut core = RadioFeatures::new(params).unwrap();
    let tensor = core.preprocess(&input).unwrap().0.to_vec();
    let done = core.process(&input).unwrap();
    let map: FeatureMap = done.map;
    map.validate().unwrap();
    assert_eq!(map.header, header);
    assert_eq!(
        (map.channels, map.height, map.width, map.stride),
        (384, 18, 32, 14)
    );
    assert_eq!(map.model_id, "dinov2_vits14");
    assert_eq!(
        done.uncalibrated.as_deref(),
        Some("no CameraInfo received yet")
    );
    assert_eq!((map.camera_info.width, map.camera_info.height), (448, 252));

    let tmp = tempfile::tempdir().unwrap();
    let (x, y) = (tmp.path().join("x.f32"), tmp.path().join("y.f32"));
    write_f32(&x, &tensor);
    let out = run_ok(
        peer("vfm_infer.py")
            .arg(model())
            .arg(&x)
            .args(["1", "3", "252", "448", &threads])
            .arg(&y),
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["shape"], serde_json::json!([1, 384, 18, 32]));
    let reference: Vec<f32> = std::fs::read(&y)
        .unwrap()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(reference.len(), map.data.len());
    let worst = map
        .data
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    let scale = reference.iter().map(|v| v.abs()).fold(0.0f32, f32::max);
    eprintln!("max |ours − onnxruntime-Python| = {worst:.2e} (values up to {scale:.1})");
    assert!(worst <= 1e-4, "max |diff| = {worst}");

    // The same pixels as bgr8 and as a PNG CompressedImage: the same input tensor, so the same features.
    assert_eq!(core.preprocess(&raw("bgr8", bgr)).unwrap().0, &tensor[..]);
    let compressed = Input::Compressed(CompressedImage {
        header: header.clone(),
        format: "png".into(),
        data: std::fs::read(&png).unwrap(),
    });
    assert_eq!(core.process(&compressed).unwrap().map.data, map.data);

    // float16: half the bytes, within half's precision (11 significant bits).
    let mut half = RadioFeatures::new(RadioParams {
        model_path: model(),
        half: true,
        ..Default::default()
    })
    .unwrap();
    let f16 = half.process(&input).unwrap().map;
    assert_eq!(
        (f16.encoding, f16.data.len()),
        (FeatureMap::ENCODING_FLOAT16, 0)
    );
    for (h, f) in f16.values().unwrap().iter().zip(&map.data) {
        assert!((h - f).abs() <= f.abs() / 1024.0 + 1e-4, "{h} vs {f}");
    }
}
