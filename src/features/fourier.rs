//! System B's Fourier-filtered angle histogram (see DESIGN.md, "Fourier path").
//!
//! Following the padded DFT filtering of Gonzalez & Woods: an M x N frame (rows x columns) is
//! zero-padded at the bottom and right to P x Q = 2M x 2N, transformed, multiplied by a real
//! transfer function H laid on the UNcentred DFT grid (frequency u > P/2 stands for u - P, v
//! likewise), transformed back; the real part's top-left M x N is the filtered frame
//! ([`FourierFilter`]). Its Sobel gradients then vote into an atan2 histogram over [-pi, pi)
//! ([`FourierHistogram`]).
//!
//! Speed comes from the structure, not from approximation: the general route uses real row FFTs
//! and skips the all-zero padded rows; the Gaussian low-pass, whose transfer function is separable, filters
//! columns then rows, two real signals per complex FFT (see `Separable` for why that is exact).
//! The angle histogram replaces atan2 with the exact table of the orientation histogram. Plans, H
//! (with the FFT scale folded in) and every buffer are made in `new`.

use rustfft::num_complex::Complex32;
use serde::{Deserialize, Serialize};

use crate::frame::GrayFrame;
use crate::util::cpu::has_avx2;
use crate::util::fft2d::{ComplexFft2Plans, Fft2Plans};
use crate::{Error, Result};

use super::FrameFeature;
use super::bins::{
    AngleBins, AngleRange, STRIP, Votes, check_bins, check_frame, check_threshold, full_circle_pseudo,
    mask_seams, normalise, row_cells, strips,
};
use super::sobel::sobel_at_f32;

/// The shape of a low- or high-pass transfer function.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum FilterShape {
    /// 1 inside D <= D0, 0 outside.
    Ideal,
    /// 1 / (1 + (D/D0)^(2n)).
    Butterworth {
        /// The order n (at least 1).
        order: u32,
    },
    /// exp(-D^2 / (2 D0^2)).
    Gaussian,
}

impl FilterShape {
    /// The low-pass value at distance `d` from the origin, cutoff `d0`.
    fn low(self, d: f64, d0: f64) -> f64 {
        match self {
            FilterShape::Ideal => {
                if d <= d0 {
                    1.0
                } else {
                    0.0
                }
            }
            // powf, not powi: the exponent 2n may exceed i32; inf gives 0, never NaN.
            FilterShape::Butterworth { order } => 1.0 / (1.0 + (d / d0).powf(2.0 * order as f64)),
            FilterShape::Gaussian => (-(d * d) / (2.0 * d0 * d0)).exp(),
        }
    }
}

/// The frequency-domain filter applied to the zero-padded frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "pass", rename_all = "snake_case")]
pub enum FilterConfig {
    /// Keep frequencies within `cutoff` (D0, in DFT samples of the padded grid).
    Low {
        /// Ideal, Butterworth or Gaussian.
        shape: FilterShape,
        /// D0 > 0.
        cutoff: f64,
    },
    /// 1 - the low-pass of the same shape and cutoff.
    High {
        /// Ideal, Butterworth or Gaussian.
        shape: FilterShape,
        /// D0 > 0.
        cutoff: f64,
    },
    /// Zero discs of `radius` around each (u, v) centre and its mirror (-u, -v).
    Notch {
        /// (u, v) = (row frequency, column frequency) on the padded grid; wrapped, so -3 and P-3
        /// are the same.
        centres: Vec<[i64; 2]>,
        /// Disc radius > 0: a frequency at wrapped distance <= radius is removed.
        radius: f64,
    },
}

impl Default for FilterConfig {
    /// Gaussian low-pass, D0 = 35 (a quarter of 140, as the peer benchmark uses).
    fn default() -> Self {
        FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 35.0 }
    }
}

