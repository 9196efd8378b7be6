//! The decoder's layers as a burn module: the same graph `farsight_decoder` exports, so the trained weights
//! go back into a [`Decoder`] and its ONNX file unchanged.

use burn::module::{Module, Param};
use burn::tensor::activation::relu;
use burn::tensor::module::conv2d;
use burn::tensor::ops::ConvOptions;
use burn::tensor::{Device, Tensor, TensorData};
use farsight_decoder::{Conv2d, Decoder, LayerError, Training};

/// One same-padded stride-1 convolution.
#[derive(Module, Debug)]
pub(crate) struct Layer {
    pub(crate) weight: Param<Tensor<4>>,
    pub(crate) bias: Param<Tensor<1>>,
}

impl Layer {
    fn new(conv: &Conv2d, device: &Device) -> Self {
        let k = conv.kernel;
        let weight = TensorData::new(
            conv.weight.clone(),
            [conv.out_channels, conv.in_channels, k, k],
        );
        let bias = TensorData::new(conv.bias.clone(), [conv.out_channels]);
        Self {
            weight: Param::from_tensor(Tensor::from_data(weight, device)),
            bias: Param::from_tensor(Tensor::from_data(bias, device)),
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let [_, _, k, _] = self.weight.dims();
        let pad = k / 2;
        conv2d(
            x,
            self.weight.val(),
            Some(self.bias.val()),
            ConvOptions::new([1, 1], [pad, pad], [1, 1], 1),
        )
    }

    fn to_conv(&self) -> Conv2d {
        let [out_channels, in_channels, kernel, _] = self.weight.dims();
        Conv2d {
            in_channels,
            out_channels,
            kernel,
            weight: values(self.weight.val()),
            bias: values(self.bias.val()),
        }
    }
}

/// f^A_θ: 1×1 conv, ReLU, ×2, 3×3 conv, ReLU, ×2, 1×1 conv.
#[derive(Module, Debug)]
pub(crate) struct Net {
    pub(crate) conv0: Layer,
    pub(crate) conv1: Layer,
    pub(crate) conv2: Layer,
}

impl Net {
    pub(crate) fn new(decoder: &Decoder, device: &Device) -> Self {
        let [c0, c1, c2] = &decoder.convs;
        Self {
            conv0: Layer::new(c0, device),
            conv1: Layer::new(c1, device),
            conv2: Layer::new(c2, device),
        }
    }

    /// Features [B, C, h, w] → logits [B, 1, 4h, 4w].
    pub(crate) fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let x = upsample2(relu(self.conv0.forward(x)));
        let x = upsample2(relu(self.conv1.forward(x)));
        self.conv2.forward(x)
    }

    pub(crate) fn to_decoder(
        &self,
        seed: u64,
        training: Option<Training>,
    ) -> Result<Decoder, LayerError> {
        Decoder::new(
            [
                self.conv0.to_conv(),
                self.conv1.to_conv(),
                self.conv2.to_conv(),
            ],
            seed,
            training,
        )
    }
}

/// Bilinear ×2 with half-pixel centres and edge clamping (ONNX Resize linear `half_pixel`, as exported) as two
/// matmuls with constant interpolation matrices, along the width then the height. burn's `interpolate` with
/// `align_corners = false` computes the same, but its backward took a quarter of a training step (measured:
/// 197 → 154 ms forward + backward at batch 8, C = 384, 9×16).
fn upsample2(x: Tensor<4>) -> Tensor<4> {
    let [b, c, h, w] = x.dims();
    let device = x.device();
    let along_w = x
        .reshape([b * c * h, w])
        .matmul(interpolation(w, &device).transpose());
    let along_h = interpolation(h, &device)
        .unsqueeze::<3>()
        .matmul(along_w.reshape([b * c, h, 2 * w]));
    along_h.reshape([b, c, 2 * h, 2 * w])
}

/// U [2n, n]: output i samples the input at (i + ½)/2 − ½, clamped to [0, n − 1], linearly between its two
/// neighbours.
fn interpolation(n: usize, device: &Device) -> Tensor<2> {
    let mut u = vec![0.0f32; 2 * n * n];
    for i in 0..2 * n {
        let source = ((i as f64 + 0.5) / 2.0 - 0.5).max(0.0);
        let low = (source.floor() as usize).min(n - 1);
        let high = (low + 1).min(n - 1);
        let t = source - low as f64;
        u[i * n + low] += (1.0 - t) as f32;
        u[i * n + high] += t as f32;
    }
    Tensor::from_data(TensorData::new(u, [2 * n, n]), device)
}

/// A tensor's values, row-major.
pub(crate) fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data()
        .try_into_vec::<f32>()
        .expect("burn float tensors are f32")
}
