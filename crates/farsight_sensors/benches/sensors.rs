//! Camera and LiDAR timings on ONE core (a one-thread rayon pool), in the default generated world, from the
//! sample views: `cargo bench -p farsight_sensors`.

#[path = "../examples/support/views.rs"]
mod views;

use std::time::Instant;

use farsight_sensors::{Camera, Intrinsics, Lidar, LidarConfig, Scene};
use farsight_world::{WorldParams, generate};

/// This thread's CPU time [ms]: on a machine shared with other builds, wall time also counts their turns.
fn cpu_ms() -> f64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    t.tv_sec as f64 * 1e3 + t.tv_nsec as f64 * 1e-6
}

/// Median CPU time and median wall time of `runs` runs of `f` after one warm-up [ms].
fn time(runs: usize, mut f: impl FnMut()) -> (f64, f64) {
    f();
    let (mut cpu, mut wall): (Vec<f64>, Vec<f64>) = (0..runs)
        .map(|_| {
            let (c, t) = (cpu_ms(), Instant::now());
            f();
            (cpu_ms() - c, t.elapsed().as_secs_f64() * 1e3)
        })
        .unzip();
    cpu.sort_by(f64::total_cmp);
    wall.sort_by(f64::total_cmp);
    (cpu[runs / 2], wall[runs / 2])
}

fn main() {
    let g = generate(&WorldParams::default()).expect("default world");
    println!(
        "world: {}×{} cells, {} trees",
        g.world.heights.width,
        g.world.heights.height,
        g.world.trees.all().len()
    );
    let t = Instant::now();
    let scene = Scene::new(g.world.clone());
    println!("scene build: {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    let one_core = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let full = Camera::default();
    let half = Camera {
        intrinsics: Intrinsics::tartan_drive().downscaled(2),
        ..full
    };
    let lidar = Lidar::default();
    // The VLP-32C at 20 Hz: 0.4° columns.
    let coarse = Lidar {
        config: LidarConfig {
            columns: 900,
            ..LidarConfig::vlp32c()
        },
        ..Lidar::default()
    };
    println!(
        "{:<24} {:>18} {:>18} {:>16} {:>16}",
        "median ms (cpu / wall)", "camera 512×272", "camera 1024×544", "lidar 0.2°", "lidar 0.4°"
    );
    one_core.install(|| {
        // A fresh scene's first frame also computes the ground light (crown shadows) of what it sees.
        let fresh = Scene::new(g.world.clone());
        let pose = views::views(&g)[0].1;
        let (c, t) = (cpu_ms(), Instant::now());
        drop(half.render(&fresh, &pose));
        println!(
            "first 512×272 frame of a fresh scene: {:.1} ms cpu, {:.1} ms wall",
            cpu_ms() - c,
            t.elapsed().as_secs_f64() * 1e3
        );
        for (name, pose) in views::views(&g) {
            let (h, hw) = time(9, || drop(half.render(&scene, &pose)));
            let (f, fw) = time(5, || drop(full.render(&scene, &pose)));
            let (l, lw) = time(15, || drop(lidar.scan(&scene, &pose)));
            let (c, cw) = time(15, || drop(coarse.scan(&scene, &pose)));
            println!(
                "{name:<24} {h:>10.1} / {hw:>5.1} {f:>10.1} / {fw:>5.1} {l:>9.1} / {lw:>4.1} {c:>9.1} / {cw:>4.1}"
            );
        }
    });
}
