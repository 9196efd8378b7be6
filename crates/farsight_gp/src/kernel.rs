//! The ARD squared-exponential kernel, k(x, x') = s² exp(−½ Σ_d ((x_d − x'_d) / l_d)²), with Gaussian noise σ²
//! on the observations, and its evaluation on whole blocks of rows as one gemm.

use nalgebra::{DMatrix, DMatrixView, Dyn};

use crate::error::{GpError, Result};

/// Hyperparameters: one lengthscale per feature, the signal variance s² and the noise variance σ².
#[derive(Debug, Clone, PartialEq)]
pub struct ArdKernel {
    lengthscales: Vec<f64>,
    signal_variance: f64,
    noise_variance: f64,
}

impl ArdKernel {
    /// Checks that every value is finite and positive (a zero lengthscale or variance has no meaning here).
    pub fn new(lengthscales: Vec<f64>, signal_variance: f64, noise_variance: f64) -> Result<Self> {
        if lengthscales.is_empty() {
            return Err(GpError::ZeroDimension);
        }
        let positive = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(GpError::InvalidHyperparameter { name, value })
            }
        };
        for &l in &lengthscales {
            positive("lengthscale", l)?;
        }
        positive("signal_variance", signal_variance)?;
        positive("noise_variance", noise_variance)?;
        Ok(Self {
            lengthscales,
            signal_variance,
            noise_variance,
        })
    }

    /// The hyperparameters as the optimiser sees them: `[log l_1 … log l_D, log s², log σ²]`.
    pub fn from_log_params(theta: &[f64]) -> Result<Self> {
        let Some((log_l, &[log_s2, log_noise])) = theta.split_last_chunk::<2>() else {
            return Err(GpError::InvalidConfig(
                "log-parameters need D + 2 ≥ 3 values",
            ));
        };
        Self::new(
            log_l.iter().map(|v| v.exp()).collect(),
            log_s2.exp(),
            log_noise.exp(),
        )
    }

    /// `[log l_1 … log l_D, log s², log σ²]`, the order of [`crate::ExactGp::log_marginal_likelihood_gradient`].
    pub fn log_params(&self) -> Vec<f64> {
        self.lengthscales
            .iter()
            .chain([&self.signal_variance, &self.noise_variance])
            .map(|v| v.ln())
            .collect()
    }

    pub fn dim(&self) -> usize {
        self.lengthscales.len()
    }

    pub fn lengthscales(&self) -> &[f64] {
        &self.lengthscales
    }

    pub fn signal_variance(&self) -> f64 {
        self.signal_variance
    }

    pub fn noise_variance(&self) -> f64 {
        self.noise_variance
    }

    pub(crate) fn check_dim(&self, dim: usize) -> Result<()> {
        if dim == self.dim() {
            Ok(())
        } else {
            Err(GpError::DimensionMismatch {
                expected: self.dim(),
                got: dim,
            })
        }
    }
}

/// The kernel's metric: rows shifted by a centre and divided by the lengthscales. The kernel is shift-invariant,
/// so centring changes nothing but keeps ‖x‖² small, which is what makes ‖x‖² + ‖z‖² − 2x·z accurate in f32.
#[derive(Debug, Clone)]
pub(crate) struct Metric {
    centre: Vec<f64>,
    inv_lengthscale: Vec<f64>,
}

impl Metric {
    pub(crate) fn new(kernel: &ArdKernel, centre: Vec<f64>) -> Self {
        Self {
            centre,
            inv_lengthscale: kernel.lengthscales.iter().map(|l| l.recip()).collect(),
        }
    }

    pub(crate) fn dim(&self) -> usize {
        self.centre.len()
    }

    /// Row-major rows as the columns of a D × n matrix: nalgebra is column-major, so this is a straight copy.
    pub(crate) fn columns(&self, x: &[f32]) -> DMatrix<f64> {
        let dim = self.dim();
        DMatrix::from_fn(dim, x.len() / dim, |d, j| {
            (f64::from(x[j * dim + d]) - self.centre[d]) * self.inv_lengthscale[d]
        })
    }

    /// The inverse of [`Metric::columns`]: scaled columns back to row-major rows in feature units.
    pub(crate) fn unscale(&self, columns: &DMatrix<f64>) -> Vec<f32> {
        let mut rows = Vec::with_capacity(columns.len());
        for col in columns.column_iter() {
            for (d, v) in col.iter().enumerate() {
                rows.push((v / self.inv_lengthscale[d] + self.centre[d]) as f32);
            }
        }
        rows
    }
}

/// Squared norms of the columns.
pub(crate) fn column_norms(cols: &DMatrix<f64>) -> Vec<f64> {
    cols.column_iter().map(|c| c.norm_squared()).collect()
}

