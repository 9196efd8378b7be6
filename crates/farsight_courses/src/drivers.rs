//! Baseline drivers, simulated kinematically on the grid, to show that a course needs a non-obvious decision:
//! a course that one of them completes without intervention is too easy.

use farsight_world::{Grid, Material};

use crate::course::Pose2;
use crate::protocol::{EpisodeRecorder, EpisodeReport, Referee, Step};

/// Something that picks where to aim next from the vehicle's pose.
pub trait Driver {
    fn name(&self) -> &str;
    /// The point to steer towards.
    fn target(&mut self, pose: Pose2) -> [f64; 2];
    /// Called after the operator has moved the vehicle.
    fn reset(&mut self) {}
}

/// The vehicle for the baselines: constant speed, pure pursuit, curvature limited like the Viking.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveParams {
    pub speed_mps: f64,
    pub dt_s: f64,
    pub wheelbase_m: f64,
    pub max_steer_rad: f64,
}

impl Default for DriveParams {
    fn default() -> Self {
        Self {
            speed_mps: 4.0,
            dt_s: 0.2,
            wheelbase_m: 3.0,
            max_steer_rad: 0.52,
        }
    }
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// Runs `driver` on the referee's course until the goal or the time limit, with the operator's resets.
pub fn run_episode(
    referee: &Referee,
    driver: &mut dyn Driver,
    params: &DriveParams,
) -> EpisodeReport {
    let max_curvature = params.max_steer_rad.tan() / params.wheelbase_m;
    let mut recorder = EpisodeRecorder::new(referee, driver.name());
    let (mut pose, mut t) = (referee.course.start, 0.0);
    loop {
        match recorder.record(t, pose) {
            Step::Continue => {}
            Step::Intervention(i) => {
                pose = i.reset_to;
                driver.reset();
            }
            Step::Finished(_) => return recorder.report(),
        }
        let [tx, ty] = driver.target(pose);
        let (dx, dy) = (tx - pose.x, ty - pose.y);
        let alpha = wrap(dy.atan2(dx) - pose.yaw);
        // Pure pursuit: the arc through the target; full lock when it is behind.
        let curvature = if alpha.abs() >= std::f64::consts::FRAC_PI_2 {
            max_curvature.copysign(alpha)
        } else {
            (2.0 * alpha.sin() / dx.hypot(dy).max(1e-6)).clamp(-max_curvature, max_curvature)
        };
        let ds = params.speed_mps * params.dt_s;
        pose.yaw = wrap(pose.yaw + curvature * ds);
        pose.x += ds * pose.yaw.cos();
        pose.y += ds * pose.yaw.sin();
        t += params.dt_s;
    }
}

/// Aims at the goal, whatever lies between.
#[derive(Debug, Clone)]
pub struct Straight {
    pub goal: [f64; 2],
}

impl Driver for Straight {
    fn name(&self) -> &str {
        "straight"
    }

    fn target(&mut self, _pose: Pose2) -> [f64; 2] {
        self.goal
    }
}

/// The privileged expert: aims 4 m along the optimal path from wherever it is. A course it cannot drive without
/// intervention is unfair to every other driver.
#[derive(Debug, Clone, Copy)]
pub struct Optimal<'a> {
    pub referee: &'a Referee,
}

impl Driver for Optimal<'_> {
    fn name(&self) -> &str {
        "optimal"
    }

    fn target(&mut self, pose: Pose2) -> [f64; 2] {
        match self.referee.field.path_from(pose.xy()) {
            Some(path) => path.point_at(4.0).0,
            // Only off the map or on lethal ground, where the operator takes over at once anyway.
            None => self.referee.course.start.xy(),
        }
    }
}

/// The myopic navigator: drive to the nearest trail, follow it, at every fork take the branch that points most
/// towards the goal, and leave it for the goal only when the goal is close.
#[derive(Debug, Clone)]
pub struct NearestTrail {
    trail: Grid<bool>,
    goal: [f64; 2],
    /// Radius of the ring on which branches are seen [m].
    pub lookahead_m: f64,
    /// Within this of the goal it drives straight there [m].
    pub leave_radius_m: f64,
    following: bool,
}

