//! Eq. 8 as tensor operations over the node's own [`HeadingTable`]: with M the dense [P, K] assignment of
//! heatmap pixels to bins, A = ((e^p ⊙ p)·M) ⊘ (e^p·M). Two matmuls with a constant M are differentiable in
//! p and cheap (P = 2304, K = 128 for a 36×64 heatmap).

use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Tensor, TensorData};
use farsight_heading::HeadingTable;

/// The table as tensors on one device.
pub(crate) struct Fold {
    /// [P, K], 1 where pixel p falls into bin k.
    assignment: Tensor<2>,
    /// 1 added to the denominators of empty bins, so they give 0 instead of 0/0 (and no NaN gradient).
    empty: Tensor<2>,
}

impl Fold {
    pub(crate) fn new(table: &HeadingTable, device: &Device) -> Self {
        let camera = table.camera();
        let pixels = camera.width as usize * camera.height as usize;
        let bins = table.bins().count;
        let mut m = vec![0.0f32; pixels * bins];
        for (&p, &k) in table.pixel_indices().iter().zip(table.bin_indices()) {
            m[p as usize * bins + k as usize] = 1.0;
        }
        let empty = table
            .covered_bins()
            .iter()
            .map(|&c| f32::from(u8::from(!c)))
            .collect();
        Self {
            assignment: Tensor::from_data(TensorData::new(m, [pixels, bins]), device),
            empty: Tensor::from_data(TensorData::new(empty, [1, bins]), device),
        }
    }

    /// Logits [B, 1, H, W] → A [B, K], 0 in bins no pixel falls into.
    pub(crate) fn scores(&self, logits: Tensor<4>) -> Tensor<2> {
        let [b, _, h, w] = logits.dims();
        let p = sigmoid(logits.reshape([b, h * w]));
        let e = p.clone().exp();
        let num = (e.clone() * p).matmul(self.assignment.clone());
        let den = e.matmul(self.assignment.clone()) + self.empty.clone();
        num / den
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_heading::{HeadingBins, Intrinsics, Mount};
    use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

    #[test]
    fn scores_equal_the_nodes_fold_on_the_same_heatmap() {
        // A 36×64 heatmap of a 46° camera, tilted and yawed, over 128 bins: some bins empty.
        let camera = Intrinsics {
            fx: 75.4,
            fy: 75.4,
            cx: 31.5,
            cy: 17.5,
            width: 64,
            height: 36,
        };
        let bins = HeadingBins {
            count: 128,
            min: -std::f64::consts::FRAC_PI_2,
            max: std::f64::consts::FRAC_PI_2,
        };
        let table = HeadingTable::new(camera, &Mount::from_rpy(0.02, 0.15, 0.3), bins).unwrap();
        let device = Device::flex();
        let fold = Fold::new(&table, &device);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let logits: Vec<f32> = (0..3 * 36 * 64)
            .map(|_| rng.random::<f32>() * 8.0 - 4.0)
            .collect();
        let ours = fold.scores(Tensor::from_data(
            TensorData::new(logits.clone(), [3, 1, 36, 64]),
            &device,
        ));
        let ours = crate::model::values(ours);
        let covered = table.covered_bins();
        assert!(covered.iter().filter(|c| **c).count() > 30);
        assert!(covered.contains(&false));
        for (sample, heatmap) in logits.chunks(36 * 64).enumerate() {
            let p: Vec<f32> = heatmap.iter().map(|x| 1.0 / (1.0 + (-x).exp())).collect();
            let expected = table.fold(&p);
            for k in 0..128 {
                let a = ours[sample * 128 + k];
                if covered[k] {
                    let d = (a - expected[k]).abs();
                    assert!(
                        d <= 1e-6,
                        "sample {sample}, bin {k}: {a} vs fold {}",
                        expected[k]
                    );
                } else {
                    assert!(expected[k].is_nan() && a == 0.0, "bin {k}: {a}");
                }
            }
        }
    }
}
