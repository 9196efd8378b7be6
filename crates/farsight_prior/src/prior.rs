//! The global prior (paper IV-B-2): a Gaussian process from satellite features to the traversability the
//! vehicle registered in visited pixels, predicted for every pixel with its variance; steep DEM cells lethal.
//!
//! Lethal evidence (LiDAR steps under the drive) is learnt apart, by a second GP on the 0/1 lethal indicator
//! of every observed pixel, read as the probability p that a pixel is lethal: the prior is the expected
//! traversability (1 − p)·t, and lethal where p > ½. Averaged into the cost, a trunk seen among passable
//! ground would vanish, and the label pipeline would see through forests and rock.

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
    /// P(lethal) per pixel, where lethal evidence was given.
    pub lethal_probability: Option<Layer>,
    pub kernel: ArdKernel,
    /// Exact log marginal likelihood of the hyperparameter subsample.
    pub log_marginal_likelihood: f64,
    pub training_points: usize,
    pub visited_pixels: usize,
}

/// Fits the GP on the visited pixels of `registered` (traversability, NaN unvisited) and predicts every pixel
/// of `features` (`dim` values per pixel, pixel-major). `lethal_evidence` (1 lethal, 0 passable, NaN
/// unobserved: `Registration::lethal`), if given and holding both kinds, trains the lethal classifier.
/// `steep` (from [`crate::slope::lethal_pixels`]), if given, zeroes steep pixels. `progress(done, total)`
/// counts predicted pixels of each GP.
pub fn fit_prior(
    features: &[f32],
    dim: usize,
    registered: &Layer,
    lethal_evidence: Option<&Layer>,
    steep: Option<&[bool]>,
    params: &FitParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<FittedPrior, PriorError> {
    let pixels = registered.width * registered.height;
    let evidence_len = lethal_evidence.map(|l| l.data.len());
    if features.len() != pixels * dim
        || steep.is_some_and(|l| l.len() != pixels)
        || evidence_len.is_some_and(|n| n != pixels)
    {
        return Err(PriorError::Shape(format!(
            "{} feature values, {:?} steep flags and {evidence_len:?} lethal observations for {pixels} pixels of {dim} dimensions",
            features.len(),
            steep.map(<[bool]>::len),
        )));
    }
    let passable = fit_layer(features, dim, &registered.data, params, &mut *progress).map_err(
        |e| match e {
            PriorError::Shape(why) => PriorError::Shape(format!("traversability: {why}")),
            e => e,
        },
    )?;
    // Lethal evidence of one kind only (a drive that never met an obstacle) says nothing to classify.
    let kinds = lethal_evidence.map(|l| {
        let lethal = l.data.iter().filter(|&&v| v == 1.0).count();
        (lethal, l.data.iter().filter(|&&v| v == 0.0).count())
    });
    let lethal = match (lethal_evidence, kinds) {
        (Some(evidence), Some((l, p))) if l > 0 && p > 0 => {
            Some(fit_layer(features, dim, &evidence.data, params, progress)?)
        }
        _ => None,
    };
    let probability: Option<Vec<f32>> = lethal
        .as_ref()
        .map(|l| l.mean.iter().map(|p| p.clamp(0.0, 1.0)).collect());
    let traversability = passable
        .mean
        .iter()
        .enumerate()
        .map(|(i, &m)| {
            let p = probability.as_ref().map_or(0.0, |p| p[i]);
            if steep.is_some_and(|l| l[i]) || p > 0.5 {
                0.0
            } else {
                (1.0 - p) * m.clamp(0.0, 1.0)
            }
        })
        .collect();
    let (w, h) = (registered.width, registered.height);
    Ok(FittedPrior {
        traversability: Layer::new(w, h, traversability)?,
        variance: Layer::new(w, h, passable.variance)?,
        lethal_probability: probability.map(|p| Layer::new(w, h, p)).transpose()?,
        kernel: passable.kernel,
        log_marginal_likelihood: passable.log_marginal_likelihood,
        training_points: passable.training_points,
        visited_pixels: passable.visited_pixels,
    })
}

/// One GP from the features to the finite values of `targets`, predicted for every pixel.
struct LayerFit {
    mean: Vec<f32>,
    variance: Vec<f32>,
    kernel: ArdKernel,
    log_marginal_likelihood: f64,
    training_points: usize,
    visited_pixels: usize,
}

fn fit_layer(
    features: &[f32],
    dim: usize,
    targets: &[f32],
    params: &FitParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<LayerFit, PriorError> {
    let visited: Vec<usize> = (0..targets.len())
        .filter(|&i| targets[i].is_finite())
        .collect();
    if visited.len() < 2 {
        return Err(PriorError::Shape(format!(
            "{} visited pixels; the GP needs registered values to learn from",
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
    let y: Vec<f32> = rows.iter().map(|&i| targets[i]).collect();
    let fit = fit_hyperparameters(&x, dim, &y, &params.hyper)?;
    let gp = SparseGp::fit(&fit.kernel, &x, dim, &y, &params.sparse)?;
    let prediction = gp
        .into_predictor()
        .predict_map_with_progress(features, dim, progress)?;
    Ok(LayerFit {
        mean: prediction.mean,
        variance: prediction.variance,
        kernel: fit.kernel,
        log_marginal_likelihood: fit.log_marginal_likelihood,
        training_points: rows.len(),
        visited_pixels: visited.len(),
    })
}
