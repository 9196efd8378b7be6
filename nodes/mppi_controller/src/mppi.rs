//! The MPPI optimiser (Williams et al.): K noisy copies of the mean control sequence are rolled out through
//! the bicycle, scored by the critics, and averaged with softmax weights exp(−(S − min S)/λ). The samples
//! live in blocks of struct-of-arrays buffers allocated once; blocks are independent, so they run on a rayon
//! pool (or the calling thread), and every reduction runs in block order, so the result does not depend on
//! the thread count.

use rayon::prelude::*;

use crate::critics::{
    CostmapCritic, Critic, GoalAngleCritic, GoalCritic, Rollouts, Scene, SmoothnessCritic,
    SpeedCritic,
};
use crate::model::{BatchState, Bicycle, VehicleState};
use crate::noise::Noise;
use crate::params::MppiParams;

/// Samples per block: a block's buffers (~90 KiB at 50 steps) stay in the core's L2 cache.
const BLOCK: usize = 64;

/// One block of samples: their commands, the states they lead to, and their costs.
#[derive(Debug, Clone)]
struct Block {
    /// Index of the block's first sample.
    first: usize,
    n: usize,
    speed_cmd: Vec<f32>,
    steering_cmd: Vec<f32>,
    x: Vec<f32>,
    y: Vec<f32>,
    cos: Vec<f32>,
    sin: Vec<f32>,
    speed: Vec<f32>,
    state: BatchState,
    cost: Vec<f32>,
    /// Σ weight × command per step, and Σ weight, for this block's samples.
    sum_speed: Vec<f64>,
    sum_steering: Vec<f64>,
    weight_sum: f64,
}

impl Block {
    fn new(first: usize, n: usize, steps: usize) -> Self {
        let v = || vec![0.0f32; n * steps];
        Self {
            first,
            n,
            speed_cmd: v(),
            steering_cmd: v(),
            x: v(),
            y: v(),
            cos: v(),
            sin: v(),
            speed: v(),
            state: BatchState::with_len(n),
            cost: vec![0.0; n],
            sum_speed: vec![0.0; steps],
            sum_steering: vec![0.0; steps],
            weight_sum: 0.0,
        }
    }

    fn rollouts(&self, steps: usize) -> Rollouts<'_> {
        Rollouts {
            n: self.n,
            steps,
            speed_cmd: &self.speed_cmd,
            steering_cmd: &self.steering_cmd,
            x: &self.x,
            y: &self.y,
            cos: &self.cos,
            sin: &self.sin,
            speed: &self.speed,
        }
    }

    /// Drives the block's (already set) commands from `start` and scores them.
    fn rollout_and_score(
        &mut self,
        model: &Bicycle,
        start: &VehicleState,
        steps: usize,
        critics: &[Box<dyn Critic>],
        scene: &Scene<'_>,
    ) {
        let n = self.n;
        self.state.reset(start);
        for t in 0..steps {
            let range = t * n..(t + 1) * n;
            self.state.step(
                model,
                &self.speed_cmd[range.clone()],
                &self.steering_cmd[range.clone()],
            );
            self.x[range.clone()].copy_from_slice(&self.state.x);
            self.y[range.clone()].copy_from_slice(&self.state.y);
            self.cos[range.clone()].copy_from_slice(&self.state.cos);
            self.sin[range.clone()].copy_from_slice(&self.state.sin);
            self.speed[range].copy_from_slice(&self.state.speed);
        }
        // Taken out for the critics, which read the rest of the block.
        let mut cost = std::mem::take(&mut self.cost);
        cost.fill(0.0);
        let rollouts = self.rollouts(steps);
        for critic in critics {
            critic.score(&rollouts, scene, &mut cost);
        }
        self.cost = cost;
    }
}

/// The outcome of [`Mppi::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// The first command of the chosen sequence (clamped to the actuators' range).
    pub speed: f32,
    pub steering: f32,
    /// Total critic cost of the chosen sequence's rollout.
    pub cost: f32,
    /// The lowest cost among the samples of the last iteration.
    pub best_sample_cost: f32,
    /// The softmax average crossed lethal ground, so the best sample was taken instead.
    pub fell_back_to_best: bool,
    /// Even the chosen trajectory crosses lethal ground (cost ≥ the lethal cost).
    pub collides: bool,
}

pub struct Mppi {
    model: Bicycle,
    steps: usize,
    temperature: f64,
    speed_std: f32,
    steering_std: f32,
    /// A trajectory whose cost reaches this touched lethal ground.
    collision_cost: f32,
    iterations: usize,
    noise: Noise,
    iteration: u64,
    critics: Vec<Box<dyn Critic>>,
    blocks: Vec<Block>,
    /// The chosen sequence's rollout (a one-sample block).
    chosen: Block,
    /// The mean control sequence (the warm start), one entry per step.
    mean_speed: Vec<f32>,
    mean_steering: Vec<f32>,
    /// Whether `mean_*` holds a solution (else the next solve starts from the vehicle's state).
    warm: bool,
    pool: Option<rayon::ThreadPool>,
}

