//! Exact GP regression from cluster residual descriptors to vibration cost, and the authors' training buffer.
//!
//! Kernel k(a, b) = σ_f²·exp(−‖a − b‖² / 2ℓ²) with σ_n² added on the training diagonal (scikit-learn's
//! `ConstantKernel(σ_f²)·RBF(ℓ)` with `alpha = σ_n²`, `optimizer=None`); the prior mean is the buffer's mean
//! cost. The predictive variance is the latent function's (no σ_n²), as scikit-learn's `return_std` gives it
//! for a kernel without a WhiteKernel.

use nalgebra::{DMatrix, DVector};

/// Fixed hyperparameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kernel {
    pub lengthscale: f64,
    pub signal_variance: f64,
    pub noise_variance: f64,
}

/// A fitted GP: training inputs, L⁻¹ of the Cholesky factor of K + σ_n²I, and α = (K + σ_n²I)⁻¹(y − ȳ).
#[derive(Debug, Clone)]
pub struct Gp {
    kernel: Kernel,
    /// n × d training descriptors.
    x: DMatrix<f64>,
    x_sq: DVector<f64>,
    /// Lower-triangular L⁻¹: variance = σ_f² − ‖L⁻¹k*‖², one GEMM per batch of cells (a triangular solve
    /// per batch measured 5× slower).
    l_inv: DMatrix<f64>,
    alpha: DVector<f64>,
    y_mean: f64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpError {
    #[error("no training samples")]
    Empty,
    #[error("the kernel matrix is not positive definite (raise gp_noise_variance)")]
    NotPositiveDefinite,
}

impl Gp {
    /// Fits to `x` (n rows of `dims` values) and costs `y`.
    pub fn fit(kernel: Kernel, x: &[f32], dims: usize, y: &[f64]) -> Result<Self, GpError> {
        let n = y.len();
        if n == 0 {
            return Err(GpError::Empty);
        }
        let x = DMatrix::from_fn(n, dims, |i, j| f64::from(x[i * dims + j]));
        let x_sq = DVector::from_fn(n, |i, _| x.row(i).norm_squared());
        let mut k = cross_kernel(&kernel, &x, &x_sq, &x, &x_sq);
        for i in 0..n {
            k[(i, i)] += kernel.noise_variance;
        }
        let chol = k.cholesky().ok_or(GpError::NotPositiveDefinite)?;
        let y_mean = y.iter().sum::<f64>() / n as f64;
        let centred = DVector::from_iterator(n, y.iter().map(|v| v - y_mean));
        let alpha = chol.solve(&centred);
        let l_inv = chol
            .l()
            .solve_lower_triangular(&DMatrix::identity(n, n))
            .ok_or(GpError::NotPositiveDefinite)?;
        Ok(Self {
            kernel,
            x,
            x_sq,
            l_inv,
            alpha,
            y_mean,
        })
    }

    pub fn len(&self) -> usize {
        self.alpha.len()
    }

    pub fn is_empty(&self) -> bool {
        self.alpha.is_empty()
    }

    /// Predictive mean and standard deviation at `m` query rows of `dims` values each.
    pub fn predict(&self, queries: &[f32]) -> (Vec<f64>, Vec<f64>) {
        let dims = self.x.ncols();
        let m = queries.len() / dims;
        let q = DMatrix::from_fn(m, dims, |i, j| f64::from(queries[i * dims + j]));
        let q_sq = DVector::from_fn(m, |i, _| q.row(i).norm_squared());
        let k_star = cross_kernel(&self.kernel, &q, &q_sq, &self.x, &self.x_sq);
        let mean = &k_star * &self.alpha;
        // Rows of K*·L⁻ᵀ are (L⁻¹k*)ᵀ.
        let v = &k_star * self.l_inv.transpose();
        let std = (0..m)
            .map(|i| {
                (self.kernel.signal_variance - v.row(i).norm_squared())
                    .max(0.0)
                    .sqrt()
            })
            .collect();
        (mean.iter().map(|v| v + self.y_mean).collect(), std)
    }
}

/// K[i, j] = σ_f²·exp(−‖a_i − b_j‖² / 2ℓ²), the squared distances by ‖a‖² + ‖b‖² − 2a·b (one GEMM).
fn cross_kernel(
    kernel: &Kernel,
    a: &DMatrix<f64>,
    a_sq: &DVector<f64>,
    b: &DMatrix<f64>,
    b_sq: &DVector<f64>,
) -> DMatrix<f64> {
    let mut k = a * b.transpose();
    let gamma = -0.5 / (kernel.lengthscale * kernel.lengthscale);
    for j in 0..k.ncols() {
        for i in 0..k.nrows() {
            let d2 = (a_sq[i] + b_sq[j] - 2.0 * k[(i, j)]).max(0.0);
            k[(i, j)] = kernel.signal_variance * (gamma * d2).exp();
        }
    }
    k
}

/// One labelled experience: the descriptor under the tyres, its vibration cost and its cluster.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub descriptor: Vec<f32>,
    pub cost: f64,
    pub cluster: usize,
    /// Insertion count, to find the oldest.
    order: u64,
}

