//! Dynamic time warping, nearest-neighbour classification of feature sequences.
//!
//! Multivariate *dependent* DTW: one warping path for all channels, the local cost of matching row
//! `i` of one sequence with row `j` of the other is the squared Euclidean distance of the two
//! vectors, and the distance is the square root of the smallest accumulated cost (as
//! dtaidistance's `dtw_ndim.distance`). The step pattern is the usual symmetric one: a cell is
//! reached from its left, upper and upper-left neighbours, each cell's cost counted once.
//!
//! Sakoe-Chiba band: cell `(i, j)` is allowed when `|i - j| <= w` (a band of 0 is the Euclidean
//! distance for equal lengths; dtaidistance's `window` is `w + 1`). The band is widened to
//! `|n - m|` so that sequences of different lengths always have a path.
//!
//! Classification is 1-NN: a class's score is the smallest DTW distance to that class's templates
//! ([`ScoreKind::Distance`]). Prediction is exact and fast: templates are stored interleaved in
//! blocks of [`LANES`] so that one pass of the recurrence serves eight templates with SIMD
//! arithmetic (AVX-512 or AVX2 when the CPU has it, chosen at run time; the results are bitwise
//! the same on every path because the arithmetic is the same, only wider); a block is skipped when
//! a lower bound (LB_Kim, and LB_Keogh for equal lengths with a band) shows that none of its
//! templates can beat its class's best so far, and abandoned as soon as a whole row of the
//! accumulated cost is past those bests.

use std::cell::RefCell;
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::classify::{Classifier, Labelled, ScoreKind};
use crate::features::series::znormalise_in_place;
use crate::sequence::Sequence;
use crate::util::cpu::{Isa, isa};
use crate::{Error, Result};

/// Number of templates one block holds and one recurrence pass serves.
pub const LANES: usize = 8;
/// Width of a short last block (so that 35 templates take 4.5 blocks' work, not 5).
const SMALL_LANES: usize = 4;

/// Width of the Sakoe-Chiba band.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Band {
    /// At most this many steps off the diagonal.
    Steps(usize),
    /// This fraction (in [0, 1]) of the longer sequence's length, rounded to the nearest step.
    Fraction(f64),
}

impl Band {
    /// The band radius in steps for sequences of `n` and `m` rows, widened to `|n - m|`.
    pub fn radius(&self, n: usize, m: usize) -> usize {
        let w = match *self {
            Band::Steps(w) => w,
            Band::Fraction(f) => (f * n.max(m) as f64).round() as usize,
        };
        w.max(n.abs_diff(m))
    }
}

/// Parameters of the DTW nearest-neighbour classifier.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DtwConfig {
    /// Sakoe-Chiba band; `None` is unconstrained.
    #[serde(default)]
    pub band: Option<Band>,
    /// Z-normalise every sequence (per channel, over time) before matching.
    #[serde(default)]
    pub znormalise: bool,
}

impl DtwConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        if let Some(Band::Fraction(f)) = self.band
            && !(f.is_finite() && (0.0..=1.0).contains(&f))
        {
            return Err(Error::config(format!("dtw: band fraction must be in [0, 1], got {f}")));
        }
        Ok(())
    }

    /// Stores the (normalised) training sequences as templates.
    pub fn fit(&self, data: &Labelled) -> Result<DtwModel> {
        self.validate()?;
        if data.sequences.is_empty() {
            return Err(Error::data("dtw: no training sequences"));
        }
        if data.sequences.len() != data.labels.len() {
            return Err(Error::data(format!(
                "dtw: {} sequences but {} labels",
                data.sequences.len(),
                data.labels.len()
            )));
        }
        let dim = data.sequences[0].dim();
        for (i, (s, &l)) in data.sequences.iter().zip(data.labels).enumerate() {
            if l >= data.classes.len() {
                return Err(Error::data(format!(
                    "dtw: training sequence {i} has label {l}, but there are only {} classes",
                    data.classes.len()
                )));
            }
            check_query(s, dim).map_err(|e| Error::data(format!("dtw: training sequence {i}: {e}")))?;
        }
        let templates = data
            .sequences
            .iter()
            .map(|s| {
                let mut v = s.as_slice().to_vec();
                if self.znormalise {
                    znormalise_in_place(&mut v, dim);
                }
                Sequence::from_vec(dim, v)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(DtwModel::assemble(Stored {
            config: self.clone(),
            classes: data.classes.to_vec(),
            dim,
            templates,
            labels: data.labels.to_vec(),
        }))
    }
}

/// The serialised form of a [`DtwModel`]: the blocks are rebuilt from it on loading.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Stored {
    config: DtwConfig,
    classes: Vec<String>,
    dim: usize,
    /// Templates as matched (already z-normalised when the config says so).
    templates: Vec<Sequence>,
    labels: Vec<usize>,
}

