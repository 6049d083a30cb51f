//! The background of a clip and the camera's motion against it.
//!
//! A hand-held or head-worn camera moves, so each frame is first registered to the background by
//! a translation found with phase correlation (the peak of the inverse FFT of the normalised
//! cross-power spectrum); the background is then the per-pixel median of the registered frames,
//! in which a moving hand, present at any one pixel in a minority of frames, does not appear.

use rustfft::num_complex::Complex32;

use crate::util::fft2d::Fft2Plans;

/// Values per block of the median's sorting network: the block's samples of every frame (32 x 256
/// bytes for 32 frames) stay in L1 while all comparators run over them.
const MEDIAN_BLOCK: usize = 256;
/// Most frames whose median goes through the sorting network.
const NETWORK_MAX: usize = 96;

/// Per-pixel, per-channel median of `frames` (each `w * h * channels` bytes), every frame `i`
/// registered by `shifts[i]`: frame pixel `(x, y)` shows background pixel `(x - dx, y - dy)`.
/// Background pixels that no shifted frame covers take the unshifted median.
///
/// The median of `k` covered samples is the `k / 2`-th smallest (0-based). It is found by a
/// sorting network run on all values at once (plain min/max over byte slices, which the compiler
/// vectorises) instead of a selection per value: a sample a frame does not cover is 0, so after
/// sorting it sits below the covered ones and the median is at rank `m - k + k / 2`.
pub fn median_background(
    frames: &[&[u8]],
    shifts: &[(i32, i32)],
    w: usize,
    h: usize,
    channels: usize,
) -> Vec<u8> {
    let m = frames.len();
    let n = w * h * channels;
    if m == 0 {
        return vec![0; n];
    }
    if m > NETWORK_MAX {
        return median_by_selection(frames, shifts, w, h, channels);
    }
    // Plane j holds frame j's sample of every background value.
    let mut planes = vec![0u8; m * n];
    let mut count = vec![0u32; w * h];
    for ((f, &(dx, dy)), plane) in frames.iter().zip(shifts).zip(planes.chunks_exact_mut(n)) {
        let (x0, x1) = covered(dx, w);
        if x0 >= x1 {
            continue;
        }
        for y in 0..h {
            let sy = y as i32 + dy;
            if sy < 0 || sy >= h as i32 {
                continue;
            }
            let src = (sy as usize * w + (x0 as i32 + dx) as usize) * channels;
            let dst = (y * w + x0) * channels;
            let len = (x1 - x0) * channels;
            plane[dst..dst + len].copy_from_slice(&f[src..src + len]);
            count[y * w + x0..y * w + x1].iter_mut().for_each(|c| *c += 1);
        }
    }
    let network = sorting_network(m);
    for start in (0..n).step_by(MEDIAN_BLOCK) {
        let len = MEDIAN_BLOCK.min(n - start);
        for &(a, b) in &network {
            // a < b: split so that both planes' blocks can be borrowed at once.
            let (lo, hi) = planes.split_at_mut(b * n);
            let pa = &mut lo[a * n + start..a * n + start + len];
            let pb = &mut hi[start..start + len];
            for (x, y) in pa.iter_mut().zip(pb.iter_mut()) {
                let (u, v) = (*x, *y);
                *x = u.min(v);
                *y = u.max(v);
            }
        }
    }
    (0..n)
        .map(|i| match count[i / channels] as usize {
            0 => unshifted_median(frames, i),
            k => planes[(m - k + k / 2) * n + i],
        })
        .collect()
}

/// The columns `x0..x1` of the background that a frame shifted by `dx` covers.
fn covered(dx: i32, w: usize) -> (usize, usize) {
    ((-dx).max(0) as usize, (w as i32 - dx).clamp(0, w as i32) as usize)
}

/// The median of every frame's value `i`, unshifted.
fn unshifted_median(frames: &[&[u8]], i: usize) -> u8 {
    let mut v: Vec<u8> = frames.iter().map(|f| f[i]).collect();
    let mid = v.len() / 2;
    *v.select_nth_unstable(mid).1
}

