//! System B's classifier: nearest neighbour on the frame-mean feature ([`Sequence::mean`]) under
//! one of four metrics, against every training sample or against each class's mean.

use serde::{Deserialize, Serialize};

use crate::classify::distance::{Metric, check_test, check_training};
use crate::classify::{Classifier, Labelled, ScoreKind};
use crate::sequence::Sequence;
use crate::{Error, Result};

/// What a test gesture is compared with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NearestTarget {
    /// Every training sample; a class scores its nearest sample (1-NN, System B).
    #[default]
    Sample,
    /// The mean of each class's training features (nearest centroid).
    ClassMean,
}

/// Parameters of the nearest-neighbour classifier.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NearestConfig {
    /// The distance. Default: Euclidean.
    #[serde(default)]
    pub metric: Metric,
    /// Samples or class means. Default: samples.
    #[serde(default)]
    pub target: NearestTarget,
}

impl Default for NearestConfig {
    fn default() -> Self {
        NearestConfig { metric: Metric::Euclidean, target: NearestTarget::Sample }
    }
}

impl NearestConfig {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        self.metric.validate()
    }

    /// Computes the frame-mean feature of every training sample (and the class means for
    /// `ClassMean`).
    pub fn fit(&self, data: &Labelled) -> Result<NearestModel> {
        self.validate()?;
        let dim = check_training(data)?;
        let c = data.classes.len();
        let features: Vec<Vec<f64>> = data.sequences.iter().map(Sequence::mean).collect();
        let (points, point_labels) = match self.target {
            NearestTarget::Sample => (features.concat(), data.labels.to_vec()),
            NearestTarget::ClassMean => {
                let mut means = vec![0.0; c * dim];
                let mut count = vec![0usize; c];
                for (f, &l) in features.iter().zip(data.labels) {
                    count[l] += 1;
                    means[l * dim..][..dim].iter_mut().zip(f).for_each(|(m, v)| *m += v);
                }
                for (m, n) in means.chunks_exact_mut(dim).zip(&count) {
                    m.iter_mut().for_each(|v| *v /= *n as f64);
                }
                (means, (0..c).collect())
            }
        };
        Ok(NearestModel { config: self.clone(), classes: data.classes.to_vec(), dim, points, point_labels })
    }
}

/// A fitted nearest-neighbour classifier: reference points (sample features or class means) and
/// their labels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "NearestModelData")]
pub struct NearestModel {
    config: NearestConfig,
    classes: Vec<String>,
    dim: usize,
    /// Reference points, row-major, `dim` values each.
    points: Vec<f64>,
    point_labels: Vec<usize>,
}

/// The serialised form of a [`NearestModel`], checked before it becomes one.
#[derive(Deserialize)]
struct NearestModelData {
    config: NearestConfig,
    classes: Vec<String>,
    dim: usize,
    points: Vec<f64>,
    point_labels: Vec<usize>,
}

impl TryFrom<NearestModelData> for NearestModel {
    type Error = Error;
    fn try_from(m: NearestModelData) -> Result<Self> {
        let model = NearestModel {
            config: m.config,
            classes: m.classes,
            dim: m.dim,
            points: m.points,
            point_labels: m.point_labels,
        };
        model.validate()?;
        Ok(model)
    }
}

impl NearestModel {
    /// The configuration it was fitted with.
    pub fn config(&self) -> &NearestConfig {
        &self.config
    }

    /// Dimension of the feature vectors.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The reference points (training features, or class means), `dim` values each.
    pub fn points(&self) -> std::slice::ChunksExact<'_, f64> {
        self.points.chunks_exact(self.dim)
    }

    /// The class of each reference point.
    pub fn point_labels(&self) -> &[usize] {
        &self.point_labels
    }

    /// Checks internal consistency (used when a model is read from a file).
    pub fn validate(&self) -> Result<()> {
        self.config.validate()?;
        let c = self.classes.len();
        let bad = |what: &str| Err(Error::data(format!("nearest-neighbour model: {what}")));
        if c == 0 || self.dim == 0 || self.point_labels.is_empty() {
            return bad("no classes, no dimension or no reference points");
        }
        if self.points.len() != self.point_labels.len() * self.dim {
            return bad("the reference points do not match their labels and dimension");
        }
        if self.point_labels.iter().any(|&l| l >= c) {
            return bad("a label is out of the range of the classes");
        }
        if self.points.iter().any(|v| !v.is_finite()) {
            return bad("a reference point is not finite");
        }
        Ok(())
    }

    /// The distance from `seq`'s frame mean to every reference point, in point order.
    pub fn distances(&self, seq: &Sequence) -> Result<Vec<f64>> {
        check_test(seq, self.dim)?;
        let f = seq.mean();
        Ok(self.points().map(|p| self.config.metric.eval(&f, p)).collect())
    }

    /// Per class, the training scores that set its rejection threshold.
    fn own_distances(&self, features: &[Vec<f64>], labels: &[usize]) -> Vec<Vec<f64>> {
        let metric = self.config.metric;
        let mut own = vec![Vec::new(); self.classes.len()];
        for (i, (f, &l)) in features.iter().zip(labels).enumerate() {
            let d = match self.config.target {
                NearestTarget::Sample => features
                    .iter()
                    .zip(labels)
                    .enumerate()
                    .filter(|&(j, (_, &lj))| j != i && lj == l)
                    .map(|(_, (g, _))| metric.eval(f, g))
                    .fold(f64::INFINITY, f64::min),
                NearestTarget::ClassMean => metric.eval(f, &self.points[l * self.dim..][..self.dim]),
            };
            if d.is_finite() {
                own[l].push(d);
            }
        }
        own
    }
}

impl Classifier for NearestModel {
    fn classes(&self) -> &[String] {
        &self.classes
    }

    fn kind(&self) -> ScoreKind {
        ScoreKind::Distance
    }

    /// A class's score is the distance to its nearest reference point.
    fn score(&self, seq: &Sequence) -> Result<Vec<f64>> {
        check_test(seq, self.dim)?;
        let f = seq.mean();
        let mut scores = vec![f64::INFINITY; self.classes.len()];
        for (p, &l) in self.points().zip(&self.point_labels) {
            scores[l] = scores[l].min(self.config.metric.eval(&f, p));
        }
        Ok(scores)
    }

    /// Leave-one-out nearest distances for `Sample`, distances to the own class mean for
    /// `ClassMean`.
    fn own_scores(&self, data: &Labelled) -> Result<Vec<Vec<f64>>> {
        let features: Vec<Vec<f64>> = data.sequences.iter().map(Sequence::mean).collect();
        Ok(self.own_distances(&features, data.labels))
    }
}