impl FilterConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        match self {
            FilterConfig::Low { shape, cutoff } | FilterConfig::High { shape, cutoff } => {
                if !(cutoff.is_finite() && *cutoff > 0.0) {
                    return Err(Error::config(format!(
                        "fourier filter: cutoff is {cutoff}, it must be a finite distance > 0 in DFT samples (35 suits 150x140 frames)"
                    )));
                }
                if let FilterShape::Butterworth { order: 0 } = shape {
                    return Err(Error::config(
                        "fourier filter: Butterworth order must be at least 1 (2 is usual)",
                    ));
                }
            }
            FilterConfig::Notch { centres, radius } => {
                if centres.is_empty() {
                    return Err(Error::config(
                        "fourier filter: a notch filter needs at least one [u, v] centre",
                    ));
                }
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(Error::config(format!(
                        "fourier filter: notch radius is {radius}, it must be a finite distance > 0 in DFT samples"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The transfer function H on the uncentred `p` x `q` grid, row-major (`h[u * q + v]`).
    /// Symmetric: H(u, v) = H(-u, -v), so a real image stays real.
    pub fn transfer(&self, p: usize, q: usize) -> Vec<f64> {
        // Signed frequency of index i on an n-point grid.
        let signed = |i: usize, n: usize| {
            if i <= n / 2 { i as f64 } else { i as f64 - n as f64 }
        };
        // Distance between indices on an n-point ring.
        let ring = |a: i64, b: i64, n: usize| {
            let d = (a - b).rem_euclid(n as i64);
            d.min(n as i64 - d) as f64
        };
        let mut h = vec![0.0; p * q];
        for u in 0..p {
            for v in 0..q {
                let (fu, fv) = (signed(u, p), signed(v, q));
                let d = (fu * fu + fv * fv).sqrt();
                h[u * q + v] = match self {
                    FilterConfig::Low { shape, cutoff } => shape.low(d, *cutoff),
                    FilterConfig::High { shape, cutoff } => 1.0 - shape.low(d, *cutoff),
                    FilterConfig::Notch { centres, radius } => {
                        let hit = centres.iter().any(|&[cu, cv]| {
                            [1, -1].iter().any(|&s| {
                                let du = ring(u as i64, s * cu, p);
                                let dv = ring(v as i64, s * cv, q);
                                (du * du + dv * dv).sqrt() <= *radius
                            })
                        });
                        if hit { 0.0 } else { 1.0 }
                    }
                };
            }
        }
        h
    }
}

/// Parameters of the Fourier-filtered angle histogram.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FourierConfig {
    /// Number of bins over [-pi, pi): 18 (default) or 36.
    pub bins: usize,
    /// Only pixels whose gradient magnitude is above this vote (default 10).
    pub threshold: f64,
    /// The filter.
    pub filter: FilterConfig,
}

impl Default for FourierConfig {
    fn default() -> Self {
        FourierConfig { bins: 18, threshold: 10.0, filter: FilterConfig::default() }
    }
}

impl FourierConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        check_bins("fourier histogram", self.bins)?;
        check_threshold("fourier histogram", self.threshold)?;
        self.filter.validate()
    }
}

fn fft_error(e: impl std::fmt::Display) -> Error {
    Error::data(format!("fourier filter: FFT failed: {e}"))
}

/// Rows per block of the transposes (8 complex f32 = one 64-byte cache line).
const BLOCK: usize = 8;

/// The padded-DFT filter for one frame size: `apply` gives the filtered M x N image.
///
/// A Gaussian low-pass takes a faster route to the same result (`Separable`); every other filter
/// the general 2-D route (`Dft2`).
pub struct FourierFilter {
    width: usize,
    height: usize,
    route: Route,
    out: Vec<f32>,
}

enum Route {
    Dft2(Box<Dft2>),
    Separable(Box<Separable>),
}

impl FourierFilter {
    /// Validates `filter` and plans for `width` x `height` frames.
    pub fn new(filter: &FilterConfig, width: usize, height: usize) -> Result<Self> {
        filter.validate()?;
        if width < 1 || height < 1 {
            return Err(Error::config(format!(
                "fourier filter: frame size {width} x {height} is empty; width and height must be at least 1"
            )));
        }
        let route = match *filter {
            // Not the high-pass: f - low(f) is exact in exact arithmetic, but in f32 it cancels
            // when the low-pass keeps almost everything (a large D0), losing the 1e-4 accuracy
            // that H_high = 1 - H computed in f64 keeps.
            FilterConfig::Low { shape: FilterShape::Gaussian, cutoff } => {
                Route::Separable(Box::new(Separable::new(cutoff, width, height)))
            }
            _ => Route::Dft2(Box::new(Dft2::new(filter, width, height))),
        };
        Ok(FourierFilter { width, height, route, out: vec![0.0; width * height] })
    }

    /// Frame width N.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Frame height M.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Filters `frame`; returns the filtered image, row-major `height x width`, valid until the
    /// next call. Errors when the frame is not the planned size.
    pub fn apply(&mut self, frame: &GrayFrame) -> Result<&[f32]> {
        check_frame("fourier filter", frame, self.width, self.height)?;
        let (m, n) = (self.height, self.width);
        match &mut self.route {
            Route::Dft2(d) => d.apply(&frame.data, m, n, &mut self.out)?,
            Route::Separable(s) => s.apply(&frame.data, m, n, &mut self.out),
        }
        Ok(&self.out)
    }

