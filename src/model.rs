//! The model file: one JSON document holding every stage's configuration and fitted state, so that
//! recognising with it reproduces the training pipeline exactly.
//!
//! Format (version 1):
//!
//! ```json
//! {
//!   "format": "mudra-model",
//!   "version": 1,
//!   "mudra": "0.1.0",
//!   "classes": ["ABOVE", "BELOW", ...],
//!   "pipeline": { "input": "video", "preprocess": {...}, "features": {"kind": "orientation", ...} },
//!   "classifier": { "classifier": "bhattacharyya", ... fitted state ... },
//!   "trained_on": { "dataset": "...", "samples": 35 }
//! }
//! ```
//!
//! `pipeline.input` is `video`, `series`, `fingertip` (a tracker, a series feature and the
//! `rejection` rule of [`crate::track::RejectionRule`]; a file without the rule gets the default
//! one) or `hand_region` (a tracker, the hand `window` and a frame feature).
//!
//! A file that is not JSON, lacks the `format` tag, or carries another `version` is refused with a
//! message saying which; a file is written atomically.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::classify::{Classifier, Prediction, TrainedClassifier};
use crate::pipeline::{Extracted, PipelineConfig};
use crate::track::ShapeCue;
use crate::util::atomic_write;
use crate::{Error, Result};

/// The value of the `format` field.
pub const FORMAT: &str = "mudra-model";
/// The model format version this build reads and writes.
pub const VERSION: u32 = 1;

/// Where a model came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainedOn {
    /// A description of the dataset.
    pub dataset: String,
    /// Number of training samples.
    pub samples: usize,
}

/// A trained gesture recogniser: the pipeline and the fitted classifier.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Model {
    pub format: String,
    pub version: u32,
    /// The mudra version that wrote the file.
    pub mudra: String,
    pub classes: Vec<String>,
    pub pipeline: PipelineConfig,
    pub classifier: TrainedClassifier,
    pub trained_on: TrainedOn,
}

/// One recognised gesture with its costs.
#[derive(Clone, Debug, Serialize)]
pub struct Recognition {
    /// The recognised class name, or `None` for an unknown gesture.
    pub label: Option<String>,
    pub prediction: Prediction,
    /// Why the pipeline's own evidence rejected the gesture (a tracked hand that is open and
    /// matches ambiguously), when it did.
    pub rejected_because: Option<String>,
    /// The tracked hand's shape, for tracking pipelines.
    pub hand: Option<ShapeCue>,
    pub decode_ms: f64,
    pub feature_ms: f64,
    pub classify_ms: f64,
}

impl Model {
    /// Wraps a fitted classifier and its pipeline.
    pub fn new(pipeline: PipelineConfig, classifier: TrainedClassifier, trained_on: TrainedOn) -> Model {
        Model {
            format: FORMAT.to_string(),
            version: VERSION,
            mudra: env!("CARGO_PKG_VERSION").to_string(),
            classes: classifier.classes().to_vec(),
            pipeline,
            classifier,
            trained_on,
        }
    }

    /// Reads and checks a model file.
    pub fn load(path: &Path) -> Result<Model> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_json(&text, path)
    }

    /// Parses a model from JSON text; `path` names it in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Model> {
        let bad = |m: String| Error::Model { path: path.to_path_buf(), message: m };
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| bad(format!("is not a mudra model file: not valid JSON ({e})")))?;
        match value.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            Some(other) => return Err(bad(format!("is a '{other}' file, not a mudra model"))),
            None => {
                return Err(bad("is not a mudra model file: no \"format\": \"mudra-model\" field".into()));
            }
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == VERSION as u64 => {}
            Some(v) => {
                return Err(bad(format!(
                    "is model format version {v}, this mudra reads version {VERSION}: retrain it with `mudra train`"
                )));
            }
            None => return Err(bad("has no format version: it is corrupt or not a mudra model".into())),
        }
        // From the text again rather than from `value`, so that an error says where (line and
        // column) the file is corrupt.
        let model: Model = serde_json::from_str(text)
            .map_err(|e| bad(format!("is corrupt: {e}; retrain it with `mudra train`")))?;
        model.pipeline.validate().map_err(|e| bad(format!("holds an invalid pipeline: {e}")))?;
        if model.classes != model.classifier.classes() {
            return Err(bad("is corrupt: its class list does not match its classifier".into()));
        }
        Ok(model)
    }

    /// Writes the model atomically as pretty JSON.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Model {
            path: path.to_path_buf(),
            message: format!("cannot be written: {e}"),
        })?;
        atomic_write(path, text.as_bytes())
    }

    /// Recognises the gesture in `input` (a video, frame folder, stream, or series file).
    pub fn recognize(&self, input: &str) -> Result<Recognition> {
        let extracted = self.pipeline.extract_input(input)?;
        self.recognize_extracted(extracted)
    }

    /// Classifies an already extracted sequence.
    pub fn recognize_extracted(&self, e: Extracted) -> Result<Recognition> {
        let t = std::time::Instant::now();
        let (prediction, rejected_because) = self.pipeline.review(&e, self.classifier.predict(&e.sequence)?);
        let classify_ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(Recognition {
            label: prediction.label.map(|l| self.classes[l].clone()),
            prediction,
            rejected_because,
            hand: e.hand,
            decode_ms: e.decode_ms,
            feature_ms: e.feature_ms,
            classify_ms,
        })
    }
}
