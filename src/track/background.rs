//! The background of a clip and the camera's motion against it.
//!
//! A hand-held or head-worn camera moves, so each frame is first registered to the background by
//! a translation found with phase correlation (the peak of the inverse FFT of the normalised
//! cross-power spectrum); the background is then the per-pixel median of the registered frames,
//! in which a moving hand, present at any one pixel in a minority of frames, does not appear.

use rustfft::num_complex::Complex32;

// The tracker's background is the one image median (its even-count rule stated there).
use crate::util::fft2d::Fft2Plans;
pub(crate) use crate::util::median::median_background;

/// The normalised cross-power of an image's and the reference's spectrum at one frequency.
#[inline]
fn cross_power(b: Complex32, r: Complex32) -> Complex32 {
    let p = b * r.conj();
    // |p| in f64 from exact squares, rounded once to f32: the value `hypot` gives, without a
    // library call per value (so the loop vectorises).
    let (re, im) = (p.re as f64, p.im as f64);
    let n = (re * re + im * im).sqrt() as f32;
    if n > 1e-12 { p / n } else { Complex32::default() }
}

/// Translation between a reference image and others by phase correlation, with its FFT plans and
/// buffers made once for one image size.
///
/// Images are real, so rows go through real-to-complex transforms and the spectrum keeps
/// `w / 2 + 1` columns. The inverse transform only finishes the rows of the correlation surface
/// that the shift search reads (the columns' transforms are needed in full, the rows' are not).
pub struct PhaseCorrelator {
    w: usize,
    h: usize,
    /// Spectrum columns, `w / 2 + 1`.
    wc: usize,
    /// Real row transforms of length `w`, complex column transforms of length `h`.
    plans: Fft2Plans,
    window: Vec<f32>,
    /// The reference's spectrum, column-major (`wc` columns of `h`).
    reference: Vec<Complex32>,
    /// An image's spectrum, column-major.
    spec: Vec<Complex32>,
    /// Row-major scratch of `h` rows of `wc`.
    rows: Vec<Complex32>,
    real: Vec<f32>,
    /// One row of the correlation surface.
    surface: Vec<f32>,
    scratch: Vec<Complex32>,
}

