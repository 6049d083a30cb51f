//! One ONNX model, loaded and planned once with tract, run on `f32` tensors.

use std::path::{Path, PathBuf};

use tract_onnx::prelude::*;

use crate::{Error, Result};

/// A planned ONNX model of fixed input shape, run on one thread, with its state kept between runs
/// so that a call allocates nothing but its outputs.
pub struct Engine {
    path: PathBuf,
    input_shape: Vec<usize>,
    state: TypedSimpleState,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine").field("path", &self.path).field("input_shape", &self.input_shape).finish()
    }
}

impl Engine {
    /// Loads `path`, optimises it for its one fixed-shape input `input_shape` and plans it.
    pub fn load(path: &Path, input_shape: &[usize]) -> Result<Engine> {
        let fail = |what: &str, e: TractError| Error::Model {
            path: path.to_path_buf(),
            message: format!("{what}: {e:#}"),
        };
        let model =
            tract_onnx::onnx().model_for_path(path).map_err(|e| fail("cannot read the ONNX model", e))?;
        let fact = InferenceFact::dt_shape(f32::datum_type(), input_shape);
        let plan = model
            .with_input_fact(0, fact)
            .and_then(|m| m.into_optimized())
            .and_then(|m| m.into_runnable())
            .map_err(|e| fail("cannot plan the model", e))?;
        let state = plan.spawn().map_err(|e| fail("cannot start the model", e))?;
        Ok(Engine { path: path.to_path_buf(), input_shape: input_shape.to_vec(), state })
    }

    /// The input shape the model was planned for.
    pub fn input_shape(&self) -> &[usize] {
        &self.input_shape
    }

    /// Runs the model on `input` (row-major, of [`Engine::input_shape`]) and returns every output,
    /// flattened row-major, in the model's output order.
    pub fn run(&mut self, input: &[f32]) -> Result<Vec<Vec<f32>>> {
        let fail = |e: TractError| Error::Model {
            path: self.path.clone(),
            message: format!("inference failed: {e:#}"),
        };
        let tensor = Tensor::from_shape(&self.input_shape, input).map_err(fail)?;
        let outputs = self.state.run(tvec!(tensor.into_tvalue())).map_err(fail)?;
        let mut flat = Vec::with_capacity(outputs.len());
        for out in &outputs {
            let view = out.to_plain_array_view::<f32>().map_err(fail)?;
            let values: Vec<f32> = view.iter().copied().collect();
            if values.iter().any(|v| !v.is_finite()) {
                return Err(Error::Model {
                    path: self.path.clone(),
                    message: "the model produced NaN or infinity".into(),
                });
            }
            flat.push(values);
        }
        Ok(flat)
    }
}
