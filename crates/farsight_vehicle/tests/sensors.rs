//! IMU, GPS and odometry readings against what the vehicle's true state says they must be.

mod common;

use common::{ORIGIN, flat, secs, world};
use farsight_vehicle::geodesy::{EnuFrame, Geodetic};
use farsight_vehicle::{
    DriveCommand, FixStatus, GRAVITY, Gps, GpsParams, Imu, ImuParams, Mount, OdometryParams, Pose2,
    Vehicle, VehicleParams,
};
use farsight_world::{Material, World};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::time::Duration;

/// No noise, no bias, no vibration: the ideal IMU.
fn quiet_imu() -> ImuParams {
    let mut vibration = ImuParams::default().vibration;
    for band in &mut vibration {
        band.rms_per_roughness_speed_per_s = 0.0;
    }
    ImuParams {
        vibration,
        accel_noise_m_s2: 0.0,
        gyro_noise_rad_s: 0.0,
        orientation_noise_rad: 0.0,
        accel_bias_m_s2: 0.0,
        gyro_bias_rad_s: 0.0,
        ..Default::default()
    }
}

fn at_rest(w: &World, yaw: f64) -> Vehicle {
    Vehicle::new(
        VehicleParams::default(),
        w,
        Pose2 {
            x: 30.0,
            y: 30.0,
            yaw,
        },
        Duration::ZERO,
    )
    .unwrap()
}

fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
}

#[test]
fn at_rest_on_flat_ground_the_imu_reads_plus_g_up_and_no_rotation() {
    let w = flat(60.0, 60.0, Material::Rock);
    let mut v = at_rest(&w, 1.0);
    v.advance_to(&w, secs(1.0));
    let r = Imu::new(quiet_imu(), 1).unwrap().sample(v.state());
    assert!(
        (Vector3::from(r.linear_acceleration) - Vector3::new(0.0, 0.0, GRAVITY)).norm() < 1e-12
    );
    assert!((r.linear_acceleration[2] - 9.81).abs() < 0.01);
    assert_eq!(r.angular_velocity, [0.0; 3]);
    assert!((quat(r.orientation).euler_angles().2 - 1.0).abs() < 1e-12);

    // With the default noise and bias: still +g up within the bias, and rates near 0.
    let mut imu = Imu::new(ImuParams::default(), 2).unwrap();
    let n = 500;
    let mut mean = Vector3::zeros();
    let mut gyro = Vector3::zeros();
    for _ in 0..n {
        let r = imu.sample(v.state());
        mean += Vector3::from(r.linear_acceleration) / n as f64;
        gyro += Vector3::from(r.angular_velocity) / n as f64;
    }
    assert!(
        (mean.z - 9.81).abs() < 0.15 && mean.xy().norm() < 0.15,
        "{mean}"
    );
    assert!(gyro.norm() < 0.01, "{gyro}");
}

#[test]
fn at_rest_on_a_slope_the_accelerometer_sees_gravity_tilted() {
    let w = world(60.0, 60.0, Material::Trail, |x, y| 0.25 * x + 0.1 * y);
    for yaw in [0.0, 2.0] {
        let v = at_rest(&w, yaw);
        let r = Imu::new(quiet_imu(), 1).unwrap().sample(v.state());
        let body = Vector3::from(r.linear_acceleration);
        // Rotated back into the world with the IMU's own orientation, it is +g straight up.
        let world_frame = quat(r.orientation) * body;
        assert!(
            (world_frame - Vector3::new(0.0, 0.0, GRAVITY)).norm() < 1e-9,
            "{world_frame}"
        );
        // And in the body it points along the plane's normal: z is g·cos(slope).
        let cos_slope = 1.0 / (1.0f64 + 0.0625 + 0.01).sqrt();
        assert!((body.z - GRAVITY * cos_slope).abs() < 1e-5, "{body}");
    }
    // Facing up a 0.25 slope the nose is up: +x reads g·sin(slope).
    let w = world(60.0, 60.0, Material::Trail, |x, _| 0.25 * x);
    let r = Imu::new(quiet_imu(), 1)
        .unwrap()
        .sample(at_rest(&w, 0.0).state());
    assert!((r.linear_acceleration[0] - GRAVITY * 0.25f64.atan().sin()).abs() < 1e-5);
}

#[test]
fn turning_shows_centripetal_acceleration_and_yaw_rate_in_the_mounted_frame() {
    let w = flat(200.0, 200.0, Material::Trail);
    let mut v = Vehicle::new(
        VehicleParams::default(),
        &w,
        Pose2 {
            x: 100.0,
            y: 90.0,
            yaw: 0.0,
        },
        Duration::ZERO,
    )
    .unwrap();
    let cmd = DriveCommand {
        speed: 4.0,
        steering_angle: 0.3,
        ..Default::default()
    };
    for k in 0..200 {
        v.command(cmd, Duration::from_millis(50 * k)).unwrap();
    }
    v.advance_to(&w, secs(9.0));
    let yaw_rate = 4.0 * 0.3f64.tan() / 3.0;
    let r = Imu::new(quiet_imu(), 1).unwrap().sample(v.state());
    // Left turn: the accelerometer is pushed left (+y) by v²/R = v·ω.
    assert!(
        (r.linear_acceleration[1] - 4.0 * yaw_rate).abs() < 1e-6,
        "{:?}",
        r.linear_acceleration
    );
    assert!((r.angular_velocity[2] - yaw_rate).abs() < 1e-7);
    // Mounted upside down (rolled by π): y and z flip, and so does the rate about z.
    let flipped = ImuParams {
        mount: Mount {
            xyz_m: [0.0; 3],
            rpy_rad: [std::f64::consts::PI, 0.0, 0.0],
        },
        ..quiet_imu()
    };
    let f = Imu::new(flipped, 1).unwrap().sample(v.state());
    assert!((f.linear_acceleration[1] + r.linear_acceleration[1]).abs() < 1e-9);
    assert!((f.linear_acceleration[2] + GRAVITY).abs() < 1e-9);
    assert!((f.angular_velocity[2] + r.angular_velocity[2]).abs() < 1e-12);
}

