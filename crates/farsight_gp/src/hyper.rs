//! Hyperparameters by type-II maximum likelihood: the exact log marginal likelihood of a seeded random subsample,
//! maximised over the log-hyperparameters within bounds, from a data-driven start and a few seeded restarts.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;

use crate::data::{centred, column_stats, training_set};
use crate::error::{GpError, Result};
use crate::exact::Posterior;
use crate::kernel::{ArdKernel, Metric};
use crate::optimize::{Stop, minimise};

/// The search: subsample size, restarts, iteration budget, seed, and bounds relative to the data's scale.
#[derive(Debug, Clone, PartialEq)]
pub struct HyperConfig {
    /// The subsample the exact likelihood is evaluated on (O(n³) per evaluation).
    pub max_points: usize,
    /// Extra starts beyond the data-driven one, each a seeded random perturbation of it (±1.5 in log space).
    pub restarts: usize,
    /// L-BFGS iterations per start.
    pub max_iterations: usize,
    pub seed: u64,
    /// Lengthscale l_d within these multiples of feature d's standard deviation (1 for a constant feature).
    pub lengthscale_bounds: (f64, f64),
    /// s² within these multiples of the target variance.
    pub signal_bounds: (f64, f64),
    /// σ² within these multiples of the target variance.
    pub noise_bounds: (f64, f64),
}

impl Default for HyperConfig {
    fn default() -> Self {
        Self {
            max_points: 1000,
            restarts: 2,
            max_iterations: 100,
            seed: 0,
            lengthscale_bounds: (1e-2, 1e3),
            signal_bounds: (1e-3, 1e2),
            noise_bounds: (1e-6, 1e1),
        }
    }
}

/// The best kernel found and what it scored.
#[derive(Debug, Clone)]
pub struct HyperFit {
    pub kernel: ArdKernel,
    /// The exact log marginal likelihood of the subsample (centred targets) at `kernel`.
    pub log_marginal_likelihood: f64,
    /// Points in the subsample.
    pub points: usize,
    /// Likelihood evaluations over all starts.
    pub evaluations: usize,
}

/// Fits the ARD kernel to `y` by maximising the exact marginal likelihood on at most `max_points` rows.
/// Deterministic for a seed: the subsample and the restarts come from one ChaCha8 stream, starts run in parallel
/// and the best (first on ties) wins.
pub fn fit_hyperparameters<Y: Copy + Into<f64>>(
    x: &[f32],
    dim: usize,
    y: &[Y],
    config: &HyperConfig,
) -> Result<HyperFit> {
    let y = training_set(x, dim, y)?;
    check_config(config)?;
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let n = y.len().min(config.max_points);
    let mut rows = rand::seq::index::sample(&mut rng, y.len(), n).into_vec();
    rows.sort_unstable();
    let xs: Vec<f32> = rows
        .iter()
        .flat_map(|&i| &x[i * dim..(i + 1) * dim])
        .copied()
        .collect();
    let (_, yc) = centred(&rows.iter().map(|&i| y[i]).collect::<Vec<_>>());

    let (centre, spread) = column_stats(&xs, dim);
    let spread: Vec<f64> = spread
        .iter()
        .map(|&s| if s > 0.0 { s } else { 1.0 })
        .collect();
    let var_y = (yc.iter().map(|v| v * v).sum::<f64>() / n as f64).max(1e-12);
    let (lower, upper) = bounds(config, &spread, var_y);
    // Start: lengthscales √D standard deviations (a typical pair of rows about one lengthscale apart),
    // s² the target variance, σ² a tenth of it.
    let mut start: Vec<f64> = spread
        .iter()
        .map(|s| (s * (dim as f64).sqrt()).ln())
        .collect();
    start.extend([var_y.ln(), (0.1 * var_y).ln()]);
    let mut starts = vec![start.clone()];
    for _ in 0..config.restarts {
        starts.push(
            start
                .iter()
                .map(|v| v + rng.random_range(-1.5..1.5))
                .collect(),
        );
    }

    let objective = |theta: &[f64]| -> Option<(f64, Vec<f64>)> {
        let kernel = ArdKernel::from_log_params(theta).ok()?;
        let posterior =
            Posterior::new(&kernel, &Metric::new(&kernel, centre.clone()), &xs, &yc).ok()?;
        // Per point, so the stopping tolerances do not depend on n.
        let scale = -1.0 / n as f64;
        let value = scale * posterior.log_marginal_likelihood();
        let grad = posterior.gradient().iter().map(|g| scale * g).collect();
        value.is_finite().then_some((value, grad))
    };
    // scikit-learn's L-BFGS-B stops at a relative decrease of 1e7·ε ≈ 2e-9 or a projected gradient of 1e-5 nats.
    let stop = Stop {
        iterations: config.max_iterations,
        gradient: 1e-5 / n as f64,
        decrease: 2e-9,
    };
    let results: Vec<_> = starts
        .par_iter()
        .map(|s| minimise(objective, s, &lower, &upper, stop))
        .collect();
    let evaluations = results.iter().flatten().map(|m| m.evaluations).sum();
    let best = results
        .into_iter()
        .flatten()
        .reduce(|best, m| if m.value < best.value { m } else { best })
        .ok_or(GpError::NotPositiveDefinite(
            "training covariance at every start",
        ))?;
    Ok(HyperFit {
        kernel: ArdKernel::from_log_params(&best.x)?,
        log_marginal_likelihood: -best.value * n as f64,
        points: n,
        evaluations,
    })
}

fn check_config(config: &HyperConfig) -> Result<()> {
    let valid = |(lo, hi): (f64, f64)| lo > 0.0 && lo <= hi && hi.is_finite();
    if config.max_points == 0 {
        return Err(GpError::InvalidConfig("max_points must be at least 1"));
    }
    if !(valid(config.lengthscale_bounds)
        && valid(config.signal_bounds)
        && valid(config.noise_bounds))
    {
        return Err(GpError::InvalidConfig(
            "bounds must satisfy 0 < low ≤ high < ∞",
        ));
    }
    Ok(())
}

/// Log-space bounds in the order of [`ArdKernel::log_params`].
fn bounds(config: &HyperConfig, spread: &[f64], var_y: f64) -> (Vec<f64>, Vec<f64>) {
    let (l_lo, l_hi) = config.lengthscale_bounds;
    let mut lower: Vec<f64> = spread.iter().map(|s| (s * l_lo).ln()).collect();
    let mut upper: Vec<f64> = spread.iter().map(|s| (s * l_hi).ln()).collect();
    for (lo, hi) in [config.signal_bounds, config.noise_bounds] {
        lower.push((var_y * lo).ln());
        upper.push((var_y * hi).ln());
    }
    (lower, upper)
}
