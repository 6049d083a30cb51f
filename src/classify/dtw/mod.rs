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

use serde::{Deserialize, Serialize};

use crate::classify::{Classifier, Labelled, ScoreKind};
use crate::features::series::znormalise_in_place;
use crate::sequence::Sequence;
use crate::util::cpu::{Isa, isa};
use crate::{Error, Result};

mod blocks;
mod kernel;
#[cfg(test)]
mod tests;

use blocks::{Block, build_blocks, lb_keogh_lanes};
use kernel::{SCRATCH, Scratch, block_kernel, lane_cost};
pub use kernel::{dtw_distance, lb_keogh, lb_kim};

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