    /// The last filtered image (zeros before the first [`apply`](Self::apply)).
    pub fn filtered(&self) -> &[f32] {
        &self.out
    }
}

/// The general route: 2-D DFT of the padded frame, product with H, inverse, crop.
///
/// The padded frame is real, so each of its M non-zero rows needs one real FFT of length Q giving
/// N + 1 columns of the half spectrum (the other half is their conjugate mirror, and H is
/// symmetric, so it stays so after filtering); the N + 1 columns take one complex FFT each way;
/// only the M rows that survive the crop are inverted back to real.
struct Dft2 {
    /// Padded height P = 2M: the length of every column transform.
    p: usize,
    /// Real row transforms of length Q, complex column transforms of length P.
    plans: Fft2Plans,
    /// H on the half spectrum, column-major like `cols` (`h[v * p + u]`), scaled by 1/(PQ).
    h: Vec<f32>,
    row_real: Vec<f32>,
    /// Half spectra of BLOCK rows, row-major.
    block: Vec<Complex32>,
    /// The N + 1 half-spectrum columns of length P, each contiguous for the column FFTs.
    cols: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

impl Dft2 {
    fn new(filter: &FilterConfig, width: usize, height: usize) -> Self {
        let (p, q) = (2 * height, 2 * width);
        let half = width + 1; // q / 2 + 1
        let plans = Fft2Plans::new(q, p);
        let scratch_len = plans.scratch_len();
        let full = filter.transfer(p, q);
        let scale = 1.0 / (p * q) as f64;
        let mut h = vec![0.0f32; half * p];
        for v in 0..half {
            for u in 0..p {
                h[v * p + u] = (full[u * q + v] * scale) as f32;
            }
        }
        Dft2 {
            p,
            plans,
            h,
            row_real: vec![0.0; q],
            block: vec![Complex32::new(0.0, 0.0); BLOCK * half],
            cols: vec![Complex32::new(0.0, 0.0); half * p],
            scratch: vec![Complex32::new(0.0, 0.0); scratch_len],
        }
    }

