//! System A's orientation histogram (see DESIGN.md, "Orientation histogram").
//!
//! Per frame: 3x3 Sobel gx, gy at interior pixels; a pixel votes when its gradient magnitude is
//! above the threshold; its direction theta = atan2(gy, gx) is folded into [-pi/2, pi/2) (opposite
//! edge directions share a bin, as the authors have it) and lands in bin
//! `k = floor((theta + pi/2) / (pi/B) + 1e-9)`; the histogram is normalised to sum 1.
//!
//! The per-pixel atan2 is replaced by [`AngleBins`], which finds the same bin from a monotone
//! "pseudo-angle" and a small table. It is exact for the integer gradients of 8-bit frames: a unit
//! test checks every possible (gx, gy) against the atan2 convention.

use serde::{Deserialize, Serialize};

use crate::frame::GrayFrame;
use crate::{Error, Result};

use super::FrameFeature;
use super::sobel::sobel_at_u8;

/// The largest number of bins accepted (one-degree bins over the half-plane, half-degree over the
/// full circle); beyond that the histogram is noise and the binning table would grow.
pub const MAX_BINS: usize = 360;

/// Parameters of the orientation histogram.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrientationConfig {
    /// Number of bins over [-pi/2, pi/2): 18 (default) or 36.
    pub bins: usize,
    /// Only pixels whose gradient magnitude is above this vote (default 10).
    pub threshold: f64,
}

impl Default for OrientationConfig {
    fn default() -> Self {
        OrientationConfig { bins: 18, threshold: 10.0 }
    }
}

impl OrientationConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        check_bins("orientation histogram", self.bins)?;
        check_threshold("orientation histogram", self.threshold)
    }
}

pub(crate) fn check_bins(what: &str, bins: usize) -> Result<()> {
    if bins == 0 || bins > MAX_BINS {
        return Err(Error::config(format!(
            "{what}: bins is {bins}, it must be between 1 and {MAX_BINS} (18 or 36 are usual)"
        )));
    }
    Ok(())
}

pub(crate) fn check_threshold(what: &str, threshold: f64) -> Result<()> {
    if !(threshold.is_finite() && threshold >= 0.0) {
        return Err(Error::config(format!(
            "{what}: threshold is {threshold}, it must be a finite gradient magnitude >= 0 (default 10)"
        )));
    }
    Ok(())
}

/// Which directions a histogram's bins cover.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleRange {
    /// [-pi/2, pi/2): atan2 folded by pi, bin `floor((theta + pi/2) / (pi/B) + 1e-9)` (System A).
    HalfPlane,
    /// [-pi, pi): atan2 with pi taken as -pi, bin `floor((theta + pi) / (2 pi/B) + 1e-9)` (System B).
    FullCircle,
}

impl AngleRange {
    fn start_and_width(self) -> (f64, f64) {
        match self {
            AngleRange::HalfPlane => (-std::f64::consts::FRAC_PI_2, std::f64::consts::PI),
            AngleRange::FullCircle => (-std::f64::consts::PI, std::f64::consts::TAU),
        }
    }

    /// Range of the pseudo-angle: [-1, 1) for the half-plane, [-2, 2) for the full circle.
    fn pseudo_lo_and_width(self) -> (f64, f64) {
        match self {
            AngleRange::HalfPlane => (-1.0, 2.0),
            AngleRange::FullCircle => (-2.0, 4.0),
        }
    }
}

/// The bin of a gradient direction, per the conventions of [`AngleRange`], without atan2.
///
/// The direction is mapped to a pseudo-angle `p` that increases with theta (gy / (|gx| + |gy|) on
/// the right half-plane, continued by +-2 on the left), and the bin is the number of bin boundaries,
/// mapped to `p` once at construction, that `p` has reached. A table of a few hundred cells over
/// `p`, each holding at most one boundary, makes that one lookup and one comparison.
#[derive(Clone, Debug)]
pub struct AngleBins {
    bins: usize,
    range: AngleRange,
    lo: f32,
    scale: f32,
    cells: usize,
    /// `cells - 1` as f32: the top of the clamp.
    top: f32,
    /// Per cell: its bin, or [`AMBIGUOUS`] when a boundary is inside; the extra last cell is the
    /// "does not vote" cell.
    lut: Vec<u16>,
    /// Per cell: the bins wholly below it.
    base: Vec<u16>,
    /// Per cell: the one boundary inside it (`+inf` if none), rounded to f32 ...
    thr: Vec<f32>,
    /// ... and in f64, for the rare pixels too close to it for f32 to decide.
    thr64: Vec<f64>,
}

/// Below this distance from a boundary the f32 pseudo-angle (relative error 6e-8) may be on the
/// wrong side, and the comparison is redone in f64 (some integer gradients come within 1e-7).
const NEAR: f32 = 1e-6;

/// Marks a table cell with a bin boundary inside it.
const AMBIGUOUS: u16 = u16::MAX;

/// Slack around each table cell, far above the rounding of the cell index (about 1e-7) and far
/// below the spacing of bin boundaries (at least pi / (2 MAX_BINS) in `p`).
const CELL_SLACK: f64 = 1e-5;

