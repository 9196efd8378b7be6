//! Batched prediction for whole maps. Both posteriors (exact and sparse) reduce to the same form over M centres
//! z_i (the training points, or the inducing points):
//!
//! mean(x) = ȳ + k_xᵀ α,   var(x) = s² − ‖R k_x‖²,   k_x = (k(x, z_1) … k(x, z_M)),
//!
//! so a chunk of c rows costs one gemm for the cross products behind K_xz (M × c), one matrix–vector product for
//! the mean and one gemm R K_xz for the variance. Chunks run in parallel with rayon.

use nalgebra::{DMatrix, DVector, RealField};
use rayon::prelude::*;

use crate::data::feature_rows;
use crate::error::{GpError, Result};
use crate::kernel::{Metric, column_norms, cross_covariance};

/// Rows per chunk for M centres: K_xz (f64) is written by the gemm, exponentiated, narrowed and read by the
/// mean, so it should stay in a core's L2 (1 MiB here): 512 rows at M = 256, measured ~20 % faster than 4096.
/// The floor keeps the gemm shapes efficient when M is large.
pub(crate) fn chunk_rows(centres: usize) -> usize {
    const BYTES: usize = 1 << 20;
    (BYTES / (8 * centres.max(1))).clamp(256, 8192)
}

/// Predictive mean and variance of the latent traversability (observation noise not added), one per row.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction<T> {
    pub mean: Vec<T>,
    pub variance: Vec<T>,
}

/// A fitted posterior, ready to predict: what [`crate::ExactGp`] and [`crate::SparseGp`] hand out.
#[derive(Debug, Clone)]
pub struct Predictor {
    metric: Metric,
    target_mean: f64,
    signal_variance: f64,
    /// Scaled centres as rows (M × D) and their squared norms.
    centres: DMatrix<f64>,
    centre_norms: Vec<f64>,
    alpha: DVector<f64>,
    r: DMatrix<f64>,
    /// R in f32 for the map path's variance gemm, the one O(M²)-per-pixel step.
    r32: DMatrix<f32>,
}

impl Predictor {
    /// `centres` are the scaled centres as columns (D × M); `target_mean` is added back to every mean.
    pub(crate) fn new(
        metric: Metric,
        centres: &DMatrix<f64>,
        alpha: DVector<f64>,
        r: DMatrix<f64>,
        signal_variance: f64,
        target_mean: f64,
    ) -> Self {
        Self {
            metric,
            target_mean,
            signal_variance,
            centres: centres.transpose(),
            centre_norms: column_norms(centres),
            alpha,
            r32: r.map(|v| v as f32),
            r,
        }
    }

    /// Features per row.
    pub fn dim(&self) -> usize {
        self.metric.dim()
    }

    /// M: the number of points the posterior is expressed over (training points or inducing points).
    pub fn centres(&self) -> usize {
        self.centres.nrows()
    }

    /// The training-target mean that is the prior mean of the GP.
    pub fn target_mean(&self) -> f64 {
        self.target_mean
    }

    /// Mean and variance in f64 throughout: for checks and modest query sets.
    pub fn predict(&self, x: &[f32], dim: usize) -> Result<Prediction<f64>> {
        self.run(&self.r, x, dim, |_, _| {})
    }

    /// Mean and variance of a whole map (row-major pixels × `dim` features), chunked and parallel. K_xz and the
    /// mean are computed in f64 (the mean is a sum of large terms of both signs when the noise is small); only
    /// the variance gemm runs in f32 (measured within 1e-6 s² of [`Self::predict`]).
    pub fn predict_map(&self, x: &[f32], dim: usize) -> Result<Prediction<f32>> {
        self.run(&self.r32, x, dim, |_, _| {})
    }

    /// [`Self::predict_map`], calling `progress(rows_done, rows_total)` on the calling thread as chunks finish.
    pub fn predict_map_with_progress(
        &self,
        x: &[f32],
        dim: usize,
        progress: impl FnMut(usize, usize),
    ) -> Result<Prediction<f32>> {
        self.run(&self.r32, x, dim, progress)
    }

    fn run<T: RealField + Copy>(
        &self,
        r: &DMatrix<T>,
        x: &[f32],
        dim: usize,
        mut progress: impl FnMut(usize, usize),
    ) -> Result<Prediction<T>> {
        if dim != self.dim() {
            return Err(GpError::DimensionMismatch {
                expected: self.dim(),
                got: dim,
            });
        }
        let rows = feature_rows(x, dim)?;
        let mut mean = vec![T::zero(); rows];
        let mut variance = vec![T::zero(); rows];
        // Waves of a few chunks per thread: the callback is FnMut, so it runs here between waves rather than
        // on the workers.
        let rows_per_chunk = chunk_rows(self.centres());
        let wave = rows_per_chunk * 4 * rayon::current_num_threads();
        let mut done = 0;
        for ((xw, mw), vw) in x
            .chunks(wave * dim)
            .zip(mean.chunks_mut(wave))
            .zip(variance.chunks_mut(wave))
        {
            xw.par_chunks(rows_per_chunk * dim)
                .zip(mw.par_chunks_mut(rows_per_chunk))
                .zip(vw.par_chunks_mut(rows_per_chunk))
                .for_each(|((xc, mc), vc)| self.chunk(r, xc, mc, vc));
            done += mw.len();
            progress(done, rows);
        }
        Ok(Prediction { mean, variance })
    }

    fn chunk<T: RealField + Copy>(
        &self,
        r: &DMatrix<T>,
        x: &[f32],
        mean: &mut [T],
        variance: &mut [T],
    ) {
        let k = cross_covariance(
            &self.centres,
            &self.centre_norms,
            &self.metric.columns(x),
            self.signal_variance,
        );
        let projected = k.tr_mul(&self.alpha);
        let rk = r * k.map(nalgebra::convert::<f64, T>);
        let s2: T = nalgebra::convert(self.signal_variance);
        for (j, (m, v)) in mean.iter_mut().zip(variance.iter_mut()).enumerate() {
            *m = nalgebra::convert(self.target_mean + projected[j]);
            *v = (s2 - rk.column(j).norm_squared()).max(T::zero());
        }
    }
}
