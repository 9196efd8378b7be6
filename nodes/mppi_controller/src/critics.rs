//! The critics, in the manner of Nav2's MPPI: each is a small struct with its own typed parameters that adds
//! its cost for every sampled trajectory of a batch into the batch's cost array. Their sum is what the
//! softmax weighs.

use crate::grid::GridView;
use crate::params::{
    CostmapCriticParams, GoalAngleCriticParams, GoalCriticParams, SmoothnessCriticParams,
    SpeedCriticParams,
};

/// A batch of rollouts, time-major: entry `t * n + i` is sample `i` at step `t`. States are after the step's
/// command, positions relative to the start of the rollouts.
#[derive(Debug, Clone, Copy)]
pub struct Rollouts<'a> {
    pub n: usize,
    pub steps: usize,
    pub speed_cmd: &'a [f32],
    pub steering_cmd: &'a [f32],
    pub x: &'a [f32],
    pub y: &'a [f32],
    pub cos: &'a [f32],
    pub sin: &'a [f32],
    pub speed: &'a [f32],
}

impl Rollouts<'_> {
    /// The range of step `t`'s entries.
    #[inline]
    fn step(&self, t: usize) -> std::ops::Range<usize> {
        t * self.n..(t + 1) * self.n
    }
}

/// What the critics score against, in the rollouts' coordinates.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    pub grid: GridView<'a>,
    pub goal_x: f32,
    pub goal_y: f32,
    /// The waypoint's heading as a unit vector.
    pub goal_cos: f32,
    pub goal_sin: f32,
    /// The command sent last, against which the first step's change is measured.
    pub last_speed_cmd: f32,
    pub last_steering_cmd: f32,
    pub dt: f32,
}

pub trait Critic: Send + Sync {
    /// Adds this critic's cost of every trajectory in `r` to `costs` (length `r.n`).
    fn score(&self, r: &Rollouts<'_>, scene: &Scene<'_>, costs: &mut [f32]);
}

/// Traversal cost: `weight` × cell cost × metres driven, averaged over the footprint's points — each body
/// point on the centre line and, with a half width, beside it on either side; `lethal_cost` for every step
/// with a footprint point on a lethal cell. Unknown and off-map cells are priced by parameters (a price
/// at or above the lethal threshold makes them lethal).
#[derive(Debug, Clone)]
pub struct CostmapCritic {
    weight: f32,
    unknown_cost: f32,
    off_map_cost: f32,
    lethal_threshold: f32,
    lethal_cost: f32,
    /// Footprint points as (forward, left) offsets from base_link [m].
    footprint: Vec<(f32, f32)>,
}

impl CostmapCritic {
    pub fn new(p: &CostmapCriticParams) -> Self {
        Self {
            weight: p.weight as f32,
            unknown_cost: p.unknown_cost as f32,
            off_map_cost: p.off_map_cost as f32,
            lethal_threshold: p.lethal_threshold as f32,
            lethal_cost: p.lethal_cost as f32,
            footprint: footprint(&p.body_points_m, p.half_width_m),
        }
    }
}

/// Each body point on the centre line and, for a half width above zero, that far to its left and right.
fn footprint(body_points_m: &[f64], half_width_m: f64) -> Vec<(f32, f32)> {
    let sides: &[f64] = if half_width_m > 0.0 {
        &[-1.0, 0.0, 1.0]
    } else {
        &[0.0]
    };
    body_points_m
        .iter()
        .flat_map(|&o| {
            sides
                .iter()
                .map(move |&s| (o as f32, (s * half_width_m) as f32))
        })
        .collect()
}

impl Critic for CostmapCritic {
    fn score(&self, r: &Rollouts<'_>, scene: &Scene<'_>, costs: &mut [f32]) {
        let per_point = self.weight * scene.dt / self.footprint.len() as f32;
        let grid = scene.grid;
        for t in 0..r.steps {
            let range = r.step(t);
            let (x, y) = (&r.x[range.clone()], &r.y[range.clone()]);
            let (c, s, v) = (
                &r.cos[range.clone()],
                &r.sin[range.clone()],
                &r.speed[range],
            );
            for i in 0..r.n {
                // Into cell units once per state; the footprint points are steps along the heading and
                // to its left (the heading turned by +90°) from there.
                let (col, row) = grid.cell_coordinates(x[i], y[i]);
                let (dcol, drow) = grid.cell_direction(c[i], s[i]);
                let mut price = 0.0;
                let mut lethal = false;
                for &(o, l) in &self.footprint {
                    let cost =
                        match grid.at_cell(col + o * dcol - l * drow, row + o * drow + l * dcol) {
                            None => self.off_map_cost,
                            Some(cost) if cost.is_nan() => self.unknown_cost,
                            Some(cost) => cost,
                        };
                    lethal |= cost >= self.lethal_threshold;
                    price += cost;
                }
                costs[i] += per_point * price * v[i].abs();
                if lethal {
                    costs[i] += self.lethal_cost;
                }
            }
        }
    }
}