/// k(a_i, b_j) = s² exp(a_i·b_j − ½‖a_i‖² − ½‖b_j‖²) for scaled rows `a` (M × D, norms `a_sq`) against scaled
/// columns `b` (D × c): the cross products are one gemm, the rest is elementwise. The exponent is capped at 0,
/// as a squared distance cannot be negative.
pub(crate) fn cross_covariance(
    a: &DMatrix<f64>,
    a_sq: &[f64],
    b: &DMatrix<f64>,
    signal_variance: f64,
) -> DMatrix<f64> {
    let b_sq = column_norms(b);
    // `*` is gemm into fresh (unzeroed) storage.
    let mut k = a * b;
    let half_a: Vec<f64> = a_sq.iter().map(|v| 0.5 * v).collect();
    let half_b: Vec<f64> = b_sq.iter().map(|v| 0.5 * v).collect();
    exponentiate(k.as_mut_slice(), &half_a, &half_b, signal_variance);
    k
}

/// Turns the cross products (column-major, one column per `half_b`) into kernel values in place. With AVX2 and
/// FMA at hand the same loop is compiled for them (4 lanes instead of SSE2's 2): it is a third of a map chunk.
fn exponentiate(k: &mut [f64], half_a: &[f64], half_b: &[f64], signal_variance: f64) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has just been found to support both features.
        unsafe { exponentiate_avx2(k, half_a, half_b, signal_variance) };
        return;
    }
    exponentiate_portable::<false>(k, half_a, half_b, signal_variance);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn exponentiate_avx2(k: &mut [f64], half_a: &[f64], half_b: &[f64], signal_variance: f64) {
    exponentiate_portable::<true>(k, half_a, half_b, signal_variance);
}

/// Plain slices and branch-free selects, so that the loop, exponential included, vectorises. `FUSED` asks for
/// fused multiply-adds, which are one instruction with FMA and a slow libm call without.
#[inline(always)]
fn exponentiate_portable<const FUSED: bool>(
    k: &mut [f64],
    half_a: &[f64],
    half_b: &[f64],
    signal_variance: f64,
) {
    for (col, hb) in k.chunks_exact_mut(half_a.len()).zip(half_b) {
        for (v, ha) in col.iter_mut().zip(half_a) {
            let exponent = *v - ha - hb;
            *v = signal_variance
                * exp_nonpositive::<FUSED>(if exponent < 0.0 { exponent } else { 0.0 });
        }
    }
}

/// e^x for x ≤ 0 to a few ulp (exp(−708) and below flush to about 3e-308), written so that LLVM vectorises it: a
/// map chunk evaluates M exponentials per pixel, and the libm call costs as much as the variance gemm.
/// x = k ln 2 + r with |r| ≤ ln 2 / 2; e^r by its Taylor series to r¹²; 2^k written into the exponent bits.
#[inline(always)]
pub(crate) fn exp_nonpositive<const FUSED: bool>(x: f64) -> f64 {
    // Adding 1.5·2⁵² rounds to an integer, which then sits in the low bits of the sum.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    // ln 2 split so that k · LN2_HI is exact (fdlibm's constants).
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    const INV_FACTORIALS: [f64; 12] = [
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ];
    let x = if x > -708.0 { x } else { -708.0 };
    let t = x * std::f64::consts::LOG2_E + ROUND;
    let k = t - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let p = INV_FACTORIALS
        .iter()
        .fold(1.0_f64 / 479_001_600.0, |p, &c| {
            if FUSED { p.mul_add(r, c) } else { p * r + c }
        });
    let two_k = f64::from_bits(t.to_bits().wrapping_sub(ROUND.to_bits()).wrapping_add(1023) << 52);
    p * two_k
}

/// The transpose of a matrix as a strided view, so gemm reads it in place (nalgebra's `tr_mul` is dot products,
/// not the blocked gemm). Only ever the right operand: for products with a dimension ≤ 5 nalgebra 0.34 falls back
/// to column axpys that step wrongly through a left operand with a row stride.
pub(crate) fn transposed(m: &DMatrix<f64>) -> DMatrixView<'_, f64, Dyn, Dyn> {
    DMatrixView::from_slice_with_strides(m.as_slice(), m.ncols(), m.nrows(), m.nrows(), 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exponential_matches_libm() {
        let worst = (0..=200_000)
            .map(|i| -708.0 * f64::from(i) / 200_000.0)
            .map(|x| {
                let fused = ((exp_nonpositive::<true>(x) - x.exp()) / x.exp()).abs();
                let plain = ((exp_nonpositive::<false>(x) - x.exp()) / x.exp()).abs();
                fused.max(plain)
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-15, "relative error {worst:e}");
        assert_eq!(exp_nonpositive::<false>(0.0), 1.0);
        assert!(exp_nonpositive::<false>(-1e6) < 1e-300);
    }
}
