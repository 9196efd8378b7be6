//! The three training losses, each returned as its named parts (batch means) whose sum is the loss, so the
//! history can show what each part contributes. Masks are 0/1 tensors built on the host, so no NaN label
//! ever enters a tensor.

use burn::tensor::Tensor;
use burn::tensor::activation::{log_sigmoid, relu};

/// Keeps the gradient of √x finite where the two cumulative sums agree exactly.
const SQRT_EPSILON: f32 = 1e-12;

/// A loss's parts by name; the loss is their sum.
pub(crate) type Parts = Vec<(&'static str, Tensor<1>)>;

/// The loss: the sum of its parts.
pub(crate) fn total(parts: Parts) -> Tensor<1> {
    (parts.into_iter().map(|(_, t)| t))
        .reduce(|a, b| a + b)
        .expect("a loss has parts")
}

/// Eq. 9 over the valid bins (`mask`): `emd` = ‖cs(p_A) − cs(p_A*)‖₂ / K² and `regulariser` = λ·Σ|A_k|,
/// p = A/ΣA over those bins; `has_frontier` [B, 1] is 0 for a sample whose A* sums to 0, whose EMD is left out.
pub(crate) fn emd(
    scores: Tensor<2>,
    labels: Tensor<2>,
    mask: Tensor<2>,
    has_frontier: Tensor<2>,
    lambda_reg: f32,
) -> Parts {
    let [_, bins] = scores.dims();
    let a = scores * mask.clone();
    let target = labels * mask;
    // A > 0 wherever the mask is set, and a sample with no valid bin has no frontier either: the clamps only
    // stop 0/0 in rows whose EMD term is then multiplied by 0.
    let p = a.clone() / a.clone().sum_dim(1).clamp_min(1e-12);
    let q = target.clone() / target.sum_dim(1).clamp_min(1e-12);
    let distance = (p - q)
        .cumsum(1)
        .square()
        .sum_dim(1)
        .add_scalar(SQRT_EPSILON)
        .sqrt()
        .div_scalar((bins * bins) as f32);
    let regulariser = a.abs().sum_dim(1).mul_scalar(lambda_reg);
    vec![
        ("emd", (distance * has_frontier).mean()),
        ("regulariser", regulariser.mean()),
    ]
}

/// DOS: `mse` against the smoothed demonstration `target` over the valid bins (`mask`), and `rank` =
/// `rank_weight` times the mean hinge max(0, margin − (A_d − A_k)) over the `rivals` k (valid bins far enough
/// from d). `demonstrated` is one-hot [B, K] at d.
pub(crate) fn dos(
    scores: Tensor<2>,
    target: Tensor<2>,
    demonstrated: Tensor<2>,
    rivals: Tensor<2>,
    mask: Tensor<2>,
    rank_weight: f32,
    margin: f32,
) -> Parts {
    let mse = (scores.clone() - target).square() * mask.clone();
    let mse = mse.sum_dim(1) / mask.sum_dim(1);
    let at_demonstrated = (scores.clone() * demonstrated).sum_dim(1);
    let hinge = relu((scores - at_demonstrated).add_scalar(margin)) * rivals.clone();
    let rank = hinge.sum_dim(1) / rivals.sum_dim(1).clamp_min(1.0);
    vec![
        ("mse", mse.mean()),
        ("rank", rank.mul_scalar(rank_weight).mean()),
    ]
}

/// DOS's rows for a sample demonstrated at bin `d`: the target exp(−(k − d)²/2σ²) (σ = `sigma` bins) over the
/// `covered` bins, 0 elsewhere, and its rivals: the covered bins more than `exclude` bins from d. A decoder
/// of a few bins' resolution cannot rank d above its neighbours, so those are neither rivals nor zeros.
/// Bin distances do not wrap: the camera covers less than the bins' span.
pub(crate) fn dos_rows(
    d: usize,
    covered: &[bool],
    sigma: f32,
    exclude: usize,
) -> (Vec<f32>, Vec<f32>) {
    covered
        .iter()
        .enumerate()
        .map(|(k, &c)| {
            let offset = k.abs_diff(d);
            let target = (-((offset * offset) as f32) / (2.0 * sigma * sigma)).exp();
            let valid = f32::from(u8::from(c));
            (
                valid * target,
                valid * f32::from(u8::from(offset > exclude)),
            )
        })
        .unzip()
}

/// LRN: binary cross-entropy of sigmoid(logits) against 0/1 targets, positives weighted by `pos_weight`;
/// log σ(x) and log σ(−x) straight from the logits, so saturated logits stay finite.
pub(crate) fn bce(logits: Tensor<2>, targets: Tensor<2>, pos_weight: f32) -> Parts {
    let positive = targets.clone() * log_sigmoid(logits.clone()).mul_scalar(pos_weight);
    let negative = (targets.neg().add_scalar(1.0)) * log_sigmoid(logits.neg());
    vec![("bce", (positive + negative).neg().mean())]
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    fn tensor(rows: &[&[f32]]) -> Tensor<2> {
        let cols = rows[0].len();
        let flat: Vec<f32> = rows.iter().flat_map(|r| r.iter().copied()).collect();
        Tensor::from_data(TensorData::new(flat, [rows.len(), cols]), &Device::flex())
    }

    fn scalar(parts: Parts) -> f64 {
        f64::from(total(parts).into_scalar::<f32>())
    }

    fn part(parts: &Parts, name: &str) -> f64 {
        let (_, t) = parts.iter().find(|(n, _)| *n == name).unwrap();
        f64::from(t.clone().into_scalar::<f32>())
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-6 * b.abs().max(1e-3)
    }

    #[test]
    fn emd_matches_the_closed_form_on_hand_made_vectors() {
        // K = 4, all bins valid. p = A/ΣA = [.1 .2 .3 .4]; q = A*/ΣA* = [.4 .3 .2 .1]; cs differences
        // [-.3 -.4 -.3 0] → ‖·‖ = √0.34; over K² = 16. Regulariser λ·ΣA = 0.5·1.0.
        let a = tensor(&[&[0.1, 0.2, 0.3, 0.4]]);
        let t = tensor(&[&[0.8, 0.6, 0.4, 0.2]]);
        let ones = tensor(&[&[1.0; 4]]);
        let has = tensor(&[&[1.0]]);
        let l = scalar(emd(a.clone(), t.clone(), ones.clone(), has.clone(), 0.0));
        assert!(close(l, 0.34f64.sqrt() / 16.0), "{l}");
        let parts = emd(a.clone(), t.clone(), ones, has.clone(), 0.5);
        assert!(close(part(&parts, "emd"), 0.34f64.sqrt() / 16.0));
        assert!(close(part(&parts, "regulariser"), 0.5));
        let l = scalar(parts);
        assert!(close(l, 0.34f64.sqrt() / 16.0 + 0.5), "{l}");

        // Mask bin 0 out: p = [.2 .3 .4]/.9, q = [.6 .4 .2]/1.2 over the valid bins; the cumsum runs over
        // all K = 4 (a masked bin adds 0), and the scale stays 1/K².
        let mask = tensor(&[&[0.0, 1.0, 1.0, 1.0]]);
        let l = scalar(emd(a.clone(), t.clone(), mask, has, 0.0));
        let (p, q) = (
            [0.2 / 0.9, 0.3 / 0.9, 0.4 / 0.9],
            [0.5, 1.0 / 3.0, 1.0 / 6.0],
        );
        let (mut cp, mut cq, mut sum) = (0.0, 0.0, 0.0);
        for i in 0..3 {
            cp += p[i];
            cq += q[i];
            sum += (cp - cq) * (cp - cq);
        }
        assert!(
            close(l, f64::sqrt(sum) / 16.0),
            "{l} vs {}",
            sum.sqrt() / 16.0
        );

        // Mass at opposite ends: cs differences [1 1 1 0] → √3 / 16. The same distribution gives ~0.
        let ends = scalar(emd(
            tensor(&[&[1.0, 0.0, 0.0, 0.0], &[0.3, 0.3, 0.2, 0.2]]),
            tensor(&[&[0.0, 0.0, 0.0, 1.0], &[0.6, 0.6, 0.4, 0.4]]),
            tensor(&[&[1.0; 4], &[1.0; 4]]),
            tensor(&[&[1.0], &[1.0]]),
            0.0,
        ));
        // Batch mean of √3/16 and √ε/16.
        assert!(close(ends, (3f64.sqrt() + 1e-6) / 32.0), "{ends}");

        // No frontier in view: only the regulariser, and no NaN from 0/0.
        let none = scalar(emd(
            a,
            tensor(&[&[0.0; 4]]),
            tensor(&[&[1.0; 4]]),
            tensor(&[&[0.0]]),
            0.25,
        ));
        assert!(close(none, 0.25), "{none}");
    }

    #[test]
    fn dos_and_bce_match_hand_computed_values() {
        // Bins 0..4 of 6 covered, demonstrated bin 1, σ = 1 bin, ±1 bin left out of the hinge.
        let covered = [true, true, true, true, true, false];
        let (target, rivals) = dos_rows(1, &covered, 1.0, 1);
        let g = |k: f64| (-(k - 1.0) * (k - 1.0) / 2.0).exp();
        let expected = [g(0.0), 1.0, g(2.0), g(3.0), g(4.0), 0.0];
        assert!(
            target
                .iter()
                .zip(expected)
                .all(|(&t, e)| close(t.into(), e)),
            "{target:?}"
        );
        assert_eq!(rivals, [0.0, 0.0, 0.0, 1.0, 1.0, 0.0]);

        // MSE over the 5 covered bins to that target; margin 0.1: bin 2 scores above bin 1 unpunished (a
        // neighbour), bin 3 is beaten by 0.3 (hinge 0), bin 4 beats it by 0.05 (hinge 0.15) → mean 0.075.
        let scores = [0.5, 0.6, 0.7, 0.3, 0.65, 0.9];
        let mse = (0..5)
            .map(|k| (scores[k] - f64::from(target[k])).powi(2))
            .sum::<f64>()
            / 5.0;
        let parts = dos(
            tensor(&[&scores.map(|v| v as f32)]),
            tensor(&[&target]),
            tensor(&[&[0.0, 1.0, 0.0, 0.0, 0.0, 0.0]]),
            tensor(&[&rivals]),
            tensor(&[&covered.map(|c| f32::from(u8::from(c)))]),
            2.0,
            0.1,
        );
        assert!(close(part(&parts, "mse"), mse), "{mse}");
        assert!(close(part(&parts, "rank"), 2.0 * 0.075));
        assert!(close(scalar(parts), mse + 0.15));

        // −[w·y·log σ(x) + (1−y)·log(1 − σ(x))], one positive (w = 3) and one negative, and a saturated
        // logit that a naive log(σ) would turn into −inf.
        let s = |x: f64| 1.0 / (1.0 + (-x).exp());
        let l = scalar(bce(tensor(&[&[0.5, -1.0]]), tensor(&[&[1.0, 0.0]]), 3.0));
        let expected = -(3.0 * s(0.5).ln() + (1.0 - s(-1.0)).ln()) / 2.0;
        assert!(close(l, expected), "{l} vs {expected}");
        let l = scalar(bce(tensor(&[&[-200.0]]), tensor(&[&[1.0]]), 1.0));
        assert!(close(l, 200.0), "{l}");
    }
}
