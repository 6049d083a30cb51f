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

    /// The forward recursion keeping only the current row. `obs` is checked.
    ///
    /// Lazy scaling: the row is rescaled to sum 1 only when the next row's sum would fall below
    /// `TINY` (and that step is then redone from the rescaled row), so the per-step division and
    /// logarithm leave the loop-carried dependency chain; the log-likelihood is the sum of the few
    /// logs of the rescaling factors plus the log of the final sum.
    fn forward_loglik<'a>(&self, obs: &[usize], mut cur: &'a mut [f64], mut next: &'a mut [f64]) -> f64 {
        const TINY: f64 = 1e-200;
        let n = self.n;
        let e = &self.emit_t[obs[0] * n..obs[0] * n + n];
        let mut s = 0.0;
        for ((x, p), b) in cur.iter_mut().zip(&self.start).zip(e) {
            *x = p * b;
            s += *x;
        }
        if s <= 0.0 {
            return f64::NEG_INFINITY;
        }
        let mut log = 0.0;
        for &o in &obs[1..] {
            let mut s_next = self.forward_step(cur, next, o);
            if s_next < TINY {
                let inv = 1.0 / s;
                cur.iter_mut().for_each(|x| *x *= inv);
                log += s.ln();
                s_next = self.forward_step(cur, next, o);
                if s_next <= 0.0 {
                    return f64::NEG_INFINITY;
                }
            }
            s = s_next;
            std::mem::swap(&mut cur, &mut next);
        }
        log + s.ln()
    }

    /// `next = (cur A) .* b(o)` over the band; returns the sum of `next`.
    #[inline]
    fn forward_step(&self, cur: &[f64], next: &mut [f64], o: usize) -> f64 {
        let n = self.n;
        let e = &self.emit_t[o * n..o * n + n];
        if !self.sup.is_empty() {
            let mut s = 0.0;
            let mut prev = 0.0;
            for ((((x, &c), d), u), b) in
                next.iter_mut().zip(cur.iter()).zip(&self.diag).zip(&self.sup).zip(e)
            {
                *x = (c * d + prev * u) * b;
                prev = c;
                s += *x;
            }
            return s;
        }
        next.fill(0.0);
        for (i, &(lo, hi)) in self.band.iter().enumerate() {
            let a = cur[i];
            let row = &self.trans[i * n + lo..i * n + hi];
            for (x, t) in next[lo..hi].iter_mut().zip(row) {
                *x += a * t;
            }
        }
        let mut s = 0.0;
        for (x, b) in next.iter_mut().zip(e) {
            *x *= b;
            s += *x;
        }
        s
    }

    /// Scaled forward pass storing every row: `alpha[t*n..]` is P(state_t | obs_0..=t) and
    /// `scale[t]` = P(obs_t | obs_0..t). `obs` is checked; buffers hold at least `obs.len()` rows.
    /// Returns false (leaving the rest unset) when the sequence is impossible.
    fn forward_full(&self, obs: &[usize], alpha: &mut [f64], scale: &mut [f64]) -> bool {
        let n = self.n;
        for (t, &o) in obs.iter().enumerate() {
            let (done, rest) = alpha.split_at_mut(t * n);
            let row = &mut rest[..n];
            if t == 0 {
                row.copy_from_slice(&self.start);
            } else {
                row.fill(0.0);
                let prev = &done[(t - 1) * n..];
                for (i, &(lo, hi)) in self.band.iter().enumerate() {
                    let a = prev[i];
                    for (x, p) in row[lo..hi].iter_mut().zip(&self.trans[i * n + lo..i * n + hi]) {
                        *x += a * p;
                    }
                }
            }
            let e = &self.emit_t[o * n..o * n + n];
            let mut c = 0.0;
            for (x, b) in row.iter_mut().zip(e) {
                *x *= b;
                c += *x;
            }
            if c <= 0.0 {
                return false;
            }
            let inv = 1.0 / c;
            row.iter_mut().for_each(|x| *x *= inv);
            scale[t] = c;
        }
        true
    }

    /// Scaled backward pass with the forward pass's scales: `beta[t*n+i]` is
    /// P(obs_t+1.. | state_t = i) / P(obs_t+1.. | obs_0..=t), so `alpha * beta` is the posterior.
    fn backward_full(&self, obs: &[usize], scale: &[f64], beta: &mut [f64]) {
        let n = self.n;
        let t_len = obs.len();
        beta[(t_len - 1) * n..t_len * n].fill(1.0);
        let mut w = vec![0.0; n];
        for t in (0..t_len - 1).rev() {
            let (head, tail) = beta.split_at_mut((t + 1) * n);
            self.backward_weights(obs[t + 1], scale[t + 1], &tail[..n], &mut w);
            for (i, b) in head[t * n..].iter_mut().enumerate() {
                let (lo, hi) = self.band[i];
                *b = self.trans[i * n + lo..i * n + hi].iter().zip(&w[lo..hi]).map(|(a, w)| a * w).sum();
            }
        }
    }

    /// `w[j] = b_j(o) beta_next[j] / c`: the factor the backward step and the expected
    /// transition counts share.
    fn backward_weights(&self, o: usize, c: f64, beta_next: &[f64], w: &mut [f64]) {
        let n = self.n;
        let inv = 1.0 / c;
        for ((w, b), e) in w.iter_mut().zip(beta_next).zip(&self.emit_t[o * n..o * n + n]) {
            *w = e * b * inv;
        }
    }

    fn impossible() -> Error {
        Error::data("the sequence has probability zero under this HMM")
    }

    /// log alpha: row `t` (of `n_states()` values) is log P(obs_0..=t, state_t = i).
    /// An error when the sequence is impossible under the model.
    pub fn forward_log(&self, obs: &[usize]) -> Result<Vec<Vec<f64>>> {
        self.check(obs)?;
        let n = self.n;
        let (mut alpha, mut scale) = (vec![0.0; obs.len() * n], vec![0.0; obs.len()]);
        if !self.forward_full(obs, &mut alpha, &mut scale) {
            return Err(Self::impossible());
        }
        let mut log_c = 0.0;
        Ok(alpha
            .chunks_exact(n)
            .zip(&scale)
            .map(|(r, c)| {
                log_c += c.ln();
                r.iter().map(|a| a.ln() + log_c).collect()
            })
            .collect())
    }

    /// The scaled forward variables, their scales and the scaled backward variables of `obs`
    /// (row-major, `n_states()` a step). An error when the sequence is impossible under the model.
    fn forward_backward(&self, obs: &[usize]) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        self.check(obs)?;
        let (n, t_len) = (self.n, obs.len());
        let (mut alpha, mut scale) = (vec![0.0; t_len * n], vec![0.0; t_len]);
        if !self.forward_full(obs, &mut alpha, &mut scale) {
            return Err(Self::impossible());
        }
        let mut beta = vec![0.0; t_len * n];
        self.backward_full(obs, &scale, &mut beta);
        Ok((alpha, scale, beta))
    }

    /// log beta: row `t` is log P(obs_t+1.. | state_t = i) (the last row is all zeros).
    /// An error when the sequence is impossible under the model.
    pub fn backward_log(&self, obs: &[usize]) -> Result<Vec<Vec<f64>>> {
        let (_, scale, beta) = self.forward_backward(obs)?;
        let (n, t_len) = (self.n, obs.len());
        let mut out = vec![Vec::new(); t_len];
        let mut log_c = 0.0;
        for t in (0..t_len).rev() {
            out[t] = beta[t * n..(t + 1) * n].iter().map(|b| b.ln() + log_c).collect();
            log_c += scale[t].ln();
        }
        Ok(out)
    }

    /// Posterior state probabilities P(state_t = i | obs) (hmmlearn's `predict_proba`): one row of
    /// `n_states()` values per step. An error when the sequence is impossible under the model.
    pub fn predict_proba(&self, obs: &[usize]) -> Result<Vec<Vec<f64>>> {
        let (alpha, _, beta) = self.forward_backward(obs)?;
        let n = self.n;
        Ok(alpha
            .chunks_exact(n)
            .zip(beta.chunks_exact(n))
            .map(|(a, b)| a.iter().zip(b).map(|(a, b)| a * b).collect())
            .collect())
    }

    /// The most probable state path (Viterbi, in log space) and its log-probability
    /// log P(obs, path) (hmmlearn's `decode`). Ties go to the lower state. When the sequence is
    /// impossible under the model the log-probability is `-inf` and the path is meaningless.
    pub fn decode(&self, obs: &[usize]) -> Result<(Vec<usize>, f64)> {
        self.check(obs)?;
        let (n, t_len) = (self.n, obs.len());
        let mut delta = vec![0.0; t_len * n];
        let mut from = vec![0usize; t_len * n];
        for (d, (s, e)) in delta.iter_mut().zip(self.log_start.iter().zip(&self.log_emit_t[obs[0] * n..])) {
            *d = s + e;
        }
        for t in 1..t_len {
            let (prev, cur) = delta.split_at_mut(t * n);
            let prev = &prev[(t - 1) * n..];
            let e = &self.log_emit_t[obs[t] * n..obs[t] * n + n];
            for j in 0..n {
                let (mut best, mut arg) = (f64::NEG_INFINITY, 0);
                for (i, p) in prev.iter().enumerate() {
                    let v = p + self.log_trans[i * n + j];
                    if v > best {
                        (best, arg) = (v, i);
                    }
                }
                cur[j] = best + e[j];
                from[t * n + j] = arg;
            }
        }
        let last = &delta[(t_len - 1) * n..];
        let (mut state, mut best) = (0, f64::NEG_INFINITY);
        for (i, &v) in last.iter().enumerate() {
            if v > best {
                (state, best) = (i, v);
            }
        }
        let mut path = vec![0; t_len];
        path[t_len - 1] = state;
        for t in (1..t_len).rev() {
            state = from[t * n + state];
            path[t - 1] = state;
        }
        Ok((path, best))
    }

    /// Baum-Welch (maximum likelihood, no priors: hmmlearn's `CategoricalHMM` with
    /// `params="ste"`, `init_params=""`) over several sequences, starting from `self`; returns the
    /// new model. Stops after `n_iter` iterations, or earlier when the total log-likelihood improves
    /// by less than `tol` (hmmlearn's rule: `tol = 0` stops only if it decreases). Structural zeros
    /// stay zero; a state with no expected visits keeps its previous rows. An error for no
    /// sequences, an empty one, a symbol outside the alphabet, or a sequence impossible under the
    /// current model.
    pub fn fit<S: AsRef<[usize]>>(
        &self,
        sequences: &[S],
        n_iter: usize,
        tol: f64,
    ) -> Result<(DiscreteHmm, FitReport)> {
        if sequences.is_empty() {
            return Err(Error::data("Baum-Welch needs at least one training sequence"));
        }
        if tol.is_nan() {
            return Err(Error::config("the Baum-Welch tolerance is NaN"));
        }
        for (k, s) in sequences.iter().enumerate() {
            self.check(s.as_ref()).map_err(|e| Error::data(format!("training sequence {k}: {e}")))?;
        }
        let (n, m) = (self.n, self.m);
        let t_max = sequences.iter().map(|s| s.as_ref().len()).max().unwrap_or(0);
        let mut alpha = vec![0.0; t_max * n];
        let mut scale = vec![0.0; t_max];
        let (mut beta, mut beta_next, mut w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut start_acc = vec![0.0; n];
        let mut trans_acc = vec![0.0; n * n];
        let mut emit_acc = vec![0.0; n * m];
        let mut model = self.clone();
        let mut report = FitReport { iterations: 0, log_likelihoods: Vec::new(), converged: false };
        for _ in 0..n_iter {
            start_acc.fill(0.0);
            trans_acc.fill(0.0);
            emit_acc.fill(0.0);
            let mut total = 0.0;
            for (k, s) in sequences.iter().enumerate() {
                let obs = s.as_ref();
                let t_len = obs.len();
                if !model.forward_full(obs, &mut alpha, &mut scale) {
                    return Err(Error::data(format!(
                        "training sequence {k} has probability zero under the HMM being fitted"
                    )));
                }
                let mut ll = LogSum::new();
                scale[..t_len].iter().for_each(|&c| ll.push(c));
                total += ll.value();
                // One backward sweep accumulates the posteriors and expected transitions at once.
                beta_next.fill(1.0);
                let last = &alpha[(t_len - 1) * n..t_len * n];
                for (i, g) in last.iter().enumerate() {
                    emit_acc[i * m + obs[t_len - 1]] += g;
                }
                if t_len == 1 {
                    start_acc.iter_mut().zip(last).for_each(|(s, g)| *s += g);
                }
                for t in (0..t_len - 1).rev() {
                    model.backward_weights(obs[t + 1], scale[t + 1], &beta_next, &mut w);
                    let a_t = &alpha[t * n..(t + 1) * n];
                    for i in 0..n {
                        let (lo, hi) = model.band[i];
                        let row = &model.trans[i * n + lo..i * n + hi];
                        let acc = &mut trans_acc[i * n + lo..i * n + hi];
                        let mut b = 0.0;
                        for ((x, a), w) in acc.iter_mut().zip(row).zip(&w[lo..hi]) {
                            let aw = a * w;
                            b += aw;
                            *x += a_t[i] * aw;
                        }
                        beta[i] = b;
                        emit_acc[i * m + obs[t]] += a_t[i] * b;
                    }
                    if t == 0 {
                        start_acc.iter_mut().zip(a_t.iter().zip(&beta)).for_each(|(s, (a, b))| *s += a * b);
                    }
                    std::mem::swap(&mut beta, &mut beta_next);
                }
            }
            model = model.m_step(&start_acc, &trans_acc, &emit_acc);
            report.iterations += 1;
            report.log_likelihoods.push(total);
            if let [.., prev, cur] = report.log_likelihoods[..]
                && cur - prev < tol
            {
                report.converged = true;
                break;
            }
        }
        // Rows are normalised by construction; the check guards against any rounding surprise.
        let model = Self::from_flat(n, m, model.start, model.trans, model.emit)?;
        Ok((model, report))
    }

    /// Normalises the expected counts into a new model; a row with no counts keeps its old values.
    fn m_step(&self, start_acc: &[f64], trans_acc: &[f64], emit_acc: &[f64]) -> Self {
        fn normalise(acc: &[f64], old: &[f64]) -> Vec<f64> {
            let s: f64 = acc.iter().sum();
            if s > 0.0 && s.is_finite() { acc.iter().map(|x| x / s).collect() } else { old.to_vec() }
        }
        let (n, m) = (self.n, self.m);
        let start = normalise(start_acc, &self.start);
        let trans = trans_acc
            .chunks_exact(n)
            .zip(self.trans.chunks_exact(n))
            .flat_map(|(a, o)| normalise(a, o))
            .collect();
        let emit = emit_acc
            .chunks_exact(m)
            .zip(self.emit.chunks_exact(m))
            .flat_map(|(a, o)| normalise(a, o))
            .collect();
        Self::unchecked(n, m, start, trans, emit)
    }

    /// Draws a sequence of `len` steps: (symbols, hidden states). Seed `rng` for reproducibility.
    pub fn sample<R: Rng + ?Sized>(&self, len: usize, rng: &mut R) -> (Vec<usize>, Vec<usize>) {
        let mut symbols = Vec::with_capacity(len);
        let mut states = Vec::with_capacity(len);
        let mut s = 0;
        for t in 0..len {
            s = draw(if t == 0 { &self.start } else { self.transition_row(s) }, rng);
            states.push(s);
            symbols.push(draw(self.emission_row(s), rng));
        }
        (symbols, states)
    }
}