    fn apply(&mut self, data: &[u8], m: usize, n: usize, out: &mut [f32]) -> Result<()> {
        let p = self.p;
        let half = n + 1;
        // Rows: only the M non-zero rows of the padded frame need a transform. They go through in
        // blocks so that the transpose into columns writes whole cache lines.
        for y0 in (0..m).step_by(BLOCK) {
            let rows = BLOCK.min(m - y0);
            for r in 0..rows {
                let y = y0 + r;
                let src = &data[y * n..(y + 1) * n];
                for (d, &s) in self.row_real[..n].iter_mut().zip(src) {
                    *d = s as f32;
                }
                // realfft uses its input as scratch, so the padding is restored every row.
                self.row_real[n..].fill(0.0);
                let spec = &mut self.block[r * half..(r + 1) * half];
                self.plans
                    .row_fwd
                    .process_with_scratch(&mut self.row_real, spec, &mut self.scratch)
                    .map_err(fft_error)?;
            }
            for v in 0..half {
                let col = &mut self.cols[v * p + y0..v * p + y0 + rows];
                for (r, c) in col.iter_mut().enumerate() {
                    *c = self.block[r * half + v];
                }
            }
        }
        for v in 0..half {
            self.cols[v * p + m..(v + 1) * p].fill(Complex32::new(0.0, 0.0));
        }
        // Columns: forward, filter, inverse (rustfft runs all N + 1 of them in one call).
        self.plans.cols.fwd.process_with_scratch(&mut self.cols, &mut self.scratch);
        for (c, &h) in self.cols.iter_mut().zip(&self.h) {
            *c *= h;
        }
        self.plans.cols.inv.process_with_scratch(&mut self.cols, &mut self.scratch);
        // Rows back to real: only the M rows of the crop, and of each only its first N samples.
        for y0 in (0..m).step_by(BLOCK) {
            let rows = BLOCK.min(m - y0);
            for v in 0..half {
                let col = &self.cols[v * p + y0..v * p + y0 + rows];
                for (r, &c) in col.iter().enumerate() {
                    self.block[r * half + v] = c;
                }
            }
            for r in 0..rows {
                let y = y0 + r;
                let spec = &mut self.block[r * half..(r + 1) * half];
                // The DC and Nyquist columns are real in exact arithmetic; drop the rounding
                // residue (taking the real part, as real(IFFT) does).
                spec[0].im = 0.0;
                spec[half - 1].im = 0.0;
                self.plans
                    .row_inv
                    .process_with_scratch(spec, &mut self.row_real, &mut self.scratch)
                    .map_err(fft_error)?;
                out[y * n..(y + 1) * n].copy_from_slice(&self.row_real[..n]);
            }
        }
        Ok(())
    }
}

/// The Gaussian route: the same padded-DFT filter as [`Dft2`] in exact arithmetic, in about 2/3
/// of the FFT work.
///
/// Why it is the same: on the uncentred grid the Gaussian transfer function is separable,
/// H(u, v) = exp(-(u'^2 + v'^2) / (2 D0^2)) = h_P(u) h_Q(v), and the 2-D DFT is the column DFT
/// followed by the row DFT, so IDFT2(H . DFT2(x)) is the 1-D filter h_P along every column of the
/// padded frame followed by h_Q along every row. The padded columns x >= N are zero and stay zero
/// under the column filter, so each row's input is its first N filtered values padded with zeros;
/// the rows y >= M are cropped away and never computed.
///
/// Why two at a time: h_P is real and symmetric (h_P(u) = h_P(-u)), so the 1-D filter maps real
/// signals to real signals and is linear over the reals: filtering a + i b gives
/// filt(a) + i filt(b). Two columns (then two rows) go through one complex FFT pair, with no
/// real-FFT pre- and post-processing.
struct Separable {
    p: usize,
    q: usize,
    /// Complex row transforms of length Q, column transforms of length P.
    plans: ComplexFft2Plans,
    /// h_P(u) / P and h_Q(v) / Q (rustfft does not normalise).
    hp: Vec<f32>,
    hq: Vec<f32>,
    /// ceil(N/2) column pairs of length P (column 2j in re, 2j+1 in im).
    cols: Vec<Complex32>,
    /// ceil(M/2) row pairs of length Q (row 2i in re, 2i+1 in im).
    rows: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

impl Separable {
    fn new(cutoff: f64, width: usize, height: usize) -> Self {
        let (p, q) = (2 * height, 2 * width);
        let plans = ComplexFft2Plans::new(q, p);
        let scratch_len = plans.scratch_len();
        // The same h as FilterConfig::transfer on one axis (its u' wrap, its exp of d^2).
        let axis = |len: usize| -> Vec<f32> {
            (0..len)
                .map(|i| {
                    let f = if i <= len / 2 { i as f64 } else { i as f64 - len as f64 };
                    ((-(f * f) / (2.0 * cutoff * cutoff)).exp() / len as f64) as f32
                })
                .collect()
        };
        let zero = Complex32::new(0.0, 0.0);
        Separable {
            p,
            q,
            plans,
            hp: axis(p),
            hq: axis(q),
            cols: vec![zero; width.div_ceil(2) * p],
            rows: vec![zero; height.div_ceil(2) * q],
            scratch: vec![zero; scratch_len],
        }
    }

