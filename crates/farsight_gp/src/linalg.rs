//! Blocked dense factorisations. nalgebra's own Cholesky and triangular solves are column-by-column axpy loops;
//! for the n ≈ 1000 kernel matrices of the hyperparameter search, pushing the O(n³) work into gemm (which
//! nalgebra hands to matrixmultiply) is what keeps one marginal-likelihood evaluation in tens of milliseconds.

use nalgebra::{Cholesky, DMatrix};

/// Block size: large enough for gemm to reach its speed, small enough that the unblocked parts stay cheap.
const BLOCK: usize = 64;

/// The lower Cholesky factor of a symmetric positive definite matrix (its lower triangle is read), right-looking
/// by blocks of columns; `None` when a pivot is not positive.
pub(crate) fn cholesky(mut a: DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    for k in (0..n).step_by(BLOCK) {
        let b = BLOCK.min(n - k);
        let diag = Cholesky::new(a.view((k, k), (b, b)).into_owned())?.unpack();
        a.view_mut((k, k), (b, b)).copy_from(&diag);
        let rest = n - k - b;
        if rest == 0 {
            break;
        }
        // Panel P = A₂₁ L₁₁⁻ᵀ, i.e. L₁₁ Pᵀ = A₂₁ᵀ; then the trailing update A₂₂ −= P Pᵀ, one gemm per block
        // column and only on and below the diagonal (the upper triangle is never read).
        let mut panel_t = a.view((k + b, k), (rest, b)).transpose();
        // Cannot fail: the diagonal of a Cholesky factor is positive.
        let solved = diag.solve_lower_triangular_mut(&mut panel_t);
        debug_assert!(solved);
        let panel = panel_t.transpose();
        a.view_mut((k + b, k), (rest, b)).copy_from(&panel);
        for j in (0..rest).step_by(BLOCK) {
            let w = BLOCK.min(rest - j);
            a.view_mut((k + b + j, k + b + j), (rest - j, w)).gemm(
                -1.0,
                &panel.rows(j, rest - j),
                &panel_t.columns(j, w),
                1.0,
            );
        }
    }
    a.fill_upper_triangle(0.0, 1);
    Some(a)
}

/// The Cholesky factor of `a + εI` for the smallest ε in `jitter, 10·jitter, …` (up to `max_jitter`) that
/// factorises; returns the factor and the ε used. Inducing-point matrices are often numerically singular.
pub(crate) fn cholesky_jittered(
    a: &DMatrix<f64>,
    jitter: f64,
    max_jitter: f64,
) -> Option<(DMatrix<f64>, f64)> {
    let mut eps = jitter;
    while eps <= max_jitter {
        let mut shifted = a.clone();
        for i in 0..a.nrows() {
            shifted[(i, i)] += eps;
        }
        if let Some(l) = cholesky(shifted) {
            return Some((l, eps));
        }
        eps *= 10.0;
    }
    None
}

/// Solves L X = B for a lower-triangular L with a positive diagonal, by blocks of rows: each block is one gemm
/// against the rows already solved and a small substitution.
pub(crate) fn solve_lower(l: &DMatrix<f64>, mut x: DMatrix<f64>) -> DMatrix<f64> {
    let n = l.nrows();
    for k in (0..n).step_by(BLOCK) {
        let b = BLOCK.min(n - k);
        let (done, mut rest) = x.rows_range_pair_mut(..k, k..k + b);
        if k > 0 {
            rest.gemm(-1.0, &l.view((k, 0), (b, k)), &done, 1.0);
        }
        let solved = l.view((k, k), (b, b)).solve_lower_triangular_mut(&mut rest);
        debug_assert!(solved);
    }
    x
}

