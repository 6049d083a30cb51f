//! Discrete (categorical) hidden Markov models: the forward, backward, Viterbi and Baum-Welch
//! algorithms in one place, under hmmlearn's names (`score`, `decode`, `predict_proba`, `fit` over
//! several sequences) and matching hmmlearn 0.3.3's `CategoricalHMM` to 1e-9 relative
//! (`tests/hmm_oracle.rs` checks it against `../shared/oracles/hmm_categorical.json`).
//!
//! Numerics: the forward and backward passes use per-step scaling (Rabiner's `c_t`): every forward
//! row is normalised to sum 1 and the log-likelihood is the sum of the logs of the normalisers, so
//! sequences of any length neither underflow nor lose precision. Viterbi runs in log space.
//!
//! Where mudra does better than hmmlearn:
//! - A structural zero (a transition a left-right topology forbids) stays exactly zero through
//!   Baum-Welch, because its expected count is a product with that zero.
//! - A state that is never visited (its expected count is zero) keeps its previous transition and
//!   emission rows, so every row always sums to one; hmmlearn leaves such a row all zeros.
//! - Bad input (a symbol outside the alphabet, an empty sequence, rows that do not sum to one) is
//!   an error that says what is wrong, never a panic or a NaN.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

mod fit;
mod passes;
#[cfg(test)]
mod tests;

/// Rows of a stochastic matrix must sum to one within this.
const ROW_SUM_TOLERANCE: f64 = 1e-9;

/// Models with at most this many states score without touching the heap.
const STACK_STATES: usize = 16;

/// Which transitions are allowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Topology {
    /// Every state may follow every state.
    Ergodic,
    /// State `i` may go only to `i, i+1, ..., i+jump` (clipped at the last state); the chain starts
    /// in state 0. System A: `jump = 1`.
    LeftRight {
        /// Largest forward step (at least 1).
        jump: usize,
    },
}

impl Default for Topology {
    fn default() -> Self {
        Topology::LeftRight { jump: 1 }
    }
}

impl Topology {
    /// Checks the parameters (a left-right jump of at least 1).
    pub fn validate(&self) -> Result<()> {
        match self {
            Topology::LeftRight { jump: 0 } => {
                Err(Error::config("a left-right HMM needs a jump of at least 1 (1 = to the next state only)"))
            }
            _ => Ok(()),
        }
    }

    /// True when the transition `i -> j` is allowed.
    pub fn allows(&self, i: usize, j: usize) -> bool {
        match *self {
            Topology::Ergodic => true,
            Topology::LeftRight { jump } => j >= i && j - i <= jump,
        }
    }
}

/// `rows` random probability rows of `cols` values: each value uniform in `[floor, 1 + floor)`,
/// then the row normalised (the peer benchmark's and hmmlearn's kind of random emissions; the
/// floor keeps every symbol possible).
pub fn random_rows<R: Rng + ?Sized>(rows: usize, cols: usize, floor: f64, rng: &mut R) -> Vec<Vec<f64>> {
    (0..rows)
        .map(|_| {
            let r: Vec<f64> = (0..cols).map(|_| rng.random::<f64>() + floor).collect();
            let s: f64 = r.iter().sum();
            r.iter().map(|x| x / s).collect()
        })
        .collect()
}

/// The start distribution of a left-right chain of `n` states: all of it on state 0.
pub(crate) fn left_right_start(n: usize) -> Vec<f64> {
    (0..n).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect()
}

/// Outcome of [`DiscreteHmm::fit`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Baum-Welch iterations run (M-steps applied).
    pub iterations: usize,
    /// Total log-likelihood of the training sequences before each M-step (as hmmlearn's monitor).
    pub log_likelihoods: Vec<f64>,
    /// True when the improvement fell below `tol` before `n_iter` iterations.
    pub converged: bool,
}