impl PhaseCorrelator {
    /// A correlator for `w` x `h` gray images (both at least 1).
    pub fn new(w: usize, h: usize) -> PhaseCorrelator {
        let (w, h) = (w.max(1), h.max(1));
        let plans = Fft2Plans::new(w, h);
        let need = plans.scratch_len();
        // A Hann window, so that the image borders (which wrap around in the FFT) do not
        // correlate as a strong edge at zero shift.
        let hann = |i: usize, n: usize| {
            if n < 2 { 1.0 } else { 0.5 - 0.5 * (std::f32::consts::TAU * i as f32 / (n - 1) as f32).cos() }
        };
        let mut window = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                window.push(hann(x, w) * hann(y, h));
            }
        }
        let wc = w / 2 + 1;
        PhaseCorrelator {
            w,
            h,
            wc,
            plans,
            window,
            reference: vec![Complex32::default(); wc * h],
            spec: vec![Complex32::default(); wc * h],
            rows: vec![Complex32::default(); wc * h],
            real: vec![0.0; w],
            surface: vec![0.0; w],
            scratch: vec![Complex32::default(); need],
        }
    }

    /// Length of a spectrum made by [`PhaseCorrelator::spectrum`].
    pub fn spectrum_len(&self) -> usize {
        self.wc * self.h
    }

    /// Sets the reference image (`w * h` gray bytes).
    pub fn set_reference(&mut self, gray: &[u8]) {
        self.forward(gray);
        std::mem::swap(&mut self.reference, &mut self.spec);
    }

    /// The windowed spectrum of `gray` (`w * h` bytes), [`PhaseCorrelator::spectrum_len`] values:
    /// an image's spectrum does not depend on the reference, so it can be kept for several
    /// references.
    pub fn spectrum(&mut self, gray: &[u8]) -> &[Complex32] {
        self.forward(gray);
        &self.spec
    }

    #[cfg(test)]
    /// The shift `(dx, dy)` of `gray` against the reference (the image shows the reference moved
    /// by `dx` right and `dy` down), limited to `max` pixels per axis, and the height of the
    /// correlation peak (1 for a pure translation, near 0 when nothing matches).
    pub fn shift(&mut self, gray: &[u8], max: (usize, usize)) -> (i32, i32, f32) {
        self.forward(gray);
        for (b, r) in self.spec.iter_mut().zip(&self.reference) {
            *b = cross_power(*b, *r);
        }
        let (at, peak) = self.peak(max);
        (at.0, at.1, peak)
    }

    /// [`PhaseCorrelator::shift`] of the image whose [`PhaseCorrelator::spectrum`] is `spectrum`.
    pub fn shift_of_spectrum(&mut self, spectrum: &[Complex32], max: (usize, usize)) -> (i32, i32, f32) {
        for ((b, &s), r) in self.spec.iter_mut().zip(spectrum).zip(&self.reference) {
            *b = cross_power(s, *r);
        }
        let (at, peak) = self.peak(max);
        (at.0, at.1, peak)
    }

    /// The integer correlation peak within `max` and its height, for the normalised cross-power
    /// spectrum in `self.spec`.
    fn peak(&mut self, max: (usize, usize)) -> ((i32, i32), f32) {
        let (w, h, wc) = (self.w, self.h, self.wc);
        for col in self.spec.chunks_exact_mut(h) {
            self.plans.cols.inv.process_with_scratch(col, &mut self.scratch);
        }
        let (mx, my) = (max.0.min(w / 2) as i32, max.1.min(h / 2) as i32);
        let (mut best, mut at) = (f32::NEG_INFINITY, (0i32, 0i32));
        for dy in -my..=my {
            let y = dy.rem_euclid(h as i32) as usize;
            for (x, r) in self.rows[..wc].iter_mut().enumerate() {
                *r = self.spec[x * h + y];
            }
            // The columns of a real image's spectrum pair up, so these rows are Hermitian: their
            // DC (and, for an even width, Nyquist) values are real up to rounding.
            self.rows[0].im = 0.0;
            if w % 2 == 0 {
                self.rows[wc - 1].im = 0.0;
            }
            self.plans
                .row_inv
                .process_with_scratch(&mut self.rows[..wc], &mut self.surface, &mut self.scratch)
                .expect("buffer sizes are fixed at construction");
            for dx in -mx..=mx {
                let v = self.surface[dx.rem_euclid(w as i32) as usize];
                if v > best {
                    best = v;
                    at = (dx, dy);
                }
            }
        }
        let peak = best / (w * h) as f32;
        (at, if peak.is_finite() { peak } else { 0.0 })
    }

    /// The windowed, mean-free image's 2-D spectrum into `self.spec` (column-major).
    fn forward(&mut self, gray: &[u8]) {
        let (w, h, wc) = (self.w, self.h, self.wc);
        let mean = gray.iter().map(|&g| g as f32).sum::<f32>() / gray.len().max(1) as f32;
        for ((row, g), win) in
            self.rows.chunks_exact_mut(wc).zip(gray.chunks_exact(w)).zip(self.window.chunks_exact(w))
        {
            for ((r, &g), &wv) in self.real.iter_mut().zip(g).zip(win) {
                *r = (g as f32 - mean) * wv;
            }
            self.plans
                .row_fwd
                .process_with_scratch(&mut self.real, row, &mut self.scratch)
                .expect("buffer sizes are fixed at construction");
        }
        // Transpose so that every column is contiguous, then transform them all in one call.
        for (y, row) in self.rows.chunks_exact(wc).enumerate() {
            for (x, &v) in row.iter().enumerate() {
                self.spec[x * h + y] = v;
            }
        }
        self.plans.cols.fwd.process_with_scratch(&mut self.spec, &mut self.scratch);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texture(w: usize, h: usize, ox: i32, oy: i32) -> Vec<u8> {
        // A smooth pseudo-random texture defined everywhere, sampled at (x - ox, y - oy).
        let f = |x: i32, y: i32| {
            let (x, y) = (x as f32, y as f32);
            (128.0
                + 50.0 * (0.31 * x + 0.17 * y).sin()
                + 40.0 * (0.23 * y - 0.11 * x).cos()
                + 30.0 * (0.07 * x * 1.3 + 0.5 * (0.05 * y).sin()).sin()) as u8
        };
        let mut v = Vec::with_capacity(w * h);
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                v.push(f(x - ox, y - oy));
            }
        }
        v
    }

    #[test]
    fn finds_known_translation() {
        let (w, h) = (80, 60);
        let mut pc = PhaseCorrelator::new(w, h);
        pc.set_reference(&texture(w, h, 0, 0));
        for (dx, dy) in [(0, 0), (3, -2), (-5, 4), (7, 6)] {
            let (sx, sy, peak) = pc.shift(&texture(w, h, dx, dy), (12, 12));
            assert_eq!((sx, sy), (dx, dy), "peak {peak}");
            assert!(peak > 0.1);
            let spec = pc.spectrum(&texture(w, h, dx, dy)).to_vec();
            assert_eq!(spec.len(), pc.spectrum_len());
            assert_eq!(pc.shift_of_spectrum(&spec, (12, 12)), (sx, sy, peak));
        }
        // Odd sizes take realfft's other path.
        let (w, h) = (81, 61);
        let mut pc = PhaseCorrelator::new(w, h);
        pc.set_reference(&texture(w, h, 0, 0));
        assert_eq!(pc.shift(&texture(w, h, -4, 3), (10, 10)).0, -4);
    }
}
