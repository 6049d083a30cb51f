//! System A's HMM gesture classifier: frames become symbols, one discrete left-right HMM per
//! gesture, the most likely gesture wins.
//!
//! Fitting ([`HmmConfig::fit`]):
//! 1. Symbols. [`Quantiser::Lbg`] fits an LBG codebook (`crate::classify::vq`) on every frame of every
//!    training sequence and replaces each frame by its codeword index. [`Quantiser::Symbols`] takes
//!    sequences that are symbols already (one value a step, a non-negative integer below `count`:
//!    chain codes of fingertip paths, for instance).
//! 2. Initialisation, segmental (as HTK's uniform segmentation): each training sequence of length
//!    `T` is cut into `states` equal shares, step `t` belonging to state `floor(t * states / T)`.
//!    Emissions are the symbol counts of each state's segments, normalised and floored (below);
//!    a state no segment reaches starts uniform. Transitions are the counts of the segment-to-
//!    segment moves the topology allows, plus one for every allowed move (so Baum-Welch can still
//!    use a move the segmentation never made), normalised. The start is state 0 for left-right and
//!    (first-state counts + 1) normalised for ergodic.
//! 3. Baum-Welch on that class's sequences (`n_iter`, `tol`), structural zeros kept.
//! 4. Emission floor: every emission probability is raised to at least `emission_floor` (default
//!    1e-3), then each row is renormalised. A symbol never seen in training for a gesture thus costs
//!    about `ln(1e-3) = -6.9` per step instead of making the gesture impossible. Together with the
//!    topology (every state can always stay or move on) this keeps every score finite.
//!
//! Deciding ([`HmmDecision`]):
//! - `LogLikelihood`: each class's score is the forward log-likelihood of the test symbols divided
//!   by their number (log-likelihood per step). Dividing by the one test length does not change
//!   which class wins, and it makes scores of gestures of different lengths comparable, which the
//!   rejection needs: the threshold of class `c` is learned by the decision stage
//!   ([`crate::decision::Rejection::learn`]) from the per-step log-likelihoods of `c`'s own
//!   training samples under `c`'s model ([`Classifier::own_scores`]). Those are
//!   in-sample (not leave-one-out; refitting per sample would multiply training time by the number
//!   of samples), so they are slightly optimistic and the threshold slightly strict.
//! - `ViterbiAgreement { min_share }`, System A's own rule: the test symbols are decoded (Viterbi)
//!   under each class's model; the training path of each of the class's samples under the same
//!   model is resampled to the test length (index `round(i (L_train - 1) / (L_test - 1))`) and the
//!   share of positions where the two paths agree is computed; the class score is its best share.
//!   The best class is accepted when its share is at least `min_share` (default 0.6), otherwise the
//!   gesture is unknown ([`Classifier::fixed_threshold`]); no threshold is learned for this rule.
//!
//! A class with a single training sample is fine (Baum-Welch works on one sequence; the class just
//! gets no rejection threshold). Sequences shorter than the number of states are fine too: a
//! left-right path need not reach the last state.

use rayon::prelude::*;
pub mod discrete;

use serde::{Deserialize, Serialize};

use crate::classify::hmm::discrete::{DiscreteHmm, Topology, left_right_start};
use crate::classify::vq::{Codebook, LbgConfig};
use crate::classify::{Classifier, Labelled, ScoreKind};
use crate::sequence::Sequence;
use crate::{Error, Result};

/// How frames become symbols.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Quantiser {
    /// An LBG codebook of `size` codewords fitted on all training frames (System A: 16); the other
    /// LBG parameters are `LbgConfig::default`'s.
    Lbg {
        /// Number of codewords = alphabet size.
        size: usize,
    },
    /// The sequences are symbols already: dimension 1, each value an integer in `0..count`.
    Symbols {
        /// Alphabet size.
        count: usize,
    },
}

impl Quantiser {
    /// The alphabet size.
    pub fn alphabet(&self) -> usize {
        match *self {
            Quantiser::Lbg { size } => size,
            Quantiser::Symbols { count } => count,
        }
    }
}

/// How the class scores become a decision.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum HmmDecision {
    /// Highest log-likelihood per step wins; rejection by learned thresholds (`rejection_k`).
    LogLikelihood,
    /// System A: best share of agreeing Viterbi-path positions wins if at least `min_share`.
    ViterbiAgreement {
        /// Smallest accepted share, in [0, 1] (System A: 0.6).
        min_share: f64,
    },
}

