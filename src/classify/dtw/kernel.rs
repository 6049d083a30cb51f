//! The DTW recurrence over interleaved lanes (one template a lane), its per-thread buffers, and
//! the distance and lower bounds of two sequences.

use std::cell::RefCell;

use crate::sequence::Sequence;
use crate::util::cpu::{Isa, isa};

/// Per-thread buffers of the recurrence, so that `score(&self)` does not allocate per call.
#[derive(Default)]
pub(super) struct Scratch {
    prev: Vec<f64>,
    cur: Vec<f64>,
    cost: Vec<f64>,
    /// The query, normalised as the model says.
    pub(super) query: Vec<f64>,
}

impl Scratch {
    pub(super) fn fit(&mut self, m: usize, lanes: usize) {
        let need = (m + 1) * lanes;
        if self.prev.len() < need {
            self.prev.resize(need, 0.0);
            self.cur.resize(need, 0.0);
            self.cost.resize(need, 0.0);
        }
    }
}

thread_local! {
    pub(super) static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// The `L` values of `s` from `at`, as an array (so that the lane loops compile to vectors).
#[inline(always)]
fn lanes<const L: usize>(s: &[f64], at: usize) -> [f64; L] {
    let mut out = [0.0; L];
    out.copy_from_slice(&s[at..at + L]);
    out
}

/// The exact minimum of two values that are never NaN (inputs are checked finite at the door,
/// and the recurrence only adds +inf): one vector instruction, unlike `f64::min`'s NaN rules.
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// Squared distance of one query row to one interleaved template row, per lane: channels summed
/// in order with fused multiply-adds (one rounding each, the same on every machine).
#[inline(always)]
pub(super) fn lane_cost<const L: usize>(q: &[f64], t: &[f64], out: &mut [f64; L]) {
    let mut acc = [0.0; L];
    for (&qv, tc) in q.iter().zip(t.chunks_exact(L)) {
        for l in 0..L {
            let x = qv - tc[l];
            acc[l] = x.mul_add(x, acc[l]);
        }
    }
    *out = acc;
}

/// [`lane_cost`] for four consecutive template rows at once: four independent accumulators hide
/// the latency of the adds. Same operations in the same order per cell, so bitwise the same.
#[inline(always)]
fn lane_cost4<const L: usize>(q: &[f64], t: &[f64], d: usize, out: &mut [f64]) {
    let (t0, rest) = t.split_at(d * L);
    let (t1, rest) = rest.split_at(d * L);
    let (t2, t3) = rest.split_at(d * L);
    let (mut a0, mut a1, mut a2, mut a3) = ([0.0; L], [0.0; L], [0.0; L], [0.0; L]);
    let rows = t0.chunks_exact(L).zip(t1.chunks_exact(L)).zip(t2.chunks_exact(L)).zip(t3.chunks_exact(L));
    for (&qv, (((r0, r1), r2), r3)) in q.iter().zip(rows) {
        for l in 0..L {
            let (x0, x1, x2, x3) = (qv - r0[l], qv - r1[l], qv - r2[l], qv - r3[l]);
            a0[l] = x0.mul_add(x0, a0[l]);
            a1[l] = x1.mul_add(x1, a1[l]);
            a2[l] = x2.mul_add(x2, a2[l]);
            a3[l] = x3.mul_add(x3, a3[l]);
        }
    }
    out[..L].copy_from_slice(&a0);
    out[L..2 * L].copy_from_slice(&a1);
    out[2 * L..3 * L].copy_from_slice(&a2);
    out[3 * L..4 * L].copy_from_slice(&a3);
}

/// [`lane_cost`] for two consecutive template rows (the remainder after groups of four).
#[inline(always)]
fn lane_cost2<const L: usize>(q: &[f64], t: &[f64], d: usize, out: &mut [f64]) {
    let (t0, t1) = t.split_at(d * L);
    let (mut a0, mut a1) = ([0.0; L], [0.0; L]);
    for (&qv, (r0, r1)) in q.iter().zip(t0.chunks_exact(L).zip(t1.chunks_exact(L))) {
        for l in 0..L {
            let (x0, x1) = (qv - r0[l], qv - r1[l]);
            a0[l] = x0.mul_add(x0, a0[l]);
            a1[l] = x1.mul_add(x1, a1[l]);
        }
    }
    out[..L].copy_from_slice(&a0);
    out[L..2 * L].copy_from_slice(&a1);
}

/// The recurrence for `L` interleaved templates of `m` rows against a query of `n` rows, band
/// radius `w` (already >= |n - m|). Returns each lane's accumulated squared cost, or all
/// INFINITY once a whole row is at or past every lane's threshold `thr` (then no lane can lower
/// its class's best, and the block is abandoned).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn block_kernel<const L: usize>(
    q: &[f64],
    n: usize,
    tpl: &[f64],
    m: usize,
    d: usize,
    w: usize,
    thr: &[f64; L],
    s: &mut Scratch,
) -> [f64; L] {
    const INF: f64 = f64::INFINITY;
    let width = (m + 1) * L;
    let (mut prev, mut cur, cost) = (&mut s.prev[..width], &mut s.cur[..width], &mut s.cost[..width]);
    // Row -1: only the corner before (0, 0) is reachable, at cost 0. Position p holds column p-1.
    prev.fill(INF);
    prev[..L].fill(0.0);
    cur.fill(INF);
    for i in 0..n {
        let lo = i.saturating_sub(w);
        let hi = (i + w).min(m - 1);
        let qi = &q[i * d..(i + 1) * d];
        let mut j = lo;
        while j + 4 <= hi + 1 {
            lane_cost4::<L>(qi, &tpl[j * d * L..(j + 4) * d * L], d, &mut cost[j * L..(j + 4) * L]);
            j += 4;
        }
        // Two cells at once for a remainder of two or three: a lone cell waits on its adds.
        if j + 2 <= hi + 1 {
            lane_cost2::<L>(qi, &tpl[j * d * L..(j + 2) * d * L], d, &mut cost[j * L..(j + 2) * L]);
            j += 2;
        }
        for j in j..=hi {
            let mut c = [0.0; L];
            lane_cost(qi, &tpl[j * d * L..(j + 1) * d * L], &mut c);
            cost[j * L..(j + 1) * L].copy_from_slice(&c);
        }
        // Guards: the column left of the band, and the one right of it that the next row reads.
        cur[lo * L..(lo + 1) * L].fill(INF);
        if hi + 2 <= m {
            cur[(hi + 2) * L..(hi + 3) * L].fill(INF);
        }
        let mut row_min = [INF; L];
        let mut left = [INF; L];
        for j in lo..=hi {
            let (c, p0, p1) =
                (lanes::<L>(cost, j * L), lanes::<L>(prev, j * L), lanes::<L>(prev, (j + 1) * L));
            let mut v = [0.0; L];
            for l in 0..L {
                v[l] = c[l] + fmin(fmin(p0[l], p1[l]), left[l]);
                row_min[l] = fmin(row_min[l], v[l]);
            }
            left = v;
            cur[(j + 1) * L..(j + 2) * L].copy_from_slice(&v);
        }
        // Costs are >= 0, so every path's total is at least its row's minimum.
        if row_min.iter().zip(thr).all(|(r, t)| r >= t) {
            return [INF; L];
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    let mut out = [0.0; L];
    out.copy_from_slice(&prev[m * L..(m + 1) * L]);
    out
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn pair_fma(a: &[f64], n: usize, b: &[f64], m: usize, d: usize, w: usize, s: &mut Scratch) -> f64 {
    block_kernel::<1>(a, n, b, m, d, w, &[f64::INFINITY], s)[0]
}

/// DTW distance between `a` and `b` (dependent multivariate, squared-Euclidean local cost, square
/// root of the accumulated cost), with a Sakoe-Chiba band of radius `band` steps (widened to
/// `|n - m|`; `None` is unconstrained). Returns INFINITY when the vector sizes differ or exactly
/// one sequence is empty (no path exists), 0 for two empty sequences, INFINITY (never NaN) when
/// a value is NaN or infinite. Bitwise equal to the distances [`DtwModel`](super::DtwModel) computes.
pub fn dtw_distance(a: &Sequence, b: &Sequence, band: Option<usize>) -> f64 {
    if a.is_empty() && b.is_empty() {
        return 0.0;
    }
    if a.dim() != b.dim() || a.is_empty() || b.is_empty() {
        return f64::INFINITY;
    }
    if a.as_slice().iter().chain(b.as_slice()).any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    let (n, m) = (a.len(), b.len());
    let w = band.map_or(n.max(m), |w| w.max(n.abs_diff(m)));
    let (a, b, d) = (a.as_slice(), b.as_slice(), a.dim());
    let sq = SCRATCH.with(|s| {
        let s = &mut *s.borrow_mut();
        s.fit(m, 1);
        match isa() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `isa` reported AVX2 (or better) and FMA on this CPU, all the call requires.
            Isa::Avx512 | Isa::Avx2 => unsafe { pair_fma(a, n, b, m, d, w, s) },
            Isa::Portable => block_kernel::<1>(a, n, b, m, d, w, &[f64::INFINITY], s)[0],
        }
    });
    sq.sqrt()
}

/// LB_Kim (first and last rows): a lower bound of [`dtw_distance`] for any lengths and band.
pub fn lb_kim(a: &Sequence, b: &Sequence) -> f64 {
    if a.dim() != b.dim() || a.is_empty() || b.is_empty() {
        return 0.0;
    }
    let mut first = [0.0];
    lane_cost::<1>(a.row(0), b.row(0), &mut first);
    let mut lb = first[0];
    if a.len() > 1 || b.len() > 1 {
        lane_cost::<1>(a.row(a.len() - 1), b.row(b.len() - 1), &mut first);
        lb += first[0];
    }
    lb.sqrt()
}

/// LB_Keogh of query `a` against the envelope of `b` (band radius `band`, `None` unconstrained):
/// a lower bound of [`dtw_distance`] for sequences of EQUAL length (0, the trivial bound, when the
/// lengths or sizes differ). It sums in another order than the distance does, so it can exceed it
/// by rounding (a relative 1e-15 or so); the classifier allows for that.
pub fn lb_keogh(a: &Sequence, b: &Sequence, band: Option<usize>) -> f64 {
    if a.dim() != b.dim() || a.len() != b.len() || a.is_empty() {
        return 0.0;
    }
    let (m, d) = (b.len(), b.dim());
    let w = band.unwrap_or(m);
    let mut lb = 0.0f64;
    for i in 0..m {
        for c in 0..d {
            let range = i.saturating_sub(w)..=(i + w).min(m - 1);
            let (lo, hi) = range
                .map(|j| b.row(j)[c])
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
            let q = a.row(i)[c];
            let x = if q > hi {
                q - hi
            } else if q < lo {
                lo - q
            } else {
                0.0
            };
            lb = x.mul_add(x, lb);
        }
    }
    lb.sqrt()
}
