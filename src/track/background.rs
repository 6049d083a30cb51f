//! The background of a clip and the camera's motion against it.
//!
//! A hand-held or head-worn camera moves, so each frame is first registered to the background by
//! a translation found with phase correlation (the peak of the inverse FFT of the normalised
//! cross-power spectrum); the background is then the per-pixel median of the registered frames,
//! in which a moving hand, present at any one pixel in a minority of frames, does not appear.

use std::sync::Arc;

use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};

/// Per-pixel, per-channel median of `frames` (each `w * h * channels` bytes), every frame `i`
/// registered by `shifts[i]`: frame pixel `(x, y)` shows background pixel `(x - dx, y - dy)`.
/// Background pixels that no shifted frame covers take the unshifted median.
pub fn median_background(
    frames: &[&[u8]],
    shifts: &[(i32, i32)],
    w: usize,
    h: usize,
    channels: usize,
) -> Vec<u8> {
    let m = frames.len();
    let mut out = vec![0u8; w * h * channels];
    // Every background value's samples side by side (frames outer, so each frame is read in
    // order and the bounds are checked per row, not per pixel).
    let mut vals = vec![0u8; w * h * channels * m];
    let mut count = vec![0usize; w * h];
    for (f, &(dx, dy)) in frames.iter().zip(shifts) {
        let (x0, x1) = ((-dx).max(0) as usize, (w as i32 - dx).clamp(0, w as i32) as usize);
        for y in 0..h {
            let sy = y as i32 + dy;
            if sy < 0 || sy >= h as i32 {
                continue;
            }
            for x in x0..x1 {
                let p = y * w + x;
                let src = (sy as usize * w + (x as i32 + dx) as usize) * channels;
                for c in 0..channels {
                    vals[(p * channels + c) * m + count[p]] = f[src + c];
                }
                count[p] += 1;
            }
        }
    }
    let mut fallback: Vec<u8> = Vec::with_capacity(m);
    for (p, &k) in count.iter().enumerate() {
        for c in 0..channels {
            let i = p * channels + c;
            out[i] = if k > 0 {
                let v = &mut vals[i * m..i * m + k];
                *v.select_nth_unstable(k / 2).1
            } else {
                fallback.clear();
                fallback.extend(frames.iter().map(|f| f[i]));
                let mid = fallback.len() / 2;
                *fallback.select_nth_unstable(mid).1
            };
        }
    }
    out
}

