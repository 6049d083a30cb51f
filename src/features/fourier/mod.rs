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

use serde::{Deserialize, Serialize};

use crate::Result;
use crate::frame::GrayFrame;

use super::FrameFeature;
use super::bins::{check_bins, check_threshold, normalise};

mod angles;
mod dft;
mod filter;
#[cfg(test)]
mod tests;

pub use angles::AngleHistogram;
pub use dft::FourierFilter;
pub use filter::{FilterConfig, FilterShape};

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