/// A discrete HMM with `n_states()` states over the symbols `0..n_symbols()`.
///
/// `start[i]` is P(state 0 = i), `transitions[i][j]` is P(next = j | current = i), `emissions[i][k]`
/// is P(symbol k | state i); every one of those is a probability vector (checked at construction
/// and when read back from JSON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "HmmParts", into = "HmmParts")]
pub struct DiscreteHmm {
    n: usize,
    m: usize,
    start: Vec<f64>,
    /// Row-major n x n.
    trans: Vec<f64>,
    /// Row-major n x m.
    emit: Vec<f64>,
    // Derived from the above, rebuilt on construction, never serialised:
    /// Emissions transposed, m x n: one contiguous row of state probabilities per symbol.
    emit_t: Vec<f64>,
    /// Per row `i`, the columns `lo..hi` that hold every non-zero transition (the band of a
    /// left-right model), so the passes skip the structural zeros.
    band: Vec<(usize, usize)>,
    /// For a bidiagonal transition matrix (left-right, jump 1: the System A models), its diagonal
    /// and `sup[j] = a[j-1][j]` (`sup[0] = 0`), for a gather kernel without bounds checks; both
    /// empty otherwise.
    diag: Vec<f64>,
    sup: Vec<f64>,
    log_start: Vec<f64>,
    log_trans: Vec<f64>,
    /// Log emissions transposed, m x n.
    log_emit_t: Vec<f64>,
}

/// The serialised form of a [`DiscreteHmm`], with nested rows like hmmlearn's arrays.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct HmmParts {
    start: Vec<f64>,
    transitions: Vec<Vec<f64>>,
    emissions: Vec<Vec<f64>>,
}

impl TryFrom<HmmParts> for DiscreteHmm {
    type Error = Error;
    fn try_from(p: HmmParts) -> Result<Self> {
        DiscreteHmm::new(p.start, p.transitions, p.emissions)
    }
}

impl From<DiscreteHmm> for HmmParts {
    fn from(h: DiscreteHmm) -> Self {
        HmmParts {
            transitions: h.trans.chunks_exact(h.n).map(<[f64]>::to_vec).collect(),
            emissions: h.emit.chunks_exact(h.m).map(<[f64]>::to_vec).collect(),
            start: h.start,
        }
    }
}

/// Sum of logs of many factors in (0, 1], taking one logarithm per ~150 decades instead of one
/// per factor (the scaled forward pass's hot loop).
struct LogSum {
    log: f64,
    prod: f64,
}

impl LogSum {
    fn new() -> Self {
        LogSum { log: 0.0, prod: 1.0 }
    }
    fn push(&mut self, c: f64) {
        self.prod *= c;
        if self.prod < 1e-150 {
            self.log += self.prod.ln();
            self.prod = 1.0;
        }
    }
    fn value(&self) -> f64 {
        self.log + self.prod.ln()
    }
}

fn check_probabilities(what: &str, v: &[f64]) -> Result<()> {
    if v.iter().any(|p| !(0.0..=1.0).contains(p)) {
        return Err(Error::data(format!("{what} holds a value outside [0, 1] (or NaN)")));
    }
    let s: f64 = v.iter().sum();
    if (s - 1.0).abs() > ROW_SUM_TOLERANCE {
        return Err(Error::data(format!("{what} sums to {s}, not 1")));
    }
    Ok(())
}

impl DiscreteHmm {
    /// A model from its probabilities: `start` (n), `transitions` (n rows of n), `emissions`
    /// (n rows of m). Every vector and row must be non-negative and sum to 1 (within 1e-9); there
    /// must be at least one state and one symbol.
    pub fn new(start: Vec<f64>, transitions: Vec<Vec<f64>>, emissions: Vec<Vec<f64>>) -> Result<Self> {
        let n = start.len();
        if n == 0 {
            return Err(Error::config("an HMM needs at least one state"));
        }
        if transitions.len() != n || transitions.iter().any(|r| r.len() != n) {
            return Err(Error::data(format!("an HMM with {n} states needs a {n} x {n} transition matrix")));
        }
        let m = emissions.first().map_or(0, Vec::len);
        if emissions.len() != n || m == 0 || emissions.iter().any(|r| r.len() != m) {
            return Err(Error::data(format!(
                "an HMM with {n} states needs {n} emission rows of one common, non-zero length"
            )));
        }
        Self::from_flat(n, m, start, transitions.concat(), emissions.concat())
    }

