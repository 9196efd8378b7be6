//! What a split's tables pool, sample by sample: each method's heading bins and heatmap pixels against the truth,
//! and the goal-conditioned outcomes of the samples where every method (and NFE) has one.

use crate::classify::{Confusion, MetricError};
use crate::goal::PathOutcome;
use crate::mask::PixelTruth;
use crate::tolerant::Tolerant;

/// `scores` divided by their largest, or all 0 when that is not positive. The EMD loss fixes the shape of A, not
/// its scale, so samples are pooled (and cut at a fraction of their largest score) scale-free.
pub fn scale_to_max(scores: &[f64]) -> Vec<f64> {
    let top = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if top > 0.0 {
        scores.iter().map(|s| s / top).collect()
    } else {
        vec![0.0; scores.len()]
    }
}

/// Pixels or bins of one method, pooled: scale-free scores for the ranking metrics and the binarised
/// prediction's counts.
#[derive(Debug, Clone, Default)]
pub struct Pooled {
    pub scores: Vec<f64>,
    pub truth: Vec<bool>,
    pub confusion: Confusion,
}

impl Pooled {
    /// One sample's scores (from [`scale_to_max`]), predicted positive at `threshold` and above.
    fn add(&mut self, scaled: &[f64], truth: &[bool], threshold: f64) -> Result<(), MetricError> {
        let pred: Vec<bool> = scaled.iter().map(|&s| s >= threshold).collect();
        self.confusion += Confusion::from(&pred, truth)?;
        self.scores.extend_from_slice(scaled);
        self.truth.extend_from_slice(truth);
        Ok(())
    }
}

/// One method's pooled classification, on a split.
#[derive(Debug, Clone, Default)]
pub struct MethodTally {
    /// Every evaluated (non-sky) heatmap pixel.
    pub pixels: Pooled,
    /// The far-field ground pixels only, scaled and cut as in `pixels`.
    pub far_pixels: Pooled,
    /// The valid heading bins (in view, with a finite score).
    pub bins: Pooled,
    pub tolerant_bins: Tolerant,
}

impl MethodTally {
    /// One sample's heading scores A_k (NaN where unknown) against the true frontier bins, the bins in view
    /// `visible`; a bin is predicted at `threshold` × the sample's largest valid score, and matched within
    /// ±`tolerance` bins for [`Tolerant`].
    pub fn add_headings(
        &mut self,
        scores: &[f32],
        visible: &[bool],
        frontier: &[bool],
        threshold: f64,
        tolerance: usize,
    ) -> Result<(), MetricError> {
        let lengths = [visible.len(), frontier.len()];
        if let Some(&truth) = lengths.iter().find(|&&n| n != scores.len()) {
            return Err(MetricError::LengthMismatch {
                values: scores.len(),
                truth,
            });
        }
        let valid: Vec<usize> = (0..scores.len())
            .filter(|&b| visible[b] && scores[b].is_finite())
            .collect();
        let scaled = scale_to_max(
            &valid
                .iter()
                .map(|&b| f64::from(scores[b]))
                .collect::<Vec<_>>(),
        );
        let truth: Vec<bool> = valid.iter().map(|&b| frontier[b]).collect();
        self.bins.add(&scaled, &truth, threshold)?;
        // Over all bins, so that neighbours are neighbours; invalid bins are neither predicted nor true.
        let mut pred_all = vec![false; scores.len()];
        let mut truth_all = vec![false; scores.len()];
        for (i, &b) in valid.iter().enumerate() {
            pred_all[b] = scaled[i] >= threshold;
            truth_all[b] = truth[i];
        }
        self.tolerant_bins += Tolerant::from(&pred_all, &truth_all, tolerance)?;
        Ok(())
    }

