//! How well a satellite prior agrees with the true traversability (evaluation only): the two things the label
//! pipeline needs from it, measured apart. Lethal ground blocks the frontiers' line of sight and the paths, so
//! the prior must rank it below passable ground (AUROC of 1 − prior against the true lethal pixels); passable
//! ground steers the paths, so its order must agree (Spearman's ρ over the truly passable pixels).

use farsight_courses::agreement::spearman;
use serde::Serialize;

use crate::classify::{MetricError, roc_auc};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PriorQuality {
    pub pixels: usize,
    /// Share of the pixels that are truly lethal (traversability 0).
    pub true_lethal_rate: f64,
    /// AUROC of 1 − prior as a lethal score against the true lethal pixels.
    pub lethal_auroc: f64,
    /// Of the truly lethal pixels, the share the prior calls lethal (0), and of those it calls lethal, the
    /// share that truly are.
    pub lethal_recall: f64,
    pub lethal_precision: f64,
    /// Spearman's ρ between prior and truth over the truly passable pixels.
    pub passable_spearman: f64,
    /// Spearman's ρ over all pixels (the one figure reported before lethal and passable were told apart).
    pub overall_spearman: f64,
}

/// Compares `prior` with `truth` (both traversability per pixel, 0 lethal; NaN pixels are left out).
pub fn prior_quality(prior: &[f32], truth: &[f32]) -> Result<PriorQuality, MetricError> {
    assert_eq!(prior.len(), truth.len(), "one value per pixel in each");
    let (p, t): (Vec<f64>, Vec<f64>) = prior
        .iter()
        .zip(truth)
        .filter(|(p, t)| p.is_finite() && t.is_finite())
        .map(|(&p, &t)| (f64::from(p), f64::from(t)))
        .unzip();
    let lethal: Vec<bool> = t.iter().map(|&t| t <= 0.0).collect();
    let lethal_score: Vec<f64> = p.iter().map(|p| 1.0 - p).collect();
    let lethal_auroc = roc_auc(&lethal_score, &lethal)?;
    let said_lethal = p.iter().filter(|&&p| p <= 0.0).count();
    let both = p
        .iter()
        .zip(&lethal)
        .filter(|&(&p, &l)| l && p <= 0.0)
        .count();
    let truly_lethal = lethal.iter().filter(|&&l| l).count();
    let (pp, tp): (Vec<f64>, Vec<f64>) = p
        .iter()
        .zip(&t)
        .filter(|&(_, &t)| t > 0.0)
        .map(|(&p, &t)| (p, t))
        .unzip();
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok(PriorQuality {
        pixels: p.len(),
        true_lethal_rate: ratio(truly_lethal, p.len()),
        lethal_auroc,
        lethal_recall: ratio(both, truly_lethal),
        lethal_precision: ratio(both, said_lethal),
        passable_spearman: spearman(&pp, &tp).unwrap_or(f64::NAN),
        overall_spearman: spearman(&p, &t).unwrap_or(f64::NAN),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_perfect_prior_and_one_that_sees_through_lethal_ground() {
        let truth = [0.0, 0.0, 0.2, 0.5, 0.9, 1.0];
        let perfect = prior_quality(&truth, &truth).unwrap();
        assert_eq!(perfect.lethal_auroc, 1.0);
        assert_eq!(
            (perfect.lethal_recall, perfect.lethal_precision),
            (1.0, 1.0)
        );
        assert!((perfect.passable_spearman - 1.0).abs() < 1e-12);
        assert!((perfect.true_lethal_rate - 1.0 / 3.0).abs() < 1e-12);
        // The lethal pixels rated as good as the best ground: ranked last as lethal, never called lethal,
        // while the passable order is intact.
        let blind = prior_quality(&[1.0, 1.0, 0.2, 0.5, 0.9, 1.0], &truth).unwrap();
        assert!(blind.lethal_auroc < 0.3, "{}", blind.lethal_auroc);
        assert_eq!(blind.lethal_recall, 0.0);
        assert!((blind.passable_spearman - 1.0).abs() < 1e-12);
    }

    #[test]
    fn nan_pixels_are_left_out_and_one_class_is_an_error() {
        let q = prior_quality(&[f32::NAN, 0.0, 1.0], &[0.0, 0.0, 1.0]).unwrap();
        assert_eq!(q.pixels, 2);
        assert!(
            prior_quality(&[0.5, 0.6], &[0.5, 0.6]).is_err(),
            "no lethal pixel"
        );
    }
}