impl AngleBins {
    /// Plans the table for `bins` bins (1..=[`MAX_BINS`]) over `range`.
    pub fn new(bins: usize, range: AngleRange) -> Result<Self> {
        check_bins("angle bins", bins)?;
        let (start, width) = range.start_and_width();
        let step = width / bins as f64;
        // The boundary where floor(t + 1e-9) reaches k, mapped to the pseudo-angle.
        let bounds: Vec<f64> = (1..bins)
            .map(|k| {
                let theta = start + (k as f64 - 1e-9) * step;
                pseudo_f64(range, theta.cos(), theta.sin())
            })
            .collect();
        let (plo, pwidth) = range.pseudo_lo_and_width();
        // Fine cells make boundary cells (resolved by comparison) rare: about B/1000 of pixels.
        let mut cells = (16 * bins).max(4096);
        loop {
            if let Some((base, thr64)) = build_cells(&bounds, plo, pwidth, cells) {
                return Ok(AngleBins {
                    bins,
                    range,
                    lo: plo as f32,
                    scale: (cells as f64 / pwidth) as f32,
                    top: (cells - 1) as f32,
                    lut: base
                        .iter()
                        .zip(&thr64)
                        .map(|(&b, &t)| if t.is_finite() { AMBIGUOUS } else { b })
                        .collect(),
                    cells,
                    base,
                    thr: thr64.iter().map(|&t| t as f32).collect(),
                    thr64,
                });
            }
            cells *= 2;
        }
    }

    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.bins
    }

    /// The range the bins cover.
    pub fn range(&self) -> AngleRange {
        self.range
    }

    /// The bin of direction (gx, gy); (0, 0) gives some bin, so test the magnitude first.
    #[inline]
    pub fn bin(&self, gx: f32, gy: f32) -> usize {
        let p = self.pseudo(gx, gy);
        self.bin_of_cell(self.cell(p), p, gx, gy)
    }

    /// The pseudo-angle of (gx, gy), monotone in theta over the range; finite for every input
    /// that is finite (0 for (0, 0)).
    #[inline]
    pub fn pseudo(&self, gx: f32, gy: f32) -> f32 {
        match self.range {
            AngleRange::HalfPlane => half_plane_pseudo(gx, gy),
            AngleRange::FullCircle => full_circle_pseudo(gx, gy),
        }
    }

    /// The table cell of pseudo-angle `p` (in `0..cells`).
    #[inline(always)]
    pub fn cell(&self, p: f32) -> u32 {
        self.cell_map().cell(p)
    }

    /// The constants of [`cell`](Self::cell) by value, for hot loops (kept in registers).
    #[inline(always)]
    pub(crate) fn cell_map(&self) -> CellMap {
        CellMap { lo: self.lo, scale: self.scale, top: self.top, no_vote: self.cells as u32 }
    }

    /// Per cell (the last one is the no-vote cell): its bin, or [`AMBIGUOUS`] when a boundary is
    /// inside and [`resolve`](Self::resolve) must decide.
    #[inline(always)]
    pub(crate) fn lut(&self) -> &[u16] {
        &self.lut
    }

    /// The cell that counts nowhere: [`bin_of_cell`](Self::bin_of_cell) gives `bins` for it, one
    /// past the last bin, so a histogram with one spare slot can take non-voting pixels unbranched.
    #[inline]
    pub fn no_vote_cell(&self) -> u32 {
        self.cells as u32
    }

    /// The bin of direction (gx, gy) with pseudo-angle `p` in table cell `cell` (from
    /// [`cell`](Self::cell) or [`no_vote_cell`](Self::no_vote_cell)).
    #[inline(always)]
    pub fn bin_of_cell(&self, cell: u32, p: f32, gx: f32, gy: f32) -> usize {
        let c = (cell as usize).min(self.cells);
        let b = self.lut[c];
        if b != AMBIGUOUS {
            return b as usize;
        }
        self.resolve(c, p, gx, gy)
    }

    /// The bin of a pixel whose table cell `c` is [`AMBIGUOUS`] (a boundary inside): one
    /// comparison with that boundary, in f64 when f32 is too close to call.
    #[cold]
    #[inline(never)]
    pub(crate) fn resolve(&self, c: usize, p: f32, gx: f32, gy: f32) -> usize {
        let t = self.thr[c];
        let above = if (p - t).abs() > NEAR {
            p >= t
        } else {
            pseudo_f64(self.range, gx as f64, gy as f64) >= self.thr64[c]
        };
        self.base[c] as usize + above as usize
    }
}

/// The half-plane pseudo-angle in [-1, 1): gy / (|gx| + |gy|) after folding by pi, with
/// theta = +-pi/2 at -1 (it folds to -pi/2).
#[inline(always)]
pub fn half_plane_pseudo(gx: f32, gy: f32) -> f32 {
    let ay = gy.abs();
    // (0, 0) gives 0/1 = 0, not NaN (a select, not f32::max, which would stop vectorisation).
    let d = gx.abs() + ay;
    let d = if d > 0.0 { d } else { 1.0 };
    let n = if gx > 0.0 { gy } else { -gy };
    let n = if gx == 0.0 { -ay } else { n };
    n / d
}

/// The full-circle pseudo-angle in [-2, 2): gy / (|gx| + |gy|) on the right half-plane,
/// continued to +-2 on the left, with theta = pi taken as -pi.
#[inline(always)]
pub fn full_circle_pseudo(gx: f32, gy: f32) -> f32 {
    let d = gx.abs() + gy.abs();
    let d = if d > 0.0 { d } else { 1.0 };
    let q = gy / d;
    let side = if gy >= 0.0 { 2.0 } else { -2.0 };
    let p = if gx >= 0.0 { q } else { side - q };
    if p >= 2.0 { -2.0 } else { p }
}

/// The pseudo-angle in f64, for mapping bin boundaries.
fn pseudo_f64(range: AngleRange, gx: f64, gy: f64) -> f64 {
    let d = gx.abs() + gy.abs();
    match range {
        AngleRange::HalfPlane => {
            let n = if gx > 0.0 {
                gy
            } else if gx < 0.0 {
                -gy
            } else {
                -gy.abs()
            };
            n / d
        }
        AngleRange::FullCircle => {
            let q = gy / d;
            let p = if gx >= 0.0 {
                q
            } else if gy >= 0.0 {
                2.0 - q
            } else {
                -2.0 - q
            };
            if p >= 2.0 { -2.0 } else { p }
        }
    }
}

/// Per-cell base bins and boundaries, or `None` when some cell (with its slack) holds two
/// boundaries and the table needs more cells.
fn build_cells(bounds: &[f64], plo: f64, pwidth: f64, cells: usize) -> Option<(Vec<u16>, Vec<f64>)> {
    let mut base = Vec::with_capacity(cells + 1);
    let mut thr = Vec::with_capacity(cells + 1);
    for c in 0..cells {
        let lo = plo + pwidth * c as f64 / cells as f64 - CELL_SLACK;
        let hi = plo + pwidth * (c + 1) as f64 / cells as f64 + CELL_SLACK;
        let below = bounds.iter().filter(|&&b| b < lo).count();
        let mut inside = bounds.iter().filter(|&&b| b >= lo && b <= hi);
        let first = inside.next();
        if inside.next().is_some() {
            return None;
        }
        base.push(below as u16);
        thr.push(first.copied().unwrap_or(f64::INFINITY));
    }
    base.push(bounds.len() as u16 + 1);
    thr.push(f64::INFINITY);
    Some((base, thr))
}

