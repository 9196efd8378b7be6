//! One training step (forward, eq. 8 + eq. 9, backward, AdamW) of the shipped decoder at DINOv2-S/14's size:
//! batch 8, C = 384 at 9×16 (a 224×126 input) → a 36×64 heatmap, K = 128 bins, on 1 and 2 threads.
//! `cargo bench -p farsight_train`.

use std::time::Instant;

use farsight_heading::{HeadingBins, HeadingTable, Intrinsics, Mount};
use farsight_train::{Method, Progress, Samples, TrainParams, train};
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

const BATCH: usize = 8;
const WARMUP: usize = 3;
const STEPS: usize = 25;
const K: usize = 128;

fn main() {
    // A 46° horizontal field of view (ORFD's camera) at the heatmap's 64×36.
    let camera = Intrinsics {
        fx: 75.4,
        fy: 75.4,
        cx: 31.5,
        cy: 17.5,
        width: 64,
        height: 36,
    };
    let bins = HeadingBins {
        count: K,
        min: -std::f64::consts::FRAC_PI_2,
        max: std::f64::consts::FRAC_PI_2,
    };
    let table = HeadingTable::new(camera, &Mount::from_rpy(0.0, 0.1, 0.0), bins).unwrap();
    let covered = table.covered_bins();
    let n = BATCH * (WARMUP + STEPS);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut samples = Samples {
        features: (0..n * 384 * 9 * 16)
            .map(|_| rng.random::<f32>() - 0.5)
            .collect(),
        n,
        channels: 384,
        height: 9,
        width: 16,
        ..Default::default()
    };
    for _ in 0..n {
        let a: Vec<f32> = covered
            .iter()
            .map(|&c| if c { rng.random() } else { f32::NAN })
            .collect();
        samples.heading_labels.extend(a.iter().chain(&a).chain(&a));
    }
    println!("one training step, batch {BATCH}, C = 384 at 9x16 -> 36x64, K = {K} (ours, eq. 9):");
    for threads in [1, 2] {
        let params = TrainParams {
            epochs: 1,
            batch_size: BATCH,
            validation_fraction: 0.0,
            threads: Some(threads),
            ..Default::default()
        };
        let mut steps = Vec::new();
        let mut last = Instant::now();
        train(&samples, &table, &Method::OURS, &params, None, &mut |p| {
            if let Progress::Batch { batch, .. } = p {
                if batch > WARMUP {
                    steps.push(last.elapsed().as_secs_f64() * 1e3);
                }
                last = Instant::now();
            }
        })
        .unwrap();
        steps.sort_by(f64::total_cmp);
        let mean = steps.iter().sum::<f64>() / steps.len() as f64;
        println!(
            "  {threads} thread(s): median {:.1} ms, mean {mean:.1} ms, min {:.1} ms per step; {:.1} s per epoch per 1000 samples",
            steps[steps.len() / 2],
            steps[0],
            mean * 1000.0 / BATCH as f64 / 1e3,
        );
    }
}