    /// A left-right chain with one state per emission row: it starts in state 0, stays in a state
    /// with probability `stay` and moves to the next with `advance` (the two must sum to 1,
    /// within 1e-9); the last state keeps the chain for good. The shape of System A's models and
    /// of the peer benchmark's (stay 0.6, move 0.4).
    pub fn left_right(stay: f64, advance: f64, emissions: Vec<Vec<f64>>) -> Result<Self> {
        let n = emissions.len();
        let trans = (0..n)
            .map(|i| {
                let mut r = vec![0.0; n];
                if i + 1 < n {
                    r[i] = stay;
                    r[i + 1] = advance;
                } else {
                    r[i] = 1.0;
                }
                r
            })
            .collect();
        Self::new(left_right_start(n), trans, emissions)
    }

    /// Uniform probabilities under `topology`: the start is state 0 for left-right, uniform for
    /// ergodic; each row spreads evenly over its allowed transitions; emissions are uniform.
    pub fn uniform(n_states: usize, n_symbols: usize, topology: Topology) -> Result<Self> {
        topology.validate()?;
        if n_states == 0 {
            return Err(Error::config("an HMM needs at least one state"));
        }
        if n_symbols == 0 {
            return Err(Error::config("an HMM needs at least one symbol"));
        }
        let n = n_states;
        let start = match topology {
            Topology::Ergodic => vec![1.0 / n as f64; n],
            Topology::LeftRight { .. } => left_right_start(n),
        };
        let mut trans = vec![0.0; n * n];
        for i in 0..n {
            let allowed: Vec<usize> = (0..n).filter(|&j| topology.allows(i, j)).collect();
            for &j in &allowed {
                trans[i * n + j] = 1.0 / allowed.len() as f64;
            }
        }
        let emit = vec![1.0 / n_symbols as f64; n * n_symbols];
        Self::from_flat(n, n_symbols, start, trans, emit)
    }

    /// Validates flat arrays and builds the derived tables.
    fn from_flat(n: usize, m: usize, start: Vec<f64>, trans: Vec<f64>, emit: Vec<f64>) -> Result<Self> {
        check_probabilities("the HMM start distribution", &start)?;
        for (i, r) in trans.chunks_exact(n).enumerate() {
            check_probabilities(&format!("row {i} of the HMM transition matrix"), r)?;
        }
        for (i, r) in emit.chunks_exact(m).enumerate() {
            check_probabilities(&format!("row {i} of the HMM emission matrix"), r)?;
        }
        let mut h = Self::unchecked(n, m, start, trans, emit);
        h.build_logs();
        Ok(h)
    }

    /// The model with its scaled-pass tables but no log tables (Baum-Welch's inner iterations,
    /// whose rows are normalised by construction, need neither checks nor logs).
    fn unchecked(n: usize, m: usize, start: Vec<f64>, trans: Vec<f64>, emit: Vec<f64>) -> Self {
        let mut emit_t = vec![0.0; m * n];
        for i in 0..n {
            for k in 0..m {
                emit_t[k * n + i] = emit[i * m + k];
            }
        }
        let band = trans
            .chunks_exact(n)
            .map(|r| {
                let lo = r.iter().position(|&p| p > 0.0).unwrap_or(0);
                let hi = r.iter().rposition(|&p| p > 0.0).map_or(0, |j| j + 1);
                (lo, hi)
            })
            .collect();
        let bidiagonal = (0..n).all(|i| (0..n).all(|j| trans[i * n + j] == 0.0 || j == i || j == i + 1));
        let (diag, sup) = if bidiagonal {
            let diag = (0..n).map(|j| trans[j * n + j]).collect();
            let sup = (0..n).map(|j| if j == 0 { 0.0 } else { trans[(j - 1) * n + j] }).collect();
            (diag, sup)
        } else {
            (Vec::new(), Vec::new())
        };
        DiscreteHmm {
            n,
            m,
            diag,
            sup,
            start,
            trans,
            emit,
            emit_t,
            band,
            log_start: Vec::new(),
            log_trans: Vec::new(),
            log_emit_t: Vec::new(),
        }
    }

