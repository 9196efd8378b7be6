//! The decoder f^A_θ run by ONNX Runtime (ort, load-dynamic).

use std::path::Path;

use ort::{session::Session, value::TensorRef};

use crate::{Decoder, Logits};

/// An ONNX decoder with input [1, C, h, w] (C fixed) and one output [1, 1, H', W'].
pub struct OrtDecoder {
    session: Session,
    channels: usize,
    untrained: bool,
}

impl OrtDecoder {
    /// Loads `model` with `threads` intra-op threads, from ONNX Runtime `library` (empty = `$ORT_DYLIB_PATH`).
    pub fn load(model: &Path, threads: usize, library: &str) -> Result<Self, String> {
        let env = farsight_vision::environment(library).map_err(|e| e.to_string())?;
        let fail = |e: ort::Error| format!("decoder {}: {e}", model.display());
        let session = Session::builder(env)
            .map_err(fail)?
            .with_intra_threads(threads)
            .map_err(|e| fail(e.into()))?
            .commit_from_file(model)
            .map_err(fail)?;
        let (inputs, outputs) = (session.inputs(), session.outputs());
        let shape = match (inputs, outputs.len()) {
            ([input], 1) => input.dtype().tensor_shape().map(|s| s.to_vec()),
            _ => None,
        };
        let channels = match shape.as_deref() {
            Some([1, c, _, _]) if *c > 0 => *c as usize,
            _ => {
                return Err(format!(
                    "decoder {}: expected one input [1, C, h, w] with a fixed C and one output, found inputs {:?}",
                    model.display(),
                    inputs
                        .iter()
                        .map(|i| (
                            i.name().to_owned(),
                            i.dtype().tensor_shape().map(|s| s.to_vec())
                        ))
                        .collect::<Vec<_>>()
                ));
            }
        };
        // `farsight_decoder` marks its seeded placeholder, so the node can say what it is running.
        let untrained = session
            .metadata()
            .ok()
            .and_then(|m| m.custom("farsight.untrained"))
            .is_some_and(|v| v == "true");
        Ok(Self {
            session,
            channels,
            untrained,
        })
    }

    /// Whether the model is marked as the untrained placeholder (`farsight.untrained = true`).
    pub fn is_untrained(&self) -> bool {
        self.untrained
    }
}

impl Decoder for OrtDecoder {
    fn channels(&self) -> usize {
        self.channels
    }

    fn logits(&mut self, features: &[f32], height: usize, width: usize) -> Result<Logits, String> {
        let input = TensorRef::from_array_view(([1usize, self.channels, height, width], features))
            .map_err(|e| e.to_string())?;
        let outputs = self
            .session
            .run(ort::inputs![input])
            .map_err(|e| e.to_string())?;
        let (shape, values) = outputs[0]
            .try_extract_tensor::<f32>()
            .map_err(|e| e.to_string())?;
        match **shape {
            [1, 1, h, w] if h > 0 && w > 0 => Ok(Logits {
                height: h as usize,
                width: w as usize,
                values: values.to_vec(),
            }),
            ref other => Err(format!("output shape {other:?}, expected [1, 1, H', W']")),
        }
    }
}
