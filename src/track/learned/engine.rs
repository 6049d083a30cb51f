//! One hand model, loaded and planned once, run on `f32` tensors by mudra's own channels-last
//! [`Net`], from the `.tflite` file MediaPipe ships. With the `tract` feature, tract runs an
//! ONNX conversion too: the independent engine the tests compare against, and the fallback for
//! a graph mudra's kernels do not compute.

use std::path::{Path, PathBuf};

#[cfg(feature = "tract")]
use tract_onnx::prelude::*;

use super::net::Net;
use crate::{Error, Result};

/// Which engine runs a model.
enum Backend {
    Own(Net),
    #[cfg(feature = "tract")]
    Tract(TypedSimpleState),
}

/// A planned model of fixed input shape, run on one thread, with its state kept between runs so
/// that a call allocates little but its outputs.
pub struct Engine {
    path: PathBuf,
    input_shape: Vec<usize>,
    backend: Backend,
    /// Why mudra's own engine does not run this model, when tract does.
    #[cfg(feature = "tract")]
    not_own: Option<String>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Engine");
        d.field("path", &self.path)
            .field("input_shape", &self.input_shape)
            .field("backend", &self.backend_name());
        #[cfg(feature = "tract")]
        d.field("not_own", &self.not_own);
        d.finish()
    }
}

impl Engine {
    /// Loads `path` (a `.tflite` model; an `.onnx` one too with the `tract` feature) for its one
    /// fixed-shape input `input_shape` (`[1, c, h, w]`) and plans it with mudra's own engine.
    ///
    /// With the `tract` feature: tract runs it instead when `MUDRA_ENGINE=tract`, or when
    /// mudra's kernels do not compute the graph (on the `.onnx` file itself or, for a `.tflite`
    /// file, the conversion beside it).
    pub fn load(path: &Path, input_shape: &[usize]) -> Result<Engine> {
        #[cfg(feature = "tract")]
        if std::env::var("MUDRA_ENGINE").is_ok_and(|v| v == "tract") {
            return Engine::load_tract(&path.with_extension("onnx"), input_shape);
        }
        match Net::load(path, input_shape)? {
            Ok(net) => Ok(Engine {
                path: path.to_path_buf(),
                input_shape: input_shape.to_vec(),
                backend: Backend::Own(net),
                #[cfg(feature = "tract")]
                not_own: None,
            }),
            #[cfg(feature = "tract")]
            Err(why) if path.with_extension("onnx").is_file() => Ok(Engine {
                not_own: Some(why.0),
                ..Engine::load_tract(&path.with_extension("onnx"), input_shape)?
            }),
            Err(why) => Err(Error::Model {
                path: path.to_path_buf(),
                message: format!(
                    "mudra's engine does not compute this model: {}{}",
                    why.0,
                    if cfg!(feature = "tract") {
                        " (and no .onnx conversion beside it for tract)"
                    } else {
                        " (a build with the tract feature runs its ONNX conversion with tract)"
                    }
                ),
            }),
        }
    }

    /// Loads the ONNX model `path` with tract alone (the reference the own engine is checked
    /// against).
    #[cfg(feature = "tract")]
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
            #[cfg(feature = "tract")]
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
            #[cfg(feature = "tract")]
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
