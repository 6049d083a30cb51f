//! System A's second classifier: the Bhattacharyya distance between the Gaussian (mean and
//! covariance over frames) of a test gesture and of every training gesture; the nearest wins.
//!
//! With S = (S1 + S2) / 2,
//! D = 1/8 (m1 - m2)^T S^-1 (m1 - m2) + 1/2 ln( det S / sqrt(det S1 det S2) ).
//! One Cholesky factor of S per pair gives both the solve and ln det S; the log-determinants of
//! the training Gaussians are computed once at fit, and the test Gaussian once per gesture.

use std::cell::RefCell;

use serde::{Deserialize, Serialize};

use crate::classify::distance::{check_test, check_training};
use crate::classify::gaussian::{self, Gaussian, Regularisation, cholesky_lanes, packed_len};
use crate::classify::{Classifier, Labelled, ScoreKind};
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
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BhattacharyyaConfig {
    /// Textbook or System A's printing of the formula. Default: standard.
    #[serde(default)]
    pub variant: BhattacharyyaVariant,
    /// How each gesture's covariance is made positive definite. Default: relative ridge 1e-3.
    #[serde(default)]
    pub regularisation: Regularisation,
}

impl BhattacharyyaConfig {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        self.regularisation.validate()
    }

    /// Fits one Gaussian per training gesture.
    pub fn fit(&self, data: &Labelled) -> Result<BhattacharyyaModel> {
        self.validate()?;
        let dim = check_training(data)?;
        let templates = data
            .sequences
            .iter()
            .map(|s| Gaussian::fit(s, self.regularisation))
            .collect::<Result<Vec<_>>>()?;
        Ok(BhattacharyyaModel {
            config: self.clone(),
            classes: data.classes.to_vec(),
            dim,
            templates,
            labels: data.labels.to_vec(),
        })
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
}

/// The serialised form of a [`BhattacharyyaModel`], checked before it becomes one.
#[derive(Deserialize)]
struct BhattacharyyaModelData {
    config: BhattacharyyaConfig,
    classes: Vec<String>,
    dim: usize,
    templates: Vec<Gaussian>,
    labels: Vec<usize>,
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
        };
        model.validate()?;
        Ok(model)
    }
}

/// Templates scored at once by the interleaved kernel (see [`gaussian`]'s `cholesky_lanes`):
/// 8 lanes ran 35 templates of 18 x 18 twice as fast as 1 (16 spill out of registers and cache).
const LANES: usize = 8;
/// Lanes for the templates left over after the batches of `LANES`.
const SMALL_LANES: usize = 4;

/// Scratch for `n` pairs at once: the interleaved average covariances (packed) and solve vectors.
const fn pair_scratch(d: usize, n: usize) -> usize {
    n * (packed_len(d) + d)
}

