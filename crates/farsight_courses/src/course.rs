//! Course files: where the world comes from, where the vehicle starts, where it must go and how long it has.

use std::path::{Path, PathBuf};

pub use farsight_world::Pose2;
use farsight_world::dem::{DemOptions, load_world};
use farsight_world::{World, WorldParams, generate};
use serde::{Deserialize, Serialize};

/// The paper's goal radius.
pub const DEFAULT_GOAL_TOLERANCE_M: f64 = 5.0;

/// The speed the vehicle is meant to drive at, which course time limits are set from [m/s].
pub const TARGET_SPEED_MPS: f64 = 4.0;

/// The time limit of a course whose optimal path is `optimal_length_m` long [s]: three times the optimal
/// path's time at [`TARGET_SPEED_MPS`], so that the limit never ends a drive that is still making progress,
/// rounded up to 10 s, and a minute for the operator.
pub fn time_limit_s(optimal_length_m: f64) -> f64 {
    (3.0 * optimal_length_m / TARGET_SPEED_MPS / 10.0).ceil() * 10.0 + 60.0
}

/// A goal position in ENU.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Point2 {
    pub x: f64,
    pub y: f64,
}

/// Where a course's world comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum WorldSource {
    /// `farsight_world`'s generator with its parameters (seed included; every key optional).
    Procedural(WorldParams),
    /// A real elevation model (`.asc`, `.tif`) and how to make a world of it (the aerial image among the
    /// options); relative paths are resolved against the course file's folder by [`Course::load`].
    Dem {
        path: PathBuf,
        #[serde(default)]
        options: DemOptions,
    },
}

/// One evaluation course.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Course {
    pub name: String,
    pub world: WorldSource,
    pub start: Pose2,
    pub goal: Point2,
    /// The episode ends unfinished after this long, operator time included.
    pub time_limit_s: f64,
    #[serde(default = "default_tolerance")]
    pub goal_tolerance_m: f64,
}

fn default_tolerance() -> f64 {
    DEFAULT_GOAL_TOLERANCE_M
}

/// A course file that cannot be used, naming the file and, where it is one key's fault, the key.
#[derive(Debug, thiserror::Error)]
pub enum CourseError {
    #[error("{}: cannot read: {source}", file.display())]
    Read {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {message}", file.display())]
    Parse { file: PathBuf, message: String },
    #[error("{name}: the world cannot be made: {message}")]
    World { name: String, message: String },
    #[error("{}: key `{key}`: {message}", file.display())]
    Invalid {
        file: PathBuf,
        key: &'static str,
        message: String,
    },
}

impl Course {
    /// Reads and checks a course file; a DEM's relative paths become relative to the file's folder.
    pub fn load(file: &Path) -> Result<Self, CourseError> {
        let text = std::fs::read_to_string(file).map_err(|source| CourseError::Read {
            file: file.to_owned(),
            source,
        })?;
        let mut course = Self::parse(&text, file)?;
        if let WorldSource::Dem { path, options } = &mut course.world {
            let dir = file.parent().unwrap_or(Path::new(""));
            *path = dir.join(&*path);
            if let Some(a) = &mut options.aerial {
                *a = dir.join(&*a);
            }
        }
        Ok(course)
    }

    /// Parses and checks course YAML; `file` only names the source in errors.
    pub fn parse(text: &str, file: &Path) -> Result<Self, CourseError> {
        let course: Course = serde_saphyr::from_str(text).map_err(|e| CourseError::Parse {
            file: file.to_owned(),
            message: e.to_string(),
        })?;
        let invalid = |key, message: &str| CourseError::Invalid {
            file: file.to_owned(),
            key,
            message: message.to_owned(),
        };
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if course.name.trim().is_empty() {
            return Err(invalid("name", "must not be empty"));
        }
        if !finite(&[course.start.x, course.start.y, course.start.yaw]) {
            return Err(invalid("start", "x, y and yaw must be finite"));
        }
        if !finite(&[course.goal.x, course.goal.y]) {
            return Err(invalid("goal", "x and y must be finite"));
        }
        if !(course.time_limit_s > 0.0 && course.time_limit_s.is_finite()) {
            return Err(invalid(
                "time_limit_s",
                "must be a positive number of seconds",
            ));
        }
        if !(course.goal_tolerance_m > 0.0 && course.goal_tolerance_m.is_finite()) {
            return Err(invalid(
                "goal_tolerance_m",
                "must be a positive number of metres",
            ));
        }
        Ok(course)
    }

    /// As YAML, in the form [`Course::parse`] reads.
    pub fn to_yaml(&self) -> String {
        serde_saphyr::to_string(self).expect("a course always serialises")
    }

    /// Makes the course's world.
    pub fn world(&self) -> Result<World, CourseError> {
        let fail = |message: String| CourseError::World {
            name: self.name.clone(),
            message,
        };
        match &self.world {
            WorldSource::Procedural(params) => generate(params)
                .map(|g| g.world)
                .map_err(|e| fail(e.to_string())),
            WorldSource::Dem { path, options } => {
                load_world(path, options).map_err(|e| fail(e.to_string()))
            }
        }
    }