/// `weight` × the mean distance of the trajectory's points to the waypoint.
#[derive(Debug, Clone)]
pub struct GoalCritic {
    weight: f32,
}

impl GoalCritic {
    pub fn new(p: &GoalCriticParams) -> Self {
        Self {
            weight: p.weight as f32,
        }
    }
}

impl Critic for GoalCritic {
    fn score(&self, r: &Rollouts<'_>, scene: &Scene<'_>, costs: &mut [f32]) {
        let w = self.weight / r.steps as f32;
        for t in 0..r.steps {
            let range = r.step(t);
            let (x, y) = (&r.x[range.clone()], &r.y[range]);
            for i in 0..r.n {
                let (dx, dy) = (x[i] - scene.goal_x, y[i] - scene.goal_y);
                costs[i] += w * (dx * dx + dy * dy).sqrt();
            }
        }
    }
}

/// Terminal cost along the waypoint's heading: `weight` × (1 − cos(terminal yaw − waypoint yaw)) for
/// trajectories that end within `activation_distance_m` of the waypoint.
#[derive(Debug, Clone)]
pub struct GoalAngleCritic {
    weight: f32,
    activation_distance: f32,
}

impl GoalAngleCritic {
    pub fn new(p: &GoalAngleCriticParams) -> Self {
        Self {
            weight: p.weight as f32,
            activation_distance: p.activation_distance_m as f32,
        }
    }
}

impl Critic for GoalAngleCritic {
    fn score(&self, r: &Rollouts<'_>, scene: &Scene<'_>, costs: &mut [f32]) {
        let Some(last) = r.steps.checked_sub(1) else {
            return;
        };
        let range = r.step(last);
        let (x, y) = (&r.x[range.clone()], &r.y[range.clone()]);
        let (c, s) = (&r.cos[range.clone()], &r.sin[range]);
        let reach = self.activation_distance * self.activation_distance;
        for i in 0..r.n {
            let (dx, dy) = (x[i] - scene.goal_x, y[i] - scene.goal_y);
            if dx * dx + dy * dy <= reach {
                costs[i] += self.weight * (1.0 - (c[i] * scene.goal_cos + s[i] * scene.goal_sin));
            }
        }
    }
}

/// Σ over steps of `speed_weight`·Δspeed_cmd² + `steering_weight`·Δsteering_cmd², the first step against
/// the command sent last.
#[derive(Debug, Clone)]
pub struct SmoothnessCritic {
    speed_weight: f32,
    steering_weight: f32,
}

impl SmoothnessCritic {
    pub fn new(p: &SmoothnessCriticParams) -> Self {
        Self {
            speed_weight: p.speed_weight as f32,
            steering_weight: p.steering_weight as f32,
        }
    }
}

impl Critic for SmoothnessCritic {
    fn score(&self, r: &Rollouts<'_>, scene: &Scene<'_>, costs: &mut [f32]) {
        let cost = |dv: f32, dd: f32| self.speed_weight * dv * dv + self.steering_weight * dd * dd;
        let first = r.step(0);
        let (v, d) = (&r.speed_cmd[first.clone()], &r.steering_cmd[first]);
        for i in 0..r.n {
            costs[i] += cost(v[i] - scene.last_speed_cmd, d[i] - scene.last_steering_cmd);
        }
        for t in 1..r.steps {
            let (prev, now) = (r.step(t - 1), r.step(t));
            let (v0, d0) = (&r.speed_cmd[prev.clone()], &r.steering_cmd[prev]);
            let (v, d) = (&r.speed_cmd[now.clone()], &r.steering_cmd[now]);
            for i in 0..r.n {
                costs[i] += cost(v[i] - v0[i], d[i] - d0[i]);
            }
        }
    }
}

/// `weight` × the mean squared difference between the speed and a target that falls linearly from
/// `target_speed_m_s` to 0 over the last `slow_down_distance_m` to the waypoint.
#[derive(Debug, Clone)]
pub struct SpeedCritic {
    weight: f32,
    target_speed: f32,
    slow_down_distance: f32,
}

impl SpeedCritic {
    pub fn new(p: &SpeedCriticParams) -> Self {
        Self {
            weight: p.weight as f32,
            target_speed: p.target_speed_m_s as f32,
            slow_down_distance: p.slow_down_distance_m as f32,
        }
    }
}

impl Critic for SpeedCritic {
    fn score(&self, r: &Rollouts<'_>, scene: &Scene<'_>, costs: &mut [f32]) {
        let w = self.weight / r.steps as f32;
        let per_metre = self.target_speed / self.slow_down_distance;
        for t in 0..r.steps {
            let range = r.step(t);
            let (x, y, v) = (&r.x[range.clone()], &r.y[range.clone()], &r.speed[range]);
            for i in 0..r.n {
                let (dx, dy) = (x[i] - scene.goal_x, y[i] - scene.goal_y);
                let target = (per_metre * (dx * dx + dy * dy).sqrt()).min(self.target_speed);
                let e = v[i] - target;
                costs[i] += w * e * e;
            }
        }
    }
}
