//! The padded-DFT filter: the general 2-D route and the separable Gaussian one.

use rustfft::num_complex::Complex32;

use super::filter::{FilterConfig, FilterShape};
use crate::features::bins::check_frame;
use crate::frame::GrayFrame;
use crate::util::fft2d::{ComplexFft2Plans, Fft2Plans};
use crate::{Error, Result};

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
    pub(super) route: Route,
    out: Vec<f32>,
}

pub(super) enum Route {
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
pub(super) struct Dft2 {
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
    pub(super) fn new(filter: &FilterConfig, width: usize, height: usize) -> Self {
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

    pub(super) fn apply(&mut self, data: &[u8], m: usize, n: usize, out: &mut [f32]) -> Result<()> {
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
pub(super) struct Separable {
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
