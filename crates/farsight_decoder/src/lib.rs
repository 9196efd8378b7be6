//! The affordance decoder f^A_θ of the paper (eq. 7) as an ONNX model that `affordance_head` runs: FeatureMap
//! tensor `features` [1, C, h, w] in, heatmap logits `logits` [1, 1, 4h, 4w] out.
//!
//! Layers: 1×1 conv C→64, ReLU, bilinear ×2 (`Resize` linear, half_pixel), 3×3 conv 64→32, ReLU, bilinear ×2,
//! 1×1 conv 32→1 (the hidden widths 64 and 32 are the default; [`Decoder::seeded`] takes others). The
//! [`Decoder::untrained`] weights are seeded He-uniform draws, so the heatmap is a fixed random function of the
//! features, not an affordance: the model says so in its `doc_string` and in the metadata entry
//! `farsight.untrained = true`. A decoder whose [`Decoder::training`] is set (as `farsight_train` returns it)
//! is written with `farsight.untrained = false` and `farsight.training.*` entries saying how it was trained.
//!
//! The ONNX file is written from the hand-written onnx.proto messages in [`onnx`], so the project's own code
//! exports it; `cargo run -p farsight_decoder --example export_decoder -- OUT.onnx` writes one.

pub mod onnx;

use onnx::{
    AttributeProto, GraphProto, ModelProto, NodeProto, OperatorSetIdProto, StringStringEntryProto,
    TensorProto, ValueInfoProto,
};
use prost::Message;
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

/// Name of the graph's input, [1, C, h, w].
pub const INPUT: &str = "features";
/// Name of the graph's output, [1, 1, UPSAMPLE·h, UPSAMPLE·w], logits (the node applies the sigmoid).
pub const OUTPUT: &str = "logits";
/// Heatmap cells per feature cell along each axis (two ×2 resizes).
pub const UPSAMPLE: usize = 4;
/// ONNX operator set of the graph (Resize with `half_pixel` as PyTorch's `align_corners=False`).
pub const OPSET: i64 = 17;
/// IR version 8 is the one that goes with opset 17.
const IR_VERSION: i64 = 8;
/// Hidden widths of the shipped architecture: 1×1 conv C→64, 3×3 conv 64→32.
pub const HIDDEN: [usize; 2] = [64, 32];

/// Why given layers do not make a decoder.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LayerError {
    #[error("conv{layer}: kernel {got}, the architecture has {expected}")]
    Kernel {
        layer: usize,
        expected: usize,
        got: usize,
    },
    #[error("conv{layer}: {got} input channels, the layer before gives {expected}")]
    Chain {
        layer: usize,
        expected: usize,
        got: usize,
    },
    #[error("conv2: {0} output channels, the heatmap has 1")]
    Output(usize),
    #[error("conv{layer}: {got} {what} values, its shape needs {expected}")]
    Length {
        layer: usize,
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("conv{layer}: a {what} value is not finite")]
    NotFinite { layer: usize, what: &'static str },
}

/// How a trained decoder's weights were obtained; written into the model's metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Training {
    /// The loss and its settings, e.g. `ours (EMD, eq. 9, lambda_reg = 0.01)`.
    pub method: String,
    /// Epochs run, and the one whose weights these are (the best validation loss).
    pub epochs: usize,
    pub best_epoch: usize,
    /// What it was trained on (a dataset path or name; the caller knows it).
    pub dataset: String,
    /// Samples trained on and held out for validation.
    pub train_samples: usize,
    pub validation_samples: usize,
    /// Losses of the kept epoch; no validation loss without a validation split.
    pub train_loss: f32,
    pub validation_loss: Option<f32>,
}

