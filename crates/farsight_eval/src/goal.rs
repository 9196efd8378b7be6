//! One sample of Table II's goal-conditioned task: the privileged path from the start, and the local plan to
//! any chosen heading judged against it.

use farsight_fmm::Grid;

use crate::path::{heading_error, modified_hausdorff, truncate_to_radius};
use crate::planner::{LocalPlanner, PlanError};

/// How a chosen heading's local plan compares with the privileged path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathOutcome {
    /// Between where the two paths leave the disc [rad].
    pub heading_error: f64,
    /// Modified Hausdorff Distance over the disc [m].
    pub mhd: f64,
}

/// The disc of radius H around a start, and the privileged path to a distant goal.
#[derive(Debug, Clone)]
pub struct GoalTask {
    planner: LocalPlanner,
    start: [f64; 2],
    horizon: f64,
    global: Vec<[f64; 2]>,
    /// `global` up to where it leaves the disc.
    truncated: Vec<[f64; 2]>,
}

impl GoalTask {
    /// `global` runs from `start` (metres on `grid`) to the goal over the whole map; the local plans see
    /// `traversability` within `horizon` of the start only (see [`LocalPlanner::new`]).
    pub fn new(
        grid: &Grid,
        traversability: &[f32],
        start: [f64; 2],
        global: Vec<[f64; 2]>,
        horizon: f64,
    ) -> Result<Self, PlanError> {
        let planner = LocalPlanner::new(grid, traversability, start, horizon)?;
        let truncated = truncate_to_radius(&global, start, horizon)
            .expect("the planner accepted the radius")
            .path;
        Ok(Self {
            planner,
            start,
            horizon,
            global,
            truncated,
        })
    }

    /// The local plan to `heading` (in the grid's frame) against the privileged path; `None` when there is no
    /// plan or a path does not reach the circle.
    pub fn judge(&self, heading: f64) -> Option<PathOutcome> {
        let local = self.planner.plan(heading).ok()?.path;
        Some(PathOutcome {
            heading_error: heading_error(&local, &self.global, self.start, self.horizon).ok()?,
            mhd: modified_hausdorff(&local, &self.truncated).ok()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_open_ground_the_global_heading_has_no_error_and_the_opposite_one_pi() {
        let grid = Grid::new(81, 81, 0.5).unwrap();
        let open = vec![1.0f32; grid.cells()];
        let start = [20.0, 20.0];
        // Straight east, 30 m: it leaves the 10 m disc at (30, 20).
        let global: Vec<[f64; 2]> = (0..=60)
            .map(|i| [20.0 + 0.5 * f64::from(i), 20.0])
            .collect();
        let task = GoalTask::new(&grid, &open, start, global, 10.0).unwrap();
        let ahead = task.judge(0.0).unwrap();
        assert!(ahead.heading_error < 0.02, "{ahead:?}");
        assert!(ahead.mhd < 0.3, "{ahead:?}");
        let behind = task.judge(std::f64::consts::PI).unwrap();
        assert!(
            (behind.heading_error - std::f64::consts::PI).abs() < 0.02,
            "{behind:?}"
        );
        assert!(behind.mhd > 4.0, "{behind:?}");
        // A global path that never leaves the disc has no heading error.
        let short = GoalTask::new(&grid, &open, start, vec![start, [25.0, 20.0]], 10.0).unwrap();
        assert_eq!(short.judge(0.0), None);
        assert!(GoalTask::new(&grid, &open, [-5.0, 0.0], vec![[0.0, 0.0]], 10.0).is_err());
    }
}
