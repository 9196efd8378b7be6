//! oracle_frontiers' parameters (`params/oracle_frontiers.yaml`). The label parameters default to what
//! `cargo xtask dataset` labels the evaluation datasets with (`farsight label` as crates/xtask/src/dataset.rs
//! runs it), which `farsight eval` reads back from each dataset.json; the bins and the mount to
//! affordance_head's as sim.launch.yaml runs it.

pub use affordance_head::CameraMount;
use affordance_head::params::validate_heading_bins;
use farsight_heading::{HeadingBins, Mount};
use farsight_node::{Invalid, NodeParams, ensure};
use farsight_vision::Fit;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OracleParams {
    /// The course file viking_sim drives (its world is the truth); required.
    pub course: String,
    /// Radius R of the goal circle [m].
    pub radius_m: f64,
    /// Cell size of the planning crop [m].
    pub cell_m: f64,
    /// Goals on the circle, at fixed angles from the vehicle's heading.
    pub goals: i64,
    /// Frontiers nearer than this [m] say nothing about a heading.
    pub min_distance_m: f64,
    /// K heading bins of equal width over [heading_min, heading_max) in base_link [rad].
    pub heading_bins: i64,
    pub heading_min: f64,
    pub heading_max: f64,
    pub camera_mount: CameraMount,
    /// The VFM's input [px] and fit (radio_features' input_width, input_height, fit): the field of view is
    /// the part of the image the model sees.
    pub input_width: i64,
    pub input_height: i64,
    pub fit: String,
    /// A frame whose newest odometry at or before its stamp is older than this has no pose [s].
    pub odom_max_age_s: f64,
    pub odom_frame: String,
    /// Frame of the heading scores and of the odometry's child.
    pub base_frame: String,
}

impl Default for OracleParams {
    fn default() -> Self {
        Self {
            course: String::new(),
            radius_m: 150.0,
            cell_m: 1.0,
            goals: 256,
            min_distance_m: 5.0,
            heading_bins: 128,
            heading_min: -std::f64::consts::FRAC_PI_2,
            heading_max: std::f64::consts::FRAC_PI_2,
            camera_mount: CameraMount {
                roll: 0.0,
                pitch: 0.1,
                yaw: 0.0,
            },
            input_width: 224,
            input_height: 126,
            fit: "crop".into(),
            odom_max_age_s: 0.2,
            odom_frame: "odom".into(),
            base_frame: "base_link".into(),
        }
    }
}

impl OracleParams {
    /// The heading bins, or what is wrong with them or the mount (affordance_head's rule).
    pub fn bins(&self) -> Result<HeadingBins, Invalid> {
        validate_heading_bins(
            self.heading_bins,
            self.heading_min,
            self.heading_max,
            &self.camera_mount,
        )
    }

    pub fn mount(&self) -> Mount {
        self.camera_mount.mount()
    }

    pub fn fit(&self) -> Fit {
        self.fit.parse().expect("validated")
    }
}

impl NodeParams for OracleParams {
    fn validate(&self) -> Result<(), Invalid> {
        ensure(
            !self.course.is_empty(),
            "course",
            "the course file viking_sim drives (e.g. courses/course_1.yaml)",
        )?;
        ensure(
            self.cell_m.is_finite() && self.cell_m > 0.0,
            "cell_m",
            "a cell size > 0 m",
        )?;
        ensure(
            self.radius_m.is_finite() && self.radius_m > 2.0 * self.cell_m,
            "radius_m",
            "a finite radius above twice cell_m",
        )?;
        ensure((1..=65536).contains(&self.goals), "goals", "1..=65536")?;
        ensure(
            self.min_distance_m.is_finite() && self.min_distance_m >= 0.0,
            "min_distance_m",
            "a distance >= 0 m",
        )?;
        self.bins()?;
        for (key, size) in [
            ("input_width", self.input_width),
            ("input_height", self.input_height),
        ] {
            ensure((1..=16384).contains(&size), key, "1..=16384 px")?;
        }
        ensure(self.fit.parse::<Fit>().is_ok(), "fit", "crop or pad")?;
        ensure(
            self.odom_max_age_s.is_finite() && self.odom_max_age_s > 0.0,
            "odom_max_age_s",
            "a time > 0 s",
        )?;
        ensure(!self.odom_frame.is_empty(), "odom_frame", "a frame id")?;
        ensure(!self.base_frame.is_empty(), "base_frame", "a frame id")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_node::params::{ParamTable, Source, read_param_file};
    use ros2_client::ParameterValue;

    #[test]
    fn a_course_is_required_and_the_rest_defaults_validly() {
        let missing = OracleParams::default().validate().unwrap_err();
        assert_eq!(missing.key, "course");
        let params = OracleParams {
            course: "courses/course_1.yaml".into(),
            ..Default::default()
        };
        params.validate().unwrap();
        let bad = OracleParams {
            radius_m: 1.5,
            ..params
        };
        assert_eq!(bad.validate().unwrap_err().key, "radius_m");
    }

    #[test]
    fn the_shipped_parameter_file_holds_the_defaults() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../params/oracle_frontiers.yaml");
        let mut table = ParamTable::defaults::<OracleParams>();
        for (key, value) in read_param_file(&file, "/oracle_frontiers").unwrap() {
            table
                .set("/oracle_frontiers", &key, value, Source::File(file.clone()))
                .unwrap();
        }
        // The file leaves the course to the launch, as the default does.
        let err = table.build::<OracleParams>().unwrap_err().to_string();
        assert!(err.contains("course"), "{err}");
        let course = ParameterValue::String("courses/course_1.yaml".into());
        table
            .set("/oracle_frontiers", "course", course, Source::CommandLine)
            .unwrap();
        assert_eq!(
            table.build::<OracleParams>().unwrap(),
            OracleParams {
                course: "courses/course_1.yaml".into(),
                ..Default::default()
            }
        );
    }
}