/// A 2-D convolution with stride 1 and "same" zero padding.
#[derive(Debug, Clone, PartialEq)]
pub struct Conv2d {
    pub in_channels: usize,
    pub out_channels: usize,
    /// Odd kernel size k (k×k); padding is k/2 on every side.
    pub kernel: usize,
    /// [out, in, k, k] row-major, as ONNX's `Conv` weight.
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

impl Conv2d {
    /// He-uniform weights (bound √(6/fan_in)) so activations keep their scale through the ReLUs, small biases.
    fn seeded(
        rng: &mut ChaCha8Rng,
        in_channels: usize,
        out_channels: usize,
        kernel: usize,
    ) -> Self {
        let fan_in = (in_channels * kernel * kernel) as f32;
        let bound = (6.0 / fan_in).sqrt();
        let mut draw = |n: usize, bound: f32| -> Vec<f32> {
            (0..n)
                .map(|_| (rng.random::<f32>() * 2.0 - 1.0) * bound)
                .collect()
        };
        Self {
            in_channels,
            out_channels,
            kernel,
            weight: draw(out_channels * in_channels * kernel * kernel, bound),
            bias: draw(out_channels, 0.1),
        }
    }
}

/// The decoder's layers and weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoder {
    /// Feature channels C the decoder expects (384 for DINOv2-S/14, 768 for C-RADIOv3-B).
    pub channels: usize,
    /// The seed of the initial weights, recorded in the model's metadata.
    pub seed: u64,
    /// 1×1 C→64, 3×3 64→32, 1×1 32→1; a ReLU after the first two, a ×2 bilinear resize after each ReLU.
    pub convs: [Conv2d; 3],
    /// `None` for the seeded placeholder.
    pub training: Option<Training>,
}

impl Decoder {
    /// The untrained decoder for `channels` feature channels: the same seed gives the same weights everywhere
    /// (ChaCha8 is a portable stream).
    pub fn untrained(channels: usize, seed: u64) -> Self {
        Self::seeded(channels, HIDDEN, seed)
    }

    /// Seeded weights with other hidden widths (the initial weights of training).
    pub fn seeded(channels: usize, hidden: [usize; 2], seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let convs = [
            Conv2d::seeded(&mut rng, channels, hidden[0], 1),
            Conv2d::seeded(&mut rng, hidden[0], hidden[1], 3),
            Conv2d::seeded(&mut rng, hidden[1], 1, 1),
        ];
        Self {
            channels,
            seed,
            convs,
            training: None,
        }
    }

    /// A decoder from given layers, checked against the architecture: kernels 1, 3, 1, each layer's input
    /// the previous one's output, one output channel, weight and bias lengths matching, all values finite.
    pub fn new(
        convs: [Conv2d; 3],
        seed: u64,
        training: Option<Training>,
    ) -> Result<Self, LayerError> {
        let mut expected_in = convs[0].in_channels;
        for (layer, (conv, kernel)) in convs.iter().zip([1, 3, 1]).enumerate() {
            if conv.kernel != kernel {
                return Err(LayerError::Kernel {
                    layer,
                    expected: kernel,
                    got: conv.kernel,
                });
            }
            if conv.in_channels != expected_in {
                return Err(LayerError::Chain {
                    layer,
                    expected: expected_in,
                    got: conv.in_channels,
                });
            }
            let weights = conv.out_channels * conv.in_channels * kernel * kernel;
            for (what, expected, values) in [
                ("weight", weights, &conv.weight),
                ("bias", conv.out_channels, &conv.bias),
            ] {
                if values.len() != expected {
                    return Err(LayerError::Length {
                        layer,
                        what,
                        expected,
                        got: values.len(),
                    });
                }
                if !values.iter().all(|v| v.is_finite()) {
                    return Err(LayerError::NotFinite { layer, what });
                }
            }
            expected_in = conv.out_channels;
        }
        if expected_in != 1 {
            return Err(LayerError::Output(expected_in));
        }
        Ok(Self {
            channels: convs[0].in_channels,
            seed,
            convs,
            training,
        })
    }

