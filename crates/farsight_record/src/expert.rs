//! The demonstrator: pure pursuit on a point a few metres along the optimal path, pushed sideways and sped up
//! or slowed down by slow random processes, so that demonstrations wander like a human driver's do.

use farsight_courses::CostToGo;
use farsight_world::Pose2;
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

/// How much the expert strays from the optimal path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpertNoise {
    /// Standard deviation of the sideways offset of the aim point [m].
    pub lateral_m: f64,
    /// Standard deviation of the relative speed change.
    pub speed_fraction: f64,
    /// Correlation time of both processes [s].
    pub correlation_s: f64,
}

impl Default for ExpertNoise {
    fn default() -> Self {
        Self {
            lateral_m: 0.6,
            speed_fraction: 0.15,
            correlation_s: 3.0,
        }
    }
}

/// An Ornstein–Uhlenbeck process with unit variance in steady state.
#[derive(Debug, Clone)]
struct Wander {
    value: f64,
    correlation_s: f64,
}

impl Wander {
    fn step(&mut self, dt: f64, rng: &mut ChaCha8Rng) -> f64 {
        let a = (-dt / self.correlation_s).exp();
        self.value = a * self.value + (1.0 - a * a).sqrt() * standard_normal(rng);
        self.value
    }
}

/// Box–Muller; `rand` alone has no normal distribution.
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Commands for the Viking towards one goal.
pub struct Expert<'a> {
    field: &'a CostToGo,
    noise: ExpertNoise,
    speed_mps: f64,
    lookahead_m: f64,
    wheelbase_m: f64,
    lateral: Wander,
    speed: Wander,
    rng: ChaCha8Rng,
    /// The last aim point and path heading, for the moments the wandering takes the vehicle onto ground
    /// the planner calls lethal (lethal cells are grown by the vehicle's half width).
    last_aim: Option<([f64; 2], f64)>,
}

impl<'a> Expert<'a> {
    pub fn new(field: &'a CostToGo, speed_mps: f64, noise: ExpertNoise, seed: u64) -> Self {
        let wander = Wander {
            value: 0.0,
            correlation_s: noise.correlation_s.max(1e-3),
        };
        Self {
            field,
            noise,
            speed_mps,
            lookahead_m: 4.0,
            wheelbase_m: 3.0,
            lateral: wander.clone(),
            speed: wander,
            rng: ChaCha8Rng::seed_from_u64(seed),
            last_aim: None,
        }
    }

    /// Steering angle [rad] and speed [m/s] for the next `dt` seconds; `None` when the goal cannot be reached
    /// from `pose` and never could (off the map or on lethal ground from the start).
    pub fn command(&mut self, pose: Pose2, dt: f64) -> Option<(f64, f64)> {
        if let Some(path) = self.field.path_from([pose.x, pose.y]) {
            self.last_aim = Some(path.point_at(self.lookahead_m));
        }
        let (aim, heading) = self.last_aim?;
        let offset = self.noise.lateral_m * self.lateral.step(dt, &mut self.rng);
        let target = [
            aim[0] - offset * heading.sin(),
            aim[1] + offset * heading.cos(),
        ];
        let (dx, dy) = (target[0] - pose.x, target[1] - pose.y);
        let alpha = dy.atan2(dx) - pose.yaw;
        let steering = (2.0 * self.wheelbase_m * alpha.sin() / dx.hypot(dy).max(1.0)).atan();
        let factor = 1.0 + self.noise.speed_fraction * self.speed.step(dt, &mut self.rng);
        Some((steering, self.speed_mps * factor.clamp(0.5, 1.5)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wandering is an OU process: unit variance and lag-one correlation exp(−dt/τ), as in closed form.
    #[test]
    fn wander_has_unit_variance_and_its_correlation_time() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut w = Wander {
            value: 0.0,
            correlation_s: 3.0,
        };
        let dt = 0.1;
        let xs: Vec<f64> = (0..200_000).map(|_| w.step(dt, &mut rng)).collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let lag1 = xs
            .windows(2)
            .map(|p| (p[0] - mean) * (p[1] - mean))
            .sum::<f64>()
            / (n - 1.0)
            / var;
        assert!(mean.abs() < 0.05, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
        assert!(
            (lag1 - (-dt / 3.0f64).exp()).abs() < 0.005,
            "lag-1 correlation {lag1}"
        );
    }
}