/// An index drawn from the probability vector `p` (never one of probability zero).
fn draw<R: Rng + ?Sized>(p: &[f64], rng: &mut R) -> usize {
    let u: f64 = rng.random();
    let mut cum = 0.0;
    for (i, &x) in p.iter().enumerate() {
        cum += x;
        if u < cum && x > 0.0 {
            return i;
        }
    }
    // Rounding left u above the last partial sum: the last possible index.
    p.iter().rposition(|&x| x > 0.0).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn toy() -> DiscreteHmm {
        DiscreteHmm::new(
            vec![0.6, 0.3, 0.1],
            vec![vec![0.7, 0.2, 0.1], vec![0.1, 0.8, 0.1], vec![0.3, 0.3, 0.4]],
            vec![vec![0.5, 0.4, 0.1], vec![0.1, 0.3, 0.6], vec![0.3, 0.3, 0.4]],
        )
        .unwrap()
    }

    fn left_right(n: usize, m: usize, seed: u64) -> DiscreteHmm {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        DiscreteHmm::left_right(0.6, 0.4, random_rows(n, m, 0.05, &mut rng)).unwrap()
    }

    /// Every state path of a tiny model enumerated: the joint log-probability of each.
    fn brute_force(h: &DiscreteHmm, obs: &[usize]) -> (Vec<usize>, f64, f64) {
        let (n, t_len) = (h.n_states(), obs.len());
        let mut best = (vec![], f64::NEG_INFINITY);
        let mut total = 0.0;
        for code in 0..n.pow(t_len as u32) {
            let path: Vec<usize> = (0..t_len).map(|t| (code / n.pow(t as u32)) % n).collect();
            let mut p = h.start()[path[0]] * h.emission_row(path[0])[obs[0]];
            for t in 1..t_len {
                p *= h.transition_row(path[t - 1])[path[t]] * h.emission_row(path[t])[obs[t]];
            }
            total += p;
            if p.ln() > best.1 {
                best = (path, p.ln());
            }
        }
        (best.0, best.1, total.ln())
    }

    #[test]
    fn viterbi_and_forward_match_brute_force() {
        let h = toy();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for len in 1..=6 {
            let (obs, _) = h.sample(len, &mut rng);
            let (path, lp) = h.decode(&obs).unwrap();
            let (bpath, blp, bll) = brute_force(&h, &obs);
            assert_eq!(path, bpath);
            assert!((lp - blp).abs() < 1e-12, "{lp} vs {blp}");
            assert!((h.score(&obs).unwrap() - bll).abs() < 1e-12);
            let fl = h.forward_log(&obs).unwrap();
            let total: f64 = fl[len - 1].iter().map(|v| v.exp()).sum::<f64>().ln();
            assert!((total - bll).abs() < 1e-12);
            // Posteriors: each row sums to 1 and agrees with alpha * beta / P.
            let bl = h.backward_log(&obs).unwrap();
            let post = h.predict_proba(&obs).unwrap();
            for t in 0..len {
                assert!((post[t].iter().sum::<f64>() - 1.0).abs() < 1e-12);
                for i in 0..3 {
                    assert!((post[t][i] - (fl[t][i] + bl[t][i] - bll).exp()).abs() < 1e-12);
                }
            }
        }
        let lr = left_right(4, 3, 1);
        let obs = [0, 2, 1, 1, 0];
        let (path, lp) = lr.decode(&obs).unwrap();
        let (bpath, blp, bll) = brute_force(&lr, &obs);
        assert_eq!(path, bpath);
        assert!((lp - blp).abs() < 1e-12);
        assert!((lr.score(&obs).unwrap() - bll).abs() < 1e-12);
    }

    #[test]
    fn long_sequences_stay_finite() {
        let h = left_right(5, 16, 2);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (obs, _) = h.sample(5000, &mut rng);
        let ll = h.score(&obs).unwrap();
        assert!(ll.is_finite() && ll < -5000.0, "{ll}");
        let fl = h.forward_log(&obs).unwrap();
        // The lazily scaled score agrees with the fully scaled pass's log alpha.
        let top = fl[4999].iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let direct = top + fl[4999].iter().map(|v| (v - top).exp()).sum::<f64>().ln();
        assert!((direct - ll).abs() < 1e-12 * ll.abs(), "{direct} vs {ll}");
        let (_, lp) = h.decode(&obs).unwrap();
        assert!(lp.is_finite() && lp <= ll);
        let post = h.predict_proba(&obs).unwrap();
        assert!(post.iter().flatten().all(|p| p.is_finite()));
        let (fitted, rep) = h.fit(&[&obs[..]], 3, 0.0).unwrap();
        assert!(rep.log_likelihoods.iter().all(|v| v.is_finite()));
        assert!(fitted.score(&obs).unwrap() >= ll);
    }

    #[test]
    fn tiny_probabilities_do_not_underflow() {
        // Each step multiplies the likelihood by about 1e-250: every step needs a rescale.
        let h = DiscreteHmm::new(
            vec![0.5, 0.5],
            vec![vec![0.5, 0.5], vec![0.5, 0.5]],
            vec![vec![1.0 - 1e-250, 1e-250], vec![1.0 - 2e-250, 2e-250]],
        )
        .unwrap();
        let obs = vec![1; 40];
        let ll = h.score(&obs).unwrap();
        let want = 40.0 * (1.5e-250f64).ln();
        assert!((ll - want).abs() < 1e-12 * want.abs(), "{ll} vs {want}");
        let post = h.predict_proba(&obs).unwrap();
        assert!((post[20][1] - 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn left_right_zeros_survive_baum_welch() {
        let h = DiscreteHmm::uniform(5, 4, Topology::LeftRight { jump: 2 }).unwrap();
        // Break the symmetry of uniform emissions, or EM has nothing to separate.
        let seed = left_right(5, 4, 9);
        let h = DiscreteHmm::from_flat(5, 4, h.start.clone(), h.trans.clone(), seed.emit.clone()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let seqs: Vec<Vec<usize>> =
            (0..6).map(|_| (0..20).map(|_| rng.random_range(0..4)).collect()).collect();
        let (fitted, rep) = h.fit(&seqs, 30, 0.0).unwrap();
        assert!(rep.iterations >= 2);
        let topo = Topology::LeftRight { jump: 2 };
        for i in 0..5 {
            for j in 0..5 {
                if !topo.allows(i, j) {
                    assert_eq!(fitted.transition_row(i)[j], 0.0, "a[{i}][{j}]");
                }
            }
        }
        assert_eq!(&fitted.start()[1..], &[0.0; 4]);
        // The likelihood never decreases under EM.
        for w in rep.log_likelihoods.windows(2) {
            assert!(w[1] >= w[0] - 1e-9, "{w:?}");
        }
    }

    #[test]
    fn unvisited_states_keep_valid_rows() {
        // Start forced to state 0 and state 0 absorbing: states 1 and 2 are never visited.
        let h = DiscreteHmm::new(
            vec![1.0, 0.0, 0.0],
            vec![vec![1.0, 0.0, 0.0], vec![0.2, 0.5, 0.3], vec![0.0, 0.5, 0.5]],
            vec![vec![0.5, 0.5], vec![0.9, 0.1], vec![0.1, 0.9]],
        )
        .unwrap();
        let (fitted, _) = h.fit(&[vec![0, 1, 1, 0], vec![1, 1]], 5, 0.0).unwrap();
        for i in 0..3 {
            assert!((fitted.transition_row(i).iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!((fitted.emission_row(i).iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        assert_eq!(fitted.transition_row(1), h.transition_row(1));
        assert_eq!(fitted.emission_row(2), h.emission_row(2));
        // A state seen only at the last step has emission counts but no transition counts.
        let h = DiscreteHmm::uniform(3, 2, Topology::LeftRight { jump: 1 }).unwrap();
        let (fitted, _) = h.fit(&[vec![0, 1]], 3, 0.0).unwrap();
        for i in 0..3 {
            assert!((fitted.transition_row(i).iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn sampling_then_fitting_recovers_the_model() {
        let truth = DiscreteHmm::new(
            vec![0.8, 0.2],
            vec![vec![0.9, 0.1], vec![0.2, 0.8]],
            vec![vec![0.8, 0.15, 0.05], vec![0.05, 0.25, 0.7]],
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let seqs: Vec<Vec<usize>> = (0..40).map(|_| truth.sample(200, &mut rng).0).collect();
        let init = DiscreteHmm::new(
            vec![0.5, 0.5],
            vec![vec![0.6, 0.4], vec![0.4, 0.6]],
            vec![vec![0.5, 0.3, 0.2], vec![0.2, 0.3, 0.5]],
        )
        .unwrap();
        let (fitted, rep) = init.fit(&seqs, 200, 1e-8).unwrap();
        assert!(rep.converged);
        for (a, b) in fitted.transitions().iter().zip(truth.transitions()) {
            assert!((a - b).abs() < 0.03, "{:?}", fitted.transitions());
        }
        for (a, b) in fitted.emissions().iter().zip(truth.emissions()) {
            assert!((a - b).abs() < 0.03, "{:?}", fitted.emissions());
        }
    }

    #[test]
    fn sampled_symbols_follow_the_emissions() {
        let h = toy();
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let (sym, st) = h.sample(20000, &mut rng);
        let mut count = [[0usize; 3]; 3];
        for (s, o) in st.iter().zip(&sym) {
            count[*s][*o] += 1;
        }
        for (i, row) in count.iter().enumerate() {
            let tot: usize = row.iter().sum();
            for (c, p) in row.iter().zip(h.emission_row(i)) {
                assert!((*c as f64 / tot as f64 - p).abs() < 0.03);
            }
        }
        let mut a = ChaCha8Rng::seed_from_u64(1);
        let mut b = ChaCha8Rng::seed_from_u64(1);
        assert_eq!(h.sample(50, &mut a), h.sample(50, &mut b));
    }

    #[test]
    fn impossible_and_bad_input() {
        let h = DiscreteHmm::new(
            vec![1.0, 0.0],
            vec![vec![1.0, 0.0], vec![0.0, 1.0]],
            vec![vec![1.0, 0.0], vec![0.0, 1.0]],
        )
        .unwrap();
        assert_eq!(h.score(&[0, 1]).unwrap(), f64::NEG_INFINITY);
        assert_eq!(h.score(&[1]).unwrap(), f64::NEG_INFINITY);
        assert_eq!(h.decode(&[0, 1]).unwrap().1, f64::NEG_INFINITY);
        assert!(h.predict_proba(&[0, 1]).is_err());
        assert!(h.fit(&[vec![0, 1]], 1, 0.0).is_err());
        assert!(h.score(&[]).is_err());
        assert!(h.score(&[2]).is_err());
        assert!(h.decode(&[5]).is_err());
        assert!(h.fit::<Vec<usize>>(&[], 1, 0.0).is_err());
        assert!(DiscreteHmm::new(vec![], vec![], vec![]).is_err());
        assert!(DiscreteHmm::new(vec![1.0], vec![vec![0.5]], vec![vec![1.0]]).is_err());
        assert!(DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![]]).is_err());
        assert!(DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![f64::NAN, 1.0]]).is_err());
        assert!(DiscreteHmm::uniform(0, 3, Topology::Ergodic).is_err());
        assert!(DiscreteHmm::uniform(3, 3, Topology::LeftRight { jump: 0 }).is_err());
    }

    #[test]
    fn emission_floor_makes_unseen_symbols_possible() {
        let h = DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![1.0, 0.0, 0.0]]).unwrap();
        assert_eq!(h.score(&[1]).unwrap(), f64::NEG_INFINITY);
        let f = h.with_emission_floor(1e-3).unwrap();
        assert!((f.emission_row(0)[1] - 1e-3 / 1.002).abs() < 1e-15);
        assert!(f.score(&[1, 2, 0]).unwrap().is_finite());
    }

    #[test]
    fn serde_round_trip_and_validation() {
        let h = left_right(5, 16, 3);
        let json = serde_json::to_string(&h).unwrap();
        let back: DiscreteHmm = serde_json::from_str(&json).unwrap();
        // serde_json's default float parser may be one ulp off (its `float_roundtrip` feature is off).
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-15 * x.abs());
        assert_eq!((back.n_states(), back.n_symbols()), (5, 16));
        assert!(close(back.start(), h.start()));
        assert!(close(back.transitions(), h.transitions()));
        assert!(close(back.emissions(), h.emissions()));
        let bad = r#"{"start":[0.5,0.4],"transitions":[[1,0],[0,1]],"emissions":[[1],[1]]}"#;
        assert!(serde_json::from_str::<DiscreteHmm>(bad).is_err());
    }
}
