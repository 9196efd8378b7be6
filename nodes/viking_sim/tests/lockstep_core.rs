//! The simulator core is deterministic: the same scripted commands at the same steps give bit-identical
//! odometry (the property lockstep mode relies on), it publishes every stream at its rate, and it stops the
//! vehicle when the commands stop.

use farsight_msgs::{
    ackermann_msgs::msg::{AckermannDrive, AckermannDriveStamped},
    nav_msgs::msg::Odometry,
};
use viking_sim::{Output, Scenario, Sim, SimParams};

/// Runs `steps` steps, answering every camera frame with the scripted command for that time while
/// `command_until` steps have not passed; returns the odometry bits and the count of each stream.
fn drive(scenario: &Scenario, steps: u32, command_until: u32) -> (Sim, Vec<[u64; 7]>, [usize; 6]) {
    let params = SimParams {
        camera: "256x136".into(),
        ..Default::default()
    };
    let mut sim = Sim::new(&params, scenario).unwrap();
    let mut odometry = Vec::new();
    let mut counts = [0; 6];
    for step in 0..steps {
        let mut frame = false;
        for output in sim.outputs() {
            let slot = match &output {
                Output::Clock(_) => 0,
                Output::Imu(_) => 1,
                Output::Odometry(o) => {
                    odometry.push(bits(o));
                    2
                }
                Output::Gps(_) => 3,
                Output::Camera(image, info) => {
                    assert_eq!(
                        (image.width, image.height, image.data.len()),
                        (256, 136, 256 * 136 * 3)
                    );
                    assert_eq!(info.header.stamp, image.header.stamp);
                    frame = true;
                    4
                }
                Output::Lidar(cloud) => {
                    assert!(
                        cloud.width > 1000,
                        "a scan hits the ground all around: {}",
                        cloud.width
                    );
                    5
                }
                Output::TrueCostMap(_) => panic!("the oracle's map is off by default"),
            };
            counts[slot] += 1;
        }
        if frame && step < command_until {
            let t = step as f32 * 0.01;
            let drive = AckermannDrive {
                speed: 3.0,
                steering_angle: 0.3 * (t * 1.3).sin(),
                ..Default::default()
            };
            sim.command(&AckermannDriveStamped {
                drive,
                ..Default::default()
            })
            .unwrap();
        }
        sim.advance();
    }
    (sim, odometry, counts)
}

fn bits(o: &Odometry) -> [u64; 7] {
    let p = &o.pose.pose;
    [
        p.position.x,
        p.position.y,
        p.position.z,
        p.orientation.z,
        p.orientation.w,
        o.twist.twist.linear.x,
        o.twist.twist.angular.z,
    ]
    .map(f64::to_bits)
}

#[test]
fn same_commands_same_odometry_bit_for_bit() {
    let scenario = Scenario::procedural(7).unwrap();
    let (sim, first, counts) = drive(&scenario, 300, 300);
    let (_, second, _) = drive(&scenario, 300, 300);
    assert_eq!(first, second);
    // 3 s at 100 Hz steps: clock and IMU 100 Hz, odometry 50 Hz, GPS, camera and LiDAR 10 Hz.
    assert_eq!(counts, [300, 300, 150, 30, 30, 30]);
    let moved = (sim.state().x - scenario.start.x).hypot(sim.state().y - scenario.start.y);
    assert!(moved > 5.0, "the vehicle drove: {moved:.1} m");
}

#[test]
fn bad_commands_are_refused_and_silence_stops_the_vehicle() {
    let scenario = Scenario::procedural(7).unwrap();
    let (mut sim, _, _) = drive(&scenario, 200, 100);
    assert!(
        sim.state().watchdog_tripped,
        "1 s without a command trips the 0.25 s watchdog"
    );
    assert!(
        sim.state().speed.abs() < 1e-9,
        "and the vehicle has braked to a stop: {}",
        sim.state().speed
    );
    let nan = AckermannDriveStamped {
        drive: AckermannDrive {
            speed: f32::NAN,
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(
        sim.command(&nan).unwrap_err().to_string(),
        "/viking/cmd: drive.speed is NaN; command ignored"
    );
}
