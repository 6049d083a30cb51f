//! System A's orientation histogram (see DESIGN.md, "Orientation histogram").
//!
//! Per frame: 3x3 Sobel gx, gy at interior pixels; a pixel votes when its gradient magnitude is
//! above the threshold; its direction theta = atan2(gy, gx) is folded into [-pi/2, pi/2) (opposite
//! edge directions share a bin, as the authors have it) and lands in bin
//! `k = floor((theta + pi/2) / (pi/B) + 1e-9)`; the histogram is normalised to sum 1.
//!
//! The per-pixel atan2 is replaced by [`AngleBins`] (in [`super::bins`], shared with the Fourier
//! histogram), which finds the same bin from a monotone
//! "pseudo-angle" and a small table. It is exact for the integer gradients of 8-bit frames: a unit
//! test checks every possible (gx, gy) against the atan2 convention.

use serde::{Deserialize, Serialize};

use crate::frame::GrayFrame;
use crate::{Error, Result};

use super::FrameFeature;
use super::bins::{
    AngleBins, AngleRange, MAX_BINS, STRIP, Votes, check_bins, check_frame, check_threshold,
    half_plane_pseudo, mask_seams, normalise, reference_bin, row_cells, strips,
};
use super::sobel::sobel_at_u8;
use crate::util::cpu::has_avx2;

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

/// The bin boundaries of the half-plane histogram as integer directions, for the cumulative-count
/// kernel: a folded 8-bit gradient (u, v) (see `fold_half_plane`) lies in bin `k` or above exactly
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
            |k: usize, u: i32, v: i32| reference_bin(bins, AngleRange::Half, u as f64, v as f64) >= k;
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

    #[cfg(test)]
    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.coef.len() + 1
    }

    #[cfg(test)]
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

#[cfg(test)]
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
        let angles = AngleBins::new(cfg.bins, AngleRange::Half)?;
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
            row_cells(map, (a, r, b), limit, half_plane_pseudo, pseudo, cell);
            mask_seams(cell, w, rows, map.no_vote);
            votes.add_row(angles, cell, pseudo, |i| {
                let (gx, gy) = sobel_at_u8(a, r, b, i);
                (gx as f32, gy as f32)
            });
        }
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
    use super::super::bins::mismatches_with_atan2;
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
            let bad = mismatches_with_atan2(bins, AngleRange::Half, |gx, gy| cb.bin(gx, gy));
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
                    let slow = reference_bin(bins, AngleRange::Half, gx as f64, gy as f64);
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
