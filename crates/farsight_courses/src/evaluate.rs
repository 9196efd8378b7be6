//! A course judged end to end: its world's true cost, the referee, and the expert's and both baselines'
//! episodes. A fair default course is one the expert drives cleanly and both baselines fail.

use farsight_world::{Grid, World, truth::true_cost};

use crate::course::Course;
use crate::drivers::{DriveParams, NearestTrail, Optimal, Straight, run_episode};
use crate::planner::PlanError;
use crate::protocol::{EpisodeReport, Outcome, ProtocolParams, Referee};
use crate::render::{TopDown, episode_figure};

#[derive(Debug, Clone)]
pub struct Evaluation {
    pub world: World,
    pub true_cost: Grid<f32>,
    pub referee: Referee,
    pub expert: EpisodeReport,
    pub straight: EpisodeReport,
    pub nearest_trail: EpisodeReport,
}

/// Whether an episode failed by the paper's measure: any intervention, or no arrival.
pub fn failed(report: &EpisodeReport) -> bool {
    !report.interventions.is_empty() || report.outcome != Outcome::Goal
}

impl Evaluation {
    /// Judges `course` in `world` (already made from the course's source) with slopes above
    /// `lethal_slope_rad` lethal.
    pub fn run(
        course: &Course,
        world: World,
        lethal_slope_rad: f64,
        params: ProtocolParams,
    ) -> Result<Self, PlanError> {
        let cost = true_cost(&world, lethal_slope_rad);
        let referee = Referee::new(course, &cost, params)?;
        let drive = DriveParams::default();
        let goal = [course.goal.x, course.goal.y];
        let expert = run_episode(&referee, &mut Optimal { referee: &referee }, &drive);
        let straight = run_episode(&referee, &mut Straight { goal }, &drive);
        let nearest_trail = run_episode(
            &referee,
            &mut NearestTrail::new(&world.materials, goal),
            &drive,
        );
        Ok(Self {
            world,
            true_cost: cost,
            referee,
            expert,
            straight,
            nearest_trail,
        })
    }

    /// A course worth driving: the expert arrives untouched and both baselines fail.
    pub fn needs_a_decision(&self) -> bool {
        !failed(&self.expert) && failed(&self.straight) && failed(&self.nearest_trail)
    }

    /// The course's picture with the baselines' tracks (orange: straight, magenta: nearest trail).
    pub fn figure(&self, m_per_px: f64) -> TopDown {
        episode_figure(
            &self.world,
            &self.true_cost,
            &self.referee,
            &[&self.straight, &self.nearest_trail],
            m_per_px,
        )
    }
}