/// Parameters of the HMM classifier; [`HmmConfig::fit`] validates them and trains a model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HmmConfig {
    /// How frames become symbols (default: LBG, 16 codewords).
    pub quantiser: Quantiser,
    /// States per gesture model (default 5).
    pub states: usize,
    /// Allowed transitions (default left-right, jump 1).
    pub topology: Topology,
    /// Most Baum-Welch iterations (default 100).
    pub n_iter: usize,
    /// Baum-Welch stops when the total log-likelihood improves by less than this (default 1e-4).
    pub tol: f64,
    /// Smallest emission probability before renormalisation, in (0, 1) (default 1e-3).
    pub emission_floor: f64,
    /// The decision rule (default: log-likelihood).
    pub decision: HmmDecision,
}

impl Default for HmmConfig {
    fn default() -> Self {
        HmmConfig {
            quantiser: Quantiser::Lbg { size: 16 },
            states: 5,
            topology: Topology::LeftRight { jump: 1 },
            n_iter: 100,
            tol: 1e-4,
            emission_floor: 1e-3,
            decision: HmmDecision::LogLikelihood,
        }
    }
}

impl HmmConfig {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        if self.states == 0 {
            return Err(Error::config(
                "an HMM classifier needs at least one state per gesture (System A uses 5)",
            ));
        }
        self.topology.validate()?;
        if self.quantiser.alphabet() == 0 {
            return Err(Error::config("the HMM alphabet (codebook size or symbol count) must be at least 1"));
        }
        if !(self.emission_floor > 0.0 && self.emission_floor < 1.0) {
            return Err(Error::config(format!(
                "the HMM emission floor must lie in (0, 1), got {} (1e-3 is usual)",
                self.emission_floor
            )));
        }
        if self.tol.is_nan() {
            return Err(Error::config("the Baum-Welch tolerance is NaN"));
        }
        if let HmmDecision::ViterbiAgreement { min_share } = self.decision
            && !(0.0..=1.0).contains(&min_share)
        {
            return Err(Error::config(format!(
                "the Viterbi agreement share must lie in [0, 1], got {min_share} (System A: 0.6)"
            )));
        }
        Ok(())
    }

    /// Trains one HMM per class on `data` (see the module documentation for every step).
    pub fn fit(&self, data: &Labelled) -> Result<HmmModel> {
        self.validate()?;
        check_data(data)?;
        let codebook = match self.quantiser {
            Quantiser::Lbg { size } => {
                Some(Codebook::fit_sequences(&LbgConfig { size, ..LbgConfig::default() }, data.sequences)?)
            }
            Quantiser::Symbols { .. } => None,
        };
        let symbols: Vec<Vec<usize>> = data
            .sequences
            .iter()
            .enumerate()
            .map(|(i, s)| {
                to_symbols(self.quantiser, codebook.as_ref(), s)
                    .map_err(|e| Error::data(format!("training sample {i}: {e}")))
            })
            .collect::<Result<_>>()?;
        let m = self.quantiser.alphabet();
        let fitted: Vec<(DiscreteHmm, Vec<Vec<usize>>)> = (0..data.classes.len())
            .into_par_iter()
            .map(|c| {
                let seqs: Vec<&[usize]> = data.of_class(c).map(|i| &symbols[i][..]).collect();
                let init = segmental_init(&seqs, self.states, m, self.topology, self.emission_floor)?;
                let (trained, _) = init.fit(&seqs, self.n_iter, self.tol).map_err(|e| {
                    Error::data(format!("training the HMM of class '{}': {e}", data.classes[c]))
                })?;
                let model = trained.with_emission_floor(self.emission_floor)?;
                let paths = match self.decision {
                    HmmDecision::ViterbiAgreement { .. } => {
                        seqs.iter().map(|s| Ok(model.decode(s)?.0)).collect::<Result<_>>()?
                    }
                    HmmDecision::LogLikelihood => Vec::new(),
                };
                Ok((model, paths))
            })
            .collect::<Result<_>>()?;
        let (models, paths) = fitted.into_iter().unzip();
        Ok(HmmModel { config: self.clone(), classes: data.classes.to_vec(), codebook, models, paths })
    }
}

