//! System A's second classifier: the Bhattacharyya distance between the Gaussian (mean and
//! covariance over frames) of a test gesture and of every training gesture; the nearest wins.
//!
//! With S = (S1 + S2) / 2,
//! D = 1/8 (m1 - m2)^T S^-1 (m1 - m2) + 1/2 ln( det S / sqrt(det S1 det S2) ).
//! One Cholesky factor of S per pair gives both the solve and ln det S; the log-determinants of
//! the training Gaussians are computed once at fit, and the test Gaussian once per gesture.

use serde::{Deserialize, Serialize};

use crate::classify::distance::{check_rejection_k, check_test, check_training};
use crate::classify::gaussian::{self, Gaussian, Regularisation, cholesky, dot, forward_solve, packed_len};
use crate::classify::{Classifier, Labelled, Prediction, ScoreKind};
use crate::decision::{self, DEFAULT_REJECTION_K, Rejection};
use crate::sequence::Sequence;
use crate::{Error, Result};

/// Which printing of the formula to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BhattacharyyaVariant {
    /// The textbook distance, mean term divided by 8.
    #[default]
    Standard,
    /// As System A's paper prints it: the mean term without the 1/8 (weighs the means 8 times more).
    SystemA,
}

impl BhattacharyyaVariant {
    /// The coefficient of the Mahalanobis term.
    fn mean_weight(self) -> f64 {
        match self {
            BhattacharyyaVariant::Standard => 0.125,
            BhattacharyyaVariant::SystemA => 1.0,
        }
    }
}

/// Parameters of the Bhattacharyya classifier.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BhattacharyyaConfig {
    /// Textbook or System A's printing of the formula. Default: standard.
    #[serde(default)]
    pub variant: BhattacharyyaVariant,
    /// How each gesture's covariance is made positive definite. Default: relative ridge 1e-3.
    #[serde(default)]
    pub regularisation: Regularisation,
    /// Rejection coefficient k (threshold = mean + k sd of the leave-one-out nearest distances of a
    /// class's training gestures); `None` turns rejection off. Default:
    /// `Some(DEFAULT_REJECTION_K)`, because every mudra classifier can say "unknown"; set `None`
    /// to reproduce System A, which always answers.
    #[serde(default = "default_k")]
    pub rejection_k: Option<f64>,
}

fn default_k() -> Option<f64> {
    Some(DEFAULT_REJECTION_K)
}

impl Default for BhattacharyyaConfig {
    fn default() -> Self {
        BhattacharyyaConfig {
            variant: BhattacharyyaVariant::Standard,
            regularisation: Regularisation::default(),
            rejection_k: default_k(),
        }
    }
}

impl BhattacharyyaConfig {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        self.regularisation.validate()?;
        check_rejection_k(self.rejection_k)
    }

    /// Fits one Gaussian per training gesture and learns the rejection thresholds.
    pub fn fit(&self, data: &Labelled) -> Result<BhattacharyyaModel> {
        self.validate()?;
        let dim = check_training(data)?;
        let templates = data
            .sequences
            .iter()
            .map(|s| Gaussian::fit(s, self.regularisation))
            .collect::<Result<Vec<_>>>()?;
        let mut model = BhattacharyyaModel {
            config: self.clone(),
            classes: data.classes.to_vec(),
            dim,
            templates,
            labels: data.labels.to_vec(),
            rejection: None,
        };
        if let Some(k) = self.rejection_k {
            model.rejection = Some(Rejection::learn(ScoreKind::Distance, &model.leave_one_out(), k));
        }
        Ok(model)
    }
}

/// A fitted Bhattacharyya classifier: the Gaussian and label of every training gesture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BhattacharyyaModelData")]
pub struct BhattacharyyaModel {
    config: BhattacharyyaConfig,
    classes: Vec<String>,
    dim: usize,
    templates: Vec<Gaussian>,
    labels: Vec<usize>,
    rejection: Option<Rejection>,
}

