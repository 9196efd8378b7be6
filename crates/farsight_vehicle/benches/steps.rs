//! How fast the vehicle and its proprioceptive sensors run: the issue wants the world to step faster than
//! 20× real time with the camera and LiDAR off. `cargo bench -p farsight_vehicle`.

use farsight_vehicle::{
    DriveCommand, Gps, GpsParams, Imu, ImuParams, OdometryParams, Pose2, Vehicle, VehicleParams,
};
use farsight_world::{GeoOrigin, Grid, Material, TreeIndex, World};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// A 1 km² hilly world at 1 m cells with a patchwork of materials.
fn world() -> World {
    let n = 1000;
    let mut heights = Grid::filled(n, n, 1.0, [0.0, 0.0], 0.0f32);
    let mut materials = Grid::filled(n, n, 1.0, [0.0, 0.0], Material::Trail);
    let patch = [
        Material::Trail,
        Material::ShortGrass,
        Material::TallGrass,
        Material::Brush,
        Material::Rock,
    ];
    for row in 0..n {
        for col in 0..n {
            let [x, y] = heights.center(col, row);
            heights.data[row * n + col] =
                (3.0 * (x / 41.0).sin() * (y / 37.0).cos() + 0.4 * (x / 7.0).sin()) as f32;
            materials.data[row * n + col] = patch[(col / 25 + row / 40) % patch.len()];
        }
    }
    World {
        heights,
        materials,
        trees: TreeIndex::new(vec![], [0.0, 0.0], [1000.0, 1000.0], 20.0),
        origin: GeoOrigin {
            latitude_deg: 45.0,
            longitude_deg: 7.0,
            altitude_m: 300.0,
        },
    }
}

/// Drives a wandering loop (a slalom around a 30 m turn) for `sim_s` seconds with commands at 20 Hz, sampling the IMU at 100 Hz and, if `all`, GPS at
/// 10 Hz and odometry at 50 Hz; returns the wall time.
fn run(w: &World, sim_s: u32, all: bool) -> Duration {
    let start = Pose2 {
        x: 500.0,
        y: 500.0,
        yaw: 0.0,
    };
    let mut v = Vehicle::new(VehicleParams::default(), w, start, Duration::ZERO).unwrap();
    let mut imu = Imu::new(ImuParams::default(), 1).unwrap();
    let mut gps = Gps::new(GpsParams::default(), w.origin, 2).unwrap();
    let odom = OdometryParams::default();
    let began = Instant::now();
    for tick in 1..=sim_s * 100 {
        let now = imu.period() * tick;
        if tick % 5 == 0 {
            let phase = f64::from(tick) / 300.0;
            let cmd = DriveCommand {
                speed: 4.0,
                steering_angle: 0.1 + 0.3 * phase.sin(),
                ..Default::default()
            };
            v.command(cmd, now).unwrap();
        }
        black_box(v.advance_to(w, now));
        black_box(imu.sample(v.state()));
        if all {
            if tick % 10 == 0 {
                black_box(gps.sample(v.state()));
            }
            if tick % 2 == 0 {
                black_box(odom.reading(v.state()));
            }
        }
    }
    assert!(!v.state().at_map_edge);
    began.elapsed()
}

fn main() {
    let w = world();
    let sim_s = 600;
    let substeps = f64::from(sim_s) / VehicleParams::default().substep_s;
    run(&w, 10, true);
    for (label, all) in [
        ("vehicle + IMU", false),
        ("vehicle + IMU + GPS + odometry", true),
    ] {
        let wall = run(&w, sim_s, all).as_secs_f64();
        println!(
            "{label}: {sim_s} s simulated in {wall:.3} s: {:.0}× real time, {:.2} M substeps/s, {:.0} k IMU samples/s",
            f64::from(sim_s) / wall,
            substeps / wall / 1e6,
            f64::from(sim_s) * 100.0 / wall / 1e3,
        );
    }
}
