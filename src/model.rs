//! The model file: one JSON document holding every stage's configuration and fitted state, so that
//! recognising with it reproduces the training pipeline exactly.
//!
//! Format (version 2):
//!
//! ```json
//! {
//!   "format": "mudra-model",
//!   "version": 2,
//!   "mudra": "0.1.0",
//!   "classes": ["ABOVE", "BELOW", ...],
//!   "pipeline": { "input": "video", "preprocess": {...}, "features": {"kind": "orientation", ...} },
//!   "classifier": { "classifier": "bhattacharyya", ... fitted state ... },
//!   "decision": { "thresholds": {"k": 3.0, "thresholds": [...]}, "hand": null },
//!   "trained_on": { "dataset": "...", "samples": 35 },
//!   "chosen": { "classifier": "dtw", "by": "...", "candidates": [...] },
//!   "left_out": [{ "sample": "up/7.txt", "reason": "..." }],
//!   "motions": { "hi": { "duration_s": 2.1, "takes": 5, "poses": [[1.57, 0.14, 0.0, -0.17, ...], ...] } }
//! }
//! ```
//!
//! `pipeline.input` is `video`, `series`, `fingertip` (a tracker and a series feature),
//! `hand_region` (a tracker, the hand `window` and a frame feature) or `hand_shape` (a learned
//! or hybrid tracker and the hand-shape feature, `{"frames": 16, "pose": false}`; builds before
//! it refuse such a file as an unknown variant). `decision` is the
//! [`DecisionConfig`]: per-class `thresholds` (`null`: never unknown) and, for fingertip models,
//! the `hand` rule that reviews tracked videos ([`crate::decision::RejectionRule`]), and, when
//! present, `ratio` (the best/second-best rule) and `null_classes` (classes trained on movements
//! that are no gesture, `mudra train --null-class`: a gesture nearest to one is unknown).
//! `chosen` (optional) says how training chose the classifier when none was named: every
//! candidate's cross-validated accuracies ([`Chosen`]); `left_out` (optional) names the training
//! samples that could not be used; `motions` (optional, sign models whose tracker saw the body)
//! holds each sign's motion made from its takes ([`crate::robot::taught::TaughtMotion`]: the
//! eight arm angles in radians, left shoulder pitch, roll, yaw, elbow then the right's, at
//! evenly spaced times over `duration_s`), which the robot signs back. Files without them read
//! as before.
//!
//! Version 1 files (which kept the thresholds inside `classifier.rejection` and the hand rule in
//! `pipeline.rejection`) are read and moved into `decision`. A file that is not JSON, lacks the
//! `format` tag, or carries another `version` is refused with a message saying which; a file is
//! written atomically.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::classify::{Classifier, ClassifierSpec, Labelled, TrainedClassifier};
use crate::dataset::LeftOut;
use crate::decision::{Decision, DecisionConfig, Rejection, RejectionRule};
use crate::pipeline::PipelineConfig;
use crate::track::ShapeCue;
use crate::util::atomic_write;
use crate::{Error, Result};

/// The value of the `format` field.
pub const FORMAT: &str = "mudra-model";
/// The model format version this build writes (it also reads version 1).
pub const VERSION: u32 = 2;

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
    pub decision: DecisionConfig,
    pub trained_on: TrainedOn,
    /// How the classifier was chosen when none was named (`mudra train` without `--classifier`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chosen: Option<Chosen>,
    /// Training samples that could not be used and were left out, with the reason.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub left_out: Vec<LeftOut>,
    /// Each sign's motion made from the takes that taught it, by class name (sign models whose
    /// tracker saw the body): what the HOAP-2 signs back when the class is recognised.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub motions: std::collections::BTreeMap<String, crate::robot::taught::TaughtMotion>,
}

/// Why the classifier is the one it is, when training chose it: the candidates ranked by
/// cross-validation on the training samples, as `mudra evaluate` ranks them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chosen {
    /// The chosen classifier's name (a `--classifier` name).
    pub classifier: String,
    /// How the candidates were compared (split, samples, rejection), in one sentence.
    pub by: String,
    /// Every candidate's cross-validated figures, in the order tried.
    pub candidates: Vec<CandidateScore>,
}

