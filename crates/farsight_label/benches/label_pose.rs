//! One label sample as the issue sizes it: R = 300 m at 1 m cells (a 603×603 crop), 64 goals, one core.
//! `cargo bench -p farsight_label`.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
use std::time::Instant;

use farsight_heading::HeadingBins;
use farsight_label::frontier::FrontierRule;
use farsight_label::sample::{LabelParams, PriorView, label_pose};

fn main() {
    // A 1100×1100 prior at 0.6 m: smooth traversability in [0.1, 1], lethal blobs (lakes) here and there.
    let (w, pixel_m) = (1100usize, 0.6);
    let traversability: Vec<f32> = (0..w * w)
        .map(|i| {
            let (x, y) = ((i % w) as f64 * pixel_m, (i / w) as f64 * pixel_m);
            let t = 0.55 + 0.45 * (x / 37.0).sin() * (y / 53.0).cos();
            let lake = ((x / 90.0).sin() * (y / 70.0).sin()) > 0.93;
            if lake { 0.0 } else { t.max(0.1) as f32 }
        })
        .collect();
    let prior = PriorView {
        width: w,
        height: w,
        pixel_m,
        traversability: &traversability,
    };
    let bins = HeadingBins {
        count: 128,
        min: -FRAC_PI_2,
        max: FRAC_PI_2,
    };
    let params = LabelParams {
        radius_m: 300.0,
        cell_m: 1.0,
        goals: 64,
        rule: FrontierRule {
            visible_bins: (0..128).map(|k| bins.centre(k).abs() < FRAC_PI_4).collect(),
            bins,
            min_distance_m: 2.0,
        },
    };
    let samples = 10;
    let mut frontiers = 0;
    let start = Instant::now();
    for i in 0..samples {
        let centre = [540.0 + 3.0 * i as f64, 560.0];
        let labels = label_pose(&prior, centre, 0.3 * i as f64, &[], &params).unwrap();
        frontiers += labels.labels.frontiers.len();
    }
    let ms = start.elapsed().as_secs_f64() * 1e3 / samples as f64;
    println!(
        "label_pose: R = 300 m at 1 m, 64 goals: {ms:.1} ms per sample (one thread), {:.1} frontiers per sample",
        frontiers as f64 / samples as f64
    );
}
