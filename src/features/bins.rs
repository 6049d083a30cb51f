//! The binning machinery both angle histograms share (the orientation histogram of System A and
//! the Fourier angle histogram of System B): the bin conventions ([`AngleRange`]), the exact
//! atan2-free bin lookup ([`AngleBins`]), the vote counters, the strip iteration of the hot loops,
//! and the checks and normalisation of their inputs and outputs.

use serde::{Deserialize, Serialize};

use super::sobel::SobelPixel;
use crate::frame::GrayFrame;
use crate::{Error, Result};

/// The largest number of bins accepted (one-degree bins over the half-plane, half-degree over the
/// full circle); beyond that the histogram is noise and the binning table would grow.
pub const MAX_BINS: usize = 360;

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

/// Which directions a histogram's bins cover, from its first bin's start to its last bin's end;
/// the report draws a polar figure over the same range (serialised as `"half"` / `"full"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleRange {
    /// [-pi, pi): directed angles, atan2 with pi taken as -pi, bin
    /// `floor((theta + pi) / (2 pi/B) + 1e-9)` (System B's Fourier path).
    Full,
    /// [-pi/2, pi/2): axial orientations, atan2 folded by pi (a direction and its opposite are one
    /// bin), bin `floor((theta + pi/2) / (pi/B) + 1e-9)` (System A).
    Half,
}

impl AngleRange {
    /// The range's start and end in radians.
    pub fn bounds(self) -> (f64, f64) {
        use std::f64::consts::{FRAC_PI_2, PI};
        match self {
            AngleRange::Full => (-PI, PI),
            AngleRange::Half => (-FRAC_PI_2, FRAC_PI_2),
        }
    }

    fn start_and_width(self) -> (f64, f64) {
        match self {
            AngleRange::Half => (-std::f64::consts::FRAC_PI_2, std::f64::consts::PI),
            AngleRange::Full => (-std::f64::consts::PI, std::f64::consts::TAU),
        }
    }