    /// One heatmap against its mask (`None`: not evaluated), scaled by its largest evaluated score and cut at
    /// `threshold` of it; the far field is a subset of the same prediction.
    pub fn add_image(
        &mut self,
        heatmap: &[f32],
        mask: &[Option<PixelTruth>],
        threshold: f64,
    ) -> Result<(), MetricError> {
        if heatmap.len() != mask.len() {
            return Err(MetricError::LengthMismatch {
                values: heatmap.len(),
                truth: mask.len(),
            });
        }
        let (raw, truths): (Vec<f64>, Vec<PixelTruth>) = heatmap
            .iter()
            .zip(mask)
            .filter_map(|(&p, m)| m.map(|m| (f64::from(p), m)))
            .unzip();
        let scaled = scale_to_max(&raw);
        let truth: Vec<bool> = truths.iter().map(|t| t.positive).collect();
        self.pixels.add(&scaled, &truth, threshold)?;
        let (far_scaled, far_truth): (Vec<f64>, Vec<bool>) = scaled
            .iter()
            .zip(&truths)
            .filter(|(_, t)| t.far)
            .map(|(&s, t)| (s, t.positive))
            .unzip();
        self.far_pixels.add(&far_scaled, &far_truth, threshold)
    }
}

/// A split's tallies: one [`MethodTally`] per model, and the goal-conditioned outcomes of every method and
/// baseline (NFE, …) on the same (paired) samples.
#[derive(Debug, Clone)]
pub struct SplitTally {
    pub methods: Vec<MethodTally>,
    /// Per method, then per baseline: its outcome on each paired sample.
    pub paired: Vec<Vec<PathOutcome>>,
    /// Per paired sample: whether the goal's heading was within the camera's view (a rule that chooses among
    /// the bins in view can head for it).
    pub goal_in_view: Vec<bool>,
    /// Per method, then per baseline: the goal-conditioned samples it had an outcome for.
    pub outcomes: Vec<usize>,
    /// Samples classified.
    pub samples: usize,
    /// Samples with a goal-conditioned task.
    pub goal_samples: usize,
}

impl SplitTally {
    pub fn new(models: usize, baselines: usize) -> Self {
        Self {
            methods: vec![MethodTally::default(); models],
            paired: vec![Vec::new(); models + baselines],
            goal_in_view: Vec::new(),
            outcomes: vec![0; models + baselines],
            samples: 0,
            goal_samples: 0,
        }
    }

    /// One goal-conditioned sample's outcomes, per method then per baseline: kept only if every one has one,
    /// so that every method's mean is over the same samples.
    pub fn add_outcomes(&mut self, outcomes: &[Option<PathOutcome>], goal_in_view: bool) {
        assert_eq!(
            outcomes.len(),
            self.paired.len(),
            "one outcome per method and baseline"
        );
        self.goal_samples += 1;
        for (count, outcome) in self.outcomes.iter_mut().zip(outcomes) {
            *count += usize::from(outcome.is_some());
        }
        if let Some(all) = outcomes.iter().copied().collect::<Option<Vec<_>>>() {
            for (paired, outcome) in self.paired.iter_mut().zip(all) {
                paired.push(outcome);
            }
            self.goal_in_view.push(goal_in_view);
        }
    }
}

/// A mean with its sample standard deviation and its standard error (standard deviation / √n).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub mean: f64,
    /// `None` below two values, as `standard_error`.
    pub standard_deviation: Option<f64>,
    pub standard_error: Option<f64>,
    pub n: usize,
}

