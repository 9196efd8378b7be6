//! The one error type: every refusal names what was wrong with the input, so a bad map tile or a NaN in the
//! features surfaces as a message, never a panic deep inside a factorisation.

use thiserror::Error;

/// What the crate refuses, and why.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GpError {
    #[error("no data: at least one feature row is needed")]
    Empty,
    #[error("feature dimension must be at least 1")]
    ZeroDimension,
    #[error("{len} feature values are not a whole number of rows of {dim}")]
    RaggedFeatures { len: usize, dim: usize },
    #[error("{rows} feature rows but {targets} targets")]
    LengthMismatch { rows: usize, targets: usize },
    #[error("feature {column} of row {row} is not finite ({value})")]
    NonFiniteFeature {
        row: usize,
        column: usize,
        value: f32,
    },
    #[error("target {index} is not finite ({value})")]
    NonFiniteTarget { index: usize, value: f64 },
    #[error("the model expects {expected} features per row, got {got}")]
    DimensionMismatch { expected: usize, got: usize },
    #[error("hyperparameter {name} must be finite and positive, got {value}")]
    InvalidHyperparameter { name: &'static str, value: f64 },
    #[error("invalid setting: {0}")]
    InvalidConfig(&'static str),
    #[error("the {0} matrix is not positive definite even with jitter")]
    NotPositiveDefinite(&'static str),
}

pub type Result<T> = std::result::Result<T, GpError>;