/// Translation between a reference image and others by phase correlation, with its FFT plans and
/// buffers made once for one image size.
pub struct PhaseCorrelator {
    w: usize,
    h: usize,
    row_fft: Arc<dyn Fft<f32>>,
    col_fft: Arc<dyn Fft<f32>>,
    row_ifft: Arc<dyn Fft<f32>>,
    col_ifft: Arc<dyn Fft<f32>>,
    window: Vec<f32>,
    reference: Vec<Complex32>,
    buf: Vec<Complex32>,
    col: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

impl PhaseCorrelator {
    /// A correlator for `w` x `h` gray images (both at least 1).
    pub fn new(w: usize, h: usize) -> PhaseCorrelator {
        let mut planner = FftPlanner::<f32>::new();
        let row_fft = planner.plan_fft_forward(w);
        let col_fft = planner.plan_fft_forward(h);
        let row_ifft = planner.plan_fft_inverse(w);
        let col_ifft = planner.plan_fft_inverse(h);
        let need = [&row_fft, &col_fft, &row_ifft, &col_ifft]
            .iter()
            .map(|f| f.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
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
        PhaseCorrelator {
            w,
            h,
            row_fft,
            col_fft,
            row_ifft,
            col_ifft,
            window,
            reference: vec![Complex32::default(); w * h],
            buf: vec![Complex32::default(); w * h],
            col: vec![Complex32::default(); h],
            scratch: vec![Complex32::default(); need],
        }
    }

    /// Sets the reference image (`w * h` gray bytes).
    pub fn set_reference(&mut self, gray: &[u8]) {
        self.load(gray);
        self.forward();
        std::mem::swap(&mut self.reference, &mut self.buf);
    }

    /// The shift `(dx, dy)` of `gray` against the reference (the image shows the reference moved
    /// by `dx` right and `dy` down), limited to `max` pixels per axis, and the height of the
    /// correlation peak (1 for a pure translation, near 0 when nothing matches).
    pub fn shift(&mut self, gray: &[u8], max: (usize, usize)) -> (i32, i32, f32) {
        let (at, peak) = self.peak(gray, max);
        (at.0, at.1, peak)
    }

    /// The integer correlation peak within `max` and its height (see [`PhaseCorrelator::shift`]).
    fn peak(&mut self, gray: &[u8], max: (usize, usize)) -> ((i32, i32), f32) {
        self.load(gray);
        self.forward();
        for (b, r) in self.buf.iter_mut().zip(&self.reference) {
            let p = *b * r.conj();
            let n = p.norm();
            *b = if n > 1e-12 { p / n } else { Complex32::default() };
        }
        self.inverse();
        let (w, h) = (self.w as i32, self.h as i32);
        let (mut best, mut at) = (f32::NEG_INFINITY, (0i32, 0i32));
        for dy in -(max.1.min(self.h / 2) as i32)..=(max.1.min(self.h / 2) as i32) {
            for dx in -(max.0.min(self.w / 2) as i32)..=(max.0.min(self.w / 2) as i32) {
                let k = (dy.rem_euclid(h) * w + dx.rem_euclid(w)) as usize;
                let v = self.buf[k].re;
                if v > best {
                    best = v;
                    at = (dx, dy);
                }
            }
        }
        let peak = best / (self.w * self.h) as f32;
        (at, if peak.is_finite() { peak } else { 0.0 })
    }

    fn load(&mut self, gray: &[u8]) {
        let mean = gray.iter().map(|&g| g as f32).sum::<f32>() / gray.len().max(1) as f32;
        for ((b, &g), &wv) in self.buf.iter_mut().zip(gray).zip(&self.window) {
            *b = Complex32::new((g as f32 - mean) * wv, 0.0);
        }
    }

    fn forward(&mut self) {
        let (row, col) = (self.row_fft.clone(), self.col_fft.clone());
        self.pass(&*row, &*col);
    }

    fn inverse(&mut self) {
        let (row, col) = (self.row_ifft.clone(), self.col_ifft.clone());
        self.pass(&*row, &*col);
    }

    /// A 2-D transform: every row, then every column through a contiguous buffer.
    fn pass(&mut self, row: &dyn Fft<f32>, col: &dyn Fft<f32>) {
        let (w, h) = (self.w, self.h);
        for r in self.buf.chunks_exact_mut(w) {
            row.process_with_scratch(r, &mut self.scratch);
        }
        for x in 0..w {
            for y in 0..h {
                self.col[y] = self.buf[y * w + x];
            }
            col.process_with_scratch(&mut self.col, &mut self.scratch);
            for y in 0..h {
                self.buf[y * w + x] = self.col[y];
            }
        }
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
        }
    }

    #[test]
    fn median_ignores_a_minority() {
        let a = [10u8, 10, 10, 10];
        let b = [200u8, 10, 10, 10];
        let frames: Vec<&[u8]> = vec![&a, &a, &b];
        let bg = median_background(&frames, &[(0, 0); 3], 2, 2, 1);
        assert_eq!(bg, vec![10; 4]);
        // A frame shifted right by one shows background pixel 0 at its pixel 1.
        let s = [0u8, 50, 0, 60];
        let bg = median_background(&[&s], &[(1, 0)], 2, 2, 1);
        // Background column 1 is seen by no shifted frame: it keeps the unshifted value.
        assert_eq!(bg, vec![50, 50, 60, 60]);
    }
}
