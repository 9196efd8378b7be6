//! Per-frame cost of the node's core with the shipped (untrained) 384-channel decoder on one thread: DINOv2-S/14
//! grids of 16×16 (224² input) and 32×32 (448²), i.e. 64×64 and 128×128 heatmaps. `cargo bench -p
//! affordance_head` (needs `ORT_DYLIB_PATH` or `cargo xtask setup`'s library).

use std::time::Instant;

use affordance_head::{AffordanceHead, HeadParams, OrtDecoder};
use farsight_msgs::FeatureMap;

fn main() {
    let library = farsight_testkit::onnxruntime_library()
        .display()
        .to_string();
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("decoder.onnx");
    std::fs::write(
        &model,
        farsight_decoder::Decoder::untrained(384, 0).to_onnx(),
    )
    .unwrap();
    let decoder = OrtDecoder::load(&model, 1, &library).unwrap();
    let mut head = AffordanceHead::new(&HeadParams::default(), decoder);
    for cells in [16u32, 32] {
        let side = f64::from(cells * 14);
        let mut map = FeatureMap {
            channels: 384,
            height: cells,
            width: cells,
            stride: 14,
            ..Default::default()
        };
        map.camera_info.width = cells * 14;
        map.camera_info.height = cells * 14;
        map.camera_info.k = [
            side / 2.0,
            0.0,
            side / 2.0 - 0.5,
            0.0,
            side / 2.0,
            side / 2.0 - 0.5,
            0.0,
            0.0,
            1.0,
        ];
        map.data = (0..384 * cells * cells)
            .map(|i| (i % 89) as f32 / 89.0 - 0.5)
            .collect();
        head.on_features(&map).unwrap();
        let frames = 20;
        let start = Instant::now();
        for _ in 0..frames {
            std::hint::black_box(head.on_features(&map).unwrap());
        }
        let ms = start.elapsed().as_secs_f64() * 1e3 / f64::from(frames);
        println!(
            "{cells}x{cells}x384 features -> {0}x{0} heatmap -> 128 bins: {ms:>7.2} ms per frame",
            4 * cells
        );
    }
}
