//! The global prior (paper IV-B-2): a Gaussian process from satellite features to the traversability the
//! vehicle registered in visited pixels, predicted for every pixel with its variance; steep DEM cells lethal.

use farsight_gp::{ArdKernel, HyperConfig, SparseConfig, SparseGp, fit_hyperparameters};

use crate::PriorError;
use crate::layers::Layer;

/// How the GP is fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct FitParams {
    /// Visited pixels the sparse GP is fitted on (a seeded, evenly spread subset when there are more).
    pub training_max: usize,
    pub hyper: HyperConfig,
    pub sparse: SparseConfig,
}

impl Default for FitParams {
    fn default() -> Self {
        Self {
            training_max: 50_000,
            // Neighbouring pixels are near-duplicates, so the likelihood alone would shrink the lengthscales
            // until the GP interpolates the drive and says nothing elsewhere: keep them ≥ one feature std.
            hyper: HyperConfig {
                lengthscale_bounds: (1.0, 1e3),
                ..HyperConfig::default()
            },
            sparse: SparseConfig::default(),
        }
    }
}

/// The fitted prior.
#[derive(Debug, Clone)]
pub struct FittedPrior {
    /// GP mean clamped to [0,1]; 0 where the DEM is too steep.
    pub traversability: Layer,
    /// Predictive variance of the latent traversability.
    pub variance: Layer,
    pub kernel: ArdKernel,
    /// Exact log marginal likelihood of the hyperparameter subsample.
    pub log_marginal_likelihood: f64,
    pub training_points: usize,
    pub visited_pixels: usize,
}

/// Fits the GP on the visited pixels of `registered` (traversability, NaN unvisited) and predicts every pixel
/// of `features` (`dim` values per pixel, pixel-major). `lethal` (from [`crate::slope::lethal_pixels`]), if
/// given, zeroes steep pixels. `progress(done, total)` counts predicted pixels.
pub fn fit_prior(
    features: &[f32],
    dim: usize,
    registered: &Layer,
    lethal: Option<&[bool]>,
    params: &FitParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<FittedPrior, PriorError> {
    let pixels = registered.width * registered.height;
    if features.len() != pixels * dim || lethal.is_some_and(|l| l.len() != pixels) {
        return Err(PriorError::Shape(format!(
            "{} feature values and {:?} lethal flags for {pixels} pixels of {dim} dimensions",
            features.len(),
            lethal.map(<[bool]>::len)
        )));
    }
    let visited: Vec<usize> = (0..pixels)
        .filter(|&i| registered.data[i].is_finite())
        .collect();
    if visited.len() < 2 {
        return Err(PriorError::Shape(format!(
            "{} visited pixels; the GP needs registered traversability to learn from",
            visited.len()
        )));
    }
    // An even stride over the visited pixels keeps the spread of a drive (neighbours are near-duplicates).
    let step = visited.len().div_ceil(params.training_max).max(1);
    let rows: Vec<usize> = visited.iter().copied().step_by(step).collect();
    let x: Vec<f32> = rows
        .iter()
        .flat_map(|&i| &features[i * dim..(i + 1) * dim])
        .copied()
        .collect();
    let y: Vec<f32> = rows.iter().map(|&i| registered.data[i]).collect();
    let fit = fit_hyperparameters(&x, dim, &y, &params.hyper)?;
    let gp = SparseGp::fit(&fit.kernel, &x, dim, &y, &params.sparse)?;
    let prediction = gp
        .into_predictor()
        .predict_map_with_progress(features, dim, progress)?;
    let traversability = prediction
        .mean
        .iter()
        .enumerate()
        .map(|(i, &m)| {
            if lethal.is_some_and(|l| l[i]) {
                0.0
            } else {
                m.clamp(0.0, 1.0)
            }
        })
        .collect();
    Ok(FittedPrior {
        traversability: Layer::new(registered.width, registered.height, traversability)?,
        variance: Layer::new(registered.width, registered.height, prediction.variance)?,
        kernel: fit.kernel,
        log_marginal_likelihood: fit.log_marginal_likelihood,
        training_points: rows.len(),
        visited_pixels: visited.len(),
    })
}