impl Summary {
    /// `None` for no values.
    pub fn of(values: &[f64]) -> Option<Self> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let variance = (n > 1)
            .then(|| values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64);
        Some(Self {
            mean,
            standard_deviation: variance.map(f64::sqrt),
            standard_error: variance.map(|v| (v / n as f64).sqrt()),
            n,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_are_scaled_to_their_largest() {
        assert_eq!(scale_to_max(&[1.0, 4.0, 2.0]), vec![0.25, 1.0, 0.5]);
        assert_eq!(scale_to_max(&[0.0, 0.0]), vec![0.0, 0.0]);
        assert_eq!(scale_to_max(&[-1.0, -2.0]), vec![0.0, 0.0]);
        assert!(scale_to_max(&[]).is_empty());
    }

    #[test]
    fn heading_bins_pool_valid_bins_scaled_per_sample() {
        let mut tally = MethodTally::default();
        // Bin 0 out of view, bin 4 unknown; the largest valid score 0.4 at bin 2; cut at 0.5 → bins 2 and 3.
        let scores = [9.0, 0.1, 0.4, 0.2, f32::NAN, 0.1];
        let visible = [false, true, true, true, true, true];
        let frontier = [true, false, false, false, true, true];
        tally
            .add_headings(&scores, &visible, &frontier, 0.5, 2)
            .unwrap();
        assert_eq!(tally.bins.truth, vec![false, false, false, true]);
        let expected: Vec<f64> = [0.1f32, 0.4, 0.2, 0.1]
            .iter()
            .map(|&s| f64::from(s) / f64::from(0.4f32))
            .collect();
        assert_eq!(tally.bins.scores, expected);
        let c = tally.bins.confusion;
        assert_eq!(
            (
                c.true_positives,
                c.false_positives,
                c.false_negatives,
                c.true_negatives
            ),
            (0, 2, 1, 1)
        );
        assert_eq!(c.base_rate(), 0.25);
        // Predictions 2 and 3 are within two bins of the frontier at 5; it is recalled.
        assert_eq!(
            tally.tolerant_bins,
            Tolerant {
                matched_predictions: 1,
                predictions: 2,
                recalled_truths: 1,
                truths: 1
            }
        );
        // A second sample with eight times the scale pools alike.
        let scaled_up: Vec<f32> = scores.iter().map(|s| 8.0 * s).collect();
        tally
            .add_headings(&scaled_up, &visible, &frontier, 0.5, 2)
            .unwrap();
        assert_eq!(tally.bins.confusion.false_positives, 4);
        assert!(
            tally
                .add_headings(&scores, &visible[1..], &frontier, 0.5, 2)
                .is_err()
        );
    }

    #[test]
    fn images_are_scaled_over_evaluated_pixels_and_the_far_field_is_a_subset() {
        let mut tally = MethodTally::default();
        let t = |positive, far| Some(PixelTruth { positive, far });
        // The sky pixel's score 8 neither scales nor counts.
        let heatmap = [8.0, 2.0, 1.0, 0.5, 0.0];
        let mask = [
            None,
            t(true, false),
            t(true, true),
            t(false, true),
            t(false, false),
        ];
        tally.add_image(&heatmap, &mask, 0.5).unwrap();
        assert_eq!(tally.pixels.scores, vec![1.0, 0.5, 0.25, 0.0]);
        assert_eq!(tally.pixels.truth, vec![true, true, false, false]);
        assert_eq!(tally.pixels.confusion.true_positives, 2);
        assert_eq!(tally.pixels.confusion.true_negatives, 2);
        assert_eq!(tally.far_pixels.scores, vec![0.5, 0.25]);
        assert_eq!(tally.far_pixels.truth, vec![true, false]);
        assert_eq!(tally.far_pixels.confusion.true_positives, 1);
        assert!(tally.add_image(&heatmap[1..], &mask, 0.5).is_err());
    }

    #[test]
    fn goal_outcomes_are_kept_only_where_every_method_has_one() {
        let mut split = SplitTally::new(2, 1);
        let o = |e| {
            Some(PathOutcome {
                heading_error: e,
                mhd: 10.0 * e,
                regret: 5.0 * e,
            })
        };
        split.add_outcomes(&[o(0.1), o(0.2), o(0.3)], true);
        split.add_outcomes(&[o(0.4), None, o(0.6)], true);
        split.add_outcomes(&[o(0.7), o(0.8), o(0.9)], false);
        assert_eq!(split.goal_samples, 3);
        assert_eq!(split.outcomes, vec![3, 2, 3]);
        let errors: Vec<Vec<f64>> = split
            .paired
            .iter()
            .map(|p| p.iter().map(|o| o.heading_error).collect())
            .collect();
        assert_eq!(errors, vec![vec![0.1, 0.7], vec![0.2, 0.8], vec![0.3, 0.9]]);
        assert_eq!(split.goal_in_view, vec![true, false]);
    }

    #[test]
    fn summaries_have_the_mean_and_its_standard_error() {
        let s = Summary::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!((s.mean, s.n), (2.5, 4));
        // Sample variance 5/3; standard error √(5/3 / 4).
        assert!((s.standard_error.unwrap() - (5.0f64 / 12.0).sqrt()).abs() < 1e-15);
        assert!((s.standard_deviation.unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(
            Summary::of(&[0.3]),
            Some(Summary {
                mean: 0.3,
                standard_deviation: None,
                standard_error: None,
                n: 1
            })
        );
        assert_eq!(Summary::of(&[]), None);
    }
}
