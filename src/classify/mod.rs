//! The classifier stage: from a gesture's [`Sequence`] to a score for every class.
//!
//! Shape (after linfa): a validated parameter struct (`*Config`) is `fit` on labelled sequences and
//! returns a new, immutable fitted model that only predicts. A prediction is a returned value: every
//! class's score, the winning class, and "unknown" when the per-class rejection threshold learned at
//! training (GRT's null rejection) says no.

pub mod bhattacharyya;
pub mod distance;
pub mod dtw;
pub mod gaussian;
pub mod hmm;
pub mod nearest;
pub mod spec;
pub mod vq;

use serde::{Deserialize, Serialize};

pub use spec::{ClassifierSpec, TrainedClassifier};

use crate::Result;
use crate::sequence::Sequence;

/// Labelled training data: `sequences[i]` belongs to class `labels[i]`, an index into `classes`.
#[derive(Clone, Copy, Debug)]
pub struct Labelled<'a> {
    pub classes: &'a [String],
    pub sequences: &'a [Sequence],
    pub labels: &'a [usize],
}

impl Labelled<'_> {
    /// Indices of the samples of class `c`.
    pub fn of_class(&self, c: usize) -> impl Iterator<Item = usize> + '_ {
        self.labels.iter().enumerate().filter(move |(_, l)| **l == c).map(|(i, _)| i)
    }
}

/// What a class score means, so that a reader (and the decision rule) knows which way is better.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScoreKind {
    /// A distance: lower is better.
    Distance,
    /// A log-likelihood: higher is better.
    LogLikelihood,
    /// A share of agreeing positions in [0, 1]: higher is better.
    Agreement,
}

impl ScoreKind {
    /// True when a smaller score is a better match.
    pub fn lower_is_better(self) -> bool {
        matches!(self, ScoreKind::Distance)
    }
}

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

/// A fitted classifier.
pub trait Classifier: Send + Sync {
    /// The class names, in score order.
    fn classes(&self) -> &[String];
    /// Scores `seq` against every class and decides.
    fn predict(&self, seq: &Sequence) -> Result<Prediction>;
}
