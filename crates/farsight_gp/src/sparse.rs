//! The inducing-point GP for the 10⁵–10⁶ visited cells: Titsias' variational (VFE) posterior, whose predictive
//! mean and variance are those of DTC,
//!
//! mean(x) = ȳ + σ⁻² k_xᵀ Σ K_zx y,   var(x) = s² − k_xᵀ K_zz⁻¹ k_x + k_xᵀ Σ k_x,   Σ = (K_zz + σ⁻² K_zx K_xz)⁻¹,
//!
//! (the variance keeps the k** − Q** term, so far from the inducing points it returns to the prior s², unlike SoR).
//! Fitting streams the training rows in chunks and costs O(N M²), in the whitened form of GPflow's SGPR: with
//! K_zz + εI = L Lᵀ and A = L⁻¹ K_zx, the sums A Aᵀ and A y are gemms over chunks; then
//! B = I + σ⁻² A Aᵀ (eigenvalues ≥ 1) and Σ = L⁻ᵀ B⁻¹ L⁻¹, all M × M; no inverse is formed.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rayon::prelude::*;

use crate::data::{centred, column_stats, feature_rows, training_set};
use crate::error::{GpError, Result};
use crate::kernel::{ArdKernel, Metric, column_norms, cross_covariance, transposed};
use crate::kmeans::kmeans;
use crate::linalg::{cholesky, cholesky_jittered, solve_lower, solve_lower_transposed};
use crate::predictor::{Predictor, chunk_rows};

/// Jitter on K_zz, relative to s²: tried first, then ×10 up to the maximum when the factorisation fails.
const JITTER: f64 = 1e-6;
const MAX_JITTER: f64 = 1e-2;
/// Training rows are summed in this many fixed groups (in parallel, then in order), so A Aᵀ and A y come out
/// bit-identical whatever the thread count.
const GROUPS: usize = 32;

/// How the inducing points are chosen.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseConfig {
    /// M, the number of inducing points (fewer if the k-means sample has fewer distinct rows).
    pub inducing: usize,
    /// k-means runs on a seeded random subset of this many training rows.
    pub kmeans_sample: usize,
    /// Lloyd iterations after k-means++ seeding.
    pub kmeans_iterations: usize,
    pub seed: u64,
}

impl Default for SparseConfig {
    fn default() -> Self {
        Self {
            inducing: 256,
            kmeans_sample: 16_384,
            kmeans_iterations: 15,
            seed: 0,
        }
    }
}

/// A fitted inducing-point GP (zero prior mean on the centred targets, ȳ added back).
#[derive(Debug, Clone)]
pub struct SparseGp {
    inducing: Vec<f32>,
    elbo: f64,
    jitter: f64,
    predictor: Predictor,
}

impl SparseGp {
    /// Chooses the inducing points by k-means in the kernel's metric (lengthscale-scaled features), on a seeded
    /// subset of the rows, then fits. The centres are k-means centroids, not training rows.
    pub fn fit<Y: Copy + Into<f64>>(
        kernel: &ArdKernel,
        x: &[f32],
        dim: usize,
        y: &[Y],
        config: &SparseConfig,
    ) -> Result<Self> {
        if config.inducing == 0 || config.kmeans_sample == 0 {
            return Err(GpError::InvalidConfig(
                "inducing and kmeans_sample must be at least 1",
            ));
        }
        kernel.check_dim(dim)?;
        let rows = training_set(x, dim, y)?.len();
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut sample =
            rand::seq::index::sample(&mut rng, rows, config.kmeans_sample.min(rows)).into_vec();
        sample.sort_unstable();
        let subset: Vec<f32> = sample
            .iter()
            .flat_map(|&i| &x[i * dim..(i + 1) * dim])
            .copied()
            .collect();
        let metric = Metric::new(kernel, column_stats(x, dim).0);
        let centres = kmeans(
            &metric.columns(&subset),
            config.inducing.min(sample.len()),
            config.kmeans_iterations,
            &mut rng,
        );
        let inducing = metric.unscale(&centres);
        Self::fit_with_inducing(kernel, x, dim, y, &inducing)
    }