/// The GP's training set, at most `capacity` samples. When full, a new sample replaces the oldest sample of
/// the most common cluster (ties: the lowest cluster index), as the authors' rule keeps rare terrain and lets
/// the common one turn over. (They pick a random member of that cluster's most common speed bin; this GP has
/// no speed input, and the oldest member is the one whose information is most out of date.)
#[derive(Debug, Clone, Default)]
pub struct Buffer {
    capacity: usize,
    samples: Vec<Sample>,
    inserted: u64,
}

impl Buffer {
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity,
            ..Default::default()
        }
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Adds a sample; returns the index it took (a replaced sample's when full).
    pub fn insert(&mut self, descriptor: Vec<f32>, cost: f64, cluster: usize) -> usize {
        let sample = Sample {
            descriptor,
            cost,
            cluster,
            order: self.inserted,
        };
        self.inserted += 1;
        if self.samples.len() < self.capacity {
            self.samples.push(sample);
            return self.samples.len() - 1;
        }
        let clusters = self.samples.iter().map(|s| s.cluster).max().unwrap_or(0) + 1;
        let mut counts = vec![0usize; clusters];
        for s in &self.samples {
            counts[s.cluster] += 1;
        }
        // max_by_key keeps the last maximum; reversing the order makes ties go to the lowest index.
        let common = (0..clusters).rev().max_by_key(|&c| counts[c]).unwrap_or(0);
        let index = (0..self.samples.len())
            .filter(|&i| self.samples[i].cluster == common)
            .min_by_key(|&i| self.samples[i].order)
            .expect("the most common cluster has members");
        self.samples[index] = sample;
        index
    }

    /// Descriptors row-major and costs, for [`Gp::fit`].
    pub fn training_set(&self) -> (Vec<f32>, Vec<f64>) {
        (
            self.samples
                .iter()
                .flat_map(|s| s.descriptor.iter().copied())
                .collect(),
            self.samples.iter().map(|s| s.cost).collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_buffer_replaces_the_oldest_of_the_most_common_cluster() {
        let mut b = Buffer::new(5);
        for (i, cluster) in [2, 0, 2, 1, 2].into_iter().enumerate() {
            assert_eq!(b.insert(vec![i as f32], 0.1, cluster), i);
        }
        // Cluster 2 holds 3 of 5; its oldest is index 0.
        assert_eq!(b.insert(vec![10.0], 0.9, 1), 0);
        assert_eq!(b.samples()[0].descriptor, vec![10.0]);
        // Now 2 has 2 (indices 2, 4), 1 has 2 (0, 3), 0 has 1: a tie, the lower cluster (1) loses its oldest (3).
        assert_eq!(b.insert(vec![11.0], 0.5, 0), 3);
        // Clusters 0 and 2 now hold two each, 1 holds one: cluster 0 loses its oldest (index 1).
        assert_eq!(b.insert(vec![12.0], 0.5, 3), 1);
        assert_eq!(b.len(), 5);
    }

    #[test]
    fn interpolates_its_training_points_when_noise_is_small() {
        let kernel = Kernel {
            lengthscale: 1.0,
            signal_variance: 1.0,
            noise_variance: 1e-8,
        };
        let x = [0.0f32, 1.0, 2.5];
        let y = [0.2, 0.7, 0.4];
        let gp = Gp::fit(kernel, &x, 1, &y).unwrap();
        let (mean, std) = gp.predict(&x);
        for i in 0..3 {
            assert!(
                (mean[i] - y[i]).abs() < 1e-5 && std[i] < 1e-3,
                "{mean:?} {std:?}"
            );
        }
        // Far from the data: the prior, mean ȳ and std σ_f.
        let (mean, std) = gp.predict(&[100.0]);
        assert!((mean[0] - 1.3 / 3.0).abs() < 1e-9 && (std[0] - 1.0).abs() < 1e-9);
    }
}