/// The bin of (gx, gy) by the written convention: atan2, fold or wrap, floor(... + 1e-9), clamp.
/// The reference the fast [`AngleBins`] is tested against.
pub fn reference_bin(bins: usize, range: AngleRange, gx: f64, gy: f64) -> usize {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let mut theta = gy.atan2(gx);
    let k = match range {
        AngleRange::HalfPlane => {
            if theta >= FRAC_PI_2 {
                theta -= PI;
            } else if theta < -FRAC_PI_2 {
                theta += PI;
            }
            ((theta + FRAC_PI_2) / (PI / bins as f64) + 1e-9).floor()
        }
        AngleRange::FullCircle => {
            if theta >= PI {
                theta -= TAU;
            }
            ((theta + PI) / (TAU / bins as f64) + 1e-9).floor()
        }
    };
    (k.max(0.0) as usize).min(bins - 1)
}

/// The largest squared magnitude `m` (an integer) with `sqrt(m) <= threshold`, so that the exact
/// integer test `gx^2 + gy^2 > limit` equals `sqrt(gx^2 + gy^2) > threshold` in f64.
fn squared_limit(threshold: f64) -> i32 {
    if threshold >= 46_000.0 {
        return i32::MAX; // beyond any 8-bit Sobel magnitude (at most 1443)
    }
    let mut m = (threshold * threshold).floor() as i64;
    while ((m + 1) as f64).sqrt() <= threshold {
        m += 1;
    }
    while m >= 0 && (m as f64).sqrt() > threshold {
        m -= 1;
    }
    m as i32
}

/// The constants that map a pseudo-angle to its table cell, by value.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CellMap {
    lo: f32,
    scale: f32,
    top: f32,
    /// The cell of pixels that do not vote (one past the last table cell).
    pub(crate) no_vote: u32,
}

impl CellMap {
    /// The table cell of pseudo-angle `p` (in `0..cells`).
    #[inline(always)]
    pub(crate) fn cell(self, p: f32) -> u32 {
        let f = (p - self.lo) * self.scale;
        // Clamped by comparisons (NaN fails the first and becomes 0), which vectorise, unlike
        // f32::max/min and the saturating `as`.
        let f = if f > 0.0 { f } else { 0.0 };
        let f = if f < self.top { f } else { self.top };
        // SAFETY: f is in [0, cells - 1], not NaN, so it is representable as i32.
        unsafe { f.to_int_unchecked::<i32>() as u32 }
    }
}

/// Number of interleaved partial histograms: consecutive pixels often share a bin, and separate
/// counters keep their increments from waiting on each other (store-to-load forwarding).
const LANES: usize = 4;

/// Slots per partial histogram: a power of two above `MAX_BINS + 1`, so that masking a bin keeps
/// the index in bounds without a check. Slot `bins` takes the pixels that do not vote.
const SLOTS: usize = 512;

/// Vote counters shared by both histograms: [`LANES`] partial histograms of [`SLOTS`] slots.
pub(crate) struct Votes {
    partial: Box<[[u32; SLOTS]; LANES]>,
}

impl Votes {
    pub(crate) fn new() -> Self {
        Votes { partial: Box::new([[0; SLOTS]; LANES]) }
    }

    pub(crate) fn clear(&mut self) {
        for p in self.partial.iter_mut() {
            p.fill(0);
        }
    }

    /// Adds the votes of one row from the cells and pseudo-angles of its pixels; `grad(i)` gives
    /// pixel i's gradient, needed only for the rare pixels in a cell with a bin boundary inside.
    #[inline(always)]
    pub(crate) fn add_row(
        &mut self,
        angles: &AngleBins,
        cell: &[u32],
        pseudo: &[f32],
        grad: impl Fn(usize) -> (f32, f32),
    ) {
        let lut = angles.lut();
        let n = cell.len().min(pseudo.len());
        let (cell, pseudo) = (&cell[..n], &pseudo[..n]);
        let [h0, h1, h2, h3] = &mut *self.partial;
        let mut i = 0;
        while i + LANES <= n {
            h0[bin_at(angles, lut, cell, pseudo, &grad, i)] += 1;
            h1[bin_at(angles, lut, cell, pseudo, &grad, i + 1)] += 1;
            h2[bin_at(angles, lut, cell, pseudo, &grad, i + 2)] += 1;
            h3[bin_at(angles, lut, cell, pseudo, &grad, i + 3)] += 1;
            i += LANES;
        }
        while i < n {
            h0[bin_at(angles, lut, cell, pseudo, &grad, i)] += 1;
            i += 1;
        }
    }

    /// Sums the partial histograms into `counts` (one per bin; the no-vote slot is dropped).
    pub(crate) fn total(&self, counts: &mut [u64]) {
        for (k, c) in counts.iter_mut().enumerate() {
            *c = self.partial.iter().map(|p| p[k] as u64).sum();
        }
    }
}

/// The slot of pixel `i` (masked into `0..SLOTS`, so the count needs no bounds check): the table's
/// bin, or for a cell with a boundary inside, the comparison with it.
#[inline(always)]
fn bin_at(
    angles: &AngleBins,
    lut: &[u16],
    cell: &[u32],
    pseudo: &[f32],
    grad: &impl Fn(usize) -> (f32, f32),
    i: usize,
) -> usize {
    let c = cell[i] as usize;
    let b = match lut.get(c) {
        Some(&b) if b != AMBIGUOUS => b as usize,
        _ => resolve_at(angles, c.min(lut.len() - 1), pseudo[i], grad(i)),
    };
    b & (SLOTS - 1)
}

#[cold]
#[inline(never)]
fn resolve_at(angles: &AngleBins, c: usize, p: f32, (gx, gy): (f32, f32)) -> usize {
    angles.resolve(c, p, gx, gy)
}

/// The bin boundaries of the half-plane histogram as integer directions, for the cumulative-count
/// kernel: a folded 8-bit gradient (u, v) (see [`fold_half_plane`]) lies in bin `k` or above exactly
/// when `p_k v - q_k u >= 0`, where `(p_k, q_k)` is the lattice direction of smallest angle among
/// those that the atan2 convention puts in bin `k` or above. As no lattice direction lies strictly
/// between that one and the true boundary, the integer sign test is exact (the unit tests check
/// every gradient), needs no table and no tolerance, and vectorises with no scatter.
#[derive(Clone, Debug)]
pub struct CrossBins {
    /// Per boundary k = 1..B-1: `(p_k, -q_k)` packed as two i16 (low: p, high: -q), the operand of
    /// a pairwise multiply-add with a packed `(v, u)`.
    coef: Vec<u32>,
}

