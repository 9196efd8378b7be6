//! viking_sim's parameters (`params/viking_sim.yaml`).

use farsight_node::{Invalid, NodeParams, ensure};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimParams {
    /// Course file (world, start, goal); empty = a procedural world from `world_seed`, start at its centre.
    pub course: String,
    pub world_seed: i64,
    /// `realtime`, `fast` (`speed_factor` × real time, 0 = as fast as possible) or `lockstep` (the world
    /// advances only after the graph answered the last camera frame with a command).
    pub time_mode: String,
    pub speed_factor: f64,
    /// Physics step rate; every sensor rate must divide it.
    pub step_hz: i64,
    pub imu_hz: i64,
    pub odom_hz: i64,
    pub gps_hz: i64,
    /// 0 turns the camera off (and the LiDAR, for `lidar_hz`): the world then steps far faster.
    pub camera_hz: i64,
    pub lidar_hz: i64,
    /// Camera resolution: `1024x544` (TartanDrive 2.0), `512x272` or `256x136` (intrinsics scaled).
    pub camera: String,
    /// Lockstep: how long to wait for the graph's answer before counting it as no command [s, wall time].
    pub lockstep_timeout_s: f64,
    /// Seed of the sensor noise (IMU vibration, GPS).
    pub noise_seed: i64,
    /// Where a course's episode report (`<course>.json`, `<course>.png`) is written.
    pub report_dir: String,
    /// The report keeps a pose of the track every this many seconds of simulation time (0: every pose, at
    /// odom_hz); the closed-loop table keeps its drives in git at 0.5 s.
    pub report_every_s: f64,
    /// End the node when a course's episode is over (a launch with `on_exit: shutdown` then ends too).
    pub exit_after_episode: bool,
    /// Evaluation only (the closed loop's oracle rows): with each LiDAR scan, the true cost around the vehicle
    /// on `/oracle/costmap`, laid out as salon_costmap's map; on a course only.
    pub true_costmap: bool,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            course: String::new(),
            world_seed: 7,
            time_mode: "realtime".into(),
            speed_factor: 1.0,
            step_hz: 100,
            imu_hz: 100,
            odom_hz: 50,
            gps_hz: 10,
            camera_hz: 10,
            lidar_hz: 10,
            camera: "512x272".into(),
            lockstep_timeout_s: 10.0,
            noise_seed: 1,
            report_dir: "episodes".into(),
            report_every_s: 0.0,
            exit_after_episode: true,
            true_costmap: false,
        }
    }
}

pub const CAMERAS: [&str; 3] = ["1024x544", "512x272", "256x136"];

impl NodeParams for SimParams {
    fn validate(&self) -> Result<(), Invalid> {
        ensure(
            ["realtime", "fast", "lockstep"].contains(&self.time_mode.as_str()),
            "time_mode",
            "realtime, fast or lockstep",
        )?;
        // Bounded so that the wall time of a step (step / speed_factor) is a representable Duration.
        ensure(
            self.speed_factor == 0.0 || (1e-3..=1e6).contains(&self.speed_factor),
            "speed_factor",
            "0 (as fast as possible) or a factor in 1e-3..=1e6",
        )?;
        ensure(
            (10..=1000).contains(&self.step_hz),
            "step_hz",
            "10..=1000 Hz",
        )?;
        // The camera and the LiDAR may be off (0): a world without frames steps far faster, and a test can
        // stand for a dead sensor. Odometry, IMU and GPS are the vehicle's own.
        for (key, hz, may_be_off) in [
            ("imu_hz", self.imu_hz, false),
            ("odom_hz", self.odom_hz, false),
            ("gps_hz", self.gps_hz, false),
            ("camera_hz", self.camera_hz, true),
            ("lidar_hz", self.lidar_hz, true),
        ] {
            let divides = hz >= 1 && hz <= self.step_hz && self.step_hz % hz == 0;
            ensure(
                divides || (may_be_off && hz == 0),
                key,
                if may_be_off {
                    format!(
                        "0 (off) or a rate in Hz that divides step_hz = {}",
                        self.step_hz
                    )
                } else {
                    format!("a rate in Hz that divides step_hz = {}", self.step_hz)
                },
            )?;
        }
        ensure(
            CAMERAS.contains(&self.camera.as_str()),
            "camera",
            CAMERAS.join(", "),
        )?;
        ensure(
            self.lockstep_timeout_s > 0.0 && self.lockstep_timeout_s <= 3600.0,
            "lockstep_timeout_s",
            "a time in (0, 3600] s",
        )?;
        ensure(
            (0.0..=60.0).contains(&self.report_every_s),
            "report_every_s",
            "0 (every pose) or an interval in (0, 60] s",
        )?;
        ensure(
            self.world_seed >= 0 && self.noise_seed >= 0,
            "world_seed",
            "seeds >= 0",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_rates_must_divide_the_step() {
        SimParams::default().validate().unwrap();
        let bad = SimParams {
            camera_hz: 30,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "camera_hz");
        // The camera and the LiDAR may be off; the vehicle's own sensors may not.
        SimParams {
            camera_hz: 0,
            lidar_hz: 0,
            ..Default::default()
        }
        .validate()
        .unwrap();
        let off = SimParams {
            imu_hz: 0,
            ..Default::default()
        };
        assert_eq!(off.validate().unwrap_err().key, "imu_hz");
        // Values that validated once and then panicked turning into a Duration.
        for (key, bad) in [
            (
                "lockstep_timeout_s",
                SimParams {
                    lockstep_timeout_s: f64::INFINITY,
                    ..Default::default()
                },
            ),
            (
                "speed_factor",
                SimParams {
                    time_mode: "fast".into(),
                    speed_factor: 1e-300,
                    ..Default::default()
                },
            ),
            (
                "report_every_s",
                SimParams {
                    report_every_s: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "report_every_s",
                SimParams {
                    report_every_s: -0.5,
                    ..Default::default()
                },
            ),
        ] {
            assert_eq!(bad.validate().unwrap_err().key, key);
        }
        let bad = SimParams {
            time_mode: "slow".into(),
            ..Default::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().allowed,
            "realtime, fast or lockstep"
        );
    }

    #[test]
    fn the_shipped_parameter_file_holds_the_defaults() {
        use farsight_node::params::{ParamTable, Source, read_param_file};
        let file =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../params/viking_sim.yaml");
        let mut table = ParamTable::defaults::<SimParams>();
        for (key, value) in read_param_file(&file, "/viking_sim").unwrap() {
            table
                .set("/viking_sim", &key, value, Source::File(file.clone()))
                .unwrap();
        }
        assert_eq!(table.build::<SimParams>().unwrap(), SimParams::default());
    }
}
