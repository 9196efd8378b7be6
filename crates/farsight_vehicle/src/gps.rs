//! The GPS receiver (`sensor_msgs/NavSatFix` content): the antenna's position through [`EnuFrame`], with white
//! noise on top of a slowly wandering (first-order Gauss–Markov) error, as real fixes wander, so that the
//! offline registration of drive logs meets the kind of error it must live with.

use crate::geodesy::EnuFrame;
use crate::noise::gaussian;
use crate::params::{Checker, InvalidParams};
use crate::vehicle::VehicleState;
use farsight_world::GeoOrigin;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// `sensor_msgs/NavSatStatus` service bit for GPS.
pub const SERVICE_GPS: u16 = 1;
/// `sensor_msgs/NavSatFix` covariance type: diagonal known.
pub const COVARIANCE_TYPE_DIAGONAL_KNOWN: u8 = 2;

/// `sensor_msgs/NavSatStatus` status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FixStatus {
    NoFix,
    Fix,
    SbasFix,
    GbasFix,
}

impl FixStatus {
    /// The message's `status` value.
    pub fn ros_value(self) -> i8 {
        match self {
            FixStatus::NoFix => -1,
            FixStatus::Fix => 0,
            FixStatus::SbasFix => 1,
            FixStatus::GbasFix => 2,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GpsParams {
    /// How often the caller should sample; the wandering error is integrated over the actual sample times.
    pub rate_hz: f64,
    /// The antenna in base_link [m].
    pub antenna_xyz_m: [f64; 3],
    /// Standard deviations of the white noise per fix, per horizontal axis and vertically [m].
    pub horizontal_noise_m: f64,
    pub vertical_noise_m: f64,
    /// Stationary standard deviations of the wandering error [m], and its correlation time [s].
    pub horizontal_drift_m: f64,
    pub vertical_drift_m: f64,
    pub drift_time_constant_s: f64,
    /// Reported as is (a simulated receiver that has a fix at all has the one it is told to claim).
    pub status: FixStatus,
}

impl Default for GpsParams {
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            antenna_xyz_m: [1.0, 0.0, 1.9],
            horizontal_noise_m: 0.3,
            vertical_noise_m: 0.6,
            horizontal_drift_m: 0.8,
            vertical_drift_m: 1.5,
            drift_time_constant_s: 60.0,
            status: FixStatus::Fix,
        }
    }
}

impl GpsParams {
    pub fn validate(&self) -> Result<(), InvalidParams> {
        let mut c = Checker::default();
        c.range("rate_hz", self.rate_hz, 0.01, 1000.0);
        c.finite("antenna_xyz_m", &self.antenna_xyz_m);
        c.non_negative("horizontal_noise_m", self.horizontal_noise_m);
        c.non_negative("vertical_noise_m", self.vertical_noise_m);
        c.non_negative("horizontal_drift_m", self.horizontal_drift_m);
        c.non_negative("vertical_drift_m", self.vertical_drift_m);
        c.positive("drift_time_constant_s", self.drift_time_constant_s);
        c.finish()
    }
}

/// `sensor_msgs/NavSatFix` content.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavSatFixReading {
    pub stamp: Duration,
    pub status: FixStatus,
    pub service: u16,
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    /// Above the WGS84 ellipsoid (the world origin's altitude is taken as ellipsoidal) [m].
    pub altitude_m: f64,
    /// ENU, row-major [m²].
    pub position_covariance: [f64; 9],
    pub position_covariance_type: u8,
}

#[derive(Debug)]
pub struct Gps {
    params: GpsParams,
    frame: EnuFrame,
    rng: ChaCha8Rng,
    /// The wandering error (ENU) and when it was last advanced.
    drift: Vector3<f64>,
    last: Option<Duration>,
}

impl Gps {
    pub fn new(params: GpsParams, origin: GeoOrigin, seed: u64) -> Result<Self, InvalidParams> {
        params.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Start from the stationary distribution, so the first fix is as wrong as any later one.
        let sigma = drift_sigma(&params);
        let drift = Vector3::from_fn(|i, _| sigma[i] * gaussian(&mut rng));
        Ok(Self {
            frame: EnuFrame::new(origin),
            params,
            rng,
            drift,
            last: None,
        })
    }

    /// The sampling period, whole nanoseconds.
    pub fn period(&self) -> Duration {
        Duration::from_nanos((1e9 / self.params.rate_hz).round() as u64)
    }

    pub fn params(&self) -> &GpsParams {
        &self.params
    }

    /// The local frame fixes are made in (the world's).
    pub fn frame(&self) -> &EnuFrame {
        &self.frame
    }

    /// A fix of the antenna on the vehicle in `state`.
    pub fn sample(&mut self, state: &VehicleState) -> NavSatFixReading {
        let p = &self.params;
        let rng = &mut self.rng;
        let dt = self
            .last
            .map_or(0.0, |t| state.time.saturating_sub(t).as_secs_f64());
        self.last = Some(state.time);
        // Exact discretisation of the Gauss–Markov process over dt.
        let keep = (-dt / p.drift_time_constant_s).exp();
        let fresh = (1.0 - keep * keep).sqrt();
        let sigma = drift_sigma(p);
        for (d, sigma) in self.drift.iter_mut().zip(sigma) {
            *d = keep * *d + fresh * sigma * gaussian(rng);
        }
        let white_sigma = [
            p.horizontal_noise_m,
            p.horizontal_noise_m,
            p.vertical_noise_m,
        ];
        let white = Vector3::from_fn(|i, _| white_sigma[i] * gaussian(rng));

        let antenna = Vector3::new(state.x, state.y, state.z)
            + state.orientation() * Vector3::from(p.antenna_xyz_m);
        let fix = self
            .frame
            .enu_to_geodetic((antenna + self.drift + white).into());
        let var = |i: usize| white_sigma[i].powi(2) + sigma[i].powi(2);
        NavSatFixReading {
            stamp: state.time,
            status: p.status,
            service: SERVICE_GPS,
            latitude_deg: fix.latitude_deg,
            longitude_deg: fix.longitude_deg,
            altitude_m: fix.altitude_m,
            position_covariance: [var(0), 0.0, 0.0, 0.0, var(1), 0.0, 0.0, 0.0, var(2)],
            position_covariance_type: COVARIANCE_TYPE_DIAGONAL_KNOWN,
        }
    }
}

fn drift_sigma(p: &GpsParams) -> [f64; 3] {
    [
        p.horizontal_drift_m,
        p.horizontal_drift_m,
        p.vertical_drift_m,
    ]
}