/// One candidate classifier's cross-validated figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateScore {
    pub classifier: String,
    /// Share of the held-out samples right, unknown answers counting as wrong.
    pub accuracy_with_rejection: f64,
    /// Share of the held-out samples whose best class is right.
    pub accuracy: f64,
    /// Set when the candidate could not be fitted or run on these features.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl Model {
    /// Wraps a fitted classifier, its decision stage and its pipeline.
    pub fn new(
        pipeline: PipelineConfig,
        classifier: TrainedClassifier,
        decision: DecisionConfig,
        trained_on: TrainedOn,
    ) -> Model {
        Model {
            format: FORMAT.to_string(),
            version: VERSION,
            mudra: env!("CARGO_PKG_VERSION").to_string(),
            classes: classifier.classes().to_vec(),
            pipeline,
            classifier,
            decision,
            trained_on,
            chosen: None,
            left_out: Vec::new(),
            motions: Default::default(),
        }
    }

    /// Fits `spec` on `data` (sequences made by `pipeline`) and learns the decision: thresholds
    /// at `rejection_k` standard deviations of the classifier's own training scores (`None`:
    /// never unknown) and, for fingertip pipelines, the default hand rule.
    ///
    /// ```
    /// use mudra::classify::{ClassifierSpec, Labelled};
    /// use mudra::model::{Model, TrainedOn};
    /// use mudra::{Sequence, pipeline::PipelineConfig};
    ///
    /// let seq = |v: &[f64]| Sequence::from_vec(1, v.to_vec()).unwrap();
    /// let sequences = [seq(&[0.0, 1.0]), seq(&[0.1, 1.1]), seq(&[5.0, 6.0]), seq(&[5.2, 6.1])];
    /// let classes = ["low".to_string(), "high".to_string()];
    /// let data = Labelled { classes: &classes, sequences: &sequences, labels: &[0, 0, 1, 1] };
    /// let pipeline = PipelineConfig::Series { features: Default::default() };
    /// let spec = mudra::presets::classifier("dtw").unwrap();
    /// let trained_on = TrainedOn { dataset: "example".into(), samples: 4 };
    /// let model = Model::fit(pipeline, &spec, Some(3.0), &data, trained_on).unwrap();
    /// let answer = model.decide_sequence(&seq(&[5.1, 6.0]), None).unwrap();
    /// assert_eq!(answer.prediction.best, 1);
    /// ```
    pub fn fit(
        pipeline: PipelineConfig,
        spec: &ClassifierSpec,
        rejection_k: Option<f64>,
        data: &Labelled,
        trained_on: TrainedOn,
    ) -> Result<Model> {
        Self::fit_with(pipeline, spec, rejection_k, None, data, trained_on)
    }

    /// [`Model::fit`], rejecting by the best/second-best ratio calibrated by cross-validation on
    /// `data` to the false-rejection rate `ratio_frr` when it is given (then `rejection_k` is not
    /// used).
    pub fn fit_with(
        pipeline: PipelineConfig,
        spec: &ClassifierSpec,
        rejection_k: Option<f64>,
        ratio_frr: Option<f64>,
        data: &Labelled,
        trained_on: TrainedOn,
    ) -> Result<Model> {
        pipeline.validate()?;
        let spec = spec.for_symbols(pipeline.symbols());
        spec.validate()?;
        let classifier = spec.fit(data)?;
        let hand = pipeline.is_fingertip().then(RejectionRule::default);
        let decision = match ratio_frr {
            Some(frr) => DecisionConfig::learn_ratio(&spec, &classifier, data, frr, hand)?,
            None => DecisionConfig::learn(&classifier, data, rejection_k, hand)?,
        };
        Ok(Model::new(pipeline, classifier, decision, trained_on))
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
        let mut value = value;
        let v1 = match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == VERSION as u64 => None,
            Some(1) => Some(take_v1_decision(&mut value)),
            Some(v) => {
                return Err(bad(format!(
                    "is model format version {v}, this mudra reads versions 1 and {VERSION}: retrain it with \
                     `mudra train`"
                )));
            }
            None => return Err(bad("has no format version: it is corrupt or not a mudra model".into())),
        };
        // A current file is read from its text again rather than from `value`, so that an error
        // says where (line and column) it is corrupt; a version-1 file from its migrated value.
        let parsed = match v1 {
            None => serde_json::from_str(text),
            Some(_) => serde_json::from_value(value),
        };
        let mut model: Model =
            parsed.map_err(|e| bad(format!("is corrupt: {e}; retrain it with `mudra train`")))?;
        if let Some((thresholds, hand)) = v1 {
            let thresholds = thresholds
                .map(serde_json::from_value::<Rejection>)
                .transpose()
                .map_err(|e| bad(format!("is corrupt: its rejection thresholds: {e}")))?;
            let fixed = model.classifier.fixed_threshold().map(|t| Rejection::fixed(t, model.classes.len()));
            let hand = match hand {
                Some(h) => Some(
                    serde_json::from_value(h)
                        .map_err(|e| bad(format!("is corrupt: its rejection rule: {e}")))?,
                ),
                None => model.pipeline.is_fingertip().then(RejectionRule::default),
            };
            model.decision = DecisionConfig {
                thresholds: fixed.or(thresholds),
                hand,
                ratio: None,
                null_classes: Vec::new(),
            };
            model.version = VERSION;
        }
        model.pipeline.validate().map_err(|e| bad(format!("holds an invalid pipeline: {e}")))?;
        if model.classes != model.classifier.classes() {
            return Err(bad("is corrupt: its class list does not match its classifier".into()));
        }
        model
            .decision
            .validate(model.classes.len())
            .map_err(|e| bad(format!("holds an invalid decision stage: {e}")))?;
        for (name, m) in &model.motions {
            m.check(name).map_err(|e| bad(format!("is corrupt: {e}")))?;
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

    /// Decides on a sequence made by this model's pipeline; `hand` is the tracked hand's shape
    /// when the sequence comes from a tracked video.
    pub fn decide_sequence(&self, seq: &crate::Sequence, hand: Option<&ShapeCue>) -> Result<Decision> {
        self.decision.classify(&self.classifier, seq, hand)
    }
}

