//! The decision stage: from every class's score to a label or "unknown gesture", with the reason.
//!
//! Classifiers only score ([`Classifier::score`]); this stage turns the scores into a
//! [`Prediction`], in up to two steps that a model stores in its [`DecisionConfig`]:
//!
//! 1. `threshold`: the best class by the scores' kind, rejected when it lies beyond its class's
//!    threshold, learned at training from the classifier's own training scores (GRT's null
//!    rejection) or fixed by the classifier's own rule (System A's Viterbi agreement share).
//! 2. `hand`: for tracked videos, a review of that answer with the tracked hand's shape (an
//!    ambiguous match of an open hand is no pointing gesture).

pub(crate) mod hand;
pub(crate) mod ratio;
pub(crate) mod threshold;

use serde::{Deserialize, Serialize};

use crate::classify::{Classifier, Labelled, ScoreKind};
use crate::track::ShapeCue;
use crate::{Error, Result};

pub use hand::RejectionRule;
pub use ratio::RatioRule;
pub use threshold::{DEFAULT_REJECTION_K, Rejection, best_class, check_rejection_k, decide};

/// The answer for one gesture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// The recognised class, or `None` for "unknown gesture" (rejected).
    pub label: Option<usize>,
    /// The best-scoring class, whether or not it was accepted.
    pub best: usize,
    /// One score per class, in the model's class order.
    pub scores: Vec<f64>,
    /// What the scores mean.
    pub kind: ScoreKind,
    /// The rejection threshold of the best class that decided acceptance, if rejection is on.
    pub threshold: Option<f64>,
}

impl Prediction {
    /// The answer for a gesture that could not be scored (not read, not tracked): unknown, with
    /// every class's score NaN.
    pub fn unscored(classes: usize) -> Prediction {
        Prediction {
            label: None,
            best: 0,
            scores: vec![f64::NAN; classes],
            kind: ScoreKind::Distance,
            threshold: None,
        }
    }
}

/// A decision and, when the hand review rejected the gesture, why.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision {
    pub prediction: Prediction,
    /// Why the tracked hand's evidence rejected the gesture, when it did.
    pub rejected_because: Option<String>,
}

/// How a model decides: stored in the model file beside the classifier.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecisionConfig {
    /// Per-class thresholds; `None`: the best class is always the answer.
    #[serde(default)]
    pub thresholds: Option<Rejection>,
    /// The hand-shape review of tracked videos (fingertip models); `None`: no review.
    #[serde(default)]
    pub hand: Option<RejectionRule>,
    /// The best/second-best ratio rule, calibrated by cross-validation; `None`: not used.
    /// (Absent from older model files, which then decide as before.)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio: Option<RatioRule>,
    /// Classes trained on movements that are no gesture (a null class, as GRT has): a gesture
    /// nearest to one of them is unknown. Empty in most models, and absent from their files.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub null_classes: Vec<usize>,
}

/// Why a gesture nearest to a null class is unknown.
pub const NULL_CLASS_REASON: &str = "a class taught as no gesture";

impl DecisionConfig {
    /// The decision of a fitted `classifier`: its fixed acceptance rule if it has one, else
    /// thresholds at `k` standard deviations of its own training scores on `data` (the data it
    /// was fitted on; `k = None` never rejects); `hand` reviews tracked videos.
    pub fn learn(
        classifier: &dyn Classifier,
        data: &Labelled,
        k: Option<f64>,
        hand: Option<RejectionRule>,
    ) -> Result<DecisionConfig> {
        check_rejection_k(k)?;
        let thresholds = match (classifier.fixed_threshold(), k) {
            (Some(t), _) => Some(Rejection::fixed(t, classifier.classes().len())),
            (None, Some(k)) => Some(Rejection::learn(classifier.kind(), &classifier.own_scores(data)?, k)),
            (None, None) => None,
        };
        Ok(DecisionConfig { thresholds, hand, ratio: None, null_classes: Vec::new() })
    }

    /// The decision of a `classifier` fitted by `spec` on `data` that rejects by the
    /// best/second-best ratio (`ratio`) calibrated by cross-validation on `data` to
    /// `target_frr`, instead of thresholds on its own training scores (a classifier's fixed rule
    /// still applies); `hand` reviews tracked videos.
    pub fn learn_ratio(
        spec: &crate::classify::ClassifierSpec,
        classifier: &dyn Classifier,
        data: &Labelled,
        target_frr: f64,
        hand: Option<RejectionRule>,
    ) -> Result<DecisionConfig> {
        let thresholds =
            classifier.fixed_threshold().map(|t| Rejection::fixed(t, classifier.classes().len()));
        let ratio = Some(RatioRule::calibrate(spec, data, target_frr, ratio::DEFAULT_FOLDS)?);
        Ok(DecisionConfig { thresholds, hand, ratio, null_classes: Vec::new() })
    }

