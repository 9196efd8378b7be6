//! The IMU (`sensor_msgs/Imu` content): the vehicle's attitude, turn rates and specific force, plus the
//! ground-induced vibration that SALON learns traversability from, sensor noise and a turn-on bias.
//!
//! Vibration is a seeded Gaussian process per axis, band-limited to where a real Viking's lives (SALON reads
//! vertical 2–30 Hz, longitudinal 0–22 Hz, lateral 9–13 Hz) with an RMS of `rms_per_roughness_speed_per_s ×
//! roughness × speed`: nothing at rest, more on rough ground and at speed.

use crate::noise::{BandNoise, gaussian};
use crate::params::{Checker, InvalidParams};
use crate::vehicle::VehicleState;
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// Ground vibration on one accelerometer axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VibrationBand {
    /// Band edges [Hz]; a low edge of 0 leaves the band open down to DC.
    pub low_hz: f64,
    pub high_hz: f64,
    /// RMS acceleration per metre of roughness per metre per second of speed [1/s].
    pub rms_per_roughness_speed_per_s: f64,
}

/// A pose in base_link: translation [m] and REP 103 roll, pitch, yaw [rad].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mount {
    pub xyz_m: [f64; 3],
    pub rpy_rad: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuParams {
    /// `Imu::sample` must be called at this rate; the vibration spectrum is shaped for it.
    pub rate_hz: f64,
    /// The IMU frame in base_link. Lever-arm accelerations are ignored: the IMU reads the rear axle's.
    pub mount: Mount,
    /// White noise per sample, standard deviations.
    pub accel_noise_m_s2: f64,
    pub gyro_noise_rad_s: f64,
    pub orientation_noise_rad: f64,
    /// Standard deviations of the constant per-axis biases drawn at power-up.
    pub accel_bias_m_s2: f64,
    pub gyro_bias_rad_s: f64,
    /// Vibration along the IMU's x (longitudinal), y (lateral), z (vertical) axes.
    pub vibration: [VibrationBand; 3],
}

impl Default for ImuParams {
    fn default() -> Self {
        let band = |low_hz, high_hz, gain| VibrationBand {
            low_hz,
            high_hz,
            rms_per_roughness_speed_per_s: gain,
        };
        Self {
            rate_hz: 100.0,
            mount: Mount {
                xyz_m: [0.5, 0.0, 0.6],
                rpy_rad: [0.0; 3],
            },
            accel_noise_m_s2: 0.02,
            gyro_noise_rad_s: 0.002,
            orientation_noise_rad: 0.002,
            accel_bias_m_s2: 0.03,
            gyro_bias_rad_s: 0.001,
            // Brush (5 cm) at 5 m/s: about 3 m/s² RMS vertically; a trail (5 mm): 0.3.
            vibration: [
                band(0.0, 22.0, 5.0),
                band(5.0, 20.0, 4.0),
                band(2.0, 30.0, 12.0),
            ],
        }
    }
}

impl ImuParams {
    pub fn validate(&self) -> Result<(), InvalidParams> {
        let mut c = Checker::default();
        c.range("rate_hz", self.rate_hz, 1.0, 10_000.0);
        c.finite("mount.xyz_m", &self.mount.xyz_m);
        c.finite("mount.rpy_rad", &self.mount.rpy_rad);
        c.non_negative("accel_noise_m_s2", self.accel_noise_m_s2);
        c.non_negative("gyro_noise_rad_s", self.gyro_noise_rad_s);
        c.non_negative("orientation_noise_rad", self.orientation_noise_rad);
        c.non_negative("accel_bias_m_s2", self.accel_bias_m_s2);
        c.non_negative("gyro_bias_rad_s", self.gyro_bias_rad_s);
        let nyquist = 0.5 * self.rate_hz;
        for b in &self.vibration {
            c.check(
                b.low_hz >= 0.0 && b.low_hz < b.high_hz && b.high_hz < nyquist,
                "vibration",
                || {
                    format!(
                        "band [{}, {}] Hz must satisfy 0 <= low < high < {nyquist} (rate_hz / 2)",
                        b.low_hz, b.high_hz
                    )
                },
            );
            c.non_negative(
                "vibration.rms_per_roughness_speed_per_s",
                b.rms_per_roughness_speed_per_s,
            );
        }
        c.finish()
    }
}

