//! Simulated sensors over a [`farsight_world::World`]: the pinhole camera rendered on the CPU and a
//! VLP-32C-like LiDAR. Pure functions of a pose and a world: no ROS, no I/O, no randomness, so the same
//! inputs give the same pixels and points on any number of threads.
//!
//! Both sensors cast rays through one [`Scene`], so that what the LiDAR hits is what the camera shows.
//!
//! ```no_run
//! # fn demo(world: farsight_world::World) {
//! use farsight_sensors::{Camera, Intrinsics, Lidar, Pose, Scene};
//! let scene = Scene::new(world);
//! let camera = Camera { intrinsics: Intrinsics::tartan_drive().downscaled(2), ..Camera::default() };
//! let vehicle = Pose::new(10.0, 20.0, 0.0, 0.0, 0.0, 0.3); // base_link at ground level
//! let frame = camera.render(&scene, &vehicle);
//! let points = Lidar::default().scan(&scene, &vehicle);
//! # }
//! ```

mod camera;
mod lidar;
mod light;
mod noise;
mod pose;
mod scene;

pub use camera::{Camera, Frame, Intrinsics, Lighting, PixelHit};
pub use lidar::{Lidar, LidarConfig, LidarPoint, POINT_STEP, point_cloud2};
pub use pose::Pose;
pub use scene::{Hit, HitKind, Scene, crown_half_height};
