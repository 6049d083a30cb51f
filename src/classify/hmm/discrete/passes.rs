//! The forward, backward and Viterbi passes of a [`DiscreteHmm`], scaled as the module says.

use super::DiscreteHmm;
use crate::{Error, Result};

impl DiscreteHmm {
    /// The forward recursion keeping only the current row. `obs` is checked.
    ///
    /// Lazy scaling: the row is rescaled to sum 1 only when the next row's sum would fall below
    /// `TINY` (and that step is then redone from the rescaled row), so the per-step division and
    /// logarithm leave the loop-carried dependency chain; the log-likelihood is the sum of the few
    /// logs of the rescaling factors plus the log of the final sum.
    pub(super) fn forward_loglik<'a>(
        &self,
        obs: &[usize],
        mut cur: &'a mut [f64],
        mut next: &'a mut [f64],
    ) -> f64 {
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
    pub(super) fn forward_full(&self, obs: &[usize], alpha: &mut [f64], scale: &mut [f64]) -> bool {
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
    pub(super) fn backward_full(&self, obs: &[usize], scale: &[f64], beta: &mut [f64]) {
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
    pub(super) fn backward_weights(&self, o: usize, c: f64, beta_next: &[f64], w: &mut [f64]) {
        let n = self.n;
        let inv = 1.0 / c;
        for ((w, b), e) in w.iter_mut().zip(beta_next).zip(&self.emit_t[o * n..o * n + n]) {
            *w = e * b * inv;
        }
    }

    pub(super) fn impossible() -> Error {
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
    pub(super) fn forward_backward(&self, obs: &[usize]) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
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
}