    /// Slopes steeper than this are lethal, as the world was made with.
    pub fn lethal_slope_rad(&self) -> f64 {
        match &self.world {
            WorldSource::Procedural(params) => params.lethal_slope_rad,
            WorldSource::Dem { options, .. } => options.lethal_slope_rad,
        }
    }

    /// Straight-line distance from start to goal [m].
    pub fn straight_distance_m(&self) -> f64 {
        (self.goal.x - self.start.x).hypot(self.goal.y - self.start.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "
name: lake_fork
world:
  procedural:
    seed: 42
    size_m: [600, 400]
start: { x: 10.0, y: -20.0, yaw: 1.57 }
goal: { x: 200.0, y: 150.0 }
time_limit_s: 300
";

    #[test]
    fn parses_defaults_and_round_trips() {
        let c = Course::parse(GOOD, Path::new("c.yaml")).unwrap();
        assert_eq!(c.goal_tolerance_m, DEFAULT_GOAL_TOLERANCE_M);
        assert_eq!(c.start.yaw, 1.57);
        let WorldSource::Procedural(params) = &c.world else {
            panic!("{:?}", c.world)
        };
        assert_eq!((params.seed, params.size_m), (42, [600.0, 400.0]));
        assert_eq!(params.trail_width_m, WorldParams::default().trail_width_m);
        assert_eq!(Course::parse(&c.to_yaml(), Path::new("c.yaml")).unwrap(), c);
    }

    #[test]
    fn time_limit_is_three_optimal_drives_rounded_up_and_a_minute() {
        // 301 m at 4 m/s is 75.25 s; three times that is 225.75 s, rounded up to 230 s, and 60 s.
        assert_eq!(time_limit_s(301.0), 290.0);
        // 400 m: 300 s exactly, not rounded up further.
        assert_eq!(time_limit_s(400.0), 360.0);
    }

    #[test]
    fn errors_name_the_file_and_the_key() {
        let missing = GOOD.replace("goal: { x: 200.0, y: 150.0 }\n", "");
        let e = Course::parse(&missing, Path::new("courses/a.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("courses/a.yaml") && e.contains("goal"), "{e}");
        let typo = GOOD.replace("time_limit_s: 300", "time_limit: 300");
        let e = Course::parse(&typo, Path::new("b.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("b.yaml") && e.contains("time_limit"), "{e}");
        // The generator's own keys are checked too.
        let world_typo = GOOD.replace("size_m:", "size:");
        let e = Course::parse(&world_typo, Path::new("d.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("d.yaml") && e.contains("size"), "{e}");
        let negative = GOOD.replace("time_limit_s: 300", "time_limit_s: -1");
        let e = Course::parse(&negative, Path::new("c.yaml"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "c.yaml: key `time_limit_s`: must be a positive number of seconds"
        );
    }

    #[test]
    fn dem_paths_are_relative_to_the_course_file_and_load() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("dem")).unwrap();
        // A 10 × 10 raster of 30 m cells, a plane rising 1 m per cell eastwards.
        let mut asc = String::from("ncols 10\nnrows 10\nxllcorner 0\nyllcorner 0\ncellsize 30\n");
        for _ in 0..10 {
            let row: Vec<String> = (0..10).map(|c| c.to_string()).collect();
            asc += &(row.join(" ") + "\n");
        }
        std::fs::write(dir.path().join("dem/a.asc"), asc).unwrap();
        let file = dir.path().join("dem.yaml");
        let yaml = GOOD.replace(
            "  procedural:\n    seed: 42\n    size_m: [600, 400]\n",
            "  dem:\n    path: dem/a.asc\n    options:\n      size_m: [200, 200]\n      \
             origin: { latitude_deg: 40.0, longitude_deg: -80.0, altitude_m: 0 }\n",
        );
        std::fs::write(&file, &yaml).unwrap();
        let c = Course::load(&file).unwrap();
        let WorldSource::Dem { path, options } = &c.world else {
            panic!("{:?}", c.world)
        };
        assert_eq!(*path, dir.path().join("dem/a.asc"));
        assert_eq!(options.size_m, Some([200.0, 200.0]));
        let world = c.world().unwrap();
        assert_eq!(world.materials.size_m(), [200.0, 200.0]);
        let with_aerial = yaml.replace("      size_m", "      aerial: a.tif\n      size_m");
        std::fs::write(&file, with_aerial).unwrap();
        let WorldSource::Dem { options, .. } = Course::load(&file).unwrap().world else {
            unreachable!()
        };
        assert_eq!(options.aerial, Some(dir.path().join("a.tif")));
        let e = Course::load(&dir.path().join("nope.yaml")).unwrap_err();
        assert!(e.to_string().contains("nope.yaml: cannot read"), "{e}");
    }
}