/// Branches within this of the heading count as ahead; the rest is where the vehicle came from.
const AHEAD_RAD: f64 = 100.0 * std::f64::consts::PI / 180.0;
const RING_SAMPLES: usize = 120;
/// Closer than this to a trail cell the vehicle is on the trail [m].
const ON_TRAIL_M: f64 = 1.5;
/// How far it looks for the nearest trail [m].
const SEARCH_M: f64 = 300.0;

impl NearestTrail {
    pub fn new(materials: &Grid<Material>, goal: [f64; 2]) -> Self {
        let trail = Grid {
            width: materials.width,
            height: materials.height,
            resolution: materials.resolution,
            origin: materials.origin,
            data: materials
                .data
                .iter()
                .map(|&m| m == Material::Trail)
                .collect(),
        };
        Self {
            trail,
            goal,
            lookahead_m: 6.0,
            leave_radius_m: 20.0,
            following: false,
        }
    }

    fn is_trail(&self, x: f64, y: f64) -> bool {
        self.trail.at(x, y).copied().unwrap_or(false)
    }

    /// Centre of the nearest trail cell within `max_m`, searched in growing square rings.
    fn nearest_trail(&self, p: [f64; 2], max_m: f64) -> Option<([f64; 2], f64)> {
        let g = &self.trail;
        let fc = ((p[0] - g.origin[0]) / g.resolution).floor() as isize;
        let fr = ((p[1] - g.origin[1]) / g.resolution).floor() as isize;
        let mut best: Option<([f64; 2], f64)> = None;
        for ring in 0..=(max_m / g.resolution).ceil() as isize {
            if best.is_some_and(|(_, d)| d < (ring - 1) as f64 * g.resolution) {
                break;
            }
            for dr in -ring..=ring {
                for dc in -ring..=ring {
                    if dr.abs() != ring && dc.abs() != ring {
                        continue;
                    }
                    let (c, r) = (fc + dc, fr + dr);
                    if c < 0 || r < 0 || !g.get(c as usize, r as usize).copied().unwrap_or(false) {
                        continue;
                    }
                    let q = g.center(c as usize, r as usize);
                    let d = (q[0] - p[0]).hypot(q[1] - p[1]);
                    if best.is_none_or(|(_, b)| d < b) {
                        best = Some((q, d));
                    }
                }
            }
        }
        best
    }

    /// Directions of the trail stretches crossing the lookahead ring around `p`.
    fn branches(&self, p: [f64; 2]) -> Vec<f64> {
        let angle = |i: usize| i as f64 * std::f64::consts::TAU / RING_SAMPLES as f64;
        let on: Vec<bool> = (0..RING_SAMPLES)
            .map(|i| {
                let a = angle(i);
                self.is_trail(
                    p[0] + self.lookahead_m * a.cos(),
                    p[1] + self.lookahead_m * a.sin(),
                )
            })
            .collect();
        let Some(gap) = on.iter().position(|&b| !b) else {
            return Vec::new(); // all trail: a clearing, no direction stands out
        };
        // Walk once round from a gap so that no run is split at index 0.
        let mut runs = Vec::new();
        let mut current: Vec<f64> = Vec::new();
        for k in 1..=RING_SAMPLES {
            let i = (gap + k) % RING_SAMPLES;
            if on[i] {
                current.push(angle(i));
            } else if !current.is_empty() {
                let (s, c) = current
                    .iter()
                    .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
                runs.push(f64::atan2(s, c));
                current.clear();
            }
        }
        runs
    }
}

impl Driver for NearestTrail {
    fn name(&self) -> &str {
        "nearest_trail"
    }

