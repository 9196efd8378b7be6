//! salon_costmap's parameters (`params/salon_costmap.yaml`).

use farsight_node::{Invalid, NodeParams, ensure};
use serde::{Deserialize, Serialize};

/// A sensor mount in base_link: translation [m] and ROS static-transform roll, pitch, yaw [rad].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MountParams {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SalonParams {
    /// Costmap and occupancy mirror rate (wall clock) [Hz].
    pub publish_hz: f64,
    /// viking_sim's lockstep: publish once per FeatureMap (per camera frame) right after taking it in,
    /// instead of on the `publish_hz` timer, so the map the controller waits for holds that frame.
    pub lockstep: bool,
    /// The map: `map_cells`² cells of `resolution` m, centred on the vehicle, in `odom_frame`.
    pub map_cells: i64,
    pub resolution: f64,
    pub odom_frame: String,
    /// camera_link (x forward, y left, z up) in base_link; the optical frame is z forward, x right, y down.
    pub camera_mount: MountParams,
    pub lidar_mount: MountParams,
    /// Weight of a new scan's per-cell mean descriptor in the exponential moving average (1 = replace).
    pub ema_alpha: f64,
    /// A FeatureMap is used for scans at most this far from its stamp [s].
    pub max_feature_age_s: f64,
    /// Odometry kept for pose look-ups [s]; a stamp farther than `max_pose_gap_s` from every pose is dropped.
    pub pose_buffer_s: f64,
    pub max_pose_gap_s: f64,
    /// Points higher than this above base_link are overhead (canopy): neither features nor obstacles [m].
    pub clearance_height_m: f64,
    /// A cell whose LiDAR heights span more than this (max − min) is lethal [m].
    pub step_threshold_m: f64,
    /// Cosine k-means: clusters (descriptor length), features collected before the one fit, iterations, seed.
    pub clusters: i64,
    pub kmeans_samples: i64,
    pub kmeans_iterations: i64,
    pub kmeans_seed: i64,
    /// IMU window [s] (1 s at 100 Hz = 100 samples) and Welch segment length (samples; overlap is half).
    pub imu_rate_hz: f64,
    pub imu_window_s: f64,
    pub welch_nperseg: i64,
    /// Vibration cost = min(1, sqrt(Σ weight·band power) / `vibration_scale`), in m/s² RMS.
    pub vibration_scale: f64,
    /// Tyre cells are labelled while |speed| exceeds this [m/s], once every `label_period_s`.
    pub min_label_speed: f64,
    pub label_period_s: f64,
    pub wheelbase_m: f64,
    pub track_m: f64,
    /// The GP: buffer capacity, RBF lengthscale (descriptor units), signal and noise variance.
    pub buffer_size: i64,
    pub gp_lengthscale: f64,
    pub gp_signal_variance: f64,
    pub gp_noise_variance: f64,
    /// Samples needed before the GP is used; fewer: known cells get `unknown_cost`.
    pub gp_min_samples: i64,
    /// Cells re-predicted per update at most: first those whose descriptor changed, then those predicted by an
    /// older GP, round-robin (bounds the update time; a full 200×200 map refreshes in 27 updates).
    pub predict_budget: i64,
    /// Cost of a known cell = mean + risk·std (clamped to [0,1]).
    pub risk: f64,
    /// Cost of cells without features, in [0,1]; negative = NaN (unknown; −1 in the occupancy mirror).
    pub unknown_cost: f64,
}

impl Default for SalonParams {
    fn default() -> Self {
        Self {
            publish_hz: 5.0,
            lockstep: false,
            map_cells: 200,
            resolution: 0.5,
            odom_frame: "odom".into(),
            camera_mount: MountParams {
                x: 1.5,
                y: 0.0,
                z: 1.6,
                roll: 0.0,
                pitch: 0.1,
                yaw: 0.0,
            },
            lidar_mount: MountParams {
                x: 1.0,
                y: 0.0,
                z: 1.95,
                roll: 0.0,
                pitch: 0.0,
                yaw: 0.0,
            },
            ema_alpha: 0.3,
            max_feature_age_s: 0.25,
            pose_buffer_s: 2.0,
            max_pose_gap_s: 0.1,
            clearance_height_m: 2.5,
            step_threshold_m: 0.5,
            clusters: 16,
            kmeans_samples: 2048,
            kmeans_iterations: 30,
            kmeans_seed: 7,
            imu_rate_hz: 100.0,
            imu_window_s: 1.0,
            welch_nperseg: 50,
            vibration_scale: 3.0,
            min_label_speed: 0.3,
            label_period_s: 0.5,
            wheelbase_m: 3.0,
            track_m: 1.44,
            buffer_size: 400,
            gp_lengthscale: 0.3,
            gp_signal_variance: 0.1,
            gp_noise_variance: 0.005,
            gp_min_samples: 10,
            predict_budget: 1500,
            risk: 0.5,
            unknown_cost: -1.0,
        }
    }
}

fn mount(prefix: &str, m: &MountParams) -> Result<(), Invalid> {
    for (name, v) in [
        ("x", m.x),
        ("y", m.y),
        ("z", m.z),
        ("roll", m.roll),
        ("pitch", m.pitch),
        ("yaw", m.yaw),
    ] {
        ensure(
            v.is_finite(),
            &format!("{prefix}.{name}"),
            "a finite number",
        )?;
    }
    Ok(())
}