    fn apply(&mut self, data: &[u8], m: usize, n: usize, out: &mut [f32]) {
        let (p, q) = (self.p, self.q);
        let zero = Complex32::new(0.0, 0.0);
        // Column pairs of the padded frame: rows y < M from the frame, the rest zeros.
        for (j, col) in self.cols.chunks_exact_mut(p).enumerate() {
            let (x, two) = (2 * j, 2 * j + 1 < n);
            for (y, c) in col[..m].iter_mut().enumerate() {
                let row = &data[y * n..(y + 1) * n];
                *c = Complex32::new(row[x] as f32, if two { row[x + 1] as f32 } else { 0.0 });
            }
            col[m..].fill(zero);
        }
        self.plans.cols.fwd.process_with_scratch(&mut self.cols, &mut self.scratch);
        for col in self.cols.chunks_exact_mut(p) {
            for (c, &h) in col.iter_mut().zip(&self.hp) {
                *c *= h;
            }
        }
        self.plans.cols.inv.process_with_scratch(&mut self.cols, &mut self.scratch);
        // Row pairs of the column-filtered frame (rows y < M only, columns x >= N are zero).
        for (i, row) in self.rows.chunks_exact_mut(q).enumerate() {
            let (y, two) = (2 * i, 2 * i + 1 < m);
            for (x, r) in row[..n].iter_mut().enumerate() {
                let c = &self.cols[(x / 2) * p + y..];
                let part = |z: Complex32| if x % 2 == 0 { z.re } else { z.im };
                *r = Complex32::new(part(c[0]), if two { part(c[1]) } else { 0.0 });
            }
            row[n..].fill(zero);
        }
        self.plans.rows.fwd.process_with_scratch(&mut self.rows, &mut self.scratch);
        for row in self.rows.chunks_exact_mut(q) {
            for (r, &h) in row.iter_mut().zip(&self.hq) {
                *r *= h;
            }
        }
        self.plans.rows.inv.process_with_scratch(&mut self.rows, &mut self.scratch);
        for (y, o) in out.chunks_exact_mut(n).enumerate() {
            let r = &self.rows[(y / 2) * q..(y / 2) * q + n];
            if y % 2 == 0 {
                for (o, z) in o.iter_mut().zip(r) {
                    *o = z.re;
                }
            } else {
                for (o, z) in o.iter_mut().zip(r) {
                    *o = z.im;
                }
            }
        }
    }
}

/// Counts gradient directions of `f32` images over [-pi, pi) (the second half of System B's
/// feature), with buffers for one image width.
///
/// As in the orientation histogram, one pass over the rows: Sobel, magnitude test, pseudo-angle
/// and table cell in a vectorised loop (AVX2 when available; the same IEEE operations in the same
/// order, so the same bits), then the table lookup and count.
pub struct AngleHistogram {
    angles: AngleBins,
    /// threshold^2: votes when gx^2 + gy^2 > limit (in f32, so equal to the sqrt test up to
    /// rounding).
    limit: f32,
    width: usize,
    pseudo: Vec<f32>,
    cell: Vec<u32>,
    votes: Votes,
    counts: Vec<u64>,
    avx2: bool,
}

impl AngleHistogram {
    /// Plans for `bins` bins and images `width` wide; `threshold` as in [`FourierConfig`].
    pub fn new(bins: usize, threshold: f64, width: usize) -> Result<Self> {
        check_bins("angle histogram", bins)?;
        check_threshold("angle histogram", threshold)?;
        let n = STRIP * width;
        Ok(AngleHistogram {
            angles: AngleBins::new(bins, AngleRange::Full)?,
            limit: (threshold * threshold) as f32,
            width,
            pseudo: vec![0.0; n],
            cell: vec![0; n],
            votes: Votes::new(),
            counts: vec![0; bins],
            avx2: has_avx2(),
        })
    }

    /// Vote counts per bin of the interior Sobel gradients of `img` (row-major, `width` as
    /// planned, any height); zeros for images smaller than 3x3.
    pub fn counts(&mut self, img: &[f32], width: usize, height: usize) -> Result<&[u64]> {
        if width != self.width || width.checked_mul(height) != Some(img.len()) {
            return Err(Error::data(format!(
                "angle histogram: image of {} values as {width} x {height} does not fit the planned width {}",
                img.len(),
                self.width
            )));
        }
        self.votes.clear();
        if width >= 3 && height >= 3 {
            self.count_image(img, height);
        }
        self.votes.total(&mut self.counts);
        Ok(&self.counts)
    }

    fn count_image(&mut self, img: &[f32], height: usize) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only when the CPU was detected to have AVX2.
            unsafe { self.count_image_avx2(img, height) };
            return;
        }
        self.count_image_generic(img, height);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn count_image_avx2(&mut self, img: &[f32], height: usize) {
        self.count_image_generic(img, height);
    }

    #[inline(always)]
    fn count_image_generic(&mut self, img: &[f32], height: usize) {
        let (w, limit, map) = (self.width, self.limit, self.angles.cell_map());
        let (angles, votes) = (&self.angles, &mut self.votes);
        let (pseudo, cell) = (&mut self.pseudo, &mut self.cell);
        for (a, r, b, rows) in strips(img, w, height) {
            let n = rows * w - 2;
            let (pseudo, cell) = (&mut pseudo[..n], &mut cell[..n]);
            row_cells(map, (a, r, b), limit, full_circle_pseudo, pseudo, cell);
            mask_seams(cell, w, rows, map.no_vote);
            votes.add_row(angles, cell, pseudo, |i| sobel_at_f32(a, r, b, i));
        }
    }
}

/// A planned Fourier-histogram extractor for one frame size.
pub struct FourierHistogram {
    cfg: FourierConfig,
    filter: FourierFilter,
    hist: AngleHistogram,
}

impl FourierHistogram {
    /// Validates `cfg` and plans the FFTs for `width` x `height` frames.
    pub fn new(cfg: FourierConfig, width: usize, height: usize) -> Result<Self> {
        cfg.validate()?;
        let filter = FourierFilter::new(&cfg.filter, width, height)?;
        let hist = AngleHistogram::new(cfg.bins, cfg.threshold, width)?;
        Ok(FourierHistogram { cfg, filter, hist })
    }

