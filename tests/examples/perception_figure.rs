//! The README's perception picture: an ORFD frame through radio_features' and affordance_head's cores (no
//! DDS), drawn with its heatmap overlay and its heading scores as bars.
//! `cargo run --release -p farsight_graph_tests --example perception_figure -- docs/img/perception_orfd.png`
//! (after `cargo xtask setup`; the decoder is the untrained placeholder until training lands).

use affordance_head::{AffordanceHead, HeadParams, OrtDecoder};
use farsight_graph_tests::orfd_frame;
use farsight_testkit::{onnxruntime_library, repo_root, shared_data};
use image::{Rgb, RgbImage, imageops};
use radio_features::{Input, RadioFeatures, RadioParams};

const WIDTH: u32 = 640;
const PLOT: u32 = 180;

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "docs/img/perception_orfd.png".into());
    let png = shared_data("camera/orfd_offroad/y0613_1242/image_data/1623721491895.png")
        .expect("ORFD frames");
    let (image, info) = orfd_frame(&png);
    // SAFETY of paths: everything relative to the repository, whatever the working directory.
    unsafe { std::env::set_var("ORT_DYLIB_PATH", onnxruntime_library()) };
    let root = repo_root();
    let mut radio = RadioFeatures::new(RadioParams {
        model_path: root
            .join(".cache/models/dinov2_vits14_backbone.onnx")
            .display()
            .to_string(),
        ..Default::default()
    })
    .expect("the VFM loads (run `cargo xtask setup`)");
    radio.on_camera_info(info);
    let map = radio
        .process(&Input::Raw(image.clone()))
        .expect("features")
        .map;
    let params = HeadParams::default();
    let decoder_path = root.join(&params.decoder_path);
    let decoder = OrtDecoder::load(
        &decoder_path,
        1,
        &onnxruntime_library().display().to_string(),
    )
    .expect("decoder");
    let outputs = AffordanceHead::new(&params, decoder)
        .on_features(&map)
        .expect("heading scores");

    // The frame, scaled to WIDTH, tinted red by the heatmap stretched to its own range (an untrained decoder's
    // probabilities sit in a narrow band; the bars below show them as they are).
    let frame = RgbImage::from_raw(image.width, image.height, image.data).unwrap();
    let height = WIDTH * image.height / image.width;
    let mut canvas = RgbImage::from_pixel(WIDTH, height + PLOT, Rgb([255, 255, 255]));
    imageops::replace(
        &mut canvas,
        &imageops::resize(&frame, WIDTH, height, imageops::FilterType::Triangle),
        0,
        0,
    );
    let hm = &outputs.heatmap;
    let probs: Vec<f32> = hm
        .data
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    let (lo, hi) = probs
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    for y in 0..height {
        for x in 0..WIDTH {
            let raw = probs[(y * hm.height / height * hm.width + x * hm.width / WIDTH) as usize];
            let p = (raw - lo) / (hi - lo).max(1e-6);
            let px = canvas.get_pixel_mut(x, y);
            let a = 0.65 * p;
            px.0 = [
                (px.0[0] as f32 * (1.0 - a) + 255.0 * a) as u8,
                (px.0[1] as f32 * (1.0 - a)) as u8,
                (px.0[2] as f32 * (1.0 - a)) as u8,
            ];
        }
    }
    // Heading scores: +90° (left) to −90° (right), as the image reads; grey where no pixel looks (NaN).
    let s = &outputs.scores;
    let k = s.scores.len() as u32;
    for (i, score) in s.scores.iter().enumerate() {
        // Bin i's heading is angle_min + i·inc, increasing to the left: draw the last bin leftmost.
        let x0 = (k - 1 - i as u32) * WIDTH / k;
        let x1 = (k - i as u32) * WIDTH / k;
        let (bar, colour) = if score.is_nan() {
            (PLOT - 20, Rgb([225, 225, 225]))
        } else {
            (((PLOT - 20) as f32 * score) as u32, Rgb([200, 40, 40]))
        };
        for x in x0..x1.saturating_sub(1).max(x0 + 1) {
            for y in 0..bar {
                canvas.put_pixel(x, height + PLOT - 10 - y, colour);
            }
        }
    }
    for x in 0..WIDTH {
        canvas.put_pixel(x, height + PLOT - 10, Rgb([0, 0, 0]));
    }
    canvas.put_pixel(WIDTH / 2, height + PLOT - 9, Rgb([0, 0, 0]));
    canvas.save(&out).unwrap();
    let valid = s.scores.iter().filter(|v| !v.is_nan()).count();
    println!("wrote {out}: {valid} of {k} bins in view, heatmap p in [{lo:.3}, {hi:.3}]");
}