/// L⁻¹ for a lower-triangular L, by blocks of rows. The inverse is lower triangular too, so block row k needs
/// only the leading k columns of the rows above it: n³/3 flops, not the n³ of solving against the identity.
pub(crate) fn lower_inverse(l: &DMatrix<f64>) -> DMatrix<f64> {
    let n = l.nrows();
    let mut x = DMatrix::zeros(n, n);
    for k in (0..n).step_by(BLOCK) {
        let b = BLOCK.min(n - k);
        let (done, mut rows) = x.rows_range_pair_mut(..k, k..k + b);
        // X_k,<k = −L_kk⁻¹ L_k,<k X_<k,<k and X_kk = L_kk⁻¹.
        let mut block = rows.columns_mut(0, k + b);
        if k > 0 {
            block
                .columns_mut(0, k)
                .gemm(-1.0, &l.view((k, 0), (b, k)), &done.columns(0, k), 0.0);
        }
        block.columns_mut(k, b).fill_with_identity();
        let solved = l
            .view((k, k), (b, b))
            .solve_lower_triangular_mut(&mut block);
        debug_assert!(solved);
    }
    x
}

/// (L Lᵀ)⁻¹ = L⁻ᵀ L⁻¹ from L⁻¹, by blocks of rows: only the non-zero parts of the triangular factors are
/// multiplied (2n³/3 flops rather than 2n³), the upper triangle is formed and mirrored.
pub(crate) fn inverse_from_lower_inverse(linv: &DMatrix<f64>) -> DMatrix<f64> {
    let n = linv.nrows();
    let mut out = DMatrix::zeros(n, n);
    for j in (0..n).step_by(BLOCK) {
        let (b, rest) = (BLOCK.min(n - j), n - j);
        // Rows j..j+b from column j on: L⁻¹[j.., j..j+b]ᵀ L⁻¹[j.., j..]; the rows above j are zero in both.
        let left = linv.view((j, j), (rest, b)).transpose();
        out.view_mut((j, j), (b, rest))
            .gemm(1.0, &left, &linv.view((j, j), (rest, rest)), 0.0);
    }
    out.fill_lower_triangle_with_upper_triangle();
    out
}

/// Solves Lᵀ X = B for the same L (backward substitution by blocks). Only M × M and single-column systems come
/// here, so the updates are nalgebra's dot-product `gemm_tr`.
pub(crate) fn solve_lower_transposed(l: &DMatrix<f64>, mut x: DMatrix<f64>) -> DMatrix<f64> {
    let n = l.nrows();
    let starts: Vec<usize> = (0..n).step_by(BLOCK).collect();
    for &k in starts.iter().rev() {
        let b = BLOCK.min(n - k);
        let (mut current, done) = x.rows_range_pair_mut(k..k + b, k + b..);
        if k + b < n {
            current.gemm_tr(-1.0, &l.view((k + b, k), (n - k - b, b)), &done, 1.0);
        }
        let solved = l
            .view((k, k), (b, b))
            .tr_solve_lower_triangular_mut(&mut current);
        debug_assert!(solved);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(n: usize) -> DMatrix<f64> {
        let a = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 17) as f64 / 17.0 - 0.5);
        &a * a.transpose() + DMatrix::identity(n, n) * 0.5
    }

    #[test]
    fn blocked_cholesky_and_solves_match_nalgebra() {
        // 150 spans two full blocks and a partial one.
        let a = spd(150);
        let l = cholesky(a.clone()).unwrap();
        let reference = Cholesky::new(a.clone()).unwrap().unpack();
        assert!((&l - &reference).amax() < 1e-10);
        let b = DMatrix::from_fn(150, 7, |i, j| (i as f64 * 0.1 + j as f64).sin());
        let x = solve_lower(&l, b.clone());
        assert!((&l * &x - &b).amax() < 1e-10);
        let y = solve_lower_transposed(&l, b.clone());
        assert!((l.transpose() * &y - &b).amax() < 1e-10);
        let linv = lower_inverse(&l);
        assert!((&l * &linv - DMatrix::identity(150, 150)).amax() < 1e-10);
        assert!(
            (inverse_from_lower_inverse(&linv) * &a - DMatrix::identity(150, 150)).amax() < 1e-8
        );
    }

    #[test]
    fn indefinite_matrix_is_refused_and_jitter_rescues_a_singular_one() {
        let mut a = spd(70);
        a[(69, 69)] = -1.0;
        assert!(cholesky(a).is_none());
        let ones = DMatrix::from_element(70, 70, 1.0);
        let (_, eps) = cholesky_jittered(&ones, 1e-12, 1e-2).unwrap();
        assert!(eps < 1e-2);
    }
}