fn check_data(data: &Labelled) -> Result<()> {
    if data.classes.is_empty() {
        return Err(Error::data("no classes to train an HMM classifier on"));
    }
    if data.labels.len() != data.sequences.len() {
        return Err(Error::data(format!(
            "{} labels for {} training sequences",
            data.labels.len(),
            data.sequences.len()
        )));
    }
    if let Some(&l) = data.labels.iter().find(|&&l| l >= data.classes.len()) {
        return Err(Error::data(format!("label {l} is not one of the {} classes", data.classes.len())));
    }
    for (c, name) in data.classes.iter().enumerate() {
        if data.of_class(c).next().is_none() {
            return Err(Error::data(format!(
                "class '{name}' has no training samples; add some or remove the class"
            )));
        }
    }
    if let Some(i) = data.sequences.iter().position(Sequence::is_empty) {
        return Err(Error::data(format!(
            "training sample {i} (class '{}') is an empty sequence",
            data.classes[data.labels[i]]
        )));
    }
    Ok(())
}

/// The symbols of `seq` under `quantiser` (with `codebook` for LBG).
fn to_symbols(quantiser: Quantiser, codebook: Option<&Codebook>, seq: &Sequence) -> Result<Vec<usize>> {
    if seq.is_empty() {
        return Err(Error::data("an HMM cannot score an empty sequence"));
    }
    match (quantiser, codebook) {
        (Quantiser::Lbg { .. }, Some(cb)) => cb.quantise_sequence(seq),
        (Quantiser::Lbg { .. }, None) => Err(Error::data("the HMM model has no codebook")),
        (Quantiser::Symbols { count }, _) => {
            if seq.dim() != 1 {
                return Err(Error::data(format!(
                    "symbol sequences have one value a step, this one has {}",
                    seq.dim()
                )));
            }
            seq.as_slice()
                .iter()
                .map(|&v| {
                    if v >= 0.0 && v < count as f64 && v.fract() == 0.0 {
                        Ok(v as usize)
                    } else {
                        Err(Error::data(format!(
                            "{v} is not a symbol: symbols are integers from 0 to {}",
                            count - 1
                        )))
                    }
                })
                .collect()
        }
    }
}

/// Segmental initialisation (module documentation, step 2).
fn segmental_init(
    seqs: &[&[usize]],
    n: usize,
    m: usize,
    topology: Topology,
    floor: f64,
) -> Result<DiscreteHmm> {
    let mut emit = vec![vec![0.0; m]; n];
    let mut trans = vec![vec![0.0; n]; n];
    for s in seqs {
        let t_len = s.len();
        let state = |t: usize| t * n / t_len;
        for (t, &o) in s.iter().enumerate() {
            emit[state(t)][o] += 1.0;
            if t + 1 < t_len && topology.allows(state(t), state(t + 1)) {
                trans[state(t)][state(t + 1)] += 1.0;
            }
        }
    }
    for (i, row) in trans.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            if topology.allows(i, j) {
                *x += 1.0;
            }
        }
        let s: f64 = row.iter().sum();
        row.iter_mut().for_each(|x| *x /= s);
    }
    for row in &mut emit {
        let s: f64 = row.iter().sum();
        if s > 0.0 {
            row.iter_mut().for_each(|x| *x /= s);
        } else {
            row.fill(1.0 / m as f64);
        }
    }
    let start = match topology {
        Topology::LeftRight { .. } => left_right_start(n),
        Topology::Ergodic => {
            let total = (seqs.len() + n) as f64;
            (0..n).map(|i| if i == 0 { (seqs.len() + 1) as f64 / total } else { 1.0 / total }).collect()
        }
    };
    DiscreteHmm::new(start, trans, emit)?.with_emission_floor(floor)
}

/// `path` resampled to `len` positions: index `round(i (P - 1) / (len - 1))`.
fn resample(path: &[usize], len: usize) -> impl Iterator<Item = usize> + '_ {
    let p = path.len();
    (0..len).map(move |i| {
        if len <= 1 || p <= 1 {
            path[0]
        } else {
            path[((i * (p - 1)) as f64 / (len - 1) as f64).round() as usize]
        }
    })
}