    fn build_logs(&mut self) {
        self.log_start = self.start.iter().map(|p| p.ln()).collect();
        self.log_trans = self.trans.iter().map(|p| p.ln()).collect();
        self.log_emit_t = self.emit_t.iter().map(|p| p.ln()).collect();
    }

    /// Number of hidden states.
    pub fn n_states(&self) -> usize {
        self.n
    }

    /// Alphabet size: the symbols are `0..n_symbols()`.
    pub fn n_symbols(&self) -> usize {
        self.m
    }

    /// P(first state = i).
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// The transition matrix, row-major `n_states() x n_states()`.
    pub fn transitions(&self) -> &[f64] {
        &self.trans
    }

    /// The emission matrix, row-major `n_states() x n_symbols()`.
    pub fn emissions(&self) -> &[f64] {
        &self.emit
    }

    /// Row `i` of the transition matrix.
    pub fn transition_row(&self, i: usize) -> &[f64] {
        &self.trans[i * self.n..(i + 1) * self.n]
    }

    /// Row `i` of the emission matrix.
    pub fn emission_row(&self, i: usize) -> &[f64] {
        &self.emit[i * self.m..(i + 1) * self.m]
    }

    /// A copy whose every emission probability is at least `floor`, each row then renormalised to
    /// sum 1 (so a probability ends at least `floor / (1 + n_symbols * floor)`). Makes a symbol never
    /// seen in training improbable rather than impossible. `floor` must lie in [0, 1].
    pub fn with_emission_floor(&self, floor: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&floor) {
            return Err(Error::config(format!("an emission floor must lie in [0, 1], got {floor}")));
        }
        let mut emit = self.emit.clone();
        for r in emit.chunks_exact_mut(self.m) {
            r.iter_mut().for_each(|p| *p = p.max(floor));
            let s: f64 = r.iter().sum();
            r.iter_mut().for_each(|p| *p /= s);
        }
        Self::from_flat(self.n, self.m, self.start.clone(), self.trans.clone(), emit)
    }

    fn check(&self, obs: &[usize]) -> Result<()> {
        if obs.is_empty() {
            return Err(Error::data("an HMM cannot score an empty sequence"));
        }
        if let Some(&bad) = obs.iter().find(|&&o| o >= self.m) {
            return Err(Error::data(format!("symbol {bad} is outside this HMM's alphabet 0..{}", self.m)));
        }
        Ok(())
    }

    /// log P(obs | model) by the scaled forward algorithm (hmmlearn's `score`). `-inf` when the
    /// sequence is impossible under the model; an error for an empty sequence or a symbol outside
    /// the alphabet. Allocates nothing for models of up to 16 states.
    pub fn score(&self, obs: &[usize]) -> Result<f64> {
        self.check(obs)?;
        let n = self.n;
        Ok(if n <= STACK_STATES {
            let (mut a, mut b) = ([0.0; STACK_STATES], [0.0; STACK_STATES]);
            self.forward_loglik(obs, &mut a[..n], &mut b[..n])
        } else {
            self.forward_loglik(obs, &mut vec![0.0; n], &mut vec![0.0; n])
        })
    }
}
