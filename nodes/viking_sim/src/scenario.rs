//! Where the simulated Viking drives: a world and a start pose (and, from a course, a goal).

use std::path::Path;
use std::sync::Arc;

use farsight_courses::Course;
use farsight_world::{Pose2, World, WorldParams, generate};

#[derive(Debug, Clone)]
pub struct Scenario {
    pub world: Arc<World>,
    pub start: Pose2,
    pub goal: Option<[f64; 2]>,
    /// The course this scenario comes from, for judging the episode.
    pub course: Option<Course>,
}

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("world_seed {seed}: {reason}")]
    World { seed: u64, reason: String },
    #[error("world_seed {0}: the generated world has no trail to start on")]
    NoTrail(u64),
    #[error("course {0}")]
    Course(#[from] farsight_courses::CourseError),
}

impl Scenario {
    /// The world, start and goal of a course file (`courses/*.yaml`).
    pub fn course(file: &Path) -> Result<Self, ScenarioError> {
        let course = Course::load(file)?;
        let world = course.world()?;
        Ok(Self {
            world: Arc::new(world),
            start: course.start,
            goal: Some([course.goal.x, course.goal.y]),
            course: Some(course),
        })
    }

    /// A procedural world from `seed`, the vehicle on the trail nearest the map centre, facing along it.
    pub fn procedural(seed: u64) -> Result<Self, ScenarioError> {
        let params = WorldParams {
            seed,
            ..Default::default()
        };
        let generated = generate(&params).map_err(|e| ScenarioError::World {
            seed,
            reason: e.to_string(),
        })?;
        let [w, h] = generated.world.heights.size_m();
        let [x0, y0] = generated.world.heights.origin;
        let on = generated
            .trails
            .nearest(x0 + w / 2.0, y0 + h / 2.0)
            .ok_or(ScenarioError::NoTrail(seed))?;
        let trail = generated
            .trails
            .trail(on.trail)
            .ok_or(ScenarioError::NoTrail(seed))?;
        let ahead = trail.point_at(on.station_m + 2.0);
        let yaw = (ahead[1] - on.point[1]).atan2(ahead[0] - on.point[0]);
        Ok(Self {
            world: Arc::new(generated.world),
            start: Pose2 {
                x: on.point[0],
                y: on.point[1],
                yaw,
            },
            goal: None,
            course: None,
        })
    }
}