/// Share of positions where `test` and `train` (resampled to `test.len()`) agree.
fn agreement(test: &[usize], train: &[usize]) -> f64 {
    if test.is_empty() || train.is_empty() {
        return 0.0;
    }
    let same = test.iter().zip(resample(train, test.len())).filter(|(a, b)| **a == *b).count();
    same as f64 / test.len() as f64
}

/// A trained HMM classifier: the codebook (for LBG), one HMM per class and, for the agreement rule,
/// the training Viterbi paths.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ModelParts", into = "ModelParts")]
pub struct HmmModel {
    config: HmmConfig,
    classes: Vec<String>,
    codebook: Option<Codebook>,
    models: Vec<DiscreteHmm>,
    /// `paths[c][k]`: Viterbi path of class `c`'s k-th training sample under `models[c]`
    /// (empty unless the decision is `ViterbiAgreement`).
    paths: Vec<Vec<Vec<usize>>>,
}

/// The serialised form of an [`HmmModel`], checked for consistency when read back.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ModelParts {
    config: HmmConfig,
    classes: Vec<String>,
    codebook: Option<Codebook>,
    models: Vec<DiscreteHmm>,
    #[serde(default)]
    paths: Vec<Vec<Vec<usize>>>,
}

impl From<HmmModel> for ModelParts {
    fn from(h: HmmModel) -> Self {
        let HmmModel { config, classes, codebook, models, paths } = h;
        ModelParts { config, classes, codebook, models, paths }
    }
}

impl TryFrom<ModelParts> for HmmModel {
    type Error = Error;
    fn try_from(p: ModelParts) -> Result<Self> {
        p.config.validate()?;
        let bad = |what: &str| Err(Error::data(format!("inconsistent HMM model: {what}")));
        let m = p.config.quantiser.alphabet();
        if p.classes.is_empty() || p.models.len() != p.classes.len() {
            return bad("the number of models differs from the number of classes");
        }
        if p.models.iter().any(|h| h.n_symbols() != m) {
            return bad("a model's alphabet differs from the quantiser's");
        }
        match (p.config.quantiser, &p.codebook) {
            (Quantiser::Lbg { size }, Some(cb)) if cb.len() == size => {}
            (Quantiser::Symbols { .. }, None) => {}
            _ => return bad("the codebook does not match the quantiser"),
        }
        if let HmmDecision::ViterbiAgreement { .. } = p.config.decision {
            let ok = p.paths.len() == p.classes.len()
                && p.paths.iter().zip(&p.models).all(|(ps, h)| {
                    !ps.is_empty() && ps.iter().all(|q| !q.is_empty() && q.iter().all(|&s| s < h.n_states()))
                });
            if !ok {
                return bad("the training Viterbi paths are missing or out of range");
            }
        }
        let ModelParts { config, classes, codebook, models, paths } = p;
        Ok(HmmModel { config, classes, codebook, models, paths })
    }
}

impl HmmModel {
    /// The configuration the model was trained with.
    pub fn config(&self) -> &HmmConfig {
        &self.config
    }

    /// One HMM per class, in class order.
    pub fn models(&self) -> &[DiscreteHmm] {
        &self.models
    }

    /// The LBG codebook (`None` for [`Quantiser::Symbols`]).
    pub fn codebook(&self) -> Option<&Codebook> {
        self.codebook.as_ref()
    }

    /// The symbols of `seq` as the models see them.
    pub fn symbols(&self, seq: &Sequence) -> Result<Vec<usize>> {
        to_symbols(self.config.quantiser, self.codebook.as_ref(), seq)
    }

    /// Scores a sequence that is symbols already (what [`Classifier::score`] does after
    /// quantising).
    pub fn score_symbols(&self, symbols: &[usize]) -> Result<Vec<f64>> {
        if symbols.is_empty() {
            return Err(Error::data("an HMM cannot score an empty sequence"));
        }
        match self.config.decision {
            HmmDecision::LogLikelihood => {
                let per_step = 1.0 / symbols.len() as f64;
                self.models.iter().map(|h| Ok(h.score(symbols)? * per_step)).collect()
            }
            HmmDecision::ViterbiAgreement { .. } => {
                let mut scores = Vec::with_capacity(self.models.len());
                for (h, train) in self.models.iter().zip(&self.paths) {
                    let (path, _) = h.decode(symbols)?;
                    scores.push(train.iter().map(|p| agreement(&path, p)).fold(0.0, f64::max));
                }
                Ok(scores)
            }
        }
    }
}

