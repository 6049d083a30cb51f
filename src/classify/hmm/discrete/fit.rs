//! Baum-Welch training of a [`DiscreteHmm`] over several sequences, and sampling from one.

use rand::Rng;

use super::{DiscreteHmm, FitReport, LogSum};
use crate::{Error, Result};

impl DiscreteHmm {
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
