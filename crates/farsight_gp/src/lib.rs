//! Gaussian-process regression that spreads the vehicle's experience over a whole satellite map (the paper's
//! "Global Traversability Map Generation"): traversability observed in the visited cells, regressed on
//! per-pixel satellite features, predicted with its variance for every pixel.
//!
//! - Kernel: ARD squared exponential plus Gaussian noise, [`ArdKernel`]. Features are f32 rows (N × D,
//!   row-major); targets f32 or f64.
//! - Prior mean: zero on the *centred* targets. Every model stores the training-target mean ȳ and adds it back,
//!   so far from the data the prediction returns to ȳ with variance s².
//! - [`fit_hyperparameters`]: type-II maximum likelihood on a random subsample with the exact GP.
//! - [`ExactGp`]: Cholesky, posterior, log marginal likelihood and its gradient (for n up to a few thousand).
//! - [`SparseGp`]: M inducing points (k-means in the kernel's metric), the VFE/DTC posterior, O(N M²).
//! - [`Predictor`]: what both hand out; predicts whole maps in chunks with gemm and rayon.
//!
//! Variances are those of the latent function (no observation noise), as scikit-learn's `predict(return_std)`
//! with `alpha` noise.

mod data;
mod error;
mod exact;
mod hyper;
mod kernel;
mod kmeans;
mod linalg;
mod optimize;
mod predictor;
mod sparse;

pub use error::{GpError, Result};
pub use exact::ExactGp;
pub use hyper::{HyperConfig, HyperFit, fit_hyperparameters};
pub use kernel::ArdKernel;
pub use predictor::{Prediction, Predictor};
pub use sparse::{SparseConfig, SparseGp};
