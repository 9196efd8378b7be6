//! Principal components of feature vectors: the covariance of a seeded random subset, its symmetric
//! eigendecomposition, the leading directions.

use nalgebra::{DMatrix, SymmetricEigen};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rayon::prelude::*;

/// A fitted projection from `channels` to `dim` dimensions: `y = components · (x − mean)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    pub channels: usize,
    pub dim: usize,
    pub mean: Vec<f64>,
    /// Row-major `[dim][channels]`, unit rows, by decreasing variance; each row's largest entry is positive
    /// (scikit-learn's sign rule), so the signs do not depend on the eigensolver.
    pub components: Vec<f64>,
    /// Variance along each component (the covariance's eigenvalues, divided by n − 1 as scikit-learn's).
    pub explained_variance: Vec<f64>,
    /// Share of the total variance along each component.
    pub explained_variance_ratio: Vec<f64>,
}

impl Pca {
    /// Fits on `vectors` (row-major, `channels` per row): on all rows when there are at most `samples`,
    /// else on `samples` rows drawn without replacement by a ChaCha8 stream seeded with `seed`.
    ///
    /// Panics unless there are at least two rows and `1 ≤ dim ≤ channels`.
    pub fn fit(vectors: &[f32], channels: usize, dim: usize, samples: usize, seed: u64) -> Self {
        let rows = vectors.len() / channels;
        assert!(rows >= 2 && (1..=channels).contains(&dim));
        let picked: Vec<usize> = if rows <= samples {
            (0..rows).collect()
        } else {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut v = rand::seq::index::sample(&mut rng, rows, samples).into_vec();
            v.sort_unstable();
            v
        };
        let n = picked.len();
        let mut x = DMatrix::<f64>::from_fn(n, channels, |r, c| {
            f64::from(vectors[picked[r] * channels + c])
        });
        let mean: Vec<f64> = (0..channels).map(|c| x.column(c).mean()).collect();
        for (c, m) in mean.iter().enumerate() {
            x.column_mut(c).add_scalar_mut(-m);
        }
        let cov = (x.transpose() * &x) / (n as f64 - 1.0);
        let total = cov.trace();
        let eigen = SymmetricEigen::new(cov);
        let mut order: Vec<usize> = (0..channels).collect();
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let mut components = Vec::with_capacity(dim * channels);
        let mut explained_variance = Vec::with_capacity(dim);
        for &k in &order[..dim] {
            let v = eigen.eigenvectors.column(k);
            let peak = v.iter().copied().max_by(|a, b| a.abs().total_cmp(&b.abs()));
            let sign = if peak.unwrap_or(0.0) < 0.0 { -1.0 } else { 1.0 };
            components.extend(v.iter().map(|&e| sign * e));
            explained_variance.push(eigen.eigenvalues[k].max(0.0));
        }
        let explained_variance_ratio = explained_variance.iter().map(|v| v / total).collect();
        Self {
            channels,
            dim,
            mean,
            components,
            explained_variance,
            explained_variance_ratio,
        }
    }

    /// Projects row-major vectors (`channels` per row) to `dim` per row.
    pub fn project(&self, vectors: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; vectors.len() / self.channels * self.dim];
        out.par_chunks_mut(self.dim)
            .zip(vectors.par_chunks_exact(self.channels))
            .for_each(|(y, x)| {
                for (yk, row) in y
                    .iter_mut()
                    .zip(self.components.chunks_exact(self.channels))
                {
                    let dot: f64 = row
                        .iter()
                        .zip(x)
                        .zip(&self.mean)
                        .map(|((w, &v), m)| w * (f64::from(v) - m))
                        .sum();
                    *yk = dot as f32;
                }
            });
        out
    }
}
