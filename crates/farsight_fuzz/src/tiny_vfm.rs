//! A stand-in VFM for radio_features: one seeded patch-embedding convolution (a ViT's first layer), image
//! [1, 3, H, W] → features [1, C, H/p, W/p] (bchw), written with farsight_decoder's ONNX messages. It runs in
//! microseconds where DINOv2 takes 200 ms, so the whole core (decode, preprocess, ONNX Runtime, the output's
//! checks, the CameraInfo it publishes) runs for every input.

use farsight_decoder::OPSET;
use farsight_decoder::onnx::{
    AttributeProto, GraphProto, ModelProto, NodeProto, OperatorSetIdProto, TensorProto,
    ValueInfoProto,
};
use prost::Message;
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

/// The ONNX IR version that goes with opset 17.
const IR_VERSION: i64 = 8;
pub const INPUT: &str = "pixels";
pub const OUTPUT: &str = "features";

/// The serialised model: `channels` features per `patch`×`patch` cell.
pub fn patch_embedding(channels: usize, patch: usize, seed: u64) -> Vec<u8> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let bound = (1.0 / (3 * patch * patch) as f32).sqrt();
    let weight: Vec<f32> = (0..channels * 3 * patch * patch)
        .map(|_| rng.random_range(-bound..bound))
        .collect();
    let p = patch as i64;
    let conv = NodeProto {
        input: vec![INPUT.into(), "weight".into()],
        output: vec![OUTPUT.into()],
        name: "patch_embedding".into(),
        op_type: "Conv".into(),
        attribute: vec![
            AttributeProto::ints("kernel_shape", &[p, p]),
            AttributeProto::ints("strides", &[p, p]),
        ],
    };
    ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: OPSET,
        }],
        producer_name: "farsight_fuzz".into(),
        graph: Some(GraphProto {
            node: vec![conv],
            name: "patch_embedding".into(),
            initializer: vec![TensorProto::float(
                "weight",
                &[channels, 3, patch, patch],
                &weight,
            )],
            input: vec![ValueInfoProto::float_tensor(
                INPUT,
                &[Ok(1), Ok(3), Err("height"), Err("width")],
            )],
            output: vec![ValueInfoProto::float_tensor(
                OUTPUT,
                &[Ok(1), Ok(channels as i64), Err("rows"), Err("cols")],
            )],
            ..Default::default()
        }),
        ..Default::default()
    }
    .encode_to_vec()
}