    /// The ONNX graph: `features` [1, C, height, width] → `logits` [1, 1, 4·height, 4·width].
    pub fn to_model(&self) -> ModelProto {
        let mut initializer = vec![TensorProto::float("up_scales", &[4], &[1.0, 1.0, 2.0, 2.0])];
        let mut node = Vec::new();
        let mut x = INPUT.to_owned();
        for (i, conv) in self.convs.iter().enumerate() {
            let (w, b) = (format!("conv{i}.weight"), format!("conv{i}.bias"));
            let k = conv.kernel;
            initializer.push(TensorProto::float(
                &w,
                &[conv.out_channels, conv.in_channels, k, k],
                &conv.weight,
            ));
            initializer.push(TensorProto::float(&b, &[conv.out_channels], &conv.bias));
            let pad = (k / 2) as i64;
            let out = if i + 1 == self.convs.len() {
                OUTPUT.to_owned()
            } else {
                format!("conv{i}")
            };
            node.push(NodeProto {
                input: vec![x, w, b],
                output: vec![out.clone()],
                name: format!("conv{i}"),
                op_type: "Conv".into(),
                attribute: vec![
                    AttributeProto::ints("kernel_shape", &[k as i64, k as i64]),
                    AttributeProto::ints("pads", &[pad, pad, pad, pad]),
                ],
            });
            x = out;
            if i + 1 < self.convs.len() {
                let (relu, up) = (format!("relu{i}"), format!("up{i}"));
                node.push(NodeProto {
                    input: vec![x],
                    output: vec![relu.clone()],
                    name: relu.clone(),
                    op_type: "Relu".into(),
                    ..Default::default()
                });
                // Inputs X, roi (absent), scales.
                node.push(NodeProto {
                    input: vec![relu, String::new(), "up_scales".into()],
                    output: vec![up.clone()],
                    name: up.clone(),
                    op_type: "Resize".into(),
                    attribute: vec![
                        AttributeProto::string("mode", "linear"),
                        AttributeProto::string("coordinate_transformation_mode", "half_pixel"),
                    ],
                });
                x = up;
            }
        }
        let (doc_string, metadata) = self.description();
        ModelProto {
            ir_version: IR_VERSION,
            opset_import: vec![OperatorSetIdProto {
                domain: String::new(),
                version: OPSET,
            }],
            producer_name: "farsight_decoder".into(),
            producer_version: env!("CARGO_PKG_VERSION").into(),
            model_version: 1,
            doc_string,
            graph: Some(GraphProto {
                node,
                name: "affordance_decoder".into(),
                initializer,
                doc_string: "FeatureMap [1,C,h,w] -> heatmap logits [1,1,4h,4w]".into(),
                input: vec![ValueInfoProto::float_tensor(
                    INPUT,
                    &[Ok(1), Ok(self.channels as i64), Err("height"), Err("width")],
                )],
                output: vec![ValueInfoProto::float_tensor(
                    OUTPUT,
                    &[Ok(1), Ok(1), Err("out_height"), Err("out_width")],
                )],
            }),
            metadata_props: metadata
                .into_iter()
                .map(|(key, value)| StringStringEntryProto {
                    key: key.into(),
                    value,
                })
                .collect(),
        }
    }

