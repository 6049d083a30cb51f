//! Every classifier behind one serialisable name: [`ClassifierSpec`] is the unfitted, validated
//! description (what a model file and the command line choose), [`TrainedClassifier`] the fitted
//! model it becomes.

use serde::{Deserialize, Serialize};

use super::bhattacharyya::{BhattacharyyaConfig, BhattacharyyaModel};
use super::dtw::{DtwConfig, DtwModel};
use super::hmm::{HmmConfig, HmmModel};
use super::nearest::{NearestConfig, NearestModel};
use super::{Classifier, Labelled, Prediction};
use crate::Result;
use crate::sequence::Sequence;

/// Which classifier, with its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "classifier", rename_all = "snake_case")]
pub enum ClassifierSpec {
    /// Bhattacharyya distance between Gaussian fits of gestures (System A).
    Bhattacharyya(BhattacharyyaConfig),
    /// Nearest neighbour on the frame-mean feature (System B).
    Nearest(NearestConfig),
    /// One discrete HMM per gesture over LBG symbols (System A).
    Hmm(HmmConfig),
    /// Dynamic time warping, 1-NN.
    Dtw(DtwConfig),
}

impl ClassifierSpec {
    /// Fits the classifier on labelled sequences.
    pub fn fit(&self, data: &Labelled) -> Result<TrainedClassifier> {
        Ok(match self {
            ClassifierSpec::Bhattacharyya(c) => TrainedClassifier::Bhattacharyya(c.fit(data)?),
            ClassifierSpec::Nearest(c) => TrainedClassifier::Nearest(c.fit(data)?),
            ClassifierSpec::Hmm(c) => TrainedClassifier::Hmm(c.fit(data)?),
            ClassifierSpec::Dtw(c) => TrainedClassifier::Dtw(c.fit(data)?),
        })
    }

    /// Checks the parameters without fitting.
    pub fn validate(&self) -> Result<()> {
        match self {
            ClassifierSpec::Bhattacharyya(c) => c.validate(),
            ClassifierSpec::Nearest(c) => c.validate(),
            ClassifierSpec::Hmm(c) => c.validate(),
            ClassifierSpec::Dtw(c) => c.validate(),
        }
    }

    /// The same classifier with rejection at `k` standard deviations (`None`: never reject).
    pub fn with_rejection(&self, k: Option<f64>) -> ClassifierSpec {
        let mut s = self.clone();
        match &mut s {
            ClassifierSpec::Bhattacharyya(c) => c.rejection_k = k,
            ClassifierSpec::Nearest(c) => c.rejection_k = k,
            ClassifierSpec::Hmm(c) => c.rejection_k = k,
            ClassifierSpec::Dtw(c) => c.rejection_k = k,
        }
        s
    }
}

/// A fitted classifier of any kind, as stored in a model file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "classifier", rename_all = "snake_case")]
pub enum TrainedClassifier {
    Bhattacharyya(BhattacharyyaModel),
    Nearest(NearestModel),
    Hmm(HmmModel),
    Dtw(DtwModel),
}

impl TrainedClassifier {
    fn inner(&self) -> &dyn Classifier {
        match self {
            TrainedClassifier::Bhattacharyya(m) => m,
            TrainedClassifier::Nearest(m) => m,
            TrainedClassifier::Hmm(m) => m,
            TrainedClassifier::Dtw(m) => m,
        }
    }
}

impl Classifier for TrainedClassifier {
    fn classes(&self) -> &[String] {
        self.inner().classes()
    }

    fn predict(&self, seq: &Sequence) -> Result<Prediction> {
        self.inner().predict(seq)
    }
}