#[test]
fn gps_reports_the_antenna_through_wgs84_with_seeded_noise_and_its_covariance() {
    let w = flat(60.0, 60.0, Material::Trail);
    // Facing north, so the antenna 1 m forward of base_link is 1 m north of it.
    let v = at_rest(&w, std::f64::consts::FRAC_PI_2);
    let frame = EnuFrame::new(ORIGIN);
    let exact = GpsParams {
        horizontal_noise_m: 0.0,
        vertical_noise_m: 0.0,
        horizontal_drift_m: 0.0,
        vertical_drift_m: 0.0,
        ..Default::default()
    };
    let fix = Gps::new(exact, ORIGIN, 1).unwrap().sample(v.state());
    let enu = frame.geodetic_to_enu(Geodetic {
        latitude_deg: fix.latitude_deg,
        longitude_deg: fix.longitude_deg,
        altitude_m: fix.altitude_m,
    });
    let expected = [30.0, 31.0, 1.9];
    assert!(
        enu.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-6),
        "{enu:?}"
    );
    assert_eq!(
        (
            fix.status.ros_value(),
            fix.service,
            fix.position_covariance_type
        ),
        (0, 1, 2)
    );

    // Noise: the spread of many fixes matches the covariance the fixes report, and a seed fixes the stream.
    let mut gps = Gps::new(GpsParams::default(), ORIGIN, 5).unwrap();
    let mut again = Gps::new(GpsParams::default(), ORIGIN, 5).unwrap();
    let mut other = Gps::new(GpsParams::default(), ORIGIN, 6).unwrap();
    let mut state = *v.state();
    let (mut sum, mut sum2, n) = ([0.0; 3], [0.0; 3], 40_000);
    for k in 0..n {
        // One fix a minute, about the drift's correlation time, so the samples are nearly independent.
        state.time = secs(60.0 * k as f64);
        let f = gps.sample(&state);
        let g = again.sample(&state);
        assert_eq!(
            (f.latitude_deg.to_bits(), f.altitude_m.to_bits()),
            (g.latitude_deg.to_bits(), g.altitude_m.to_bits())
        );
        assert_ne!(f.latitude_deg, other.sample(&state).latitude_deg);
        let e = frame.geodetic_to_enu(Geodetic {
            latitude_deg: f.latitude_deg,
            longitude_deg: f.longitude_deg,
            altitude_m: f.altitude_m,
        });
        for i in 0..3 {
            let d = e[i] - expected[i];
            sum[i] += d / n as f64;
            sum2[i] += d * d / n as f64;
        }
    }
    let cov = gps.sample(&state).position_covariance;
    for i in 0..3 {
        let var = sum2[i] - sum[i] * sum[i];
        assert!(
            (var / cov[4 * i] - 1.0).abs() < 0.1,
            "axis {i}: {var} vs {}",
            cov[4 * i]
        );
        assert!(sum[i].abs() < 0.1, "axis {i}: bias {}", sum[i]);
    }
    assert!(cov[1] == 0.0 && (cov[0] - (0.3f64.powi(2) + 0.8f64.powi(2))).abs() < 1e-12);
    let no_fix = GpsParams {
        status: FixStatus::NoFix,
        ..Default::default()
    };
    assert_eq!(
        Gps::new(no_fix, ORIGIN, 1)
            .unwrap()
            .sample(&state)
            .status
            .ros_value(),
        -1
    );
}

#[test]
fn odometry_is_the_pose_in_odom_and_the_twist_in_base_link() {
    let w = world(120.0, 60.0, Material::Trail, |x, y| 0.05 * x + 0.02 * y);
    let mut v = Vehicle::new(
        VehicleParams::default(),
        &w,
        Pose2 {
            x: 20.0,
            y: 30.0,
            yaw: 0.2,
        },
        Duration::ZERO,
    )
    .unwrap();
    for k in 0..60 {
        let cmd = DriveCommand {
            speed: 3.0,
            steering_angle: 0.1,
            ..Default::default()
        };
        v.command(cmd, Duration::from_millis(50 * k)).unwrap();
    }
    v.advance_to(&w, secs(3.0));
    let s = *v.state();
    let o = OdometryParams::default().reading(&s);
    assert_eq!(o.stamp, s.time);
    assert_eq!(o.position, [s.x, s.y, s.z]);
    assert!(quat(o.orientation).angle_to(&s.orientation()) < 1e-12);
    assert_eq!(o.linear_velocity, [s.speed, 0.0, 0.0]);
    // The body rate about its own z is close to the yaw rate on this mild slope.
    assert!((o.angular_velocity[2] - s.yaw_rate).abs() < 0.01 * s.yaw_rate.abs());
    assert_eq!(
        (
            o.pose_covariance[0],
            o.pose_covariance[35],
            o.pose_covariance[1]
        ),
        (0.01, 4e-4, 0.0)
    );
    assert_eq!(o.twist_covariance[7], 0.01);
    assert!(
        OdometryParams {
            pose_variance: [-1.0; 6],
            ..Default::default()
        }
        .validate()
        .is_err()
    );
}
