//! Where the demonstrations go: random trail starts and goals a few hundred metres away that the expert can
//! reach on the true cost.

use farsight_courses::{CostToGo, PlanError, planner};
use farsight_world::{GeneratedWorld, Grid, Pose2};
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

/// One demonstration: start pose, goal, and the optimal path's length.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Drive {
    pub start: Pose2,
    pub goal: [f64; 2],
    pub optimal_length_m: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum DriveError {
    #[error("found only {found} of {wanted} drives between {min_m} and {max_m} m in {tries} tries")]
    TooFew {
        found: usize,
        wanted: usize,
        min_m: f64,
        max_m: f64,
        tries: usize,
    },
    #[error("the world has no trails to start on")]
    NoTrails,
    #[error("{0}")]
    Plan(#[from] PlanError),
}

/// Keeps goals and starts this far inside the map, so the cameras see terrain and not the world's edge.
const MARGIN_M: f64 = 40.0;

/// `count` drives whose goals lie `min_m..max_m` from their starts (straight line); `cost` is the inflated
/// true cost the expert plans on. Each is returned with its cost-to-go field.
pub fn pick_drives(
    generated: &GeneratedWorld,
    cost: &Grid<f32>,
    count: usize,
    min_m: f64,
    max_m: f64,
    seed: u64,
) -> Result<Vec<(Drive, CostToGo)>, DriveError> {
    let trails = &generated.trails.trails;
    if trails.is_empty() {
        return Err(DriveError::NoTrails);
    }
    let [w, h] = cost.size_m();
    let [x0, y0] = cost.origin;
    let inside = |p: [f64; 2]| {
        p[0] > x0 + MARGIN_M
            && p[0] < x0 + w - MARGIN_M
            && p[1] > y0 + MARGIN_M
            && p[1] < y0 + h - MARGIN_M
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut drives: Vec<(Drive, CostToGo)> = Vec::new();
    let tries = 50 * count.max(1);
    for _ in 0..tries {
        if drives.len() == count {
            break;
        }
        let trail = &trails[rng.random_range(0..trails.len())];
        let start = trail.point_at(rng.random::<f64>() * trail.length_m());
        let angle = rng.random::<f64>() * std::f64::consts::TAU;
        let distance = min_m + rng.random::<f64>() * (max_m - min_m);
        let goal = [
            start[0] + distance * angle.cos(),
            start[1] + distance * angle.sin(),
        ];
        let lethal = |p: [f64; 2]| cost.at(p[0], p[1]).is_none_or(|c| planner::is_lethal(*c));
        if !inside(start) || !inside(goal) || lethal(start) || lethal(goal) {
            continue;
        }
        // Starts too close to an earlier one would repeat its images.
        if drives
            .iter()
            .any(|(d, _)| (d.start.x - start[0]).hypot(d.start.y - start[1]) < 30.0)
        {
            continue;
        }
        let field = CostToGo::from_goal(cost, goal, planner::DEFAULT_EPSILON)?;
        let Some(path) = field.path_from(start) else {
            continue;
        };
        // Facing along the route, as a driver who has just set off.
        let (ahead, _) = path.point_at(6.0);
        let yaw = (ahead[1] - start[1]).atan2(ahead[0] - start[0]);
        drives.push((
            Drive {
                start: Pose2 {
                    x: start[0],
                    y: start[1],
                    yaw,
                },
                goal,
                optimal_length_m: path.length_m,
            },
            field,
        ));
    }
    if drives.len() < count {
        return Err(DriveError::TooFew {
            found: drives.len(),
            wanted: count,
            min_m,
            max_m,
            tries,
        });
    }
    Ok(drives)
}