impl Classifier for HmmModel {
    fn classes(&self) -> &[String] {
        &self.classes
    }

    fn kind(&self) -> ScoreKind {
        match self.config.decision {
            HmmDecision::LogLikelihood => ScoreKind::LogLikelihood,
            HmmDecision::ViterbiAgreement { .. } => ScoreKind::Agreement,
        }
    }

    fn score(&self, seq: &Sequence) -> Result<Vec<f64>> {
        self.score_symbols(&self.symbols(seq)?)
    }

    /// The per-step log-likelihood of each class's training samples under its own model
    /// (in-sample: see the module documentation).
    fn own_scores(&self, data: &Labelled) -> Result<Vec<Vec<f64>>> {
        (0..self.classes.len())
            .into_par_iter()
            .map(|c| {
                data.of_class(c)
                    .map(|i| {
                        let s = self.symbols(&data.sequences[i])?;
                        Ok(self.models[c].score(&s)? / s.len() as f64)
                    })
                    .collect()
            })
            .collect()
    }

    /// System A's rule accepts the best class at a fixed Viterbi agreement share.
    fn fixed_threshold(&self) -> Option<f64> {
        match self.config.decision {
            HmmDecision::ViterbiAgreement { min_share } => Some(min_share),
            HmmDecision::LogLikelihood => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decision::Prediction;
    use crate::decision::{Decided, decided};

    /// The decision on symbols that need no quantising.
    fn decide_symbols(m: &Decided<HmmModel>, symbols: &[usize]) -> Result<Prediction> {
        Ok(m.decision.decide(m.model.kind(), m.model.score_symbols(symbols)?, None).prediction)
    }
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A left-right source whose state `i` emits mostly the symbols of `favourite[i]`.
    fn source(favourite: &[usize], m: usize) -> DiscreteHmm {
        let emit = favourite
            .iter()
            .map(|&f| (0..m).map(|k| if k == f { 0.7 } else { 0.3 / (m - 1) as f64 }).collect())
            .collect();
        DiscreteHmm::left_right(0.8, 0.2, emit).unwrap()
    }

    fn sources() -> Vec<DiscreteHmm> {
        vec![source(&[0, 1, 2, 3], 6), source(&[3, 2, 1, 0], 6), source(&[4, 5, 4, 5], 6)]
    }

    fn as_seq(sym: &[usize]) -> Sequence {
        Sequence::from_vec(1, sym.iter().map(|&s| s as f64).collect()).unwrap()
    }

    /// `per` sequences of 25-40 steps from each source.
    fn dataset(per: usize, seed: u64) -> (Vec<Sequence>, Vec<usize>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut seqs, mut labels) = (Vec::new(), Vec::new());
        for (c, h) in sources().iter().enumerate() {
            for _ in 0..per {
                let len = rng.random_range(25..=40);
                seqs.push(as_seq(&h.sample(len, &mut rng).0));
                labels.push(c);
            }
        }
        (seqs, labels)
    }

    /// System A's kind of data: every gesture 30 steps long, each state holding for about a
    /// quarter of it (boundaries jittered by one step), emitting its favourite symbol 70% of the time.
    fn timed_dataset(per: usize, seed: u64) -> (Vec<Sequence>, Vec<usize>) {
        let favourites = [[0, 1, 2, 3], [3, 2, 1, 0], [4, 5, 4, 5]];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut seqs, mut labels) = (Vec::new(), Vec::new());
        for (c, fav) in favourites.iter().enumerate() {
            for _ in 0..per {
                let bounds: Vec<i64> =
                    (1..4).map(|k| (k * 30 / 4) as i64 + rng.random_range(-1..=1)).collect();
                let sym: Vec<usize> = (0..30)
                    .map(|t| {
                        let state = bounds.iter().filter(|&&b| t >= b).count();
                        if rng.random::<f64>() < 0.7 { fav[state] } else { rng.random_range(0..6) }
                    })
                    .collect();
                seqs.push(as_seq(&sym));
                labels.push(c);
            }
        }
        (seqs, labels)
    }

    fn classes() -> Vec<String> {
        ["rise", "fall", "wave"].iter().map(|s| s.to_string()).collect()
    }

