//! One ONNX model, loaded and planned once, run on `f32` tensors: by mudra's own channels-last
//! [`Net`] where it computes every operator of the graph, else by tract.

use std::path::{Path, PathBuf};

use tract_onnx::prelude::*;

use super::net::Net;
use crate::{Error, Result};

/// Which engine runs a model.
enum Backend {
    Own(Net),
    Tract(TypedSimpleState),
}

/// A planned ONNX model of fixed input shape, run on one thread, with its state kept between runs
/// so that a call allocates little but its outputs.
pub struct Engine {
    path: PathBuf,
    input_shape: Vec<usize>,
    backend: Backend,
    /// Why mudra's own engine does not run this model, when it does not.
    not_own: Option<String>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("path", &self.path)
            .field("input_shape", &self.input_shape)
            .field("backend", &self.backend_name())
            .field("not_own", &self.not_own)
            .finish()
    }
}

impl Engine {
    /// Loads `path` for its one fixed-shape input `input_shape` and plans it: with mudra's own
    /// engine when it computes the whole graph, unless `MUDRA_ENGINE=tract`, else with tract.
    pub fn load(path: &Path, input_shape: &[usize]) -> Result<Engine> {
        if std::env::var("MUDRA_ENGINE").is_ok_and(|v| v == "tract") {
            return Engine::load_tract(path, input_shape);
        }
        match Net::load(path, input_shape)? {
            Ok(net) => Ok(Engine {
                path: path.to_path_buf(),
                input_shape: input_shape.to_vec(),
                backend: Backend::Own(net),
                not_own: None,
            }),
            Err(why) => Ok(Engine { not_own: Some(why.0), ..Engine::load_tract(path, input_shape)? }),
        }
    }

    /// Loads `path` with tract alone (the reference the own engine is checked against).
    pub fn load_tract(path: &Path, input_shape: &[usize]) -> Result<Engine> {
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
        Ok(Engine {
            path: path.to_path_buf(),
            input_shape: input_shape.to_vec(),
            backend: Backend::Tract(state),
            not_own: None,
        })
    }

    /// `"mudra"` or `"tract"`: which engine runs the model.
    pub fn backend_name(&self) -> &'static str {
        match self.backend {
            Backend::Own(_) => "mudra",
            Backend::Tract(_) => "tract",
        }
    }

    /// The input shape the model was planned for.
    pub fn input_shape(&self) -> &[usize] {
        &self.input_shape
    }

    /// Runs the model on `input` (row-major, of [`Engine::input_shape`]) and returns every output,
    /// flattened row-major, in the model's output order.
    pub fn run(&mut self, input: &[f32]) -> Result<Vec<Vec<f32>>> {
        let flat = match &mut self.backend {
            Backend::Own(net) => net.run(input)?,
            Backend::Tract(state) => {
                let fail = |e: TractError| Error::Model {
                    path: self.path.clone(),
                    message: format!("inference failed: {e:#}"),
                };
                let tensor = Tensor::from_shape(&self.input_shape, input).map_err(fail)?;
                let outputs = state.run(tvec!(tensor.into_tvalue())).map_err(fail)?;
                let mut flat = Vec::with_capacity(outputs.len());
                for out in &outputs {
                    flat.push(out.to_plain_array_view::<f32>().map_err(fail)?.iter().copied().collect());
                }
                flat
            }
        };
        if flat.iter().flatten().any(|v: &f32| !v.is_finite()) {
            return Err(Error::Model {
                path: self.path.clone(),
                message: "the model produced NaN or infinity".into(),
            });
        }
        Ok(flat)
    }
}
