//! How much faster than real time the simulator steps: with the camera and LiDAR off (the issue asks for more
//! than 20×), and with them on. `cargo bench -p viking_sim`.

use std::time::Instant;

use farsight_msgs::ackermann_msgs::msg::{AckermannDrive, AckermannDriveStamped};
use viking_sim::{Scenario, Sim, SimParams};

fn real_time_factor(params: &SimParams, scenario: &Scenario, seconds: u32) -> f64 {
    let mut sim = Sim::new(params, scenario).unwrap();
    let drive = AckermannDriveStamped {
        drive: AckermannDrive {
            speed: 3.0,
            steering_angle: 0.05,
            ..Default::default()
        },
        ..Default::default()
    };
    let start = Instant::now();
    for step in 0..seconds * params.step_hz as u32 {
        std::hint::black_box(sim.outputs());
        if step % 10 == 0 {
            sim.command(&drive).unwrap();
        }
        sim.advance();
    }
    f64::from(seconds) / start.elapsed().as_secs_f64()
}

fn main() {
    let scenario = Scenario::procedural(7).unwrap();
    let off = SimParams {
        camera_hz: 0,
        lidar_hz: 0,
        ..Default::default()
    };
    println!(
        "sensors off (IMU 100 Hz, odometry 50 Hz, GPS 10 Hz): {:>7.1}x real time",
        real_time_factor(&off, &scenario, 120)
    );
    for camera in ["256x136", "512x272"] {
        let on = SimParams {
            camera: camera.into(),
            ..Default::default()
        };
        println!(
            "camera {camera} + LiDAR at 10 Hz:        {:>7.1}x real time",
            real_time_factor(&on, &scenario, 10)
        );
    }
}
