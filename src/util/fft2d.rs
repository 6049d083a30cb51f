//! The plan set of a 2-D FFT, made once per image size (the rustfft / realfft rule: plan at
//! configuration time, never per frame).
//!
//! Every 2-D transform in mudra is done the same way, as row transforms then column transforms
//! (or the reverse on the way back): System B's padded-DFT filter and its separable Gaussian route
//! (`features/fourier.rs`), and the tracker's phase correlation (`track/background.rs`). This is
//! the one place they plan: [`Fft2Plans`] for real images (real rows, complex columns of the half
//! spectrum), [`ComplexFft2Plans`] for complex rows and columns.

use std::sync::Arc;

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

/// Forward and inverse complex transforms of one length, in place.
pub struct FftPair {
    /// Forward transform.
    pub fwd: Arc<dyn Fft<f32>>,
    /// Inverse transform (unnormalised).
    pub inv: Arc<dyn Fft<f32>>,
}

impl FftPair {
    fn plan(planner: &mut FftPlanner<f32>, len: usize) -> Self {
        FftPair { fwd: planner.plan_fft_forward(len), inv: planner.plan_fft_inverse(len) }
    }

    fn scratch_len(&self) -> usize {
        self.fwd.get_inplace_scratch_len().max(self.inv.get_inplace_scratch_len())
    }
}

/// The plans of a real image: real-to-complex row transforms of length `row_len` (giving
/// `row_len / 2 + 1` columns of the half spectrum) and complex column transforms of length
/// `col_len`. rustfft and realfft do not normalise: a forward and inverse pass scales by
/// `row_len * col_len`.
pub struct Fft2Plans {
    /// Row transform, real to half spectrum.
    pub row_fwd: Arc<dyn RealToComplex<f32>>,
    /// Row transform, half spectrum to real.
    pub row_inv: Arc<dyn ComplexToReal<f32>>,
    /// Column transforms.
    pub cols: FftPair,
}

impl Fft2Plans {
    /// Plans rows of `row_len` real samples and columns of `col_len` complex samples.
    pub fn new(row_len: usize, col_len: usize) -> Self {
        let mut real_planner = RealFftPlanner::<f32>::new();
        let row_fwd = real_planner.plan_fft_forward(row_len);
        let row_inv = real_planner.plan_fft_inverse(row_len);
        let cols = FftPair::plan(&mut FftPlanner::new(), col_len);
        Fft2Plans { row_fwd, row_inv, cols }
    }

    /// The scratch length that serves all four transforms (the column ones in place).
    pub fn scratch_len(&self) -> usize {
        self.row_fwd.get_scratch_len().max(self.row_inv.get_scratch_len()).max(self.cols.scratch_len())
    }
}

/// The plans of complex rows of `row_len` and columns of `col_len` samples, all in place (for
/// real signals packed two to a complex one).
pub struct ComplexFft2Plans {
    /// Row transforms.
    pub rows: FftPair,
    /// Column transforms.
    pub cols: FftPair,
}

impl ComplexFft2Plans {
    /// Plans rows of `row_len` and columns of `col_len` complex samples.
    pub fn new(row_len: usize, col_len: usize) -> Self {
        let mut planner = FftPlanner::<f32>::new();
        let cols = FftPair::plan(&mut planner, col_len);
        let rows = FftPair::plan(&mut planner, row_len);
        ComplexFft2Plans { rows, cols }
    }

    /// The in-place scratch length that serves all four transforms.
    pub fn scratch_len(&self) -> usize {
        self.rows.scratch_len().max(self.cols.scratch_len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustfft::num_complex::Complex32;

    /// A row then column round trip gives the image back times `row_len * col_len`.
    #[test]
    fn real_round_trip_scales_by_the_size() {
        let (w, h) = (6, 5);
        let plans = Fft2Plans::new(w, h);
        let mut scratch = vec![Complex32::default(); plans.scratch_len()];
        let img: Vec<f32> = (0..w * h).map(|i| (i * 7 % 11) as f32).collect();
        let wc = w / 2 + 1;
        let mut cols = vec![Complex32::default(); wc * h];
        let mut spec = vec![Complex32::default(); wc];
        for y in 0..h {
            let mut row = img[y * w..(y + 1) * w].to_vec();
            plans.row_fwd.process_with_scratch(&mut row, &mut spec, &mut scratch).unwrap();
            for (x, &c) in spec.iter().enumerate() {
                cols[x * h + y] = c;
            }
        }
        plans.cols.fwd.process_with_scratch(&mut cols, &mut scratch);
        plans.cols.inv.process_with_scratch(&mut cols, &mut scratch);
        for y in 0..h {
            for (x, s) in spec.iter_mut().enumerate() {
                *s = cols[x * h + y];
            }
            spec[0].im = 0.0;
            spec[wc - 1].im = 0.0;
            let mut row = vec![0.0; w];
            plans.row_inv.process_with_scratch(&mut spec, &mut row, &mut scratch).unwrap();
            for (x, &v) in row.iter().enumerate() {
                assert!((v / (w * h) as f32 - img[y * w + x]).abs() < 1e-4, "{x} {y}");
            }
        }
    }
}