/// The serialised form of a [`BhattacharyyaModel`], checked before it becomes one.
#[derive(Deserialize)]
struct BhattacharyyaModelData {
    config: BhattacharyyaConfig,
    classes: Vec<String>,
    dim: usize,
    templates: Vec<Gaussian>,
    labels: Vec<usize>,
    rejection: Option<Rejection>,
}

impl TryFrom<BhattacharyyaModelData> for BhattacharyyaModel {
    type Error = Error;
    fn try_from(m: BhattacharyyaModelData) -> Result<Self> {
        let model = BhattacharyyaModel {
            config: m.config,
            classes: m.classes,
            dim: m.dim,
            templates: m.templates,
            labels: m.labels,
            rejection: m.rejection,
        };
        model.validate()?;
        Ok(model)
    }
}

/// Gestures up to this dimension are scored with stack scratch; larger ones allocate per call.
const STACK_DIM: usize = 36;
const STACK_LEN: usize = scratch_len(STACK_DIM);

/// Scratch for one gesture against many templates: test mean (d), test covariance (packed),
/// pair factor (packed), inverse diagonal (d), solve vector (d), centred row (d).
const fn scratch_len(d: usize) -> usize {
    2 * packed_len(d) + 4 * d
}

impl BhattacharyyaModel {
    /// The configuration it was fitted with.
    pub fn config(&self) -> &BhattacharyyaConfig {
        &self.config
    }

    /// Dimension of the feature vectors.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The training gestures' Gaussians, in training order.
    pub fn templates(&self) -> &[Gaussian] {
        &self.templates
    }

    /// The training gestures' labels, in training order.
    pub fn labels(&self) -> &[usize] {
        &self.labels
    }

    /// The learned rejection thresholds, if rejection is on.
    pub fn rejection(&self) -> Option<&Rejection> {
        self.rejection.as_ref()
    }

    /// Checks internal consistency (used when a model is read from a file).
    pub fn validate(&self) -> Result<()> {
        self.config.validate()?;
        let c = self.classes.len();
        let bad = |what: &str| Err(Error::data(format!("Bhattacharyya model: {what}")));
        if c == 0 || self.templates.is_empty() {
            return bad("no classes or no training gestures");
        }
        if self.labels.len() != self.templates.len() {
            return bad("the number of labels differs from the number of training gestures");
        }
        if self.labels.iter().any(|&l| l >= c) {
            return bad("a label is out of the range of the classes");
        }
        if self.dim == 0 || self.templates.iter().any(|g| g.dim() != self.dim) {
            return bad("training gestures differ in dimension");
        }
        if let Some(r) = &self.rejection
            && r.thresholds.len() != c
        {
            return bad("the rejection has not one threshold per class");
        }
        Ok(())
    }

    /// The distance from `seq` to every training gesture, in training order (the report's
    /// distance bars).
    pub fn template_distances(&self, seq: &Sequence) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.templates.len()];
        self.each_distance(seq, |i, d| out[i] = d)?;
        Ok(out)
    }

    /// Fits the Gaussian of `seq` into scratch and calls `f(i, D)` for every template `i`.
    fn each_distance(&self, seq: &Sequence, mut f: impl FnMut(usize, f64)) -> Result<()> {
        check_test(seq, self.dim)?;
        let d = self.dim;
        let mut run = |work: &mut [f64]| -> Result<()> {
            let (mean, rest) = work.split_at_mut(d);
            let (cov, rest) = rest.split_at_mut(packed_len(d));
            let log_det = gaussian::fit_into(seq, self.config.regularisation, mean, cov, rest)?;
            let w = self.config.variant.mean_weight();
            for (i, t) in self.templates.iter().enumerate() {
                f(i, pair_distance(d, w, mean, cov, log_det, t, rest));
            }
            Ok(())
        };
        if d <= STACK_DIM {
            let mut work = [0.0f64; STACK_LEN];
            run(&mut work[..scratch_len(d)])
        } else {
            run(&mut vec![0.0; scratch_len(d)])
        }
    }

    /// Per class, the training distances of its gestures to their nearest other gesture of the class.
    fn leave_one_out(&self) -> Vec<Vec<f64>> {
        let d = self.dim;
        let w = self.config.variant.mean_weight();
        let mut work = vec![0.0; scratch_len(d)];
        let mut own = vec![Vec::new(); self.classes.len()];
        for (i, (a, &la)) in self.templates.iter().zip(&self.labels).enumerate() {
            let nearest = self
                .templates
                .iter()
                .zip(&self.labels)
                .enumerate()
                .filter(|&(j, (_, &lb))| j != i && lb == la)
                .map(|(_, (b, _))| pair_distance(d, w, a.mean(), a.packed_covariance(), a.log_det(), b, &mut work))
                .fold(f64::INFINITY, f64::min);
            if nearest.is_finite() {
                own[la].push(nearest);
            }
        }
        own
    }
}

