//! The simulated Yamaha Viking and its proprioceptive sensors, as a pure library: the world, drive commands and
//! times go in; the vehicle state, events and sensor readings come out. No ROS, no I/O, no wall clock, and
//! every random number comes from a seeded stream, so a replay of the same commands is bit-identical.
//!
//! - [`Vehicle`]: kinematic bicycle behind a drive-by-wire bridge (limits, rate limit, actuator lags, command
//!   watchdog), its body on the ground under its four wheels; map edges and lethal ground are [`VehicleEvent`]s.
//! - [`Imu`], [`Gps`], [`OdometryParams::reading`]: `sensor_msgs/Imu`, `sensor_msgs/NavSatFix` and
//!   `nav_msgs/Odometry` content from a [`VehicleState`].
//! - [`geodesy`]: WGS84 geodetic ↔ ECEF ↔ ENU, usable on its own (GPS goals, registration of drive logs).
//!
//! A simulator loop advances the vehicle to each sensor's next sample time and samples it there:
//!
//! ```
//! # use farsight_world::{GeoOrigin, Grid, Material, TreeIndex, World};
//! # use std::time::Duration;
//! use farsight_vehicle::{DriveCommand, Imu, ImuParams, Pose2, Vehicle, VehicleParams};
//! # let world = World {
//! #     heights: Grid::filled(100, 100, 1.0, [0.0, 0.0], 0.0f32),
//! #     materials: Grid::filled(100, 100, 1.0, [0.0, 0.0], Material::ShortGrass),
//! #     trees: TreeIndex::new(vec![], [0.0, 0.0], [100.0, 100.0], 10.0),
//! #     origin: GeoOrigin { latitude_deg: 45.0, longitude_deg: 7.0, altitude_m: 300.0 },
//! # };
//! let start = Pose2 { x: 10.0, y: 50.0, yaw: 0.0 };
//! let mut viking = Vehicle::new(VehicleParams::default(), &world, start, Duration::ZERO).unwrap();
//! let mut imu = Imu::new(ImuParams::default(), 7).unwrap();
//! let cmd = DriveCommand { speed: 3.0, steering_angle: 0.1, ..Default::default() };
//! for tick in 1..=200u32 {
//!     let now = imu.period() * tick;
//!     viking.command(cmd, now).unwrap();
//!     for event in viking.advance_to(&world, now) {
//!         println!("{event:?}");
//!     }
//!     let reading = imu.sample(viking.state());
//!     assert_eq!(reading.stamp, now);
//! }
//! assert!(viking.state().speed > 2.5);
//! ```

pub mod geodesy;
mod gps;
mod imu;
mod noise;
mod odometry;
mod params;
mod vehicle;

pub use gps::{
    COVARIANCE_TYPE_DIAGONAL_KNOWN, FixStatus, Gps, GpsParams, NavSatFixReading, SERVICE_GPS,
};
pub use imu::{Imu, ImuParams, ImuReading, Mount, VibrationBand};
pub use odometry::{OdometryParams, OdometryReading};
pub use params::{InvalidParam, InvalidParams};
pub use vehicle::{
    DriveCommand, EventKind, GRAVITY, Lethal, Pose2, Vehicle, VehicleError, VehicleEvent,
    VehicleParams, VehicleState,
};