/// `sensor_msgs/Imu` content, in the IMU frame; vectors x, y, z, quaternions x, y, z, w as ROS orders them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    pub stamp: Duration,
    /// The IMU frame in the world's ENU frame.
    pub orientation: [f64; 4],
    pub orientation_covariance: [f64; 9],
    pub angular_velocity: [f64; 3],
    pub angular_velocity_covariance: [f64; 9],
    /// Specific force, +g up at rest (REP 103).
    pub linear_acceleration: [f64; 3],
    pub linear_acceleration_covariance: [f64; 9],
}

/// A simulated IMU; deterministic given its seed and the states it is sampled at.
#[derive(Debug)]
pub struct Imu {
    params: ImuParams,
    mount: UnitQuaternion<f64>,
    rng: ChaCha8Rng,
    vibration: [BandNoise; 3],
    accel_bias: Vector3<f64>,
    gyro_bias: Vector3<f64>,
}

impl Imu {
    pub fn new(params: ImuParams, seed: u64) -> Result<Self, InvalidParams> {
        params.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut draw = |sigma: f64| Vector3::from_fn(|_, _| sigma * gaussian(&mut rng));
        let accel_bias = draw(params.accel_bias_m_s2);
        let gyro_bias = draw(params.gyro_bias_rad_s);
        let [r, p, y] = params.mount.rpy_rad;
        Ok(Self {
            mount: UnitQuaternion::from_euler_angles(r, p, y),
            vibration: params
                .vibration
                .map(|b| BandNoise::new(b.low_hz, b.high_hz, params.rate_hz)),
            params,
            rng,
            accel_bias,
            gyro_bias,
        })
    }

    /// The sampling period, whole nanoseconds.
    pub fn period(&self) -> Duration {
        Duration::from_nanos((1e9 / self.params.rate_hz).round() as u64)
    }

    pub fn params(&self) -> &ImuParams {
        &self.params
    }

    /// One reading of the vehicle in `state`; call once per `period()`.
    pub fn sample(&mut self, state: &VehicleState) -> ImuReading {
        let p = &self.params;
        let rng = &mut self.rng;
        // Every draw is made whatever the parameters, so that one seed gives one stream.
        let excitation = state.roughness_m * state.speed.abs();
        let vibration = Vector3::from_fn(|i, _| {
            self.vibration[i].next(rng) * p.vibration[i].rms_per_roughness_speed_per_s * excitation
        });
        let mut white = |sigma: f64| Vector3::from_fn(|_, _| sigma * gaussian(rng));
        let accel_noise = white(p.accel_noise_m_s2);
        let gyro_noise = white(p.gyro_noise_rad_s);
        let attitude_noise = white(p.orientation_noise_rad);

        let to_imu = self.mount.inverse();
        let accel = to_imu * state.specific_force() + vibration + self.accel_bias + accel_noise;
        let gyro = to_imu * state.angular_velocity() + self.gyro_bias + gyro_noise;
        let orientation =
            state.orientation() * self.mount * UnitQuaternion::from_scaled_axis(attitude_noise);
        let q = orientation.coords;
        let diag = |sigma: f64| {
            let v = sigma * sigma;
            [v, 0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0, v]
        };
        ImuReading {
            stamp: state.time,
            orientation: [q.x, q.y, q.z, q.w],
            orientation_covariance: diag(p.orientation_noise_rad),
            angular_velocity: gyro.into(),
            angular_velocity_covariance: diag(p.gyro_noise_rad_s.hypot(p.gyro_bias_rad_s)),
            linear_acceleration: accel.into(),
            linear_acceleration_covariance: diag(p.accel_noise_m_s2.hypot(p.accel_bias_m_s2)),
        }
    }
}