/// Takes a version-1 file's decision state out of `value`: the classifier's learned thresholds
/// and a fingertip pipeline's hand rule, as raw JSON (`None` where absent).
fn take_v1_decision(value: &mut serde_json::Value) -> (Option<serde_json::Value>, Option<serde_json::Value>) {
    let mut take = |section: &str| {
        value
            .get_mut(section)
            .and_then(|s| s.as_object_mut())
            .and_then(|o| o.remove("rejection"))
            .filter(|r| !r.is_null())
    };
    let taken = (take("classifier"), take("pipeline"));
    // Filled in from what was taken, once the classifier is read.
    if let Some(o) = value.as_object_mut() {
        o.insert("decision".into(), serde_json::json!({}));
    }
    taken
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sequence::Sequence;

    fn fitted(pipeline: &str, classifier: &str) -> Model {
        let seq = |v: &[f64]| Sequence::from_vec(2, v.to_vec()).unwrap();
        let sequences: Vec<Sequence> = (0..6)
            .map(|i| {
                let (c, d) = ((i % 2) as f64, i as f64 * 0.01);
                seq(&[c, d, c + 1.0, 2.0 * c + d, c + 2.0, d, 3.0 * c, 1.0 + d])
            })
            .collect();
        let pipeline = crate::presets::pipeline(pipeline, false).unwrap();
        let sequences: Vec<Sequence> = sequences
            .into_iter()
            .map(|s| pipeline.extract(&crate::dataset::SampleData::Series(s)).unwrap().sequence)
            .collect();
        let classes = ["a".to_string(), "b".to_string()];
        let labels = [0, 1, 0, 1, 0, 1];
        let data = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
        let spec = crate::presets::classifier(classifier).unwrap();
        Model::fit(pipeline, &spec, Some(3.0), &data, TrainedOn { dataset: "toy".into(), samples: 6 })
            .unwrap()
    }

    /// The model as version 1 wrote it: thresholds inside the classifier, the hand rule (if
    /// `keep_rule`) inside a fingertip pipeline, no `decision`.
    fn as_version_1(m: &Model, keep_rule: bool) -> String {
        let mut v = serde_json::to_value(m).unwrap();
        let decision = v.as_object_mut().unwrap().remove("decision").unwrap();
        v["version"] = 1.into();
        v["classifier"]["rejection"] = decision["thresholds"].clone();
        if keep_rule && !decision["hand"].is_null() {
            v["pipeline"]["rejection"] = decision["hand"].clone();
        }
        serde_json::to_string(&v).unwrap()
    }

    #[test]
    fn version_1_files_move_into_the_decision_stage() {
        let path = Path::new("old.json");
        for (pipeline, classifier) in
            [("fingertip", "dtw"), ("path", "bhattacharyya"), ("chain", "hmm-viterbi")]
        {
            let m = fitted(pipeline, classifier);
            assert!(m.decision.thresholds.is_some(), "{classifier}");
            assert_eq!(m.decision.hand.is_some(), pipeline == "fingertip");
            let back = Model::from_json(&as_version_1(&m, true), path).unwrap();
            assert_eq!((back.version, &back.decision), (VERSION, &m.decision), "{pipeline} {classifier}");
        }
        // A fingertip model from before the hand rule gets the default one.
        let mut m = fitted("fingertip", "dtw");
        m.decision.hand = Some(RejectionRule { max_ratio: 2.0, min_tip_width: 0.1, ..Default::default() });
        let back = Model::from_json(&as_version_1(&m, false), path).unwrap();
        assert_eq!(back.decision.hand, Some(RejectionRule::default()));
        let kept = Model::from_json(&as_version_1(&m, true), path).unwrap();
        assert_eq!(kept.decision.hand, m.decision.hand);
        // Version 3 is refused, saying which versions this build reads.
        let future = serde_json::to_string(&m).unwrap().replace("\"version\":2", "\"version\":3");
        let err = Model::from_json(&future, path).unwrap_err().to_string();
        assert!(err.contains("versions 1 and 2"), "{err}");
    }
}