    /// Checks the stored state against a model of `classes` classes.
    pub fn validate(&self, classes: usize) -> Result<()> {
        if let Some(r) = &self.thresholds {
            check_rejection_k(r.k)?;
            if r.thresholds.len() != classes {
                return Err(Error::data(format!(
                    "the decision has {} thresholds for {classes} classes",
                    r.thresholds.len()
                )));
            }
        }
        if let Some(h) = &self.hand {
            h.validate()?;
        }
        if let Some(r) = &self.ratio {
            r.validate()?;
        }
        if let Some(c) = self.null_classes.iter().find(|&&c| c >= classes) {
            return Err(Error::data(format!(
                "the decision's null class {c} is not one of the {classes} classes"
            )));
        }
        if self.null_classes.len() >= classes {
            return Err(Error::data(
                "every class of the decision is a null class: no gesture can be recognised",
            ));
        }
        Ok(())
    }

    /// Decides on one gesture's `scores` (of `kind`); `shape` is the tracked hand's shape when
    /// the gesture is a tracked video, which the hand rule (if any) then reviews.
    pub fn decide(&self, kind: ScoreKind, scores: Vec<f64>, shape: Option<&ShapeCue>) -> Decision {
        let mut prediction = decide(kind, scores, self.thresholds.as_ref());
        let mut rejected_because = None;
        if let (Some(rule), Some(shape)) = (&self.hand, shape) {
            rejected_because = rule.review(shape, &prediction);
            prediction.label = if rejected_because.is_some() { None } else { Some(prediction.best) };
        }
        // Last, so that the hand review's acceptance cannot undo it.
        if let Some(r) = &self.ratio
            && prediction.label.is_some()
            && !r.accepts(kind, &prediction.scores)
        {
            prediction.label = None;
        }
        // A null class is never the answer, whatever the rules above said.
        if self.null_classes.contains(&prediction.best) {
            prediction.label = None;
            rejected_because = Some(NULL_CLASS_REASON.into());
        }
        Decision { prediction, rejected_because }
    }

    /// [`DecisionConfig::decide`] on `seq`'s scores by `classifier`.
    pub fn classify(
        &self,
        classifier: &dyn Classifier,
        seq: &crate::Sequence,
        shape: Option<&ShapeCue>,
    ) -> Result<Decision> {
        Ok(self.decide(classifier.kind(), classifier.score(seq)?, shape))
    }
}

/// A fitted classifier with its decision: what a [`crate::model::Model`] is without a pipeline,
/// for classifying sequences directly (and for the classifiers' own tests).
pub struct Decided<M> {
    pub model: M,
    pub decision: DecisionConfig,
}

/// `model` with thresholds at `k` standard deviations learned on `data`, the data it was fitted
/// on (`None`: never unknown).
pub fn decided<M: Classifier>(model: M, data: &Labelled, k: Option<f64>) -> Result<Decided<M>> {
    let decision = DecisionConfig::learn(&model, data, k, None)?;
    Ok(Decided { model, decision })
}

impl<M> std::ops::Deref for Decided<M> {
    type Target = M;
    fn deref(&self) -> &M {
        &self.model
    }
}

impl<M: Classifier> Decided<M> {
    /// The decision on `seq`.
    pub fn predict(&self, seq: &crate::Sequence) -> Result<Prediction> {
        Ok(self.decision.classify(&self.model, seq, None)?.prediction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratio_rule_rejects_ambiguous_gestures_and_old_decisions_read_without_it() {
        let d = DecisionConfig {
            ratio: Some(RatioRule { max_cue: 0.5, target_frr: 0.01, folds: 5 }),
            ..DecisionConfig::default()
        };
        let clear = d.decide(ScoreKind::Distance, vec![1.0, 4.0], None).prediction;
        assert_eq!(clear.label, Some(0));
        let close = d.decide(ScoreKind::Distance, vec![3.0, 4.0], None).prediction;
        assert_eq!((close.label, close.best), (None, 0));
        let back: DecisionConfig = serde_json::from_str(&serde_json::to_string(&d).unwrap()).unwrap();
        assert_eq!(back, d);
        // A format-2 decision written before the ratio rule existed.
        let old: DecisionConfig = serde_json::from_str(r#"{"thresholds":null,"hand":null}"#).unwrap();
        assert_eq!(old.ratio, None);
        assert!(!serde_json::to_string(&old).unwrap().contains("ratio"));
    }

    #[test]
    fn a_gesture_nearest_to_a_null_class_is_unknown_with_the_reason() {
        let d = DecisionConfig { null_classes: vec![2], ..DecisionConfig::default() };
        let sign = d.decide(ScoreKind::Distance, vec![1.0, 4.0, 2.0], None);
        assert_eq!((sign.prediction.label, sign.rejected_because), (Some(0), None));
        let none = d.decide(ScoreKind::Distance, vec![3.0, 4.0, 2.0], None);
        assert_eq!((none.prediction.label, none.prediction.best), (None, 2));
        assert_eq!(none.rejected_because.as_deref(), Some(NULL_CLASS_REASON));
        // Written only when there is one; checked against the classes when read.
        assert!(!serde_json::to_string(&DecisionConfig::default()).unwrap().contains("null_classes"));
        let back: DecisionConfig = serde_json::from_str(&serde_json::to_string(&d).unwrap()).unwrap();
        assert_eq!(back, d);
        assert!(d.validate(3).is_ok());
        assert!(d.validate(2).unwrap_err().to_string().contains("null class 2"));
        let all = DecisionConfig { null_classes: vec![0, 1], ..DecisionConfig::default() };
        assert!(all.validate(2).is_err());
    }
}
