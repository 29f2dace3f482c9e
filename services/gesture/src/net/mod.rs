//! The inference backends behind one interface: ONNX Runtime (`ort`, the
//! default) and OpenCV's dnn module (feature `dnn`, a slower fallback).

mod onnxruntime;
#[cfg(feature = "dnn")]
mod opencv_dnn;

use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

pub use onnxruntime::OrtRuntime;

#[derive(Debug, Error)]
pub enum NetError {
    #[error("loading ONNX Runtime from {path}: {why}")]
    Runtime { path: String, why: String },
    #[error("loading the model {path}: {why}")]
    Load { path: String, why: String },
    #[error("running {model}: {why}")]
    Run { model: String, why: String },
    #[error("{model} gave no output named `{name}`")]
    MissingOutput { model: String, name: String },
    #[error("this build has no `{0}` backend (build with `--features dnn`)")]
    NotBuilt(&'static str),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// ONNX Runtime through `ort`.
    Ort,
    /// OpenCV's dnn module (a build with `--features dnn`).
    OpencvDnn,
}

impl Backend {
    pub fn name(self) -> &'static str {
        match self {
            Self::Ort => "ort",
            Self::OpencvDnn => "opencv-dnn",
        }
    }
}

impl NetError {
    /// A failed run of `model`, whatever the backend's error type.
    pub fn run(model: &str, why: impl std::fmt::Display) -> Self {
        Self::Run {
            model: model.to_string(),
            why: why.to_string(),
        }
    }
}

/// A model's name in logs and errors: its file name.
fn model_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// One model with one NCHW input [1, 3, n, n].
pub trait Net: Send {
    /// The named outputs, flattened, in the order asked.
    fn run(&mut self, input: &[f32], n: usize, outputs: &[&str])
        -> Result<Vec<Vec<f32>>, NetError>;
}

/// Opens `model` with `backend` (`threads` for ONNX Runtime's intra-op pool;
/// OpenCV's is set once for the process).
pub fn open(
    backend: Backend,
    runtime: Option<&OrtRuntime>,
    model: &Path,
    threads: usize,
) -> Result<Box<dyn Net>, NetError> {
    match backend {
        Backend::Ort => {
            let rt = runtime.ok_or_else(|| NetError::Runtime {
                path: "?".into(),
                why: "not loaded".into(),
            })?;
            Ok(Box::new(rt.session(model, threads)?))
        }
        #[cfg(feature = "dnn")]
        Backend::OpencvDnn => Ok(Box::new(opencv_dnn::DnnNet::open(model)?)),
        #[cfg(not(feature = "dnn"))]
        Backend::OpencvDnn => Err(NetError::NotBuilt("opencv-dnn")),
    }
}
