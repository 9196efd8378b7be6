//! Input checks shared by every entry point, and the column statistics the metric and the bounds are built from.

use crate::error::{GpError, Result};

/// The number of rows of a flat row-major block of `dim` features, after checking its shape and that every
/// value is finite.
pub(crate) fn feature_rows(x: &[f32], dim: usize) -> Result<usize> {
    if dim == 0 {
        return Err(GpError::ZeroDimension);
    }
    if !x.len().is_multiple_of(dim) {
        return Err(GpError::RaggedFeatures { len: x.len(), dim });
    }
    if x.is_empty() {
        return Err(GpError::Empty);
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(GpError::NonFiniteFeature {
            row: i / dim,
            column: i % dim,
            value: x[i],
        });
    }
    Ok(x.len() / dim)
}

/// Checks a training set (features and one finite target per row) and returns the targets as f64.
pub(crate) fn training_set<Y: Copy + Into<f64>>(
    x: &[f32],
    dim: usize,
    y: &[Y],
) -> Result<Vec<f64>> {
    let rows = feature_rows(x, dim)?;
    if rows != y.len() {
        return Err(GpError::LengthMismatch {
            rows,
            targets: y.len(),
        });
    }
    let y: Vec<f64> = y.iter().map(|&v| v.into()).collect();
    if let Some(index) = y.iter().position(|v| !v.is_finite()) {
        return Err(GpError::NonFiniteTarget {
            index,
            value: y[index],
        });
    }
    Ok(y)
}

/// Per-column mean and (population) standard deviation of row-major rows.
pub(crate) fn column_stats(x: &[f32], dim: usize) -> (Vec<f64>, Vec<f64>) {
    let n = (x.len() / dim) as f64;
    let mut mean = vec![0.0; dim];
    for row in x.chunks_exact(dim) {
        for (m, &v) in mean.iter_mut().zip(row) {
            *m += f64::from(v);
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = vec![0.0; dim];
    for row in x.chunks_exact(dim) {
        for ((s, &v), m) in var.iter_mut().zip(row).zip(&mean) {
            *s += (f64::from(v) - m).powi(2);
        }
    }
    (mean, var.iter().map(|s| (s / n).sqrt()).collect())
}

/// Mean of the targets and the targets minus it: the GP has a zero prior mean on the centred targets.
pub(crate) fn centred(y: &[f64]) -> (f64, Vec<f64>) {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    (mean, y.iter().map(|v| v - mean).collect())
}