    /// Fits with given inducing points `z` (row-major, `dim` per row). With z = x it is the exact GP, up to jitter.
    pub fn fit_with_inducing<Y: Copy + Into<f64>>(
        kernel: &ArdKernel,
        x: &[f32],
        dim: usize,
        y: &[Y],
        z: &[f32],
    ) -> Result<Self> {
        kernel.check_dim(dim)?;
        let y = training_set(x, dim, y)?;
        feature_rows(z, dim)?;
        let (target_mean, yc) = centred(&y);
        let metric = Metric::new(kernel, column_stats(x, dim).0);
        let s2 = kernel.signal_variance();
        let noise = kernel.noise_variance();

        let z_columns = metric.columns(z);
        let z_rows = z_columns.transpose();
        let z_norms = column_norms(&z_columns);
        let kzz = cross_covariance(&z_rows, &z_norms, &z_columns, s2);
        let (l, jitter) = cholesky_jittered(&kzz, JITTER * s2, MAX_JITTER * s2)
            .ok_or(GpError::NotPositiveDefinite("inducing-point covariance"))?;

        // B = I + σ⁻² A Aᵀ with A = L⁻¹ K_zx, symmetrised against rounding.
        let (aat, ay) = project(&metric, &z_rows, &z_norms, s2, &l, x, &yc);
        let m = z_norms.len();
        let mut big_b = (&aat + aat.transpose()) * (0.5 / noise);
        for i in 0..m {
            big_b[(i, i)] += 1.0;
        }
        let lb =
            cholesky(big_b.clone()).ok_or(GpError::NotPositiveDefinite("whitened posterior"))?;
        // c = σ⁻² L_B⁻¹ A y; α = L⁻ᵀ L_B⁻ᵀ c gives mean(x) = ȳ + k_xᵀ α.
        let c = solve_lower(&lb, DMatrix::from_column_slice(m, 1, ay.as_slice())) / noise;
        let alpha = solve_lower_transposed(&l, solve_lower_transposed(&lb, c.clone()));

        let n = yc.len() as f64;
        let yy: f64 = yc.iter().map(|v| v * v).sum();
        let log_det_b: f64 = lb.diagonal().iter().map(|d| 2.0 * d.ln()).sum();
        let elbo = -0.5 * n * (2.0 * std::f64::consts::PI * noise).ln()
            - 0.5 * log_det_b
            - 0.5 * yy / noise
            + 0.5 * c.norm_squared()
            - 0.5 * (n * s2 - aat.trace()) / noise;

        let predictor = Predictor::new(
            metric,
            &z_columns,
            alpha.column(0).into_owned(),
            variance_factor(&l, big_b),
            s2,
            target_mean,
        );
        Ok(Self {
            inducing: z.to_vec(),
            elbo,
            jitter,
            predictor,
        })
    }

    /// The inducing points, row-major in the input feature units.
    pub fn inducing_points(&self) -> &[f32] {
        &self.inducing
    }

    /// Titsias' evidence lower bound log N(y | 0, Q + σ²I) − tr(K − Q) / 2σ² ≤ log p(y): a check on M and Z.
    pub fn elbo(&self) -> f64 {
        self.elbo
    }

    /// The jitter ε actually added to the diagonal of K_zz.
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    pub fn predictor(&self) -> &Predictor {
        &self.predictor
    }

    pub fn into_predictor(self) -> Predictor {
        self.predictor
    }
}

/// A Aᵀ and A y for A = L⁻¹ K_zx over all training rows, chunk by chunk. Whitening each chunk before the product
/// (GPflow's SGPR form) keeps the entries of A bounded by s; forming K_zx K_xz first and whitening the M × M
/// result amplifies its rounding by cond(K_zz) and loses the positive definiteness of B when σ² ≪ s².
fn project(
    metric: &Metric,
    z_rows: &DMatrix<f64>,
    z_norms: &[f64],
    s2: f64,
    l: &DMatrix<f64>,
    x: &[f32],
    yc: &[f64],
) -> (DMatrix<f64>, DVector<f64>) {
    let dim = metric.dim();
    let m = z_norms.len();
    let group_rows = yc.len().div_ceil(GROUPS).max(1);
    let rows_per_chunk = chunk_rows(m);
    let partial: Vec<(DMatrix<f64>, DVector<f64>)> = x
        .par_chunks(group_rows * dim)
        .zip(yc.par_chunks(group_rows))
        .map(|(xg, yg)| {
            let mut aat = DMatrix::zeros(m, m);
            let mut ay = DVector::zeros(m);
            for (xc, yc) in xg
                .chunks(rows_per_chunk * dim)
                .zip(yg.chunks(rows_per_chunk))
            {
                let a = solve_lower(
                    l,
                    cross_covariance(z_rows, z_norms, &metric.columns(xc), s2),
                );
                aat.gemm(1.0, &a, &transposed(&a), 1.0);
                ay.gemv(1.0, &a, &DVector::from_column_slice(yc), 1.0);
            }
            (aat, ay)
        })
        .collect();
    partial.into_iter().fold(
        (DMatrix::zeros(m, m), DVector::zeros(m)),
        |(aat, ay), (pa, py)| (aat + pa, ay + py),
    )
}

/// R with var(x) = s² − ‖R k_x‖²: k_xᵀ (K_zz⁻¹ − Σ) k_x = ‖L⁻¹k_x‖²_{I − B⁻¹}, and with B = U Λ Uᵀ,
/// R = diag(√(1 − 1/λ)) Uᵀ L⁻¹. The eigen-split keeps the weights non-negative, so the variance never exceeds s²
/// and both terms of the DTC variance cost one gemm together.
fn variance_factor(l: &DMatrix<f64>, big_b: DMatrix<f64>) -> DMatrix<f64> {
    let eigen = SymmetricEigen::new(big_b);
    let mut scaled = eigen.eigenvectors;
    for (mut col, &lambda) in scaled.column_iter_mut().zip(eigen.eigenvalues.iter()) {
        col *= (1.0 - lambda.recip()).max(0.0).sqrt();
    }
    solve_lower_transposed(l, scaled).transpose()
}
