//! Eq. 8 on a 128×128 heatmap (the issue asks for ≤ 1 ms on one core), and the once-per-camera table build.
//! `cargo bench -p farsight_heading`.

use std::hint::black_box;
use std::time::Instant;

use farsight_heading::{HeadingBins, HeadingTable, Intrinsics, Mount};

fn main() {
    // 90° horizontal field of view, 128 bins over [-π/2, π/2).
    let camera = Intrinsics {
        fx: 64.0,
        fy: 64.0,
        cx: 63.5,
        cy: 63.5,
        width: 128,
        height: 128,
    };
    let bins = HeadingBins {
        count: 128,
        min: -std::f64::consts::FRAC_PI_2,
        max: std::f64::consts::FRAC_PI_2,
    };
    let mount = Mount::from_rpy(0.0, 0.1, 0.0);
    let heatmap: Vec<f32> = (0..128 * 128).map(|i| (i % 97) as f32 / 97.0).collect();

    let builds = 200;
    let start = Instant::now();
    for _ in 0..builds {
        black_box(HeadingTable::new(black_box(camera), &mount, bins).unwrap());
    }
    let build_us = start.elapsed().as_secs_f64() * 1e6 / f64::from(builds);

    let table = HeadingTable::new(camera, &mount, bins).unwrap();
    let frames = 5000;
    let start = Instant::now();
    for _ in 0..frames {
        black_box(table.fold(black_box(&heatmap)));
    }
    let fold_us = start.elapsed().as_secs_f64() * 1e6 / f64::from(frames);
    println!("128x128 heatmap, 128 bins, one thread:");
    println!("  per frame (eq. 8 over the table): {fold_us:>8.1} us");
    println!("  table build (once per CameraInfo): {build_us:>8.1} us");
}
