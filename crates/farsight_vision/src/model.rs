//! ONNX models through ort with ONNX Runtime loaded at run time from `ORT_DYLIB_PATH`.
//!
//! Execution providers are tried in the order given; one that the loaded runtime was not built with (the
//! PyPI CPU wheel has neither CUDA nor TensorRT) is skipped with a warning, and ONNX Runtime runs whatever
//! a provider does not take on the CPU, so a configuration written for the ATV's GPU still runs on a laptop.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ort::environment::Environment;
use ort::ep::{self, ExecutionProvider, ExecutionProviderDispatch};
use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::TensorRef;

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error(
        "ORT_DYLIB_PATH is not set: point it at libonnxruntime.so.1.31 (`cargo xtask setup` unpacks it into .cache/onnxruntime/)"
    )]
    NoRuntime,
    #[error("ONNX Runtime: {0}")]
    Runtime(String),
    #[error("model {path}: {error}")]
    Load { path: PathBuf, error: String },
    #[error("model has no {what} named `{name}` (it has {have:?})")]
    NoSuchTensor {
        what: &'static str,
        name: String,
        have: Vec<String>,
    },
    #[error("inference: {0}")]
    Run(String),
}

/// An execution provider a node may ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Provider {
    Cpu,
    Cuda,
    TensorRt,
}

impl std::str::FromStr for Provider {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "cpu" => Ok(Provider::Cpu),
            "cuda" => Ok(Provider::Cuda),
            "tensorrt" => Ok(Provider::TensorRt),
            other => Err(format!("`{other}`: cpu, cuda or tensorrt")),
        }
    }
}

impl Provider {
    /// The provider, or `None` (with a warning) when the loaded runtime lacks it.
    fn dispatch(self) -> Result<Option<ExecutionProviderDispatch>, ModelError> {
        let (name, available, dispatch) = match self {
            // ort's CPU default turns ONNX Runtime's memory arena off; onnxruntime (and its Python API)
            // keeps it on, and without it every run allocates its activations afresh.
            Provider::Cpu => (
                "cpu",
                ep::CPU::is_available(),
                ep::CPU::default().with_arena_allocator(true).build(),
            ),
            Provider::Cuda => (
                "cuda",
                ep::CUDA::is_available(),
                ep::CUDA::default().build(),
            ),
            Provider::TensorRt => (
                "tensorrt",
                ep::TensorRT::is_available(),
                ep::TensorRT::default().build(),
            ),
        };
        if available.map_err(runtime)? {
            Ok(Some(dispatch))
        } else {
            tracing::warn!(
                "execution provider `{name}` is not in this ONNX Runtime build; skipped (falls back to the next, then the CPU)"
            );
            Ok(None)
        }
    }
}

fn runtime(e: impl std::fmt::Display) -> ModelError {
    ModelError::Runtime(e.to_string())
}

/// The process's one ONNX Runtime environment (the library can be loaded only once, so every model of the
/// process, VFM or decoder, goes through here). `library` is the libonnxruntime to load; empty means
/// `$ORT_DYLIB_PATH`. The first call decides which library the process uses.
pub fn environment(library: &str) -> Result<&'static Environment, ModelError> {
    static ENV: OnceLock<Result<Environment, String>> = OnceLock::new();
    ENV.get_or_init(|| {
        let path = match library {
            "" => std::env::var_os("ORT_DYLIB_PATH")
                .filter(|p| !p.is_empty())
                .ok_or_else(|| ModelError::NoRuntime.to_string())?,
            given => given.into(),
        };
        ort::init_from(&path)
            .map_err(|e| e.to_string())?
            .with_name("farsight")
            .build()
            .map_err(|e| e.to_string())
    })
    .as_ref()
    .map_err(|e| ModelError::Runtime(e.clone()))
}

/// One loaded model with the names of the input it is fed and the output it is read from.
pub struct Model {
    session: Session,
    input: String,
    output: String,
}

impl Model {
    /// Loads `path` with `threads` intra-op threads and the providers in order. Empty names pick the
    /// model's first input or output.
    pub fn load(
        path: &Path,
        threads: usize,
        providers: &[Provider],
        input: &str,
        output: &str,
    ) -> Result<Self, ModelError> {
        if !path.is_file() {
            return Err(ModelError::Load {
                path: path.to_owned(),
                error: "no such file (relative paths start from the working directory; `cargo xtask setup` \
                        makes the default model)"
                    .into(),
            });
        }
        let env = environment("")?;
        let load = |error: ort::Error| ModelError::Load {
            path: path.to_owned(),
            error: error.to_string(),
        };
        let mut dispatch = Vec::new();
        for p in providers {
            dispatch.extend(p.dispatch()?);
        }
        let session = Session::builder(env)
            .map_err(load)?
            .with_optimization_level(GraphOptimizationLevel::Level3)
            .map_err(|e| load(e.into()))?
            .with_intra_threads(threads)
            .map_err(|e| load(e.into()))?
            .with_execution_providers(dispatch)
            .map_err(|e| load(e.into()))?
            .commit_from_file(path)
            .map_err(load)?;
        let pick = |what, outlets: &[ort::value::Outlet], name: &str| {
            let have: Vec<String> = outlets.iter().map(|o| o.name().to_owned()).collect();
            match name {
                "" => have.first().cloned(),
                n => have.iter().find(|h| *h == n).cloned(),
            }
            .ok_or(ModelError::NoSuchTensor {
                what,
                name: name.to_owned(),
                have,
            })
        };
        let input = pick("input", session.inputs(), input)?;
        let output = pick("output", session.outputs(), output)?;
        Ok(Self {
            session,
            input,
            output,
        })
    }

    /// Runs the model on one f32 tensor and returns the output's shape and values (row-major).
    pub fn run(
        &mut self,
        shape: &[usize],
        data: &[f32],
    ) -> Result<(Vec<usize>, Vec<f32>), ModelError> {
        let run = |e: ort::Error| ModelError::Run(e.to_string());
        let tensor = TensorRef::from_array_view((shape, data)).map_err(run)?;
        let outputs = self
            .session
            .run(ort::inputs![self.input.as_str() => tensor])
            .map_err(run)?;
        let (shape, values) = outputs[self.output.as_str()]
            .try_extract_tensor::<f32>()
            .map_err(run)?;
        Ok((
            shape.iter().map(|&d| d.max(0) as usize).collect(),
            values.to_vec(),
        ))
    }
}