    /// The model's `doc_string` and metadata entries: what the weights are and where they came from.
    fn description(&self) -> (String, Vec<(&'static str, String)>) {
        let seed = ("farsight.seed", self.seed.to_string());
        let Some(t) = &self.training else {
            let doc = format!(
                "UNTRAINED affordance decoder (seeded weights, seed {}): a placeholder until training exists; \
                 its heatmap is not an affordance.",
                self.seed
            );
            return (doc, vec![("farsight.untrained", "true".into()), seed]);
        };
        let validation = t
            .validation_loss
            .map_or_else(|| "none".to_owned(), |v| v.to_string());
        let doc = format!(
            "Affordance decoder trained by {} on {} ({} training, {} validation samples): epoch {} of {}, \
             train loss {}, validation loss {validation}.",
            t.method,
            t.dataset,
            t.train_samples,
            t.validation_samples,
            t.best_epoch,
            t.epochs,
            t.train_loss
        );
        let metadata = vec![
            ("farsight.untrained", "false".into()),
            seed,
            ("farsight.training.method", t.method.clone()),
            ("farsight.training.dataset", t.dataset.clone()),
            ("farsight.training.epochs", t.epochs.to_string()),
            ("farsight.training.best_epoch", t.best_epoch.to_string()),
            (
                "farsight.training.train_samples",
                t.train_samples.to_string(),
            ),
            (
                "farsight.training.validation_samples",
                t.validation_samples.to_string(),
            ),
            ("farsight.training.train_loss", t.train_loss.to_string()),
            ("farsight.training.validation_loss", validation),
        ];
        (doc, metadata)
    }

    /// The serialised ONNX file.
    pub fn to_onnx(&self) -> Vec<u8> {
        self.to_model().encode_to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeded_weights_are_deterministic_and_the_file_decodes_back() {
        let a = Decoder::untrained(8, 3);
        assert_eq!(a, Decoder::untrained(8, 3));
        assert_ne!(a.convs[0].weight, Decoder::untrained(8, 4).convs[0].weight);
        let model = ModelProto::decode(a.to_onnx().as_slice()).unwrap();
        assert_eq!(model, a.to_model());
        let graph = model.graph.unwrap();
        let ops: Vec<&str> = graph.node.iter().map(|n| n.op_type.as_str()).collect();
        assert_eq!(
            ops,
            ["Conv", "Relu", "Resize", "Conv", "Relu", "Resize", "Conv"]
        );
        let w1 = graph
            .initializer
            .iter()
            .find(|t| t.name == "conv1.weight")
            .unwrap();
        assert_eq!(w1.dims, [32, 64, 3, 3]);
        assert_eq!(w1.raw_data.len(), 32 * 64 * 9 * 4);
    }

    #[test]
    fn given_layers_are_checked_and_a_trained_model_says_how_it_was_trained() {
        let seeded = Decoder::seeded(6, [5, 4], 1);
        assert_eq!(seeded.convs[1].weight.len(), 4 * 5 * 9);
        let training = Training {
            method: "ours".into(),
            epochs: 3,
            best_epoch: 2,
            dataset: "drive".into(),
            train_samples: 90,
            validation_samples: 10,
            train_loss: 0.5,
            validation_loss: Some(0.25),
        };
        let trained = Decoder::new(seeded.convs.clone(), 1, Some(training)).unwrap();
        assert_eq!(trained.channels, 6);
        let metadata: Vec<(String, String)> = trained
            .to_model()
            .metadata_props
            .into_iter()
            .map(|e| (e.key, e.value))
            .collect();
        for entry in [
            ("farsight.untrained", "false"),
            ("farsight.training.method", "ours"),
            ("farsight.training.best_epoch", "2"),
            ("farsight.training.validation_loss", "0.25"),
        ] {
            assert!(
                metadata.contains(&(entry.0.into(), entry.1.into())),
                "{entry:?} in {metadata:?}"
            );
        }

        let mut convs = seeded.convs.clone();
        convs[1].in_channels = 4;
        assert_eq!(
            Decoder::new(convs, 1, None).unwrap_err().to_string(),
            "conv1: 4 input channels, the layer before gives 5"
        );
        let mut convs = seeded.convs.clone();
        convs[2].bias.push(0.0);
        assert_eq!(
            Decoder::new(convs, 1, None).unwrap_err().to_string(),
            "conv2: 2 bias values, its shape needs 1"
        );
        let mut convs = seeded.convs;
        convs[0].weight[3] = f32::NAN;
        assert_eq!(
            Decoder::new(convs, 1, None).unwrap_err(),
            LayerError::NotFinite {
                layer: 0,
                what: "weight"
            }
        );
    }
}
