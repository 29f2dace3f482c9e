//! OpenCV's dnn module running the `.dnn.onnx` graphs (the same models with
//! the fixes OpenCV 4.6's importer needs; see models/dnn_fixes.py).

use super::{model_name, Net, NetError};
use opencv::core::{Mat, Vector};
use opencv::dnn;
use opencv::prelude::*;
use std::path::Path;

pub struct DnnNet {
    net: dnn::Net,
    name: String,
}

// The net is used from one thread at a time.
unsafe impl Send for DnnNet {}

impl DnnNet {
    /// OpenCV's thread count is set by the caller (`HandDetector::open`).
    pub fn open(model: &Path) -> Result<Self, NetError> {
        let err = |why: String| NetError::Load {
            path: model.display().to_string(),
            why,
        };
        let mut net = dnn::read_net_from_onnx(model).map_err(|e| err(e.to_string()))?;
        net.set_preferable_backend(dnn::DNN_BACKEND_OPENCV)
            .map_err(|e| err(e.to_string()))?;
        net.set_preferable_target(dnn::DNN_TARGET_CPU)
            .map_err(|e| err(e.to_string()))?;
        let name = model_name(model);
        Ok(Self { net, name })
    }
}

impl Net for DnnNet {
    fn run(
        &mut self,
        input: &[f32],
        n: usize,
        outputs: &[&str],
    ) -> Result<Vec<Vec<f32>>, NetError> {
        let err = |why: String| NetError::run(&self.name, why);
        let flat = Mat::from_slice(input).map_err(|e| err(e.to_string()))?;
        let blob = flat
            .reshape_nd(1, &[1, 3, n as i32, n as i32])
            .map_err(|e| err(e.to_string()))?;
        self.net
            .set_input(&blob, "image", 1.0, opencv::core::Scalar::default())
            .map_err(|e| err(e.to_string()))?;
        let names: Vector<String> = outputs.iter().copied().collect();
        let mut outs: Vector<Mat> = Vector::new();
        self.net
            .forward(&mut outs, &names)
            .map_err(|e| err(e.to_string()))?;
        outs.iter()
            .map(|m| {
                let m = if m.is_continuous() {
                    m
                } else {
                    m.try_clone().map_err(|e| err(e.to_string()))?
                };
                Ok(m.data_typed::<f32>()
                    .map_err(|e| err(e.to_string()))?
                    .to_vec())
            })
            .collect()
    }
}