    fn symbols_config() -> HmmConfig {
        HmmConfig { quantiser: Quantiser::Symbols { count: 6 }, states: 4, ..HmmConfig::default() }
    }

    fn accuracy(model: &Decided<HmmModel>, seqs: &[Sequence], labels: &[usize]) -> f64 {
        let right = seqs.iter().zip(labels).filter(|(s, l)| model.predict(s).unwrap().best == **l).count();
        right as f64 / seqs.len() as f64
    }

    #[test]
    fn classifies_sequences_from_distinct_hmms() {
        let names = classes();
        let (train, train_l) = dataset(8, 1);
        let (test, test_l) = dataset(10, 2);
        let data = Labelled { classes: &names, sequences: &train, labels: &train_l };
        let model = decided(symbols_config().fit(&data).unwrap(), &data, Some(3.0)).unwrap();
        assert!(accuracy(&model, &test, &test_l) >= 0.95);
        let p = model.predict(&test[0]).unwrap();
        assert_eq!(p.kind, ScoreKind::LogLikelihood);
        assert!(p.scores.iter().all(|s| s.is_finite() && *s < 0.0));
        for h in model.models() {
            for i in 0..4 {
                for j in 0..4 {
                    if !(j == i || j == i + 1) {
                        assert_eq!(h.transition_row(i)[j], 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn other_topologies_train_and_score() {
        let names = classes();
        let (train, train_l) = dataset(6, 11);
        let (test, test_l) = dataset(6, 12);
        let data = Labelled { classes: &names, sequences: &train, labels: &train_l };
        for topology in [Topology::Ergodic, Topology::LeftRight { jump: 2 }] {
            let model =
                decided(HmmConfig { topology, ..symbols_config() }.fit(&data).unwrap(), &data, Some(3.0))
                    .unwrap();
            assert!(accuracy(&model, &test, &test_l) >= 0.9, "{topology:?}");
            for h in model.models() {
                for i in 0..4 {
                    for j in 0..4 {
                        if !topology.allows(i, j) {
                            assert_eq!(h.transition_row(i)[j], 0.0);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn classifies_vectors_through_lbg() {
        // Each symbol is a 2-D cluster; LBG has to recover the symbols from the vectors.
        let centres = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [4.0, 4.0], [8.0, 0.0], [0.0, 8.0]];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut to_vectors = |seqs: &[Sequence]| -> Vec<Sequence> {
            seqs.iter()
                .map(|s| {
                    let mut v = Sequence::new(2);
                    for &x in s.as_slice() {
                        let c = centres[x as usize];
                        v.push(&[c[0] + rng.random_range(-0.3..0.3), c[1] + rng.random_range(-0.3..0.3)]);
                    }
                    v
                })
                .collect()
        };
        let names = classes();
        let (train, train_l) = dataset(8, 4);
        let (test, test_l) = dataset(10, 5);
        let (train, test) = (to_vectors(&train), to_vectors(&test));
        let data = Labelled { classes: &names, sequences: &train, labels: &train_l };
        let cfg = HmmConfig { quantiser: Quantiser::Lbg { size: 8 }, states: 4, ..HmmConfig::default() };
        let model = decided(cfg.fit(&data).unwrap(), &data, Some(3.0)).unwrap();
        assert_eq!(model.codebook().unwrap().len(), 8);
        assert!(accuracy(&model, &test, &test_l) >= 0.9);
        assert!(model.predict(&Sequence::from_vec(3, vec![0.0; 3]).unwrap()).is_err());
    }

    #[test]
    fn unseen_symbol_keeps_scores_finite_and_rejects() {
        // Alphabet of 8; training never uses symbols 6 and 7.
        let names = classes();
        let (train, train_l) = dataset(8, 6);
        let data = Labelled { classes: &names, sequences: &train, labels: &train_l };
        let cfg = HmmConfig { quantiser: Quantiser::Symbols { count: 8 }, states: 4, ..HmmConfig::default() };
        let model = decided(cfg.fit(&data).unwrap(), &data, Some(3.0)).unwrap();
        let odd = as_seq(&[0, 1, 7, 2, 6, 3, 3]);
        let p = model.predict(&odd).unwrap();
        assert!(p.scores.iter().all(|s| s.is_finite()), "{:?}", p.scores);
        let alien = as_seq(&[6, 7, 6, 7, 7, 6, 6, 7, 6, 7]);
        let p = model.predict(&alien).unwrap();
        assert!(p.scores.iter().all(|s| s.is_finite()));
        assert_eq!(p.label, None, "an all-unseen gesture is unknown: {p:?}");
        assert!(p.threshold.is_some());
        // A training-like gesture is accepted.
        let p = model.predict(&train[0]).unwrap();
        assert_eq!(p.label, Some(train_l[0]));
    }

    #[test]
    fn viterbi_agreement_rule() {
        let names = classes();
        let (train, train_l) = timed_dataset(6, 7);
        let (test, test_l) = timed_dataset(5, 8);
        let data = Labelled { classes: &names, sequences: &train, labels: &train_l };
        let cfg = |min_share| HmmConfig {
            decision: HmmDecision::ViterbiAgreement { min_share },
            ..symbols_config()
        };
        let model = decided(cfg(0.6).fit(&data).unwrap(), &data, Some(3.0)).unwrap();
        let acc = accuracy(&model, &test, &test_l);
        assert!(acc >= 0.8);
        // The scores are the best shares, recomputed here independently.
        let sym = model.symbols(&test[0]).unwrap();
        let p = decide_symbols(&model, &sym).unwrap();
        assert_eq!(p.kind, ScoreKind::Agreement);
        for c in 0..3 {
            let h = &model.models()[c];
            let (path, _) = h.decode(&sym).unwrap();
            let mut best: f64 = 0.0;
            for i in data.of_class(c) {
                let (tp, _) = h.decode(&model.symbols(&train[i]).unwrap()).unwrap();
                let l = path.len();
                let same = (0..l)
                    .filter(|&k| {
                        let j = if l == 1 {
                            0
                        } else {
                            ((k * (tp.len() - 1)) as f64 / (l - 1) as f64).round() as usize
                        };
                        tp[j] == path[k]
                    })
                    .count();
                best = best.max(same as f64 / l as f64);
            }
            assert_eq!(p.scores[c], best);
        }
        // Accept exactly when the best share reaches min_share.
        let s = p.scores[p.best];
        assert!(s > 0.0 && s < 1.0, "{s}");
        let at = decide_symbols(&decided(cfg(s).fit(&data).unwrap(), &data, None).unwrap(), &sym).unwrap();
        assert_eq!((at.label, at.threshold), (Some(at.best), Some(s)));
        let above = decide_symbols(
            &decided(cfg((s + 1e-9).min(1.0)).fit(&data).unwrap(), &data, None).unwrap(),
            &sym,
        )
        .unwrap();
        assert_eq!(above.label, None);
        assert_eq!(above.scores, p.scores);
        // A training sample agrees with itself completely.
        let p = model.predict(&train[0]).unwrap();
        assert_eq!(p.scores[train_l[0]], 1.0);
        assert_eq!(p.label, Some(train_l[0]));
    }

    #[test]
    fn resampling_paths() {
        assert_eq!(resample(&[0, 1, 2], 5).collect::<Vec<_>>(), vec![0, 1, 1, 2, 2]);
        assert_eq!(resample(&[0, 0, 1, 1, 2, 2], 3).collect::<Vec<_>>(), vec![0, 1, 2]);
        assert_eq!(resample(&[3], 4).collect::<Vec<_>>(), vec![3; 4]);
        assert_eq!(resample(&[1, 2], 1).collect::<Vec<_>>(), vec![1]);
        assert_eq!(agreement(&[0, 0, 1, 2], &[0, 1, 2]), 0.75);
    }

    #[test]
    fn short_sequences_and_single_samples() {
        // Sequences shorter than the number of states, one sample for a class.
        let names = classes();
        let train =
            vec![as_seq(&[0, 1]), as_seq(&[0]), as_seq(&[5, 5, 4]), as_seq(&[2, 3, 3, 2, 3, 2, 2, 3])];
        let labels = vec![0, 0, 1, 2];
        let data = Labelled { classes: &names, sequences: &train, labels: &labels };
        for decision in [HmmDecision::LogLikelihood, HmmDecision::ViterbiAgreement { min_share: 0.6 }] {
            let model = decided(
                HmmConfig { states: 5, decision, ..symbols_config() }.fit(&data).unwrap(),
                &data,
                Some(3.0),
            )
            .unwrap();
            for s in [as_seq(&[0]), as_seq(&[1, 0]), as_seq(&[5; 40]), as_seq(&[0, 1, 2, 3, 4, 5])] {
                let p = model.predict(&s).unwrap();
                assert!(p.scores.iter().all(|v| v.is_finite()), "{p:?}");
            }
            for h in model.models() {
                for i in 0..5 {
                    assert!((h.transition_row(i).iter().sum::<f64>() - 1.0).abs() < 1e-12);
                    assert!((h.emission_row(i).iter().sum::<f64>() - 1.0).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn errors() {
        let names = classes();
        let (train, labels) = dataset(2, 9);
        let data = Labelled { classes: &names, sequences: &train, labels: &labels };
        let err = HmmConfig { states: 0, ..symbols_config() }.fit(&data).unwrap_err();
        assert!(matches!(err, Error::Config(_)), "{err}");
        assert!(HmmConfig { emission_floor: 0.0, ..symbols_config() }.fit(&data).is_err());
        assert!(
            HmmConfig { topology: Topology::LeftRight { jump: 0 }, ..symbols_config() }.fit(&data).is_err()
        );
        let bad_share = HmmDecision::ViterbiAgreement { min_share: 1.5 };
        assert!(HmmConfig { decision: bad_share, ..symbols_config() }.fit(&data).is_err());
        // A class with no samples.
        let four: Vec<String> = ["a", "b", "c", "d"].iter().map(|s| s.to_string()).collect();
        let err = symbols_config().fit(&Labelled { classes: &four, ..data }).unwrap_err();
        assert!(err.to_string().contains("'d'"), "{err}");
        // Empty sequence, non-symbol values, symbol out of range, wrong dimension.
        let mut t = train.clone();
        t[1] = Sequence::new(1);
        assert!(symbols_config().fit(&Labelled { sequences: &t, ..data }).is_err());
        t[1] = Sequence::from_vec(1, vec![0.5, 1.0]).unwrap();
        assert!(symbols_config().fit(&Labelled { sequences: &t, ..data }).is_err());
        t[1] = as_seq(&[6]);
        assert!(symbols_config().fit(&Labelled { sequences: &t, ..data }).is_err());
        t[1] = Sequence::from_vec(2, vec![0.0, 1.0]).unwrap();
        assert!(symbols_config().fit(&Labelled { sequences: &t, ..data }).is_err());
        assert!(symbols_config().fit(&Labelled { labels: &labels[1..], ..data }).is_err());
        let model = decided(symbols_config().fit(&data).unwrap(), &data, Some(3.0)).unwrap();
        assert!(model.predict(&Sequence::new(1)).is_err());
        assert!(model.predict(&as_seq(&[9])).is_err());
        assert!(decide_symbols(&model, &[]).is_err());
    }

    #[test]
    fn serde_round_trip() {
        let names = classes();
        let (train, labels) = dataset(4, 10);
        let data = Labelled { classes: &names, sequences: &train, labels: &labels };
        let cfgs = [
            HmmConfig { quantiser: Quantiser::Lbg { size: 4 }, ..symbols_config() },
            HmmConfig { decision: HmmDecision::ViterbiAgreement { min_share: 0.6 }, ..symbols_config() },
        ];
        for cfg in cfgs {
            let model = decided(cfg.fit(&data).unwrap(), &data, Some(3.0)).unwrap();
            let json = serde_json::to_string(&model.model).unwrap();
            let back = decided(serde_json::from_str::<HmmModel>(&json).unwrap(), &data, Some(3.0)).unwrap();
            assert_eq!(back.config(), model.config());
            assert_eq!(back.classes(), model.classes());
            for s in &train {
                let (a, b) = (model.predict(s).unwrap(), back.predict(s).unwrap());
                assert_eq!((a.label, a.best), (b.label, b.best));
                for (x, y) in a.scores.iter().zip(&b.scores) {
                    assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0));
                }
            }
            // A tampered file is refused, not trusted.
            let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
            v["models"].as_array_mut().unwrap().pop();
            assert!(serde_json::from_value::<HmmModel>(v).is_err());
        }
        let cfg: HmmConfig = serde_json::from_str(r#"{"states": 3}"#).unwrap();
        assert_eq!(cfg.states, 3);
        assert_eq!(cfg.quantiser, Quantiser::Lbg { size: 16 });
    }
}