/// Largest |gx|, |gy| of a 3x3 Sobel on 8-bit data.
const GRAD_MAX: i32 = 1020;

/// The packed word of a pixel that does not vote: (u, v) = (0, -2000), negative against every
/// boundary (p > 0) and unlike any real gradient (|v| <= 1020), so it can be counted apart.
pub(crate) const NO_VOTE_WORD: u32 = (-2000i16 as u16) as u32;

impl CrossBins {
    /// Finds the boundary directions for `bins` bins over the half-plane (about 3 atan2 per
    /// boundary and column of the gradient square: a millisecond for 18 bins).
    pub fn new(bins: usize) -> Result<Self> {
        check_bins("cross-product bins", bins)?;
        let step = std::f64::consts::PI / bins as f64;
        let at_least =
            |k: usize, u: i32, v: i32| reference_bin(bins, AngleRange::HalfPlane, u as f64, v as f64) >= k;
        let mut coef = Vec::with_capacity(bins.saturating_sub(1));
        for k in 1..bins {
            let tan = (-std::f64::consts::FRAC_PI_2 + k as f64 * step).tan();
            let mut best: Option<(i32, i32)> = None;
            // u = 0 folds to theta = -pi/2, bin 0, and never reaches a boundary.
            for u in 1..=GRAD_MAX {
                // The smallest v with (u, v) in bin k or above (monotone in v for u > 0).
                let mut v = ((u as f64 * tan).ceil() as i32).clamp(-GRAD_MAX, GRAD_MAX);
                while v > -GRAD_MAX && at_least(k, u, v - 1) {
                    v -= 1;
                }
                while v <= GRAD_MAX && !at_least(k, u, v) {
                    v += 1;
                }
                if v > GRAD_MAX {
                    continue;
                }
                // Keep the smaller angle: v / u < bv / bu.
                if best.is_none_or(|(bu, bv)| (v as i64) * (bu as i64) < (bv as i64) * (u as i64)) {
                    best = Some((u, v));
                }
            }
            let Some((p, q)) = best else {
                return Err(Error::config(format!(
                    "cross-product bins: no 8-bit gradient reaches bin {k} of {bins}; use at most {MAX_BINS} bins"
                )));
            };
            coef.push((p as i16 as u16) as u32 | (((-q) as i16 as u16) as u32) << 16);
        }
        Ok(CrossBins { coef })
    }

    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.coef.len() + 1
    }

    /// The bin of an integer gradient (gx, gy) (not both 0), by the same sign tests as the kernel.
    pub fn bin(&self, gx: i16, gy: i16) -> usize {
        let w = fold_half_plane(gx, gy);
        self.coef.iter().filter(|&&c| madd(w, c) >= 0).count()
    }
}

/// Folds (gx, gy) into the half-plane of theta in [-pi/2, pi/2) and packs it as (low: v, high: u):
/// gx > 0 stays, gx < 0 turns by pi, and gx = 0 (theta = +-pi/2) becomes (0, -|gy|) at -pi/2.
#[inline(always)]
pub(crate) fn fold_half_plane(gx: i16, gy: i16) -> u32 {
    let u = gx.abs();
    let v = if gx > 0 { gy } else { -gy };
    let v = if gx == 0 { -gy.abs() } else { v };
    (v as u16 as u32) | ((u as u16 as u32) << 16)
}

/// The pairwise multiply-add of two packed i16 pairs, as `_mm256_madd_epi16` does per lane.
#[inline(always)]
fn madd(a: u32, b: u32) -> i32 {
    let lo = (a as u16 as i16 as i32) * (b as u16 as i16 as i32);
    let hi = ((a >> 16) as u16 as i16 as i32) * ((b >> 16) as u16 as i16 as i32);
    lo + hi
}

/// Adds to `neg[k]` the number of `words` with a negative cross product against boundary k, and
/// returns the number of non-voting words. Scalar twin of [`count_cross_avx2`].
#[cfg(test)]
fn count_cross_scalar(coef: &[u32], words: &[u32], neg: &mut [u64]) -> u64 {
    for (n, &c) in neg.iter_mut().zip(coef) {
        *n += words.iter().filter(|&&w| madd(w, c) < 0).count() as u64;
    }
    words.iter().filter(|&&w| w == NO_VOTE_WORD).count() as u64
}

/// [`count_cross_scalar`] with AVX2: 8 pixels a vector, one multiply-add, shift and add per
/// boundary, four boundaries per load. `words.len()` must be a multiple of 8 (pad with
/// [`NO_VOTE_WORD`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn count_cross_avx2(coef: &[u32], words: &[u32], neg: &mut [u64]) -> u64 {
    use std::arch::x86_64::*;
    let chunks = words.len() / 8;
    let ptr = words.as_ptr() as *const __m256i;
    // Per lane sums of -1 over at most 2^31 / 8 pixels: a strip is far below that.
    let hsum = |v: __m256i| -> u64 {
        let mut a = [0i32; 8];
        // SAFETY: `a` is 32 bytes; unaligned store.
        unsafe { _mm256_storeu_si256(a.as_mut_ptr() as *mut __m256i, v) };
        (-a.iter().map(|&x| x as i64).sum::<i64>()) as u64
    };
    let mut k = 0;
    while k < coef.len() {
        let m = (coef.len() - k).min(4);
        let c: [__m256i; 4] = std::array::from_fn(|j| _mm256_set1_epi32(coef[k + j.min(m - 1)] as i32));
        let mut acc = [_mm256_setzero_si256(); 4];
        // Two vectors a step, their products packed to i16 with saturation (which keeps the
        // sign): half the shifts and adds. The i16 lane sums are flushed before they can wrap.
        let mut i = 0;
        while i + 2 <= chunks {
            let stop = (i + 2 * 4096).min(chunks - chunks % 2);
            let mut a16 = [_mm256_setzero_si256(); 4];
            while i < stop {
                // SAFETY: i + 1 < chunks, so the 16 words at 8i are inside `words`.
                let (x, y) = unsafe { (_mm256_loadu_si256(ptr.add(i)), _mm256_loadu_si256(ptr.add(i + 1))) };
                for j in 0..4 {
                    let p = _mm256_packs_epi32(_mm256_madd_epi16(x, c[j]), _mm256_madd_epi16(y, c[j]));
                    a16[j] = _mm256_add_epi16(a16[j], _mm256_srai_epi16(p, 15));
                }
                i += 2;
            }
            for j in 0..4 {
                // Widen the (non-positive) i16 sums pairwise into the i32 lanes.
                acc[j] = _mm256_add_epi32(acc[j], _mm256_madd_epi16(a16[j], _mm256_set1_epi16(1)));
            }
        }
        if i < chunks {
            // SAFETY: i < chunks.
            let x = unsafe { _mm256_loadu_si256(ptr.add(i)) };
            for j in 0..4 {
                acc[j] = _mm256_add_epi32(acc[j], _mm256_srai_epi32(_mm256_madd_epi16(x, c[j]), 31));
            }
        }
        for j in 0..m {
            neg[k + j] += hsum(acc[j]);
        }
        k += 4;
    }
    let nv = _mm256_set1_epi32(NO_VOTE_WORD as i32);
    let mut acc = _mm256_setzero_si256();
    for i in 0..chunks {
        // SAFETY: as above.
        let x = unsafe { _mm256_loadu_si256(ptr.add(i)) };
        acc = _mm256_add_epi32(acc, _mm256_cmpeq_epi32(x, nv));
    }
    hsum(acc)
}