    /// The configuration.
    pub fn config(&self) -> &FourierConfig {
        &self.cfg
    }

    /// Filters `frame` and returns the vote count of every bin (before normalisation).
    pub fn counts(&mut self, frame: &GrayFrame) -> Result<&[u64]> {
        let (w, h) = (self.filter.width(), self.filter.height());
        let img = self.filter.apply(frame)?;
        self.hist.counts(img, w, h)
    }

    /// The filtered image of the last frame (row-major, frame size).
    pub fn filtered(&self) -> &[f32] {
        self.filter.filtered()
    }
}

impl FrameFeature for FourierHistogram {
    fn dim(&self) -> usize {
        self.cfg.bins
    }

    fn extract(&mut self, frame: &GrayFrame, out: &mut [f64]) -> Result<()> {
        self.counts(frame)?;
        normalise("fourier histogram", &self.hist.counts, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: usize, h: usize, f: impl Fn(usize, usize) -> f64) -> GrayFrame {
        GrayFrame::from_vec(
            w,
            h,
            (0..w * h).map(|i| f(i % w, i / w).round().clamp(0.0, 255.0) as u8).collect(),
        )
    }

    /// Pseudo-random bytes from a 64-bit LCG (Knuth's MMIX constants), its top byte a step.
    fn lcg_bytes(mut seed: u64) -> impl FnMut() -> u8 {
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 56) as u8
        }
    }

    /// The padded-DFT filter straight from its definition, O((PQ)^2), in f64.
    fn direct(filter: &FilterConfig, img: &GrayFrame) -> Vec<f64> {
        let (m, n) = (img.height, img.width);
        let (p, q) = (2 * m, 2 * n);
        let h = filter.transfer(p, q);
        let tau = std::f64::consts::TAU;
        let mut g = vec![0.0; p * q * 2];
        for u in 0..p {
            for v in 0..q {
                let (mut re, mut im) = (0.0, 0.0);
                for y in 0..m {
                    for x in 0..n {
                        let a = -tau * ((u * y) as f64 / p as f64 + (v * x) as f64 / q as f64);
                        let f = img.get(x, y) as f64;
                        re += f * a.cos();
                        im += f * a.sin();
                    }
                }
                g[2 * (u * q + v)] = re * h[u * q + v];
                g[2 * (u * q + v) + 1] = im * h[u * q + v];
            }
        }
        let mut out = vec![0.0; m * n];
        for y in 0..m {
            for x in 0..n {
                let mut re = 0.0;
                for u in 0..p {
                    for v in 0..q {
                        let a = tau * ((u * y) as f64 / p as f64 + (v * x) as f64 / q as f64);
                        re += g[2 * (u * q + v)] * a.cos() - g[2 * (u * q + v) + 1] * a.sin();
                    }
                }
                out[y * n + x] = re / (p * q) as f64;
            }
        }
        out
    }

    fn all_filters() -> Vec<FilterConfig> {
        vec![
            FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 2.5 },
            FilterConfig::Low { shape: FilterShape::Ideal, cutoff: 3.0 },
            FilterConfig::Low { shape: FilterShape::Butterworth { order: 2 }, cutoff: 2.0 },
            FilterConfig::High { shape: FilterShape::Gaussian, cutoff: 2.0 },
            FilterConfig::High { shape: FilterShape::Ideal, cutoff: 2.0 },
            FilterConfig::Notch { centres: vec![[2, 3], [-1, 4]], radius: 1.5 },
        ]
    }

    #[test]
    fn agrees_with_direct_dft() {
        for (w, h) in [(5, 4), (3, 6), (1, 1), (2, 3)] {
            let img = frame(w, h, |x, y| ((x * 53 + y * 97 + x * y * 31) % 256) as f64);
            for filter in all_filters() {
                let want = direct(&filter, &img);
                let mut f = FourierFilter::new(&filter, w, h).unwrap();
                let got = f.apply(&img).unwrap();
                let scale = want.iter().fold(1e-9f64, |a, &b| a.max(b.abs()));
                for (g, e) in got.iter().zip(&want) {
                    assert!((*g as f64 - e).abs() <= 1e-4 * scale, "{w}x{h} {filter:?}: {g} vs {e}");
                }
            }
        }
    }

