//! Exact GP regression: the Cholesky factor of K + σ²I, the posterior, and the log marginal likelihood with its
//! gradient in the log-hyperparameters (what the hyperparameter search climbs). O(n³): for the n ≲ 2000 points of
//! a subsample, not for a whole trajectory's cells (that is [`crate::SparseGp`]).

use nalgebra::{DMatrix, DVector};

use crate::data::{centred, column_stats, training_set};
use crate::error::{GpError, Result};
use crate::kernel::{ArdKernel, Metric, column_norms, cross_covariance};
use crate::linalg::{
    cholesky, inverse_from_lower_inverse, lower_inverse, solve_lower, solve_lower_transposed,
};
use crate::predictor::Predictor;

/// An exact GP fitted to centred targets: zero prior mean on y − ȳ, with ȳ added back to every prediction.
#[derive(Debug, Clone)]
pub struct ExactGp {
    posterior: Posterior,
    predictor: Predictor,
}

impl ExactGp {
    /// Fits the posterior for fixed hyperparameters. `x` is row-major, `dim` features per row, one target per row.
    pub fn fit<Y: Copy + Into<f64>>(
        kernel: &ArdKernel,
        x: &[f32],
        dim: usize,
        y: &[Y],
    ) -> Result<Self> {
        kernel.check_dim(dim)?;
        let y = training_set(x, dim, y)?;
        let (target_mean, yc) = centred(&y);
        let metric = Metric::new(kernel, column_stats(x, dim).0);
        let posterior = Posterior::new(kernel, &metric, x, &yc)?;
        // var(x) = s² − ‖L⁻¹ k_x‖²: R is the inverse of the triangular factor of the well-conditioned K + σ²I.
        let r = lower_inverse(&posterior.chol);
        let predictor = Predictor::new(
            metric,
            &posterior.columns,
            posterior.alpha.clone(),
            r,
            kernel.signal_variance(),
            target_mean,
        );
        Ok(Self {
            posterior,
            predictor,
        })
    }

    pub fn kernel(&self) -> &ArdKernel {
        &self.posterior.kernel
    }

    /// log p(y − ȳ | X, θ) = −½ yᵀ(K + σ²I)⁻¹y − ½ log|K + σ²I| − n/2 log 2π.
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.posterior.log_marginal_likelihood()
    }

    /// ∂ log p / ∂θ for θ = [`ArdKernel::log_params`] = `[log l_1 … log l_D, log s², log σ²]`.
    pub fn log_marginal_likelihood_gradient(&self) -> Vec<f64> {
        self.posterior.gradient()
    }

    pub fn predictor(&self) -> &Predictor {
        &self.predictor
    }

    pub fn into_predictor(self) -> Predictor {
        self.predictor
    }
}

/// The factorised training covariance of centred targets, without a predictor: one step of the optimiser.
#[derive(Debug, Clone)]
pub(crate) struct Posterior {
    kernel: ArdKernel,
    /// Training rows in the kernel's metric, as columns (D × n).
    columns: DMatrix<f64>,
    /// s² exp(…) without the noise.
    signal: DMatrix<f64>,
    /// Lower Cholesky factor of signal + σ²I.
    chol: DMatrix<f64>,
    /// (K + σ²I)⁻¹ y.
    alpha: DVector<f64>,
    yc: DVector<f64>,
}

impl Posterior {
    /// `x` must already be checked and `yc` centred.
    pub(crate) fn new(kernel: &ArdKernel, metric: &Metric, x: &[f32], yc: &[f64]) -> Result<Self> {
        let columns = metric.columns(x);
        let signal = cross_covariance(
            &columns.transpose(),
            &column_norms(&columns),
            &columns,
            kernel.signal_variance(),
        );
        let mut k = signal.clone();
        for i in 0..k.nrows() {
            k[(i, i)] += kernel.noise_variance();
        }
        let chol = cholesky(k).ok_or(GpError::NotPositiveDefinite("training covariance"))?;
        let yc = DVector::from_column_slice(yc);
        let alpha = solve_lower_transposed(
            &chol,
            solve_lower(
                &chol,
                DMatrix::from_column_slice(yc.len(), 1, yc.as_slice()),
            ),
        );
        Ok(Self {
            kernel: kernel.clone(),
            columns,
            signal,
            chol,
            alpha: alpha.column(0).into_owned(),
            yc,
        })
    }

    pub(crate) fn log_marginal_likelihood(&self) -> f64 {
        let n = self.yc.len() as f64;
        let log_det_half: f64 = self.chol.diagonal().iter().map(|d| d.ln()).sum();
        -0.5 * self.yc.dot(&self.alpha) - log_det_half - 0.5 * n * (2.0 * std::f64::consts::PI).ln()
    }

    /// ½ tr((ααᵀ − K⁻¹) ∂K/∂θ_j): ∂K/∂log l_d = K_f ∘ Δ²_d / l_d², ∂K/∂log s² = K_f, ∂K/∂log σ² = σ² I.
    pub(crate) fn gradient(&self) -> Vec<f64> {
        let n = self.yc.len();
        let dim = self.columns.nrows();
        let kinv = inverse_from_lower_inverse(&lower_inverse(&self.chol));
        let a = &self.alpha;
        let mut grad = vec![0.0; dim + 2];
        for j in 0..n {
            let cj = self.columns.column(j);
            for i in 0..n {
                let p = (a[i] * a[j] - kinv[(i, j)]) * self.signal[(i, j)];
                grad[dim] += 0.5 * p;
                // Δ is symmetric and zero on the diagonal: sum each pair once, counted twice.
                if i < j {
                    let ci = self.columns.column(i);
                    for d in 0..dim {
                        grad[d] += p * (ci[d] - cj[d]).powi(2);
                    }
                }
            }
        }
        grad[dim + 1] = 0.5 * self.kernel.noise_variance() * (a.norm_squared() - kinv.trace());
        grad
    }
}