    fn target(&mut self, pose: Pose2) -> [f64; 2] {
        let p = pose.xy();
        let to_goal = (self.goal[1] - p[1]).atan2(self.goal[0] - p[0]);
        if (self.goal[0] - p[0]).hypot(self.goal[1] - p[1]) <= self.leave_radius_m {
            return self.goal;
        }
        let Some((nearest, d)) = self.nearest_trail(p, SEARCH_M) else {
            return self.goal;
        };
        // Off the trail it makes for the nearest trail cell; once on, it only lets go when it loses the trail.
        self.following = d
            <= if self.following {
                2.0 * ON_TRAIL_M
            } else {
                ON_TRAIL_M
            };
        if !self.following {
            return nearest;
        }
        let branches = self.branches(p);
        let ahead = branches
            .iter()
            .filter(|&&b| wrap(b - pose.yaw).abs() <= AHEAD_RAD);
        let towards_goal = |a: &&f64, b: &&f64| {
            wrap(**a - to_goal)
                .abs()
                .total_cmp(&wrap(**b - to_goal).abs())
        };
        // At a dead end nothing is ahead: it turns back along the trail.
        match ahead
            .min_by(towards_goal)
            .or_else(|| branches.iter().min_by(towards_goal))
        {
            Some(&b) => [
                p[0] + self.lookahead_m * b.cos(),
                p[1] + self.lookahead_m * b.sin(),
            ],
            None => nearest,
        }
    }

    fn reset(&mut self) {
        self.following = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures;
    use crate::protocol::{Outcome, Reason};

    #[test]
    fn both_baselines_fail_the_fixture_and_the_expert_does_not() {
        let referee = fixtures::referee();
        let params = DriveParams::default();

        let straight = run_episode(
            &referee,
            &mut Straight {
                goal: fixtures::GOAL,
            },
            &params,
        );
        let first = &straight.interventions[0];
        // Straight east the causeway is the line to the goal: committed past the fork.
        assert_eq!(first.reason, Reason::DeadEnd);
        assert!(
            (first.decision_point[0] - fixtures::FORK[0]).abs() < 3.0,
            "{first:?}"
        );

        let mut trail = NearestTrail::new(&fixtures::world().materials, fixtures::GOAL);
        let report = run_episode(&referee, &mut trail, &params);
        // At the fork the causeway points at the goal, so the greedy follower takes it.
        let first = &report.interventions[0];
        assert_eq!(first.reason, Reason::DeadEnd);
        assert!(
            (first.decision_point[0] - fixtures::FORK[0]).abs() < 3.0,
            "{first:?}"
        );
        // Handed back on the right branch, it follows the southern trail home.
        assert_eq!(report.outcome, Outcome::Goal, "{:?}", report.interventions);
        assert_eq!(report.interventions.len(), 1);

        // The expert on the optimal path gets there untouched.
        let oracle = run_episode(&referee, &mut Optimal { referee: &referee }, &params);
        assert_eq!(oracle.outcome, Outcome::Goal);
        assert!(
            oracle.interventions.is_empty(),
            "{:?}",
            oracle.interventions
        );
        assert!(
            oracle.distance_m < referee.optimal.length_m,
            "it stops 5 m short"
        );
    }

    #[test]
    fn the_trail_follower_finds_the_trail_and_its_branches() {
        let world = fixtures::world();
        let driver = NearestTrail::new(&world.materials, fixtures::GOAL);
        let (q, d) = driver.nearest_trail([30.25, 60.25], 50.0).unwrap();
        // The trail's northern edge cells have their centres at y = 51.25.
        assert!(q == [30.25, 51.25] && (d - 9.0).abs() < 1e-9, "{q:?} {d}");
        assert_eq!(driver.nearest_trail([30.0, 90.0], 10.0), None);
        let branches = driver.branches([50.0, 50.0]);
        // East (the causeway), west (back to the start), south-south-east (the right branch).
        assert_eq!(branches.len(), 3, "{branches:?}");
        for expected in [0.0f64, 180.0, (-35.0f64).atan2(10.0).to_degrees()] {
            let seen = |b: &f64| wrap(b - expected.to_radians()).abs() < 3f64.to_radians();
            assert!(branches.iter().any(seen), "{expected} not in {branches:?}");
        }
    }
}