/// Up to `lanes` templates of one length, interleaved: value `c` of row `j` of lane `l` is at
/// `data[(j * dim + c) * lanes + l]`. Unused lanes repeat lane 0 and are never reported.
#[derive(Clone, Debug)]
struct Block {
    len: usize,
    /// [`LANES`] or [`SMALL_LANES`].
    lanes: usize,
    data: Vec<f64>,
    /// LB_Keogh envelopes (same layout) for queries of the block's own length, when banded.
    upper: Vec<f64>,
    lower: Vec<f64>,
    /// Template index per used lane.
    members: Vec<usize>,
}

/// A fitted DTW 1-NN classifier. Serialisable (the lead's model files); immutable.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "Stored", into = "Stored")]
pub struct DtwModel {
    config: DtwConfig,
    classes: Vec<String>,
    dim: usize,
    templates: Vec<Sequence>,
    labels: Vec<usize>,
    blocks: Vec<Block>,
}

impl TryFrom<Stored> for DtwModel {
    type Error = Error;
    /// A model file is checked before its blocks are built: they index templates by label and
    /// by dimension, so a corrupt file must be refused here, not panic there.
    fn try_from(s: Stored) -> Result<Self> {
        s.config.validate()?;
        let bad = |what: String| Err(Error::data(format!("dtw model: {what}")));
        if s.classes.is_empty() || s.templates.is_empty() || s.dim == 0 {
            return bad("no classes, no templates or no dimension".into());
        }
        if s.labels.len() != s.templates.len() {
            return bad(format!("{} templates but {} labels", s.templates.len(), s.labels.len()));
        }
        for (i, (t, &l)) in s.templates.iter().zip(&s.labels).enumerate() {
            if l >= s.classes.len() {
                return bad(format!("template {i} has label {l}, but there are {} classes", s.classes.len()));
            }
            let v = t.as_slice();
            if t.dim() != s.dim || v.is_empty() || !v.len().is_multiple_of(s.dim) {
                return bad(format!("template {i} is not a sequence of {}-value rows", s.dim));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return bad(format!("template {i} holds a value that is not finite"));
            }
        }
        Ok(DtwModel::assemble(s))
    }
}

impl From<DtwModel> for Stored {
    fn from(m: DtwModel) -> Self {
        Stored { config: m.config, classes: m.classes, dim: m.dim, templates: m.templates, labels: m.labels }
    }
}

/// Per-thread buffers of the recurrence, so that `score(&self)` does not allocate per call.
#[derive(Default)]
struct Scratch {
    prev: Vec<f64>,
    cur: Vec<f64>,
    cost: Vec<f64>,
    query: Vec<f64>,
}