    /// Range of the pseudo-angle: [-1, 1) for the half-plane, [-2, 2) for the full circle.
    fn pseudo_lo_and_width(self) -> (f64, f64) {
        match self {
            AngleRange::Half => (-1.0, 2.0),
            AngleRange::Full => (-2.0, 4.0),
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

    #[cfg(test)]
    /// The bin of direction (gx, gy); (0, 0) gives some bin, so test the magnitude first.
    #[inline]
    pub fn bin(&self, gx: f32, gy: f32) -> usize {
        let p = self.pseudo(gx, gy);
        self.bin_of_cell(self.cell(p), p, gx, gy)
    }

    #[cfg(test)]
    /// The pseudo-angle of (gx, gy), monotone in theta over the range; finite for every input
    /// that is finite (0 for (0, 0)).
    #[inline]
    pub fn pseudo(&self, gx: f32, gy: f32) -> f32 {
        match self.range {
            AngleRange::Half => half_plane_pseudo(gx, gy),
            AngleRange::Full => full_circle_pseudo(gx, gy),
        }
    }

    #[cfg(test)]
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

    #[cfg(test)]
    /// The bin of direction (gx, gy) with pseudo-angle `p` in table cell `cell` (from
    /// [`cell`](Self::cell), or the no-vote cell `cells`, for which it gives `bins`).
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
        AngleRange::Half => {
            let n = if gx > 0.0 {
                gy
            } else if gx < 0.0 {
                -gy
            } else {
                -gy.abs()
            };
            n / d
        }
        AngleRange::Full => {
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
        AngleRange::Half => {
            if theta >= FRAC_PI_2 {
                theta -= PI;
            } else if theta < -FRAC_PI_2 {
                theta += PI;
            }
            ((theta + FRAC_PI_2) / (PI / bins as f64) + 1e-9).floor()
        }
        AngleRange::Full => {
            if theta >= PI {
                theta -= TAU;
            }
            ((theta + PI) / (TAU / bins as f64) + 1e-9).floor()
        }
    };
    (k.max(0.0) as usize).min(bins - 1)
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

/// Rows per strip of the hot loops.
pub(crate) const STRIP: usize = 8;

/// Strips of up to [`STRIP`] interior rows of a `w x h` image (`w, h >= 3`), as
/// `(above, row, below, rows)`. A strip is one contiguous run of the centre pixels from column 1
/// of its first row to column w-2 of its last (`rows * w - 2` pixels), so the vectorised loop runs
/// long and has one remainder per strip, not per row; the `2 (rows - 1)` border pixels it crosses
/// between rows get gradients that wrap around and must be masked ([`mask_seams`]).
/// `above`, `row`, `below` are the runs shifted by one row up, none, down, each starting one
/// pixel left, as [`sobel_at_u8`](super::sobel::sobel_at_u8) and
/// [`sobel_at_f32`](super::sobel::sobel_at_f32) take them. An iterator, not a closure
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

/// The vectorised pass over one strip of either histogram: per interior pixel the Sobel gradient,
/// the magnitude test `gx^2 + gy^2 > limit` in f32, the pseudo-angle by `angle` and its table cell
/// (the no-vote cell where the magnitude is not above the limit). Takes the map by value and plain
/// slices so nothing in the loop can alias; inlined, with `angle`, into each caller's
/// target-feature function.
///
/// For 8-bit frames the f32 test is exact: |gx|, |gy| <= 1020, so gx^2 + gy^2 <= 2_080_800 < 2^24
/// (and cheaper than the i32 multiply).
#[inline(always)]
pub(crate) fn row_cells<T: SobelPixel>(
    map: CellMap,
    (above, row, below): (&[T], &[T], &[T]),
    limit: f32,
    angle: impl Fn(f32, f32) -> f32,
    pseudo: &mut [f32],
    cell: &mut [u32],
) {
    let n = pseudo.len().min(cell.len()).min(above.len().min(row.len()).min(below.len()).saturating_sub(2));
    let (a, r, b) = (&above[..n + 2], &row[..n + 2], &below[..n + 2]);
    let (pseudo, cell) = (&mut pseudo[..n], &mut cell[..n]);
    for i in 0..n {
        let (x, y) = T::sobel_at(a, r, b, i);
        let (x, y): (f32, f32) = (x.into(), y.into());
        let q = angle(x, y);
        pseudo[i] = q;
        cell[i] = if x * x + y * y > limit { map.cell(q) } else { map.no_vote };
    }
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

/// The number of 8-bit gradients (every (gx, gy) in [-1020, 1020]^2 but (0, 0)) that `fast`
/// puts in another bin than [`reference_bin`] does, printing the first few.
#[cfg(test)]
pub(crate) fn mismatches_with_atan2(
    bins: usize,
    range: AngleRange,
    fast: impl Fn(i16, i16) -> usize,
) -> usize {
    let mut bad = 0;
    for gx in -1020i16..=1020 {
        for gy in -1020i16..=1020 {
            if gx == 0 && gy == 0 {
                continue;
            }
            let (f, slow) = (fast(gx, gy), reference_bin(bins, range, gx as f64, gy as f64));
            if f != slow {
                bad += 1;
                if bad < 5 {
                    eprintln!("{bins} bins {range:?} gx={gx} gy={gy}: fast {f}, atan2 {slow}");
                }
            }
        }
    }
    bad
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every integer gradient an 8-bit frame can produce lands where atan2 puts it.
    #[test]
    fn table_equals_atan2_for_all_integer_gradients() {
        for (bins, range) in
            [(18, AngleRange::Half), (36, AngleRange::Half), (18, AngleRange::Full), (36, AngleRange::Full)]
        {
            let ab = AngleBins::new(bins, range).unwrap();
            let bad = mismatches_with_atan2(bins, range, |gx, gy| ab.bin(gx as f32, gy as f32));
            assert_eq!(bad, 0, "{bins} bins {range:?}");
        }
    }

    #[test]
    fn table_equals_atan2_on_a_sample_for_other_bin_counts() {
        for bins in [1, 2, 3, 5, 7, 90, 180, 360] {
            for range in [AngleRange::Half, AngleRange::Full] {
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
        let ab = AngleBins::new(18, AngleRange::Half).unwrap();
        assert_eq!(ab.bin(5.0, 0.0), 9); // theta = 0: the bin that begins at 0
        assert_eq!(ab.bin(-5.0, 0.0), 9); // theta = pi folds to 0
        assert_eq!(ab.bin(-5.0, -0.0), 9);
        assert_eq!(ab.bin(0.0, 5.0), 0); // pi/2 folds to -pi/2
        assert_eq!(ab.bin(0.0, -5.0), 0);
        assert_eq!(ab.bin(-0.0, 5.0), 0);
        let full = AngleBins::new(18, AngleRange::Full).unwrap();
        assert_eq!(full.bin(5.0, 0.0), 9);
        assert_eq!(full.bin(-5.0, 0.0), 0); // pi is -pi
        assert_eq!(full.bin(-5.0, -0.0), 0);
        assert_eq!(full.bin(0.0, 5.0), 13); // pi/2
        assert_eq!(full.bin(0.0, -5.0), 4); // -pi/2
        let b36 = AngleBins::new(36, AngleRange::Half).unwrap();
        assert_eq!(b36.bin(3.0, 3.0), 27); // pi/4 begins bin 27
        assert_eq!(b36.bin(3.0, -3.0), 9); // -pi/4 begins bin 9
    }
}
