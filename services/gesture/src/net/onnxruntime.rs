//! ONNX Runtime, loaded at run time from the library the setup script
//! unpacked (`ort` with load-dynamic: nothing is downloaded at build time).

use super::{model_name, Net, NetError};
use ort::session::Session;
use ort::value::Tensor;
use std::path::Path;

/// The loaded runtime: one environment per process.
pub struct OrtRuntime {
    env: ort::environment::Environment,
}

impl OrtRuntime {
    pub fn load(library: &Path) -> Result<Self, NetError> {
        let err = |why: String| NetError::Runtime {
            path: library.display().to_string(),
            why,
        };
        let env = ort::init_from(library)
            .map_err(|e| err(e.to_string()))?
            .with_name("hint-gesture")
            .build()
            .map_err(|e| err(e.to_string()))?;
        Ok(Self { env })
    }

    pub fn session(&self, model: &Path, threads: usize) -> Result<OrtNet, NetError> {
        let err = |why: String| NetError::Load {
            path: model.display().to_string(),
            why,
        };
        let session = Session::builder(&self.env)
            .map_err(|e| err(e.to_string()))?
            .with_intra_threads(threads.max(1))
            .map_err(|e| err(e.to_string()))?
            .commit_from_file(model)
            .map_err(|e| err(e.to_string()))?;
        let name = model_name(model);
        Ok(OrtNet { session, name })
    }
}

pub struct OrtNet {
    session: Session,
    name: String,
}

impl Net for OrtNet {
    fn run(
        &mut self,
        input: &[f32],
        n: usize,
        outputs: &[&str],
    ) -> Result<Vec<Vec<f32>>, NetError> {
        let err = |why: String| NetError::run(&self.name, why);
        let tensor = Tensor::from_array(([1usize, 3, n, n], input.to_vec()))
            .map_err(|e| err(e.to_string()))?;
        let result = self
            .session
            .run(ort::inputs!["image" => tensor])
            .map_err(|e| err(e.to_string()))?;
        outputs
            .iter()
            .map(|&name| {
                let value = result.get(name).ok_or_else(|| NetError::MissingOutput {
                    model: self.name.clone(),
                    name: name.into(),
                })?;
                let (_, data) = value
                    .try_extract_tensor::<f32>()
                    .map_err(|e| NetError::run(&self.name, e))?;
                Ok(data.to_vec())
            })
            .collect()
    }
}