    /// The Gaussian's separable route against the general 2-D route on random frames: odd and
    /// even sizes (a lone last column or row in a pair), narrow and wide cutoffs.
    #[test]
    fn separable_gaussian_equals_general_route() {
        let mut rnd = lcg_bytes(12345u64);
        for (w, h) in [(1, 1), (2, 3), (3, 2), (7, 5), (16, 9), (33, 40), (150, 140)] {
            let img = GrayFrame::from_vec(w, h, (0..w * h).map(|_| rnd()).collect());
            for cutoff in [0.3, 2.0, 7.5, 35.0, 400.0] {
                {
                    let cfg = FilterConfig::Low { shape: FilterShape::Gaussian, cutoff };
                    let mut f = FourierFilter::new(&cfg, w, h).unwrap();
                    assert!(matches!(f.route, Route::Separable(_)));
                    let got = f.apply(&img).unwrap().to_vec();
                    let mut want = vec![0.0; w * h];
                    Dft2::new(&cfg, w, h).apply(&img.data, h, w, &mut want).unwrap();
                    let scale = want.iter().fold(1.0f32, |a, &b| a.max(b.abs()));
                    for (i, (g, e)) in got.iter().zip(&want).enumerate() {
                        assert!((g - e).abs() <= 2e-5 * scale, "{w}x{h} {cfg:?} pixel {i}: {g} vs {e}");
                    }
                }
            }
        }
        // Every other filter keeps the general route.
        for cfg in all_filters() {
            let f = FourierFilter::new(&cfg, 8, 6).unwrap();
            let gaussian = matches!(cfg, FilterConfig::Low { shape: FilterShape::Gaussian, .. });
            assert_eq!(matches!(f.route, Route::Separable(_)), gaussian, "{cfg:?}");
        }
    }