impl NodeParams for SalonParams {
    fn validate(&self) -> Result<(), Invalid> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        ensure(
            positive(self.publish_hz) && self.publish_hz <= 100.0,
            "publish_hz",
            "(0, 100] Hz",
        )?;
        ensure(
            (2..=2000).contains(&self.map_cells),
            "map_cells",
            "2..=2000",
        )?;
        ensure(positive(self.resolution), "resolution", "a cell size > 0 m")?;
        ensure(!self.odom_frame.is_empty(), "odom_frame", "a frame id")?;
        mount("camera_mount", &self.camera_mount)?;
        mount("lidar_mount", &self.lidar_mount)?;
        ensure(
            self.ema_alpha > 0.0 && self.ema_alpha <= 1.0,
            "ema_alpha",
            "(0, 1]",
        )?;
        ensure(
            positive(self.max_feature_age_s),
            "max_feature_age_s",
            "> 0 s",
        )?;
        ensure(positive(self.pose_buffer_s), "pose_buffer_s", "> 0 s")?;
        ensure(
            positive(self.max_pose_gap_s) && self.max_pose_gap_s <= self.pose_buffer_s,
            "max_pose_gap_s",
            "> 0 s and at most pose_buffer_s",
        )?;
        ensure(
            self.clearance_height_m.is_finite(),
            "clearance_height_m",
            "a finite height in m",
        )?;
        ensure(positive(self.step_threshold_m), "step_threshold_m", "> 0 m")?;
        ensure((1..=256).contains(&self.clusters), "clusters", "1..=256")?;
        ensure(
            self.kmeans_samples >= self.clusters && self.kmeans_samples <= 1_000_000,
            "kmeans_samples",
            "at least `clusters`, at most 1000000",
        )?;
        ensure(
            (1..=1000).contains(&self.kmeans_iterations),
            "kmeans_iterations",
            "1..=1000",
        )?;
        ensure(self.kmeans_seed >= 0, "kmeans_seed", ">= 0")?;
        ensure(
            positive(self.imu_rate_hz),
            "imu_rate_hz",
            "> 0 Hz (the IMU's sample rate)",
        )?;
        let window = (self.imu_window_s * self.imu_rate_hz).round();
        ensure(
            positive(self.imu_window_s) && (4.0..=100_000.0).contains(&window),
            "imu_window_s",
            "> 0 s, 4 to 100000 IMU samples long",
        )?;
        ensure(
            self.welch_nperseg >= 4 && self.welch_nperseg as f64 <= window,
            "welch_nperseg",
            "4 samples up to the window's length (imu_window_s·imu_rate_hz)",
        )?;
        ensure(
            positive(self.vibration_scale),
            "vibration_scale",
            "> 0 m/s²",
        )?;
        ensure(
            self.min_label_speed.is_finite() && self.min_label_speed >= 0.0,
            "min_label_speed",
            ">= 0 m/s",
        )?;
        ensure(positive(self.label_period_s), "label_period_s", "> 0 s")?;
        ensure(positive(self.wheelbase_m), "wheelbase_m", "> 0 m")?;
        ensure(positive(self.track_m), "track_m", "> 0 m")?;
        ensure(
            (2..=5000).contains(&self.buffer_size),
            "buffer_size",
            "2..=5000",
        )?;
        ensure(positive(self.gp_lengthscale), "gp_lengthscale", "> 0")?;
        ensure(
            positive(self.gp_signal_variance),
            "gp_signal_variance",
            "> 0",
        )?;
        ensure(
            positive(self.gp_noise_variance),
            "gp_noise_variance",
            "> 0 (keeps the Cholesky factor well conditioned)",
        )?;
        ensure(
            self.gp_min_samples >= 1 && self.gp_min_samples <= self.buffer_size,
            "gp_min_samples",
            "1 up to buffer_size",
        )?;
        ensure(
            (1..=4_000_000).contains(&self.predict_budget),
            "predict_budget",
            "1..=4000000 cells",
        )?;
        ensure(
            self.risk.is_finite() && self.risk >= 0.0,
            "risk",
            ">= 0 standard deviations",
        )?;
        ensure(
            self.unknown_cost.is_finite() && self.unknown_cost <= 1.0,
            "unknown_cost",
            "a cost in [0,1], or negative for NaN (unknown)",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_node::params::{ParamTable, Source, read_param_file};

    #[test]
    fn defaults_are_valid_and_each_bad_value_names_its_key() {
        SalonParams::default().validate().unwrap();
        let cases: [(&str, SalonParams); 6] = [
            (
                "resolution",
                SalonParams {
                    resolution: 0.0,
                    ..Default::default()
                },
            ),
            (
                "welch_nperseg",
                SalonParams {
                    welch_nperseg: 101,
                    ..Default::default()
                },
            ),
            (
                "camera_mount.pitch",
                SalonParams {
                    camera_mount: MountParams {
                        pitch: f64::NAN,
                        ..SalonParams::default().camera_mount
                    },
                    ..Default::default()
                },
            ),
            (
                "gp_min_samples",
                SalonParams {
                    gp_min_samples: 401,
                    ..Default::default()
                },
            ),
            (
                "unknown_cost",
                SalonParams {
                    unknown_cost: 1.5,
                    ..Default::default()
                },
            ),
            (
                "ema_alpha",
                SalonParams {
                    ema_alpha: 0.0,
                    ..Default::default()
                },
            ),
        ];
        for (key, params) in cases {
            assert_eq!(params.validate().unwrap_err().key, key);
        }
    }

    #[test]
    fn the_shipped_parameter_file_holds_the_defaults() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../params/salon_costmap.yaml");
        let mut table = ParamTable::defaults::<SalonParams>();
        for (key, value) in read_param_file(&file, "/salon_costmap").unwrap() {
            table
                .set("/salon_costmap", &key, value, Source::File(file.clone()))
                .unwrap();
        }
        assert_eq!(
            table.build::<SalonParams>().unwrap(),
            SalonParams::default()
        );
    }
}