thread_local! {
    /// Per-thread scratch of `each_distance`, grown to the largest model's need and then reused:
    /// recognising a gesture allocates nothing but its returned scores (`score` takes `&self`,
    /// so the buffer cannot live in the model).
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` on `len` values of scratch (contents unspecified).
fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [f64]) -> R) -> R {
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut v) => {
            if v.len() < len {
                v.resize(len, 0.0);
            }
            f(&mut v[..len])
        }
        // Re-entered from inside `f` (never, today): a buffer of its own.
        Err(_) => f(&mut vec![0.0; len]),
    })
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
        let p = packed_len(d);
        // Test mean and covariance, then the pair scratch (which the test fit uses first).
        let len = d + p + pair_scratch(d, LANES).max(gaussian::fit_scratch(d));
        with_scratch(len, |work| {
            let (mean, rest) = work.split_at_mut(d);
            let (cov, rest) = rest.split_at_mut(p);
            let log_det = gaussian::fit_into(seq, self.config.regularisation, mean, cov, rest)?;
            let test = (&*mean, &*cov, log_det);
            let w = self.config.variant.mean_weight();
            let mut full = self.templates.chunks_exact(LANES);
            for (c, chunk) in full.by_ref().enumerate() {
                score_chunk::<LANES>(d, w, test, chunk, c * LANES, rest, &mut f);
            }
            // The rest in narrower batches, so that 35 templates cost 36 lanes, not 40.
            let done = self.templates.len() - full.remainder().len();
            for (c, chunk) in full.remainder().chunks(SMALL_LANES).enumerate() {
                score_chunk::<SMALL_LANES>(d, w, test, chunk, done + c * SMALL_LANES, rest, &mut f);
            }
            Ok(())
        })
    }

    /// Per class, the training distances of its gestures to their nearest other gesture of the class.
    fn leave_one_out(&self) -> Vec<Vec<f64>> {
        let d = self.dim;
        let w = self.config.variant.mean_weight();
        let mut work = vec![0.0; pair_scratch(d, 1)];
        let mut own = vec![Vec::new(); self.classes.len()];
        for (i, (a, &la)) in self.templates.iter().zip(&self.labels).enumerate() {
            let nearest = self
                .templates
                .iter()
                .zip(&self.labels)
                .enumerate()
                .filter(|&(j, (_, &lb))| j != i && lb == la)
                .map(|(_, (b, _))| pair_distance(d, w, a, b, &mut work))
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

    fn kind(&self) -> ScoreKind {
        ScoreKind::Distance
    }

    /// A class's score is the distance to its nearest training gesture.
    fn score(&self, seq: &Sequence) -> Result<Vec<f64>> {
        let mut scores = vec![f64::INFINITY; self.classes.len()];
        let labels = &self.labels;
        self.each_distance(seq, |i, d| {
            let s = &mut scores[labels[i]];
            *s = s.min(d);
        })?;
        Ok(scores)
    }

    /// Each training gesture's distance to its nearest other gesture of its class (the templates
    /// are the training data, so `data` is not read again).
    fn own_scores(&self, _data: &Labelled) -> Result<Vec<Vec<f64>>> {
        Ok(self.leave_one_out())
    }
}

/// The Bhattacharyya distance between two Gaussians of the same dimension.
pub fn bhattacharyya(a: &Gaussian, b: &Gaussian, variant: BhattacharyyaVariant) -> Result<f64> {
    let d = a.dim();
    if b.dim() != d {
        return Err(Error::data(format!("cannot compare Gaussians of dimensions {d} and {}", b.dim())));
    }
    let mut work = vec![0.0; pair_scratch(d, 1)];
    Ok(pair_distance(d, variant.mean_weight(), a, b, &mut work))
}

/// Scores `chunk` (at most `N` templates, the first being template `first`) through the kernel and
/// reports each distance to `f`; a short chunk repeats its last template in the unused lanes.
fn score_chunk<const N: usize>(
    d: usize,
    w: f64,
    test: (&[f64], &[f64], f64),
    chunk: &[Gaussian],
    first: usize,
    work: &mut [f64],
    f: &mut impl FnMut(usize, f64),
) {
    let ts: [&Gaussian; N] = std::array::from_fn(|k| &chunk[k.min(chunk.len() - 1)]);
    let ds = distances_lanes(d, w, test, ts, work);
    for (k, &dist) in ds[..chunk.len()].iter().enumerate() {
        f(first + k, dist);
    }
}

/// One pair through the kernel, `work` holding `pair_scratch(d, 1)` values.
fn pair_distance(d: usize, w: f64, a: &Gaussian, b: &Gaussian, work: &mut [f64]) -> f64 {
    let test = (a.mean(), a.packed_covariance(), a.log_det());
    let [dist] = distances_lanes(d, w, test, [b], work);
    dist
}

/// The distance kernel: the test Gaussian (m1, S1 packed, ln det S1) against `N` templates at
/// once, `work` holding at least `pair_scratch(d, N)` values. `w` weighs the Mahalanobis term
/// (1/8 or 1).
///
/// Clamped at 0 (the distance is non-negative; rounding can give -1e-17 for equal Gaussians).
/// Should an average covariance have no factor (impossible for two positive definite
/// covariances short of rounding), that pair is infinitely far, never NaN.
#[inline(always)]
fn distances_lanes<const N: usize>(
    d: usize,
    w: f64,
    (m1, s1, ld1): (&[f64], &[f64], f64),
    ts: [&Gaussian; N],
    work: &mut [f64],
) -> [f64; N] {
    let p = packed_len(d);
    let (u, rest) = work[..pair_scratch(d, N)].split_at_mut(p * N);
    let (u, y) = (u.as_chunks_mut::<N>().0, rest.as_chunks_mut::<N>().0);
    for (k, (uk, a)) in u.iter_mut().zip(s1).enumerate() {
        *uk = std::array::from_fn(|l| 0.5 * (a + ts[l].packed_covariance()[k]));
    }
    for (i, (yi, a)) in y.iter_mut().zip(m1).enumerate() {
        *yi = std::array::from_fn(|l| a - ts[l].mean()[i]);
    }
    let ld = cholesky_lanes(d, u, y);
    std::array::from_fn(|l| {
        let Some(ld) = ld[l] else {
            return f64::INFINITY;
        };
        let maha: f64 = y.iter().map(|v| v[l] * v[l]).sum();
        let dist = w * maha + 0.5 * (ld - 0.5 * (ld1 + ts[l].log_det()));
        if dist.is_nan() { f64::INFINITY } else { dist.max(0.0) }
    })
}
