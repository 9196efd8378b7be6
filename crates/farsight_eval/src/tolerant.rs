//! Precision and recall of heading bins with a tolerance: an exact 1.4° bin match asks more than a heatmap of
//! 16 feature columns can give, so a detection one or two bins off a frontier counts as found.

use std::ops::AddAssign;

use crate::classify::{MetricError, ratio};

/// Counts of a binary prediction over adjacent bins against the truth, matched within ±`tolerance` bins. They
/// add up over samples, so the ratios of the total pool a split's bins as [`Confusion`](crate::Confusion)'s do.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tolerant {
    /// Predicted positives with a true positive within the tolerance.
    pub matched_predictions: u64,
    pub predictions: u64,
    /// True positives with a predicted positive within the tolerance.
    pub recalled_truths: u64,
    pub truths: u64,
}

impl Tolerant {
    /// The counts of `pred` against `truth`, index i and j matching when |i − j| ≤ `tolerance` (bins are not
    /// wrapped around: a camera sees less than half the circle). With `tolerance` 0 these are the exact counts.
    pub fn from(pred: &[bool], truth: &[bool], tolerance: usize) -> Result<Self, MetricError> {
        if pred.len() != truth.len() {
            return Err(MetricError::LengthMismatch {
                values: pred.len(),
                truth: truth.len(),
            });
        }
        let near = |of: &[bool], i: usize| {
            let lo = i.saturating_sub(tolerance);
            let hi = (i + tolerance).min(of.len() - 1);
            of[lo..=hi].contains(&true)
        };
        let mut counts = Self::default();
        for i in 0..pred.len() {
            if pred[i] {
                counts.predictions += 1;
                counts.matched_predictions += u64::from(near(truth, i));
            }
            if truth[i] {
                counts.truths += 1;
                counts.recalled_truths += u64::from(near(pred, i));
            }
        }
        Ok(counts)
    }

    /// Matched predictions / predictions; 0 when nothing is predicted positive.
    pub fn precision(&self) -> f64 {
        ratio(self.matched_predictions, self.predictions)
    }

    /// Recalled truths / truths; 0 when no bin is truly positive.
    pub fn recall(&self) -> f64 {
        ratio(self.recalled_truths, self.truths)
    }

    /// The harmonic mean of [`precision`](Self::precision) and [`recall`](Self::recall); 0 when both are.
    pub fn f1(&self) -> f64 {
        let (p, r) = (self.precision(), self.recall());
        if p + r == 0.0 {
            0.0
        } else {
            2.0 * p * r / (p + r)
        }
    }
}

impl AddAssign for Tolerant {
    fn add_assign(&mut self, other: Self) {
        self.matched_predictions += other.matched_predictions;
        self.predictions += other.predictions;
        self.recalled_truths += other.recalled_truths;
        self.truths += other.truths;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Confusion;

    fn bins(positive: &[usize], n: usize) -> Vec<bool> {
        (0..n).map(|i| positive.contains(&i)).collect()
    }

    #[test]
    fn a_prediction_one_bin_off_is_found_within_the_tolerance_only() {
        let truth = bins(&[5], 12);
        let pred = bins(&[6], 12);
        let exact = Confusion::from(&pred, &truth).unwrap();
        assert_eq!((exact.precision(), exact.recall()), (0.0, 0.0));
        let off = Tolerant::from(&pred, &truth, 2).unwrap();
        assert_eq!((off.precision(), off.recall(), off.f1()), (1.0, 1.0, 1.0));
        // Three bins off is beyond ±2.
        let far = Tolerant::from(&bins(&[8], 12), &truth, 2).unwrap();
        assert_eq!((far.precision(), far.recall(), far.f1()), (0.0, 0.0, 0.0));
    }

    #[test]
    fn precision_and_recall_count_predictions_and_truths_separately() {
        // Truths at 2 and 9; predictions at 0, 1, 2, 3 (all within 2 of bin 2) and 6 (3 from 9).
        let truth = bins(&[2, 9], 12);
        let pred = bins(&[0, 1, 2, 3, 6], 12);
        let t = Tolerant::from(&pred, &truth, 2).unwrap();
        assert_eq!(
            t,
            Tolerant {
                matched_predictions: 4,
                predictions: 5,
                recalled_truths: 1,
                truths: 2
            }
        );
        assert_eq!((t.precision(), t.recall()), (0.8, 0.5));
        assert!((t.f1() - 2.0 * 0.8 * 0.5 / 1.3).abs() < 1e-15);
        // The ends of the bins are not wrapped: bin 0 is not near bin 11.
        let ends = Tolerant::from(&bins(&[0], 12), &bins(&[11], 12), 2).unwrap();
        assert_eq!(ends.matched_predictions + ends.recalled_truths, 0);
        // Counts add up over samples.
        let mut both = t;
        both += ends;
        assert_eq!((both.predictions, both.truths), (6, 3));
        assert!(Tolerant::from(&[true], &[], 2).is_err());
        assert_eq!(Tolerant::from(&[], &[], 2).unwrap(), Tolerant::default());
    }

    #[test]
    fn without_tolerance_it_is_the_exact_confusion() {
        let pred = [true, false, true, true, false, false, true, false];
        let truth = [true, true, false, true, false, true, false, false];
        let exact = Confusion::from(&pred, &truth).unwrap();
        let t = Tolerant::from(&pred, &truth, 0).unwrap();
        assert_eq!(t.precision(), exact.precision());
        assert_eq!(t.recall(), exact.recall());
        assert!((t.f1() - exact.f1()).abs() < 1e-15);
    }
}