    #[test]
    fn low_pass_removes_period_two_stripes_and_keeps_slow_ramp() {
        let (w, h) = (32, 32);
        // A slow ramp plus stripes of period 2 along x.
        let ramp = |x: usize| 100.0 + 2.0 * x as f64;
        let img = frame(w, h, |x, _| ramp(x) + if x % 2 == 0 { 40.0 } else { -40.0 });
        let mut f =
            FourierFilter::new(&FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 6.0 }, w, h)
                .unwrap();
        let g = f.apply(&img).unwrap();
        for y in 10..22 {
            for x in 10..22 {
                let v = g[y * w + x] as f64;
                // The stripes' mean over a period is the ramp, which a low-pass keeps.
                assert!((v - ramp(x) + 1.0).abs() < 1.5, "({x},{y}): {v} vs ramp {}", ramp(x));
                let next = g[y * w + x + 1] as f64;
                assert!((next - v - 2.0).abs() < 1.0, "stripes left at ({x},{y}): {v} {next}");
            }
        }
    }

    #[test]
    fn high_pass_of_flat_image_is_zero_inside() {
        let (w, h) = (32, 32);
        let img = frame(w, h, |_, _| 77.0);
        let mut f =
            FourierFilter::new(&FilterConfig::High { shape: FilterShape::Gaussian, cutoff: 4.0 }, w, h)
                .unwrap();
        let g = f.apply(&img).unwrap();
        for y in 12..20 {
            for x in 12..20 {
                assert!(g[y * w + x].abs() < 1e-2, "({x},{y}): {}", g[y * w + x]);
            }
        }
    }

    #[test]
    fn histogram_of_flat_or_tiny_frames_is_zeros() {
        for (w, h) in [(1, 1), (2, 2), (2, 7), (10, 10)] {
            let mut e = FourierHistogram::new(FourierConfig::default(), w, h).unwrap();
            let mut out = vec![f64::NAN; 18];
            e.extract(&frame(w, h, |_, _| 50.0), &mut out).unwrap();
            if w < 3 || h < 3 {
                assert!(out.iter().all(|&v| v == 0.0), "{w}x{h}: {out:?}");
            } else {
                assert!(out.iter().all(|v| v.is_finite()));
            }
        }
    }

    #[test]
    fn histogram_sums_to_one_and_edge_directions_are_full_circle() {
        // Bright right half: gx > 0 at the edge, theta = 0 (the border of the padding adds others).
        let (w, h) = (24, 20);
        let cfg = FourierConfig {
            filter: FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 20.0 },
            ..Default::default()
        };
        let mut e = FourierHistogram::new(cfg.clone(), w, h).unwrap();
        let mut out = vec![0.0; 18];
        e.extract(&frame(w, h, |x, _| if x < 12 { 30.0 } else { 220.0 }), &mut out).unwrap();
        assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // Float rounding leaves gy at +-1e-5 along the edge, so theta = +-0: bins 8 and 9.
        assert!(out[8] + out[9] > 0.6, "{out:?}");
        // Bright left half: theta = pi, around the -pi/pi seam (not folded as in System A).
        e.extract(&frame(w, h, |x, _| if x < 12 { 220.0 } else { 30.0 }), &mut out).unwrap();
        assert!(out[17] + out[0] > 0.6 && out[8] + out[9] < 0.2, "{out:?}");
    }

    #[test]
    fn wrong_size_is_an_error() {
        let mut e = FourierHistogram::new(FourierConfig::default(), 12, 10).unwrap();
        let mut out = vec![0.0; 18];
        assert!(e.extract(&GrayFrame::new(10, 12), &mut out).is_err());
        assert!(e.extract(&GrayFrame::new(12, 10), &mut [0.0; 3]).is_err());
        let mut f = FourierFilter::new(&FilterConfig::default(), 12, 10).unwrap();
        assert!(f.apply(&GrayFrame::new(13, 10)).is_err());
    }

    #[test]
    fn bad_configs_are_errors() {
        let low = |shape, cutoff| FilterConfig::Low { shape, cutoff };
        let bad_filters = [
            low(FilterShape::Gaussian, 0.0),
            low(FilterShape::Gaussian, -3.0),
            low(FilterShape::Ideal, f64::NAN),
            FilterConfig::High { shape: FilterShape::Gaussian, cutoff: f64::INFINITY },
            low(FilterShape::Butterworth { order: 0 }, 5.0),
            FilterConfig::Notch { centres: vec![], radius: 2.0 },
            FilterConfig::Notch { centres: vec![[1, 2]], radius: 0.0 },
            FilterConfig::Notch { centres: vec![[1, 2]], radius: f64::NAN },
        ];
        for filter in bad_filters {
            let cfg = FourierConfig { filter, ..Default::default() };
            assert!(cfg.validate().is_err(), "{cfg:?}");
            assert!(FourierHistogram::new(cfg.clone(), 8, 8).is_err());
            assert!(FourierFilter::new(&cfg.filter, 8, 8).is_err());
        }
        for (bins, threshold) in [(0, 10.0), (18, -0.5), (18, f64::NAN), (361, 10.0)] {
            let cfg = FourierConfig { bins, threshold, ..Default::default() };
            assert!(cfg.validate().is_err(), "{cfg:?}");
        }
        assert!(FourierHistogram::new(FourierConfig::default(), 0, 5).is_err());
        assert!(FourierHistogram::new(FourierConfig::default(), 5, 0).is_err());
    }

    #[test]
    fn transfer_is_symmetric_and_notch_hits_centre_and_mirror() {
        let (p, q) = (12, 10);
        let filt = FilterConfig::Notch { centres: vec![[2, 3]], radius: 1.0 };
        let h = filt.transfer(p, q);
        assert_eq!(h[2 * q + 3], 0.0);
        assert_eq!(h[(p - 2) * q + (q - 3)], 0.0);
        assert_eq!(h[3 * q + 3], 0.0); // distance 1 <= radius
        assert_eq!(h[4 * q + 3], 1.0);
        for f in all_filters() {
            let h = f.transfer(p, q);
            for u in 0..p {
                for v in 0..q {
                    assert_eq!(h[u * q + v], h[((p - u) % p) * q + (q - v) % q], "{f:?} {u} {v}");
                }
            }
        }
    }

    /// At the benchmark's size and filter, the separable route's histograms equal the general
    /// route's to within one vote a bin (f32 rounding may move a pixel across the threshold or a
    /// bin boundary, as the oracle allows), and its images to f32 rounding.
    #[test]
    fn separable_route_keeps_the_histograms() {
        let mut rnd = lcg_bytes(7u64);
        let (w, h) = (150, 140);
        let cfg = FilterConfig::default();
        let mut fast = FourierFilter::new(&cfg, w, h).unwrap();
        let mut general = Dft2::new(&cfg, w, h);
        let (mut ha, mut hb) =
            (AngleHistogram::new(18, 10.0, w).unwrap(), AngleHistogram::new(18, 10.0, w).unwrap());
        let mut want = vec![0.0; w * h];
        for _ in 0..4 {
            let img = GrayFrame::from_vec(w, h, (0..w * h).map(|_| rnd()).collect());
            let got = fast.apply(&img).unwrap().to_vec();
            general.apply(&img.data, h, w, &mut want).unwrap();
            for (a, b) in got.iter().zip(&want) {
                assert!((a - b).abs() <= 1e-6 * 255.0, "{a} vs {b}");
            }
            let a = ha.counts(&got, w, h).unwrap();
            let b = hb.counts(&want, w, h).unwrap();
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                assert!(x.abs_diff(*y) <= 1, "bin {k}: {x} vs {y}");
            }
        }
    }
}