/// A planned orientation-histogram extractor for one frame size.
///
/// One pass over the rows with per-row scratch: the integer Sobel gradients, the magnitude test,
/// the pseudo-angle and the table cell are computed together in a loop the compiler vectorises
/// (with AVX2 when the CPU has it: integer Sobel, exact compares and IEEE division give the same
/// bits either way), then a scalar pass looks the bins up and counts.
pub struct OrientationHistogram {
    cfg: OrientationConfig,
    width: usize,
    height: usize,
    angles: AngleBins,
    limit: i32,
    pseudo: Vec<f32>,
    cell: Vec<u32>,
    votes: Votes,
    counts: Vec<u64>,
    avx2: bool,
    /// The cumulative-count kernel, used with AVX2 for up to [`CROSS_MAX_BINS`] bins.
    cross: Option<CrossBins>,
    /// Per strip: the packed folded gradient of each pixel, padded to a multiple of 8.
    words: Vec<u32>,
    /// Per boundary: pixels below it (non-voters included).
    neg: Vec<u64>,
}

/// Up to this many bins the cumulative-count kernel (one sign test per boundary) beats the table
/// lookup and scatter; above it the table path is used.
const CROSS_MAX_BINS: usize = 18;

impl OrientationHistogram {
    /// Validates `cfg` and plans for `width` x `height` frames.
    pub fn new(cfg: OrientationConfig, width: usize, height: usize) -> Result<Self> {
        cfg.validate()?;
        if width < 1 || height < 1 {
            return Err(Error::config(format!(
                "orientation histogram: frame size {width} x {height} is empty; width and height must be at least 1"
            )));
        }
        let angles = AngleBins::new(cfg.bins, AngleRange::HalfPlane)?;
        let n = STRIP * width;
        let avx2 = has_avx2();
        let cross = if avx2 && cfg.bins <= CROSS_MAX_BINS { Some(CrossBins::new(cfg.bins)?) } else { None };
        Ok(OrientationHistogram {
            cross,
            words: vec![NO_VOTE_WORD; n + 8],
            neg: vec![0; cfg.bins],
            limit: squared_limit(cfg.threshold),
            width,
            height,
            angles,
            pseudo: vec![0.0; n],
            cell: vec![0; n],
            votes: Votes::new(),
            counts: vec![0; cfg.bins],
            cfg,
            avx2,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &OrientationConfig {
        &self.cfg
    }

    /// The vote count of every bin for `frame` (before normalisation); their sum is the number of
    /// interior pixels whose magnitude is above the threshold.
    pub fn counts(&mut self, frame: &GrayFrame) -> Result<&[u64]> {
        check_frame("orientation histogram", frame, self.width, self.height)?;
        self.votes.clear();
        self.votes.total(&mut self.counts);
        if self.width >= 3 && self.height >= 3 {
            self.count_frame(&frame.data);
            if self.cross.is_none() || !self.avx2 {
                self.votes.total(&mut self.counts);
            }
        }
        Ok(&self.counts)
    }

    fn count_frame(&mut self, data: &[u8]) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 && self.cross.is_some() {
            // SAFETY: `avx2` is true only when the CPU was detected to have AVX2.
            unsafe { self.count_frame_cross_avx2(data) };
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only when the CPU was detected to have AVX2.
            unsafe { self.count_frame_avx2(data) };
            return;
        }
        self.count_frame_generic(data);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn count_frame_avx2(&mut self, data: &[u8]) {
        self.count_frame_generic(data);
    }

    /// The whole frame by cumulative counts: per strip, fold and pack every pixel's gradient,
    /// then count per boundary the pixels below it; bin k holds those at or above boundary k
    /// and below boundary k+1. Writes `counts` itself (the partial histograms stay empty).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn count_frame_cross_avx2(&mut self, data: &[u8]) {
        let Some(cross) = &self.cross else { return };
        let (w, limit) = (self.width, self.limit);
        let (words, neg) = (&mut self.words, &mut self.neg);
        neg.fill(0);
        let (mut total, mut silent) = (0u64, 0u64);
        for (a, r, b, rows) in strips(data, w, self.height) {
            let n = rows * w - 2;
            let padded = n.div_ceil(8) * 8;
            let words = &mut words[..padded];
            fold_words(a, r, b, limit, &mut words[..n]);
            words[n..].fill(NO_VOTE_WORD);
            mask_seams(words, w, rows, NO_VOTE_WORD);
            silent += count_cross_avx2(&cross.coef, words, neg);
            total += padded as u64;
        }
        // cum_k: pixels at or above boundary k (cum_0: all voters, cum_B: none).
        let bins = self.counts.len();
        let cum = |k: usize| match k {
            0 => total - silent,
            k if k >= bins => 0,
            k => total - neg[k - 1],
        };
        for (k, c) in self.counts.iter_mut().enumerate() {
            *c = cum(k) - cum(k + 1);
        }
    }

    /// The whole frame; inlined into each target-feature variant so that each is compiled for it.
    #[inline(always)]
    fn count_frame_generic(&mut self, data: &[u8]) {
        // The integer limit as f32: exact up to 2^24, and any larger value stays above every
        // 8-bit magnitude, so the f32 test equals the integer one.
        let (w, limit, map) = (self.width, self.limit as f32, self.angles.cell_map());
        let (angles, votes) = (&self.angles, &mut self.votes);
        let (pseudo, cell) = (&mut self.pseudo, &mut self.cell);
        for (a, r, b, rows) in strips(data, w, self.height) {
            let n = rows * w - 2;
            let (pseudo, cell) = (&mut pseudo[..n], &mut cell[..n]);
            half_plane_cells(map, a, r, b, limit, pseudo, cell);
            mask_seams(cell, w, rows, map.no_vote);
            votes.add_row(angles, cell, pseudo, |i| {
                let (gx, gy) = sobel_at_u8(a, r, b, i);
                (gx as f32, gy as f32)
            });
        }
    }
}

/// Rows per strip of the hot loops.
pub(crate) const STRIP: usize = 8;

/// Strips of up to [`STRIP`] interior rows of a `w x h` image (`w, h >= 3`), as
/// `(above, row, below, rows)`. A strip is one contiguous run of the centre pixels from column 1
/// of its first row to column w-2 of its last (`rows * w - 2` pixels), so the vectorised loop runs
/// long and has one remainder per strip, not per row; the `2 (rows - 1)` border pixels it crosses
/// between rows get gradients that wrap around and must be masked ([`mask_seams`]).
/// `above`, `row`, `below` are the runs shifted by one row up, none, down, each starting one
/// pixel left, as [`sobel_at_u8`] and [`sobel_at_f32`] take them. An iterator, not a closure
/// taker, so that the loop body stays inside the caller's target-feature function.
pub(crate) fn strips<T>(data: &[T], w: usize, h: usize) -> impl Iterator<Item = (&[T], &[T], &[T], usize)> {
    (1..h.saturating_sub(1)).step_by(STRIP).map(move |y0| {
        let rows = STRIP.min(h - 1 - y0);
        // Centres y0*w + 1 .. (y0 + rows)*w - 1; each slice starts one pixel left of them.
        let (start, len) = (y0 * w, rows * w);
        (
            &data[start - w..start - w + len],
            &data[start..start + len],
            &data[start + w..start + w + len],
            rows,
        )
    })
}

/// Marks the border pixels inside a strip of `rows` rows (last column of one row, first of the
/// next) as not voting.
#[inline(always)]
pub(crate) fn mask_seams(cell: &mut [u32], w: usize, rows: usize, no_vote: u32) {
    for k in 1..rows {
        // Centre k*w - 1 (x = w-1) is index k*w - 2; centre k*w (x = 0) is index k*w - 1.
        if let Some(c) = cell.get_mut(k * w - 2..k * w) {
            c.fill(no_vote);
        }
    }
}

/// Whether the CPU has AVX2 (detected once per extractor).
pub(crate) fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The vectorised pass over one row: Sobel, magnitude test, pseudo-angle and table cell of every
/// interior pixel (the no-vote cell where the magnitude is not above the limit). Takes the map by
/// value and plain slices so nothing in the loop can alias.
#[inline(always)]
fn half_plane_cells(
    map: CellMap,
    above: &[u8],
    row: &[u8],
    below: &[u8],
    limit: f32,
    pseudo: &mut [f32],
    cell: &mut [u32],
) {
    let n = pseudo.len().min(cell.len()).min(above.len().min(row.len()).min(below.len()).saturating_sub(2));
    let (a, r, b) = (&above[..n + 2], &row[..n + 2], &below[..n + 2]);
    let (pseudo, cell) = (&mut pseudo[..n], &mut cell[..n]);
    for i in 0..n {
        let (x, y) = sobel_at_u8(a, r, b, i);
        let (x, y) = (x as f32, y as f32);
        let q = half_plane_pseudo(x, y);
        pseudo[i] = q;
        // Exact in f32: |gx|, |gy| <= 1020, so gx^2 + gy^2 <= 2_080_800 < 2^24 (and cheaper than
        // the i32 multiply).
        cell[i] = if x * x + y * y > limit { map.cell(q) } else { map.no_vote };
    }
}

/// The vectorised first pass of the cumulative-count kernel: Sobel, the exact integer magnitude
/// test and the folded, packed gradient ([`NO_VOTE_WORD`] for pixels that do not vote).
#[inline(always)]
fn fold_words(above: &[u8], row: &[u8], below: &[u8], limit: i32, words: &mut [u32]) {
    let n = words.len().min(above.len().min(row.len()).min(below.len()).saturating_sub(2));
    let (a, r, b) = (&above[..n + 2], &row[..n + 2], &below[..n + 2]);
    for (i, word) in words[..n].iter_mut().enumerate() {
        let (x, y) = sobel_at_u8(a, r, b, i);
        let m = x as i32 * x as i32 + y as i32 * y as i32;
        *word = if m > limit { fold_half_plane(x, y) } else { NO_VOTE_WORD };
    }
}

/// Errors (never panics) when `frame` is not the size an extractor was planned for, or its buffer
/// does not match its own size.
pub(crate) fn check_frame(what: &str, frame: &GrayFrame, width: usize, height: usize) -> Result<()> {
    if frame.width != width || frame.height != height {
        return Err(Error::data(format!(
            "{what}: frame is {} x {} but the extractor was built for {width} x {height}; resize the frames or build one for this size",
            frame.width, frame.height
        )));
    }
    if frame.data.len() != width * height {
        return Err(Error::data(format!(
            "{what}: frame buffer has {} pixels, expected {width} x {height}",
            frame.data.len()
        )));
    }
    Ok(())
}

/// Writes `counts / sum(counts)` into `out`, all zeros when nothing voted.
pub(crate) fn normalise(what: &str, counts: &[u64], out: &mut [f64]) -> Result<()> {
    if out.len() != counts.len() {
        return Err(Error::data(format!(
            "{what}: output has {} values, the feature has {}",
            out.len(),
            counts.len()
        )));
    }
    let total: u64 = counts.iter().sum();
    let scale = if total == 0 { 0.0 } else { 1.0 / total as f64 };
    for (o, &c) in out.iter_mut().zip(counts) {
        *o = c as f64 * scale;
    }
    Ok(())
}

impl FrameFeature for OrientationHistogram {
    fn dim(&self) -> usize {
        self.cfg.bins
    }

    fn extract(&mut self, frame: &GrayFrame, out: &mut [f64]) -> Result<()> {
        self.counts(frame)?;
        normalise("orientation histogram", &self.counts, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hist(frame: &GrayFrame, bins: usize) -> Vec<f64> {
        let mut h =
            OrientationHistogram::new(OrientationConfig { bins, threshold: 10.0 }, frame.width, frame.height)
                .unwrap();
        let mut out = vec![f64::NAN; bins];
        h.extract(frame, &mut out).unwrap();
        out
    }

    fn draw(w: usize, h: usize, f: impl Fn(usize, usize) -> u8) -> GrayFrame {
        GrayFrame::from_vec(w, h, (0..w * h).map(|i| f(i % w, i / w)).collect())
    }

    /// Every integer gradient an 8-bit frame can produce lands where atan2 puts it.
    #[test]
    fn table_equals_atan2_for_all_integer_gradients() {
        for (bins, range) in [
            (18, AngleRange::HalfPlane),
            (36, AngleRange::HalfPlane),
            (18, AngleRange::FullCircle),
            (36, AngleRange::FullCircle),
        ] {
            let ab = AngleBins::new(bins, range).unwrap();
            let mut bad = 0;
            for gx in -1020i32..=1020 {
                for gy in -1020i32..=1020 {
                    if gx == 0 && gy == 0 {
                        continue;
                    }
                    let fast = ab.bin(gx as f32, gy as f32);
                    let slow = reference_bin(bins, range, gx as f64, gy as f64);
                    if fast != slow {
                        bad += 1;
                        if bad < 5 {
                            eprintln!("{bins} {range:?} gx={gx} gy={gy}: table {fast}, atan2 {slow}");
                        }
                    }
                }
            }
            assert_eq!(bad, 0, "{bins} bins {range:?}");
        }
    }

    #[test]
    fn table_equals_atan2_on_a_sample_for_other_bin_counts() {
        for bins in [1, 2, 3, 5, 7, 90, 180, 360] {
            for range in [AngleRange::HalfPlane, AngleRange::FullCircle] {
                let ab = AngleBins::new(bins, range).unwrap();
                for gx in (-1020i32..=1020).step_by(7) {
                    for gy in -1020i32..=1020 {
                        if gx == 0 && gy == 0 {
                            continue;
                        }
                        let slow = reference_bin(bins, range, gx as f64, gy as f64);
                        assert_eq!(ab.bin(gx as f32, gy as f32), slow, "{bins} {range:?} {gx} {gy}");
                    }
                }
            }
        }
    }

    #[test]
    fn boundary_directions() {
        let ab = AngleBins::new(18, AngleRange::HalfPlane).unwrap();
        assert_eq!(ab.bin(5.0, 0.0), 9); // theta = 0: the bin that begins at 0
        assert_eq!(ab.bin(-5.0, 0.0), 9); // theta = pi folds to 0
        assert_eq!(ab.bin(-5.0, -0.0), 9);
        assert_eq!(ab.bin(0.0, 5.0), 0); // pi/2 folds to -pi/2
        assert_eq!(ab.bin(0.0, -5.0), 0);
        assert_eq!(ab.bin(-0.0, 5.0), 0);
        let full = AngleBins::new(18, AngleRange::FullCircle).unwrap();
        assert_eq!(full.bin(5.0, 0.0), 9);
        assert_eq!(full.bin(-5.0, 0.0), 0); // pi is -pi
        assert_eq!(full.bin(-5.0, -0.0), 0);
        assert_eq!(full.bin(0.0, 5.0), 13); // pi/2
        assert_eq!(full.bin(0.0, -5.0), 4); // -pi/2
        let b36 = AngleBins::new(36, AngleRange::HalfPlane).unwrap();
        assert_eq!(b36.bin(3.0, 3.0), 27); // pi/4 begins bin 27
        assert_eq!(b36.bin(3.0, -3.0), 9); // -pi/4 begins bin 9
    }

    #[test]
    fn squared_limit_matches_sqrt_test() {
        for t in [0.0, 0.5, 1.0, 9.99, 10.0, 10.0001, 33.3, 1442.0, 1443.0, 1e6] {
            let lim = squared_limit(t);
            for m in 0i64..2_100_000 {
                if m % 997 != 0 && (m - (t * t) as i64).abs() > 3 {
                    continue;
                }
                assert_eq!(m > lim as i64, (m as f64).sqrt() > t, "t={t} m={m}");
            }
        }
    }

    #[test]
    fn vertical_edge_lands_in_the_bin_beginning_at_zero() {
        // Dark left, bright right: gx > 0, gy = 0, theta = 0.
        let f = draw(10, 8, |x, _| if x < 5 { 20 } else { 200 });
        let h = hist(&f, 18);
        assert_eq!(h[9], 1.0);
        // Bright left: theta = pi, folded to 0, the same bin.
        let f = draw(10, 8, |x, _| if x < 5 { 200 } else { 20 });
        assert_eq!(hist(&f, 18)[9], 1.0);
        assert_eq!(hist(&f, 36)[18], 1.0);
    }

    #[test]
    fn horizontal_edge_lands_in_bin_zero() {
        // Bright below: gy > 0, gx = 0, theta = pi/2, folded to -pi/2.
        let f = draw(9, 10, |_, y| if y < 5 { 10 } else { 250 });
        assert_eq!(hist(&f, 18)[0], 1.0);
        let f = draw(9, 10, |_, y| if y < 5 { 250 } else { 10 });
        assert_eq!(hist(&f, 36)[0], 1.0);
    }

    #[test]
    fn diagonal_edges() {
        // Brightness grows with x + y: gradient along (1, 1), theta = pi/4.
        let f = draw(12, 12, |x, y| if x + y < 11 { 0 } else { 200 });
        let h = hist(&f, 36);
        assert_eq!(h[27], 1.0, "{h:?}");
        let h = hist(&f, 18); // pi/4 is inside the bin [40, 50) degrees: bin 13
        assert_eq!(h[13], 1.0, "{h:?}");
        // Brightness grows with x - y: theta = -pi/4, the bin beginning at -45 degrees.
        let f = draw(12, 12, |x, y| if x < y { 0 } else { 200 });
        let h = hist(&f, 36);
        assert_eq!(h[9], 1.0, "{h:?}");
    }

    #[test]
    fn flat_and_tiny_frames_give_zeros_not_nan() {
        let f = draw(10, 10, |_, _| 77);
        assert!(hist(&f, 18).iter().all(|&v| v == 0.0));
        for (w, h) in [(1, 1), (2, 5), (5, 2), (1, 9)] {
            let f = draw(w, h, |x, y| (x * 100 + y * 50) as u8);
            assert!(hist(&f, 18).iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn sums_to_one_and_counts_interior_votes() {
        let f = draw(20, 15, |x, y| ((x * 37 + y * 91 + x * y) % 256) as u8);
        let mut e = OrientationHistogram::new(OrientationConfig::default(), 20, 15).unwrap();
        let total: u64 = e.counts(&f).unwrap().iter().sum();
        assert!(total > 0 && total <= 18 * 13);
        let mut out = vec![0.0; 18];
        e.extract(&f, &mut out).unwrap();
        assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn wrong_size_is_an_error() {
        let mut e = OrientationHistogram::new(OrientationConfig::default(), 10, 10).unwrap();
        let mut out = vec![0.0; 18];
        assert!(e.extract(&GrayFrame::new(10, 11), &mut out).is_err());
        assert!(e.extract(&GrayFrame::new(10, 10), &mut [0.0; 17]).is_err());
        let bad = GrayFrame { width: 10, height: 10, data: vec![0; 99] };
        assert!(e.extract(&bad, &mut out).is_err());
    }

    #[test]
    fn bad_configs_are_errors() {
        for (bins, threshold) in [(0, 10.0), (361, 10.0), (18, -1.0), (18, f64::NAN), (18, f64::INFINITY)] {
            let cfg = OrientationConfig { bins, threshold };
            assert!(cfg.validate().is_err(), "{cfg:?}");
            assert!(OrientationHistogram::new(cfg, 10, 10).is_err());
        }
        assert!(OrientationHistogram::new(OrientationConfig::default(), 0, 10).is_err());
        assert!(OrientationHistogram::new(OrientationConfig::default(), 10, 0).is_err());
        assert!(OrientationHistogram::new(OrientationConfig { bins: 36, threshold: 0.0 }, 1, 1).is_ok());
    }

    /// The integer boundary directions put every 8-bit gradient where atan2 does.
    #[test]
    fn cross_bins_equal_atan2_for_all_integer_gradients() {
        for bins in [18, 36] {
            let cb = CrossBins::new(bins).unwrap();
            let mut bad = 0;
            for gx in -1020i16..=1020 {
                for gy in -1020i16..=1020 {
                    if gx == 0 && gy == 0 {
                        continue;
                    }
                    let fast = cb.bin(gx, gy);
                    let slow = reference_bin(bins, AngleRange::HalfPlane, gx as f64, gy as f64);
                    if fast != slow {
                        bad += 1;
                        if bad < 5 {
                            eprintln!("{bins} gx={gx} gy={gy}: cross {fast}, atan2 {slow}");
                        }
                    }
                }
            }
            assert_eq!(bad, 0, "{bins} bins");
        }
    }

    #[test]
    fn cross_bins_equal_atan2_on_a_sample_for_other_bin_counts() {
        for bins in [1, 2, 3, 4, 5, 7, 12, 24, 30] {
            let cb = CrossBins::new(bins).unwrap();
            assert_eq!(cb.bins(), bins);
            for gx in (-1020i16..=1020).step_by(5) {
                for gy in -1020i16..=1020 {
                    if gx == 0 && gy == 0 {
                        continue;
                    }
                    let slow = reference_bin(bins, AngleRange::HalfPlane, gx as f64, gy as f64);
                    assert_eq!(cb.bin(gx, gy), slow, "{bins} {gx} {gy}");
                }
            }
        }
    }

    #[test]
    fn cross_kernel_equals_its_scalar_twin() {
        if !has_avx2() {
            return;
        }
        let cb = CrossBins::new(18).unwrap();
        let mut s = 12345u64;
        let mut words: Vec<u32> = (0..8 * 8195)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let (gx, gy) = (((s >> 33) % 2041) as i16 - 1020, ((s >> 45) % 2041) as i16 - 1020);
                fold_half_plane(gx, gy)
            })
            .collect();
        words[3] = NO_VOTE_WORD;
        words[100] = NO_VOTE_WORD;
        let (mut a, mut b) = (vec![0; 17], vec![0; 17]);
        let sa = count_cross_scalar(&cb.coef, &words, &mut a);
        // SAFETY: AVX2 was detected above.
        let sb = unsafe { count_cross_avx2(&cb.coef, &words, &mut b) };
        assert_eq!((sa, &a), (sb, &b));
        assert_eq!(sa, 2);
    }

    /// The cumulative-count path and the table path give the same counts on random frames.
    #[test]
    fn cross_path_equals_table_path() {
        let mut s = 99u64;
        for (w, h) in [(3, 3), (4, 5), (11, 9), (37, 23), (150, 140)] {
            let data: Vec<u8> = (0..w * h)
                .map(|i| {
                    s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    // Some flat runs so that small gradients and exact boundaries occur.
                    if i % 7 < 3 { 128 } else { (s >> 56) as u8 }
                })
                .collect();
            let f = GrayFrame::from_vec(w, h, data);
            for bins in [1, 18, 36] {
                for threshold in [0.0, 1.0, 10.0, 33.3, 2000.0] {
                    let cfg = OrientationConfig { bins, threshold };
                    let mut fast = OrientationHistogram::new(cfg.clone(), w, h).unwrap();
                    let mut table = OrientationHistogram::new(cfg, w, h).unwrap();
                    table.cross = None;
                    let want = table.counts(&f).unwrap().to_vec();
                    assert_eq!(fast.counts(&f).unwrap(), &want[..], "{w}x{h} {bins} {threshold}");
                }
            }
        }
    }
}