/// [`median_background`] by a selection per value, for many frames (where a sorting network's
/// `m log^2 m` comparators cost more than selections).
fn median_by_selection(
    frames: &[&[u8]],
    shifts: &[(i32, i32)],
    w: usize,
    h: usize,
    channels: usize,
) -> Vec<u8> {
    let m = frames.len();
    // Every background value's samples side by side.
    let mut vals = vec![0u8; w * h * channels * m];
    let mut count = vec![0usize; w * h];
    for (f, &(dx, dy)) in frames.iter().zip(shifts) {
        let (x0, x1) = covered(dx, w);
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
    (0..w * h * channels)
        .map(|i| match count[i / channels] {
            0 => unshifted_median(frames, i),
            k => *vals[i * m..i * m + k].select_nth_unstable(k / 2).1,
        })
        .collect()
}

/// Comparators `(a, b)`, `a < b`, of Batcher's odd-even merge sort for `n` values: after every
/// `(a, b)` in order puts the smaller value at `a`, the values are sorted. Built for the next
/// power of two; comparators reaching past `n` are dropped (as if the missing values were
/// larger than all others, which such a comparator would leave in place).
fn sorting_network(n: usize) -> Vec<(usize, usize)> {
    let size = n.next_power_of_two();
    let mut out = Vec::new();
    let mut p = 1;
    while p < size {
        let mut k = p;
        while k >= 1 {
            let mut j = k % p;
            while j + k < size {
                for i in 0..k.min(size - j - k) {
                    let (a, b) = (i + j, i + j + k);
                    if a / (2 * p) == b / (2 * p) && b < n {
                        out.push((a, b));
                    }
                }
                j += 2 * k;
            }
            k /= 2;
        }
        p *= 2;
    }
    out
}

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

    #[test]
    fn sorting_networks_sort() {
        // The 0-1 principle: a network that sorts every 0/1 input sorts everything.
        for n in 1..=14 {
            let net = sorting_network(n);
            for bits in 0u32..1 << n {
                let mut v: Vec<u32> = (0..n).map(|i| (bits >> i) & 1).collect();
                for &(a, b) in &net {
                    if v[a] > v[b] {
                        v.swap(a, b);
                    }
                }
                assert!(v.windows(2).all(|p| p[0] <= p[1]), "n {n} input {bits:b}");
            }
        }
        // Larger sizes on pseudo-random inputs.
        let mut seed = 12345u64;
        for n in [15, 17, 30, 32, 33, 64, 100] {
            let net = sorting_network(n);
            for _ in 0..200 {
                let mut v: Vec<u64> = (0..n)
                    .map(|_| {
                        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                        seed >> 58
                    })
                    .collect();
                let mut want = v.clone();
                want.sort();
                for &(a, b) in &net {
                    if v[a] > v[b] {
                        v.swap(a, b);
                    }
                }
                assert_eq!(v, want, "n {n}");
            }
        }
    }

    #[test]
    fn median_matches_a_selection() {
        // Against the plain definition, with shifts that leave some values covered by few frames
        // and some by none.
        let (w, h, c) = (7, 5, 3);
        let mut seed = 99u64;
        let mut byte = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 56) as u8
        };
        for m in [1, 2, 3, 8, 31, 97] {
            let frames: Vec<Vec<u8>> = (0..m).map(|_| (0..w * h * c).map(|_| byte()).collect()).collect();
            let shifts: Vec<(i32, i32)> =
                (0..m).map(|i: i32| ((i % 5) - 2 + 3 * (i % 2), (i % 3) - 1)).collect();
            let refs: Vec<&[u8]> = frames.iter().map(|f| f.as_slice()).collect();
            let got = median_background(&refs, &shifts, w, h, c);
            assert_eq!(got, median_by_selection(&refs, &shifts, w, h, c));
            for y in 0..h as i32 {
                for x in 0..w as i32 {
                    for ch in 0..c {
                        let i = ((y * w as i32 + x) as usize) * c + ch;
                        let mut v: Vec<u8> = refs
                            .iter()
                            .zip(&shifts)
                            .filter_map(|(f, &(dx, dy))| {
                                let (sx, sy) = (x + dx, y + dy);
                                (sx >= 0 && sy >= 0 && sx < w as i32 && sy < h as i32)
                                    .then(|| f[(sy as usize * w + sx as usize) * c + ch])
                            })
                            .collect();
                        if v.is_empty() {
                            v = refs.iter().map(|f| f[i]).collect();
                        }
                        let k = v.len();
                        assert_eq!(got[i], *v.select_nth_unstable(k / 2).1, "m {m} at {x},{y},{ch}");
                    }
                }
            }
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
