//! Binary classification metrics, each equal to scikit-learn's (`roc_auc_score`, `average_precision_score`,
//! `precision_score` / `recall_score` / `f1_score` with `zero_division=0`), which `tests/reference.rs` checks.

use std::iter::Sum;
use std::ops::AddAssign;

/// Why a metric is not defined for the given samples.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricError {
    #[error("no samples")]
    Empty,
    #[error("{values} values but {truth} labels")]
    LengthMismatch { values: usize, truth: usize },
    #[error("score {value} at index {index}: scores must be finite")]
    NonFiniteScore { index: usize, value: f64 },
    #[error(
        "only one class present in the labels (all {0}): AUROC is not defined (scikit-learn raises too)"
    )]
    OneClass(bool),
    #[error(
        "no positive label: average precision is not defined (scikit-learn warns and returns 0)"
    )]
    NoPositives,
}

/// Area under the ROC curve: one curve point per distinct score (tied scores move together, diagonally),
/// trapezoidal area, as `sklearn.metrics.roc_auc_score`. Errors on empty or mismatched input, a non-finite
/// score, or labels of one class only.
pub fn roc_auc(scores: &[f64], truth: &[bool]) -> Result<f64, MetricError> {
    let points = curve(scores, truth)?;
    let &(negatives, positives) = points.last().expect("curve of a non-empty input");
    if positives == 0 || negatives == 0 {
        return Err(MetricError::OneClass(positives > 0));
    }
    let (n, p) = (negatives as f64, positives as f64);
    let mut area = 0.0;
    let (mut fpr0, mut tpr0) = (0.0, 0.0);
    for &(fp, tp) in &points {
        let (fpr, tpr) = (fp as f64 / n, tp as f64 / p);
        area += (fpr - fpr0) * (tpr + tpr0) / 2.0;
        (fpr0, tpr0) = (fpr, tpr);
    }
    Ok(area)
}

/// Average precision (area under the precision-recall curve, not interpolated): Σ (R_n − R_{n−1}) · P_n over
/// the distinct scores from the highest down, as `sklearn.metrics.average_precision_score`. Errors on empty or
/// mismatched input, a non-finite score, or no positive label.
pub fn average_precision(scores: &[f64], truth: &[bool]) -> Result<f64, MetricError> {
    let points = curve(scores, truth)?;
    let &(_, positives) = points.last().expect("curve of a non-empty input");
    if positives == 0 {
        return Err(MetricError::NoPositives);
    }
    let p = positives as f64;
    let mut sum = 0.0;
    let mut recall0 = 0.0;
    for &(fp, tp) in &points {
        let recall = tp as f64 / p;
        sum += (recall - recall0) * (tp as f64 / (tp + fp) as f64);
        recall0 = recall;
    }
    Ok(sum)
}

/// The cumulative (false positive, true positive) counts at each distinct score, highest score first:
/// scikit-learn's `confusion_matrix_at_thresholds`.
fn curve(scores: &[f64], truth: &[bool]) -> Result<Vec<(usize, usize)>, MetricError> {
    check_lengths(scores.len(), truth.len())?;
    if scores.is_empty() {
        return Err(MetricError::Empty);
    }
    if let Some((index, &value)) = scores.iter().enumerate().find(|(_, s)| !s.is_finite()) {
        return Err(MetricError::NonFiniteScore { index, value });
    }
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_unstable_by(|&a, &b| scores[b].total_cmp(&scores[a]));
    let mut points = Vec::new();
    let (mut fp, mut tp) = (0, 0);
    for (k, &i) in order.iter().enumerate() {
        if truth[i] {
            tp += 1;
        } else {
            fp += 1;
        }
        // `!=`, not the sort's total order, decides ties: −0.0 and 0.0 are one threshold, as in numpy.
        if order.get(k + 1).is_none_or(|&j| scores[j] != scores[i]) {
            points.push((fp, tp));
        }
    }
    Ok(points)
}

fn check_lengths(values: usize, truth: usize) -> Result<(), MetricError> {
    if values == truth {
        Ok(())
    } else {
        Err(MetricError::LengthMismatch { values, truth })
    }
}

/// Counts of a binary prediction against the truth. Counts add up over samples ([`AddAssign`], [`Sum`]), so
/// the ratios of the total are micro-averaged, as the paper's tables pool a split's pixels or heading bins.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Confusion {
    pub true_positives: u64,
    pub false_positives: u64,
    pub false_negatives: u64,
    pub true_negatives: u64,
}

