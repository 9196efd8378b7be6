//! One sample of Table II's goal-conditioned task: the privileged path from the start, and the local plan to
//! any chosen heading judged against it.

use farsight_fmm::{Grid, TravelTime};

use crate::path::{heading_error, modified_hausdorff, truncate_to_radius};
use crate::planner::{LocalPlanner, PlanError};

/// How a chosen heading's local plan compares with the privileged path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathOutcome {
    /// Between where the two paths leave the disc [rad].
    pub heading_error: f64,
    /// Modified Hausdorff Distance over the disc [m].
    pub mhd: f64,
    /// The cost of going this way rather than the optimal way (eq. 2 of the paper, with the true map): the
    /// local plan's cost plus the true cost-to-go from where it leaves the disc, minus the cost-to-go from the
    /// start [m of fully traversable ground]. A heading that differs from the privileged path's but leads as
    /// well to the goal costs nothing here, while it counts fully in the heading error.
    pub regret: f64,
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

    /// The local plan to `heading` (in the grid's frame) against the privileged path, `to_goal` the true
    /// arrival times from the goal over the whole grid; `None` when there is no plan, a path does not reach the
    /// circle, or the plan's end has no way to the goal.
    pub fn judge(&self, heading: f64, to_goal: &TravelTime) -> Option<PathOutcome> {
        let plan = self.planner.plan(heading).ok()?;
        let cost_to_go = |p: [f64; 2]| {
            let grid = to_goal.grid();
            let dx = grid.cell_size();
            let (c, r) = ((p[0] / dx).round(), (p[1] / dx).round());
            let inside =
                c >= 0.0 && r >= 0.0 && (c as usize) < grid.width() && (r as usize) < grid.height();
            let t = inside.then(|| to_goal.times()[r as usize * grid.width() + c as usize])?;
            t.is_finite().then_some(t)
        };
        let regret = plan.cost + cost_to_go(plan.target)? - cost_to_go(self.start)?;
        Some(PathOutcome {
            heading_error: heading_error(&plan.path, &self.global, self.start, self.horizon)
                .ok()?,
            mhd: modified_hausdorff(&plan.path, &self.truncated).ok()?,
            regret: regret.is_finite().then_some(regret)?,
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
        // The goal 30 m east: on open ground its cost-to-go is the distance.
        let to_goal = farsight_fmm::travel_time_from_point(
            &grid,
            &vec![1.0; grid.cells()],
            farsight_fmm::Point { x: 30.0, y: 20.0 },
        )
        .unwrap();
        let ahead = task.judge(0.0, &to_goal).unwrap();
        assert!(ahead.heading_error < 0.02, "{ahead:?}");
        assert!(ahead.mhd < 0.3, "{ahead:?}");
        // Straight at the goal costs nothing but the plan's uncounted last 1.5 cells and the rounding of its
        // start to a cell: up to 2 m less, the same for every heading.
        assert!(ahead.regret.abs() < 2.0, "{ahead:?}");
        let behind = task.judge(std::f64::consts::PI, &to_goal).unwrap();
        assert!(
            (behind.heading_error - std::f64::consts::PI).abs() < 0.02,
            "{behind:?}"
        );
        assert!(behind.mhd > 4.0, "{behind:?}");
        // 10 m away and 20 m back: the detour costs twice the radius (less the same uncounted part).
        assert!((behind.regret - 20.0).abs() < 2.0, "{behind:?}");
        // A global path that never leaves the disc has no heading error.
        let short = GoalTask::new(&grid, &open, start, vec![start, [25.0, 20.0]], 10.0).unwrap();
        assert_eq!(short.judge(0.0, &to_goal), None);
        assert!(GoalTask::new(&grid, &open, [-5.0, 0.0], vec![[0.0, 0.0]], 10.0).is_err());
    }
}
