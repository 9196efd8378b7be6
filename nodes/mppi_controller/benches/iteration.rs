//! One MPPI iteration (the defaults: 2048 samples × 50 steps, all five critics, then the chosen sequence's
//! rollout) on a 200×200 cost map at 0.25 m with unknown and lethal cells, on 1 and 2 threads; median of 100
//! iterations. `cargo bench -p mppi_controller`.

use std::time::Instant;

use mppi_controller::MppiParams;
use mppi_controller::critics::Scene;
use mppi_controller::grid::Grid;
use mppi_controller::model::VehicleState;
use mppi_controller::mppi::Mppi;

fn main() {
    // A fixed pattern of costs: smooth terrain, a few lethal blobs, some unknown cells.
    let (width, height) = (200, 200);
    let cost = (0..width * height)
        .map(|i| {
            let (c, r) = ((i % width) as f32, (i / width) as f32);
            let base = 0.3 + 0.25 * (0.11 * c).sin() * (0.07 * r).cos();
            if (c - 140.0).hypot(r - 110.0) < 8.0 || (c - 120.0).hypot(r - 60.0) < 5.0 {
                1.0
            } else if (i * 7919) % 97 == 0 {
                f32::NAN
            } else {
                base
            }
        })
        .collect();
    let grid = Grid {
        origin_x: -25.0,
        origin_y: -25.0,
        origin_yaw: 0.0,
        resolution: 0.25,
        width,
        height,
        cost,
        evidence_ns: 0,
    };
    let start = VehicleState {
        x: 0.0,
        y: 0.0,
        yaw: 0.1,
        speed: 3.0,
        steering: 0.05,
    };
    let scene = Scene {
        grid: grid.view(start.x, start.y),
        goal_x: 18.0,
        goal_y: 6.0,
        goal_cos: 1.0,
        goal_sin: 0.0,
        last_speed_cmd: 3.0,
        last_steering_cmd: 0.05,
        dt: 0.1,
    };
    for threads in [1, 2] {
        let params = MppiParams {
            threads,
            ..Default::default()
        };
        let mut mppi = Mppi::new(&params);
        for _ in 0..10 {
            std::hint::black_box(mppi.solve(&start, &scene));
        }
        let mut ms: Vec<f64> = (0..100)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(mppi.solve(&start, &scene));
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        println!(
            "{} samples x {} steps, 200x200 cost map, {threads} thread(s): {:>6.2} ms per iteration \
             (median of 100; min {:.2}, max {:.2})",
            params.samples, params.steps, ms[50], ms[0], ms[99]
        );
    }
}