impl Confusion {
    /// The counts of `pred` against `truth` (empty slices give zero counts, so an empty sample adds nothing).
    pub fn from(pred: &[bool], truth: &[bool]) -> Result<Self, MetricError> {
        check_lengths(pred.len(), truth.len())?;
        let mut counts = Self::default();
        for (&p, &t) in pred.iter().zip(truth) {
            *match (p, t) {
                (true, true) => &mut counts.true_positives,
                (true, false) => &mut counts.false_positives,
                (false, true) => &mut counts.false_negatives,
                (false, false) => &mut counts.true_negatives,
            } += 1;
        }
        Ok(counts)
    }

    /// TP / (TP + FP); 0 when nothing is predicted positive (`zero_division=0`).
    pub fn precision(&self) -> f64 {
        ratio(
            self.true_positives,
            self.true_positives + self.false_positives,
        )
    }

    /// TP / (TP + FN); 0 when no label is positive (`zero_division=0`).
    pub fn recall(&self) -> f64 {
        ratio(
            self.true_positives,
            self.true_positives + self.false_negatives,
        )
    }

    /// 2·TP / (2·TP + FP + FN), the harmonic mean of precision and recall; 0 when there is neither a positive
    /// prediction nor a positive label (`zero_division=0`).
    pub fn f1(&self) -> f64 {
        ratio(
            2 * self.true_positives,
            2 * self.true_positives + self.false_positives + self.false_negatives,
        )
    }

    /// (TP + FN) / all: the share of positive labels, the precision and AUPRC of a guess; 0 when empty.
    pub fn base_rate(&self) -> f64 {
        ratio(
            self.true_positives + self.false_negatives,
            self.true_positives + self.false_positives + self.false_negatives + self.true_negatives,
        )
    }
}

pub(crate) fn ratio(numerator: u64, denominator: u64) -> f64 {
    if denominator == 0 {
        0.0
    } else {
        numerator as f64 / denominator as f64
    }
}

impl AddAssign for Confusion {
    fn add_assign(&mut self, other: Self) {
        self.true_positives += other.true_positives;
        self.false_positives += other.false_positives;
        self.false_negatives += other.false_negatives;
        self.true_negatives += other.true_negatives;
    }
}

impl Sum for Confusion {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::default(), |mut total, c| {
            total += c;
            total
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degenerate_inputs_are_named() {
        assert_eq!(roc_auc(&[], &[]), Err(MetricError::Empty));
        assert_eq!(
            roc_auc(&[0.1, 0.2], &[true]),
            Err(MetricError::LengthMismatch {
                values: 2,
                truth: 1
            })
        );
        let nan = roc_auc(&[0.1, f64::NAN], &[true, false]);
        assert!(
            matches!(nan, Err(MetricError::NonFiniteScore { index: 1, value }) if value.is_nan())
        );
        assert_eq!(
            roc_auc(&[0.1, 0.2], &[true, true]),
            Err(MetricError::OneClass(true))
        );
        assert_eq!(
            roc_auc(&[0.1, 0.2], &[false, false]),
            Err(MetricError::OneClass(false))
        );
        assert_eq!(
            average_precision(&[0.1, 0.2], &[false, false]),
            Err(MetricError::NoPositives)
        );
        // All positive is well defined for AP: every precision is 1.
        assert_eq!(average_precision(&[0.1, 0.2], &[true, true]), Ok(1.0));
        assert!(Confusion::from(&[true], &[]).is_err());
    }

    #[test]
    fn zero_division_gives_zero_and_counts_add_up() {
        let none = Confusion::from(&[false, false], &[false, false]).unwrap();
        assert_eq!(
            (none.precision(), none.recall(), none.f1()),
            (0.0, 0.0, 0.0)
        );
        let a = Confusion::from(&[true, false, true], &[true, true, false]).unwrap();
        let b = Confusion::from(&[true, true], &[true, true]).unwrap();
        let total: Confusion = [a, b].into_iter().sum();
        let pooled = Confusion::from(
            &[true, false, true, true, true],
            &[true, true, false, true, true],
        )
        .unwrap();
        assert_eq!(total, pooled);
        assert_eq!(total.precision(), 3.0 / 4.0);
        assert_eq!(total.recall(), 3.0 / 4.0);
        assert_eq!(total.f1(), 3.0 / 4.0);
        assert_eq!(total.base_rate(), 4.0 / 5.0);
        assert_eq!(Confusion::default().base_rate(), 0.0);
    }
}