impl Classifier for BhattacharyyaModel {
    fn classes(&self) -> &[String] {
        &self.classes
    }

    /// A class's score is the distance to its nearest training gesture; the nearest class wins,
    /// unless it lies beyond that class's rejection threshold.
    fn predict(&self, seq: &Sequence) -> Result<Prediction> {
        let mut scores = vec![f64::INFINITY; self.classes.len()];
        let labels = &self.labels;
        self.each_distance(seq, |i, d| {
            let s = &mut scores[labels[i]];
            *s = s.min(d);
        })?;
        Ok(decision::decide(ScoreKind::Distance, scores, self.rejection.as_ref()))
    }
}

/// The Bhattacharyya distance between two Gaussians of the same dimension.
pub fn bhattacharyya(a: &Gaussian, b: &Gaussian, variant: BhattacharyyaVariant) -> Result<f64> {
    let d = a.dim();
    if b.dim() != d {
        return Err(Error::data(format!(
            "cannot compare Gaussians of dimensions {d} and {}",
            b.dim()
        )));
    }
    let mut work = vec![0.0; scratch_len(d)];
    Ok(pair_distance(
        d,
        variant.mean_weight(),
        a.mean(),
        a.packed_covariance(),
        a.log_det(),
        b,
        &mut work,
    ))
}

/// The distance kernel: (m1, S1 packed, ln det S1) against template `t`, with `work` holding at
/// least packed_len(d) + 2d values. `w` weighs the Mahalanobis term (1/8 or 1).
///
/// Clamped at 0 (the distance is non-negative; rounding can give -1e-17 for equal Gaussians).
/// Should the average covariance have no factor (impossible for two positive definite
/// covariances short of rounding), the pair is infinitely far, never NaN.
#[inline]
fn pair_distance(
    d: usize,
    w: f64,
    m1: &[f64],
    s1: &[f64],
    ld1: f64,
    t: &Gaussian,
    work: &mut [f64],
) -> f64 {
    let (l, rest) = work.split_at_mut(packed_len(d));
    let (inv, rest) = rest.split_at_mut(d);
    let y = &mut rest[..d];
    let (m2, s2) = (t.mean(), t.packed_covariance());
    let (s1, s2) = (&s1[..packed_len(d)], &s2[..packed_len(d)]);
    let Some(ld) = cholesky(d, |k| 0.5 * (s1[k] + s2[k]), l, inv) else {
        return f64::INFINITY;
    };
    y.iter_mut().zip(m1.iter().zip(m2)).for_each(|(y, (a, b))| *y = a - b);
    forward_solve(d, l, inv, y);
    let maha = dot(y, y);
    let dist = w * maha + 0.5 * (ld - 0.5 * (ld1 + t.log_det()));
    if dist.is_nan() { f64::INFINITY } else { dist.max(0.0) }
}