impl Scratch {
    fn fit(&mut self, m: usize, lanes: usize) {
        let need = (m + 1) * lanes;
        if self.prev.len() < need {
            self.prev.resize(need, 0.0);
            self.cur.resize(need, 0.0);
            self.cost.resize(need, 0.0);
        }
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

impl DtwModel {
    fn assemble(s: Stored) -> Self {
        let blocks = build_blocks(&s.templates, &s.labels, s.dim, s.config.band);
        DtwModel {
            config: s.config,
            classes: s.classes,
            dim: s.dim,
            templates: s.templates,
            labels: s.labels,
            blocks,
        }
    }

    /// The configuration the model was fitted with.
    pub fn config(&self) -> &DtwConfig {
        &self.config
    }

    /// The stored templates (after normalisation) and their labels.
    pub fn templates(&self) -> (&[Sequence], &[usize]) {
        (&self.templates, &self.labels)
    }

    /// Every class's smallest DTW distance to `seq` (INFINITY for a class without templates).
    pub fn class_distances(&self, seq: &Sequence) -> Result<Vec<f64>> {
        check_query(seq, self.dim)?;
        SCRATCH.with(|s| {
            let s = &mut *s.borrow_mut();
            let mut q = std::mem::take(&mut s.query);
            q.clear();
            q.extend_from_slice(seq.as_slice());
            if self.config.znormalise {
                znormalise_in_place(&mut q, self.dim);
            }
            let mut best = vec![f64::INFINITY; self.classes.len()];
            self.scan(&q, seq.len(), &mut best, s, |t| Some(self.labels[t]));
            s.query = q;
            best.iter_mut().for_each(|b| *b = b.sqrt());
            Ok(best)
        })
    }

    /// Index of the nearest template and its distance (plain 1-NN over all templates).
    pub fn nearest(&self, seq: &Sequence) -> Result<(usize, f64)> {
        check_query(seq, self.dim)?;
        SCRATCH.with(|s| {
            let s = &mut *s.borrow_mut();
            let mut q = std::mem::take(&mut s.query);
            q.clear();
            q.extend_from_slice(seq.as_slice());
            if self.config.znormalise {
                znormalise_in_place(&mut q, self.dim);
            }
            // One slot shared by every template: the running best of plain 1-NN.
            let mut best = [f64::INFINITY];
            let arg = self.scan(&q, seq.len(), &mut best, s, |_| Some(0));
            s.query = q;
            Ok((arg.unwrap_or(0), best[0].sqrt()))
        })
    }

    /// For every class, the leave-one-out distances of its templates to their nearest other
    /// template of the same class.
    fn leave_one_out(&self) -> Vec<Vec<f64>> {
        let mut own = vec![Vec::new(); self.classes.len()];
        SCRATCH.with(|s| {
            let s = &mut *s.borrow_mut();
            for (t, tpl) in self.templates.iter().enumerate() {
                let c = self.labels[t];
                let mut best = [f64::INFINITY];
                self.scan(tpl.as_slice(), tpl.len(), &mut best, s, |u| {
                    (u != t && self.labels[u] == c).then_some(0)
                });
                if best[0].is_finite() {
                    own[c].push(best[0].sqrt());
                }
            }
        });
        own
    }

    /// Runs every block against the query `q` (`n` rows, already normalised); `slot(template)`
    /// says which entry of `best` (squared distances, lowered in place) a template competes for,
    /// or `None` to leave it out. Returns the template that set the lowest value, if any did.
    /// Dispatches once to the widest vector unit the CPU has.
    fn scan<F: Fn(usize) -> Option<usize>>(
        &self,
        q: &[f64],
        n: usize,
        best: &mut [f64],
        s: &mut Scratch,
        slot: F,
    ) -> Option<usize> {
        match isa() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `isa` reported AVX-512F and FMA on this CPU, all the call requires.
            Isa::Avx512 => unsafe { self.scan_avx512(q, n, best, s, &slot) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `isa` reported AVX2 and FMA on this CPU, all the call requires.
            Isa::Avx2 => unsafe { self.scan_avx2(q, n, best, s, &slot) },
            Isa::Portable => self.scan_inner(q, n, best, s, &slot),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,fma")]
    fn scan_avx512<F: Fn(usize) -> Option<usize>>(
        &self,
        q: &[f64],
        n: usize,
        best: &mut [f64],
        s: &mut Scratch,
        slot: &F,
    ) -> Option<usize> {
        self.scan_inner(q, n, best, s, slot)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn scan_avx2<F: Fn(usize) -> Option<usize>>(
        &self,
        q: &[f64],
        n: usize,
        best: &mut [f64],
        s: &mut Scratch,
        slot: &F,
    ) -> Option<usize> {
        self.scan_inner(q, n, best, s, slot)
    }

    #[inline(always)]
    fn scan_inner<F: Fn(usize) -> Option<usize>>(
        &self,
        q: &[f64],
        n: usize,
        best: &mut [f64],
        s: &mut Scratch,
        slot: &F,
    ) -> Option<usize> {
        let mut winner = None;
        let mut low = f64::INFINITY;
        for blk in &self.blocks {
            let got = if blk.lanes == LANES {
                self.scan_block::<LANES, F>(blk, q, n, best, s, slot)
            } else {
                self.scan_block::<SMALL_LANES, F>(blk, q, n, best, s, slot)
            };
            if let Some((t, v)) = got
                && v < low
            {
                low = v;
                winner = Some(t);
            }
        }
        winner
    }

    /// Runs one block against the query and lowers `best`; returns the lane that set the lowest
    /// new value (template, squared distance), if any lane improved.
    #[inline(always)]
    fn scan_block<const L: usize, F: Fn(usize) -> Option<usize>>(
        &self,
        blk: &Block,
        q: &[f64],
        n: usize,
        best: &mut [f64],
        s: &mut Scratch,
        slot: &F,
    ) -> Option<(usize, f64)> {
        let d = self.dim;
        let m = blk.len;
        let mut thr = [f64::NEG_INFINITY; L];
        let mut slots = [usize::MAX; L];
        for (l, &t) in blk.members.iter().enumerate() {
            if let Some(k) = slot(t) {
                slots[l] = k;
                thr[l] = best[k];
            }
        }
        if thr.iter().all(|&t| t == f64::NEG_INFINITY) {
            return None;
        }
        // LB_Kim: the first and last cells are on every path. Computed exactly as the
        // recurrence computes those cells, so the bound holds to the last bit.
        let mut lb = [0.0; L];
        lane_cost(&q[..d], &blk.data[..d * L], &mut lb);
        if n > 1 || m > 1 {
            let mut last = [0.0; L];
            lane_cost(&q[(n - 1) * d..n * d], &blk.data[(m - 1) * d * L..m * d * L], &mut last);
            lb.iter_mut().zip(last).for_each(|(a, b)| *a += b);
        }
        if lb.iter().zip(&thr).all(|(l, t)| l >= t) {
            return None;
        }
        let w = match self.config.band {
            Some(band) => band.radius(n, m),
            None => n.max(m),
        };
        if n == m && !blk.upper.is_empty() && lb_keogh_lanes(q, blk, &thr) {
            return None;
        }
        s.fit(m, L);
        let res = block_kernel(q, n, &blk.data, m, d, w, &thr, s);
        let mut winner = None;
        for (l, &t) in blk.members.iter().enumerate() {
            let k = slots[l];
            if k != usize::MAX && res[l] < best[k] {
                best[k] = res[l];
                if winner.is_none_or(|(_, v)| res[l] < v) {
                    winner = Some((t, res[l]));
                }
            }
        }
        winner
    }
}

impl Classifier for DtwModel {
    fn classes(&self) -> &[String] {
        &self.classes
    }

    fn kind(&self) -> ScoreKind {
        ScoreKind::Distance
    }

    fn score(&self, seq: &Sequence) -> Result<Vec<f64>> {
        self.class_distances(seq)
    }

    /// Each template's distance to its nearest other template of its class (the templates are the
    /// training data, so `data` is not read again).
    fn own_scores(&self, _data: &Labelled) -> Result<Vec<Vec<f64>>> {
        Ok(self.leave_one_out())
    }
}

fn check_query(seq: &Sequence, dim: usize) -> Result<()> {
    if seq.is_empty() {
        return Err(Error::data("dtw: the sequence is empty"));
    }
    if seq.dim() != dim {
        return Err(Error::data(format!(
            "dtw: the sequence has vectors of {} values, the model expects {dim}",
            seq.dim()
        )));
    }
    if seq.as_slice().iter().any(|v| !v.is_finite()) {
        return Err(Error::data("dtw: the sequence holds a NaN or infinite value"));
    }
    Ok(())
}

/// Groups templates by length into interleaved blocks. Within a length, templates are dealt out
/// class by class in turn (the first of every class, then the second, ...) so that the first
/// blocks give every class a best-so-far that later blocks can be pruned against.
fn build_blocks(templates: &[Sequence], labels: &[usize], dim: usize, band: Option<Band>) -> Vec<Block> {
    let mut by_len: BTreeMap<usize, BTreeMap<usize, Vec<usize>>> = BTreeMap::new();
    for (t, s) in templates.iter().enumerate() {
        by_len.entry(s.len()).or_default().entry(labels[t]).or_default().push(t);
    }
    let mut blocks = Vec::new();
    for (len, per_class) in by_len {
        let mut order = Vec::new();
        let deepest = per_class.values().map(Vec::len).max().unwrap_or(0);
        for r in 0..deepest {
            order.extend(per_class.values().filter_map(|v| v.get(r).copied()));
        }
        for chunk in order.chunks(LANES) {
            // A short last block runs at half width rather than wasting lanes.
            let lanes = if chunk.len() <= SMALL_LANES { SMALL_LANES } else { LANES };
            let mut data = vec![0.0; len * dim * lanes];
            for l in 0..lanes {
                let src = templates[chunk[l.min(chunk.len() - 1)]].as_slice();
                for (k, v) in src.iter().enumerate() {
                    data[k * lanes + l] = *v;
                }
            }
            let (upper, lower) = match band {
                Some(b) => envelopes(&data, len, dim * lanes, b.radius(len, len)),
                None => (Vec::new(), Vec::new()),
            };
            blocks.push(Block { len, lanes, data, upper, lower, members: chunk.to_vec() });
        }
    }
    blocks
}

/// Running max and min over `|j - i| <= w` of every one of the `width` values of a row.
fn envelopes(data: &[f64], m: usize, width: usize, w: usize) -> (Vec<f64>, Vec<f64>) {
    let mut upper = vec![f64::NEG_INFINITY; data.len()];
    let mut lower = vec![f64::INFINITY; data.len()];
    for i in 0..m {
        for j in i.saturating_sub(w)..=(i + w).min(m - 1) {
            for k in 0..width {
                let v = data[j * width + k];
                let o = i * width + k;
                upper[o] = upper[o].max(v);
                lower[o] = lower[o].min(v);
            }
        }
    }
    (upper, lower)
}

/// True when LB_Keogh shows that no lane can beat its threshold. The bound sums its terms in
/// another order than the recurrence does, so it is shrunk by a relative 1e-9 (far above any
/// rounding difference) before it may prune.
#[inline(always)]
fn lb_keogh_lanes<const L: usize>(q: &[f64], blk: &Block, thr: &[f64; L]) -> bool {
    let mut lb = [0.0; L];
    for ((&qv, u), lo) in q.iter().zip(blk.upper.chunks_exact(L)).zip(blk.lower.chunks_exact(L)) {
        for l in 0..L {
            let x = if qv > u[l] {
                qv - u[l]
            } else if qv < lo[l] {
                lo[l] - qv
            } else {
                0.0
            };
            lb[l] = x.mul_add(x, lb[l]);
        }
    }
    lb.iter().zip(thr).all(|(l, t)| l * (1.0 - 1e-9) >= *t)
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
fn lane_cost<const L: usize>(q: &[f64], t: &[f64], out: &mut [f64; L]) {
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
fn block_kernel<const L: usize>(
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
/// a value is NaN or infinite. Bitwise equal to the distances [`DtwModel`] computes.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decision::decided;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn naive(a: &Sequence, b: &Sequence, band: Option<usize>) -> f64 {
        let (n, m) = (a.len(), b.len());
        let w = band.map_or(n.max(m), |w| w.max(n.abs_diff(m))) as isize;
        let mut dp = vec![vec![f64::INFINITY; m + 1]; n + 1];
        dp[0][0] = 0.0;
        for i in 1..=n {
            for j in 1..=m {
                if (i as isize - j as isize).abs() > w {
                    continue;
                }
                let c: f64 = a.row(i - 1).iter().zip(b.row(j - 1)).map(|(x, y)| (x - y) * (x - y)).sum();
                dp[i][j] = c + dp[i - 1][j - 1].min(dp[i - 1][j]).min(dp[i][j - 1]);
            }
        }
        dp[n][m].sqrt()
    }

    fn random_seq(rng: &mut ChaCha8Rng, n: usize, d: usize) -> Sequence {
        Sequence::from_vec(d, (0..n * d).map(|_| rng.random_range(-1.0..1.0)).collect()).unwrap()
    }

    #[test]
    fn matches_naive_on_random_cases() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for case in 0..300 {
            let d = 1 + case % 4;
            let (n, m) = (rng.random_range(1..25), rng.random_range(1..25));
            let (a, b) = (random_seq(&mut rng, n, d), random_seq(&mut rng, m, d));
            for band in [None, Some(0), Some(1), Some(3), Some(40)] {
                let (got, want) = (dtw_distance(&a, &b, band), naive(&a, &b, band));
                assert!(
                    (got - want).abs() <= 1e-12 * want.max(1.0),
                    "case {case} {n}x{m} band {band:?}: {got} vs {want}"
                );
                if band.is_none() {
                    assert!(lb_kim(&a, &b) <= got + 1e-12);
                    if n == m {
                        assert!(lb_keogh(&a, &b, None) <= got + 1e-12);
                    }
                } else if n == m {
                    assert!(lb_keogh(&a, &b, band) <= got + 1e-12, "keogh {band:?}");
                }
            }
        }
    }

    #[test]
    fn hand_cases() {
        let s = |v: &[f64]| Sequence::from_vec(1, v.to_vec()).unwrap();
        // [0 1 2] vs [0 0 1 2]: the repeated 0 warps for free.
        assert_eq!(dtw_distance(&s(&[0.0, 1.0, 2.0]), &s(&[0.0, 0.0, 1.0, 2.0]), None), 0.0);
        // [0 0] vs [1 1 1]: every path has at least 3 cells of cost 1.
        assert_eq!(dtw_distance(&s(&[0.0, 0.0]), &s(&[1.0, 1.0, 1.0]), None), 3f64.sqrt());
        // Band 0 on equal lengths is the Euclidean distance.
        assert_eq!(dtw_distance(&s(&[0.0, 1.0, 0.0]), &s(&[1.0, 0.0, 0.0]), Some(0)), 2f64.sqrt());
        assert_eq!(dtw_distance(&s(&[0.0, 1.0, 0.0]), &s(&[1.0, 0.0, 0.0]), None), 1.0);
        // Two channels: cost is the squared Euclidean distance of the vectors.
        let a = Sequence::from_vec(2, vec![0.0, 0.0]).unwrap();
        let b = Sequence::from_vec(2, vec![3.0, 4.0]).unwrap();
        assert_eq!(dtw_distance(&a, &b, None), 5.0);
        assert_eq!(dtw_distance(&a, &s(&[1.0]), None), f64::INFINITY);
    }

    #[test]
    fn identity_symmetry_and_wide_band() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..50 {
            let (n, m) = (rng.random_range(1..20), rng.random_range(1..20));
            let (a, b) = (random_seq(&mut rng, n, 3), random_seq(&mut rng, m, 3));
            assert_eq!(dtw_distance(&a, &a, None), 0.0);
            assert_eq!(dtw_distance(&a, &a, Some(0)), 0.0);
            assert_eq!(dtw_distance(&a, &b, None), dtw_distance(&b, &a, None));
            assert_eq!(dtw_distance(&a, &b, Some(2)), dtw_distance(&b, &a, Some(2)));
            assert_eq!(dtw_distance(&a, &b, Some(n.max(m))), dtw_distance(&a, &b, None));
        }
    }

    /// Brute force class minima through `dtw_distance`, for checking the pruned model.
    fn brute(model: &DtwModel, q: &Sequence) -> Vec<f64> {
        let mut q = q.clone();
        if model.config.znormalise {
            q = crate::features::series::znormalise(&q);
        }
        let mut best = vec![f64::INFINITY; model.classes.len()];
        for (t, l) in model.templates.iter().zip(&model.labels) {
            let n = q.len().max(t.len());
            let band = model.config.band.map(|b| b.radius(q.len(), t.len()).min(n));
            best[*l] = best[*l].min(dtw_distance(&q, t, band));
        }
        best
    }

    #[test]
    fn pruned_model_equals_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let classes: Vec<String> = (0..3).map(|c| format!("c{c}")).collect();
        let mut seqs = Vec::new();
        let mut labels = Vec::new();
        // 9 of length 12 and 34 of length 15: full and half-width blocks of both lengths.
        for i in 0..43 {
            let c = i % 3;
            let n = if i % 5 == 0 { 12 } else { 15 };
            let s: Vec<f64> =
                (0..n * 2).map(|k| (k as f64 * 0.3 + c as f64).sin() + rng.random_range(-0.3..0.3)).collect();
            seqs.push(Sequence::from_vec(2, s).unwrap());
            labels.push(c);
        }
        let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
        for cfg in [
            DtwConfig::default(),
            DtwConfig { band: Some(Band::Steps(2)), ..Default::default() },
            DtwConfig { band: Some(Band::Fraction(0.1)), znormalise: true },
        ] {
            let model = decided(cfg.fit(&data).unwrap(), &data, Some(3.0)).unwrap();
            for _ in 0..20 {
                let n = rng.random_range(10..18);
                let q = random_seq(&mut rng, n, 2);
                assert_eq!(model.class_distances(&q).unwrap(), brute(&model, &q), "{cfg:?}");
            }
            for (s, l) in seqs.iter().zip(&labels).take(6) {
                let p = model.predict(s).unwrap();
                assert_eq!(p.best, *l);
                assert_eq!(p.scores[*l], 0.0);
                let (t, d) = model.nearest(s).unwrap();
                assert_eq!(d, 0.0);
                assert_eq!(labels[t], *l);
            }
            let back: DtwModel = serde_json::from_str(&serde_json::to_string(&model.model).unwrap()).unwrap();
            assert_eq!(back.class_distances(&seqs[7]).unwrap(), model.class_distances(&seqs[7]).unwrap());
        }
    }

    #[test]
    fn leave_one_out_rejection() {
        let classes = vec!["flat".to_string(), "ramp".to_string()];
        let mk = |v: Vec<f64>| Sequence::from_vec(1, v).unwrap();
        let seqs = vec![
            mk(vec![0.0, 0.0, 0.0]),
            mk(vec![0.1, 0.0, 0.0]),
            mk(vec![0.0, 0.0, 0.3]),
            mk(vec![0.0, 1.0, 2.0]),
            mk(vec![0.0, 1.0, 2.2]),
        ];
        let labels = vec![0, 0, 0, 1, 1];
        let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
        let model = decided(DtwConfig::default().fit(&data).unwrap(), &data, Some(1.0)).unwrap();
        let own = model.leave_one_out();
        // Nearest same-class neighbours: 0.1, 0.1, 0.3 (to [0 0 0]); 0.2 and 0.2.
        assert!(
            (own[0][0] - 0.1).abs() < 1e-12
                && (own[0][1] - 0.1).abs() < 1e-12
                && (own[0][2] - 0.3).abs() < 1e-12
        );
        assert!((own[1][0] - 0.2).abs() < 1e-12 && (own[1][1] - 0.2).abs() < 1e-12);
        let p = model.predict(&mk(vec![5.0, -5.0, 5.0])).unwrap();
        assert_eq!(p.label, None);
        assert_eq!(model.predict(&mk(vec![0.0, 0.05, 0.0])).unwrap().label, Some(0));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let classes = vec!["a".to_string()];
        let seqs = vec![Sequence::from_vec(2, vec![0.0, 1.0]).unwrap()];
        assert!(
            DtwConfig::default()
                .fit(&Labelled { classes: &classes, sequences: &seqs, labels: &[1] })
                .is_err()
        );
        assert!(
            DtwConfig::default().fit(&Labelled { classes: &classes, sequences: &[], labels: &[] }).is_err()
        );
        let cfg = DtwConfig { band: Some(Band::Fraction(1.5)), ..Default::default() };
        assert!(matches!(cfg.validate(), Err(Error::Config(_))));
        let data = Labelled { classes: &classes, sequences: &seqs, labels: &[0] };
        let model = decided(DtwConfig::default().fit(&data).unwrap(), &data, None).unwrap();
        assert!(model.predict(&Sequence::from_vec(3, vec![0.0; 3]).unwrap()).is_err());
        assert!(model.predict(&Sequence::new(2)).is_err());
        assert!(model.predict(&Sequence::from_vec(2, vec![f64::NAN, 0.0]).unwrap()).is_err());
    }
}