impl Mppi {
    /// The optimiser with the five critics of `params`.
    pub fn new(params: &MppiParams) -> Self {
        let critics: Vec<Box<dyn Critic>> = vec![
            Box::new(CostmapCritic::new(&params.costmap_critic)),
            Box::new(GoalCritic::new(&params.goal_critic)),
            Box::new(GoalAngleCritic::new(&params.goal_angle_critic)),
            Box::new(SmoothnessCritic::new(&params.smoothness_critic)),
            Box::new(SpeedCritic::new(&params.speed_critic)),
        ];
        Self::with_critics(params, critics)
    }

    pub fn with_critics(params: &MppiParams, critics: Vec<Box<dyn Critic>>) -> Self {
        let (samples, steps) = (params.samples as usize, params.steps as usize);
        let blocks = (0..samples)
            .step_by(BLOCK)
            .map(|first| Block::new(first, BLOCK.min(samples - first), steps))
            .collect();
        let pool = (params.threads > 1).then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(params.threads as usize)
                .thread_name(|i| format!("mppi-{i}"))
                .build()
                .expect("rayon pool")
        });
        Self {
            model: Bicycle::new(&params.vehicle, params.dt_s),
            steps,
            temperature: params.temperature,
            speed_std: params.speed_std_m_s as f32,
            steering_std: params.steering_std_rad as f32,
            collision_cost: params.costmap_critic.lethal_cost as f32,
            iterations: params.iterations as usize,
            noise: Noise::new(params.seed as u64, steps, params.noise_correlation as f32),
            iteration: 0,
            critics,
            blocks,
            chosen: Block::new(0, 1, steps),
            mean_speed: vec![0.0; steps],
            mean_steering: vec![0.0; steps],
            warm: false,
            pool,
        }
    }

    pub fn model(&self) -> &Bicycle {
        &self.model
    }

    /// Forgets the warm start: the next solve starts from holding the vehicle's speed and steering.
    pub fn reset(&mut self) {
        self.warm = false;
    }

    /// Moves the warm start `elapsed_s` into the future (one step per `dt`, linearly between steps, the last
    /// command repeated at the end); past the horizon it is forgotten.
    pub fn shift(&mut self, elapsed_s: f64) {
        let by = elapsed_s / f64::from(self.model.dt);
        if !(0.0..self.steps as f64).contains(&by) {
            self.warm = false;
        }
        if !self.warm {
            return;
        }
        let last = self.steps - 1;
        for series in [&mut self.mean_speed, &mut self.mean_steering] {
            // In place: entry t reads entries at or after t only, which are not yet overwritten.
            for t in 0..self.steps {
                let at = t as f64 + by;
                let i = (at.floor() as usize).min(last);
                let j = (i + 1).min(last);
                let f = (at - i as f64).min(1.0) as f32;
                series[t] = series[i] + f * (series[j] - series[i]);
            }
        }
    }

    /// Runs the configured iterations from `start` against `scene`; the mean sequence becomes the warm start
    /// of the next call.
    pub fn solve(&mut self, start: &VehicleState, scene: &Scene<'_>) -> Solution {
        if !self.warm {
            let (v, d) = self.model.clamp(start.speed as f32, start.steering as f32);
            self.mean_speed.fill(v);
            self.mean_steering.fill(d);
            self.warm = true;
        }
        let mut best = (f32::INFINITY, 0usize);
        for _ in 0..self.iterations {
            best = self.iterate(start, scene);
        }
        // The chosen sequence is the softmax mean, unless that averages two ways around an obstacle into one
        // through it: then the best sample, which is the cheapest thing actually tried.
        self.roll_out_mean(start, scene);
        let mut fell_back_to_best = false;
        if self.chosen.cost[0] >= self.collision_cost && best.0 < self.chosen.cost[0] {
            self.take_sample(best.1);
            self.roll_out_mean(start, scene);
            fell_back_to_best = true;
        }
        let cost = self.chosen.cost[0];
        Solution {
            speed: self.mean_speed[0],
            steering: self.mean_steering[0],
            cost,
            best_sample_cost: best.0,
            fell_back_to_best,
            // A NaN cost counts as a collision.
            collides: cost >= self.collision_cost || cost.is_nan(),
        }
    }

    /// The chosen trajectory after the last solve: (x, y, cos yaw, sin yaw) after each step, relative to the
    /// start position.
    pub fn path(&self) -> impl Iterator<Item = (f32, f32, f32, f32)> + '_ {
        let c = &self.chosen;
        (0..self.steps).map(|t| (c.x[t], c.y[t], c.cos[t], c.sin[t]))
    }

    /// The mean command sequence (speed, steering) per step.
    pub fn controls(&self) -> impl Iterator<Item = (f32, f32)> + '_ {
        self.mean_speed
            .iter()
            .copied()
            .zip(self.mean_steering.iter().copied())
    }

    /// One MPPI iteration; returns the lowest sample cost and its sample index.
    fn iterate(&mut self, start: &VehicleState, scene: &Scene<'_>) -> (f32, usize) {
        let iteration = self.iteration;
        self.iteration += 1;
        let (steps, model, noise) = (self.steps, self.model, &self.noise);
        let (mean_speed, mean_steering) = (&self.mean_speed, &self.mean_steering);
        let (speed_std, steering_std) = (self.speed_std, self.steering_std);
        let critics = &self.critics;
        for_each_block(self.pool.as_ref(), &mut self.blocks, |b| {
            let n = b.n;
            for i in 0..n {
                let sample = b.first + i;
                // Sample 0 is the mean itself, so the warm start is always among the candidates.
                if sample == 0 {
                    for t in 0..steps {
                        b.speed_cmd[t * n] = 0.0;
                        b.steering_cmd[t * n] = 0.0;
                    }
                } else {
                    noise.fill(
                        iteration,
                        sample,
                        n,
                        &mut b.speed_cmd[i..],
                        &mut b.steering_cmd[i..],
                    );
                }
            }
            for t in 0..steps {
                let (mv, md) = (mean_speed[t], mean_steering[t]);
                let range = t * n..(t + 1) * n;
                for (v, d) in b.speed_cmd[range.clone()]
                    .iter_mut()
                    .zip(&mut b.steering_cmd[range])
                {
                    (*v, *d) = model.clamp(mv + speed_std * *v, md + steering_std * *d);
                }
            }
            b.rollout_and_score(&model, start, steps, critics, scene);
        });

        let mut best = (f32::INFINITY, 0);
        for b in &self.blocks {
            for (i, &c) in b.cost.iter().enumerate() {
                // `<` is false for NaN, so a NaN cost never wins.
                if c < best.0 {
                    best = (c, b.first + i);
                }
            }
        }
        if !best.0.is_finite() {
            // Nothing scored: keep the mean as it is (the caller sees the non-finite cost and stops).
            return best;
        }
        let (min, inv_lambda) = (f64::from(best.0), 1.0 / self.temperature);
        for_each_block(self.pool.as_ref(), &mut self.blocks, |b| {
            b.sum_speed.fill(0.0);
            b.sum_steering.fill(0.0);
            b.weight_sum = 0.0;
            let n = b.n;
            for i in 0..n {
                let c = f64::from(b.cost[i]);
                // NaN costs weigh nothing.
                let w = if c.is_nan() {
                    0.0
                } else {
                    (-(c - min) * inv_lambda).exp()
                };
                b.weight_sum += w;
                for t in 0..steps {
                    b.sum_speed[t] += w * f64::from(b.speed_cmd[t * n + i]);
                    b.sum_steering[t] += w * f64::from(b.steering_cmd[t * n + i]);
                }
            }
        });
        let total: f64 = self.blocks.iter().map(|b| b.weight_sum).sum();
        for t in 0..steps {
            let (mut v, mut d) = (0.0, 0.0);
            for b in &self.blocks {
                v += b.sum_speed[t];
                d += b.sum_steering[t];
            }
            let (v, d) = self.model.clamp((v / total) as f32, (d / total) as f32);
            self.mean_speed[t] = v;
            self.mean_steering[t] = d;
        }
        best
    }

    /// Makes sample `index` of the last iteration the mean sequence.
    fn take_sample(&mut self, index: usize) {
        let b = &self.blocks[index / BLOCK];
        let i = index - b.first;
        for t in 0..self.steps {
            self.mean_speed[t] = b.speed_cmd[t * b.n + i];
            self.mean_steering[t] = b.steering_cmd[t * b.n + i];
        }
    }

    fn roll_out_mean(&mut self, start: &VehicleState, scene: &Scene<'_>) {
        self.chosen.speed_cmd.copy_from_slice(&self.mean_speed);
        self.chosen
            .steering_cmd
            .copy_from_slice(&self.mean_steering);
        self.chosen
            .rollout_and_score(&self.model, start, self.steps, &self.critics, scene);
    }
}

/// `f` on every block: on the pool when there is one, else on this thread.
fn for_each_block(
    pool: Option<&rayon::ThreadPool>,
    blocks: &mut [Block],
    f: impl Fn(&mut Block) + Send + Sync,
) {
    match pool {
        Some(pool) => pool.install(|| blocks.par_iter_mut().for_each(f)),
        None => blocks.iter_mut().for_each(f),
    }
}
