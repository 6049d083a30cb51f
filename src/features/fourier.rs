//! System B's Fourier-filtered angle histogram (see DESIGN.md, "Fourier path").

use serde::{Deserialize, Serialize};

use crate::frame::GrayFrame;
use crate::{Error, Result};

use super::FrameFeature;

/// The shape of a low- or high-pass transfer function.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum FilterShape {
    /// 1 inside D <= D0, 0 outside.
    Ideal,
    /// 1 / (1 + (D/D0)^(2n)).
    Butterworth { order: u32 },
    /// exp(-D^2 / (2 D0^2)).
    Gaussian,
}

/// The frequency-domain filter applied to the zero-padded frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "pass", rename_all = "snake_case")]
pub enum FilterConfig {
    /// Keep frequencies within `cutoff` (D0, in DFT samples of the padded grid).
    Low { shape: FilterShape, cutoff: f64 },
    /// 1 - the low-pass of the same shape and cutoff.
    High { shape: FilterShape, cutoff: f64 },
    /// Zero discs of `radius` around each (u, v) centre and its mirror (-u, -v).
    Notch { centres: Vec<[i64; 2]>, radius: f64 },
}

impl Default for FilterConfig {
    /// Gaussian low-pass, D0 = 35 (a quarter of 140, as the peer benchmark uses).
    fn default() -> Self {
        FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 35.0 }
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
        if self.bins == 0 {
            return Err(Error::config("fourier histogram: bins must be at least 1 (18 or 36 are usual)"));
        }
        Ok(())
    }
}

/// A planned Fourier-histogram extractor for one frame size.
pub struct FourierHistogram {
    cfg: FourierConfig,
}

impl FourierHistogram {
    /// Validates `cfg` and plans the FFTs for `width` x `height` frames.
    pub fn new(cfg: FourierConfig, width: usize, height: usize) -> Result<Self> {
        cfg.validate()?;
        let _ = (width, height);
        Ok(FourierHistogram { cfg })
    }
}

impl FrameFeature for FourierHistogram {
    fn dim(&self) -> usize {
        self.cfg.bins
    }

    fn extract(&mut self, frame: &GrayFrame, out: &mut [f64]) -> Result<()> {
        let _ = (frame, out);
        Err(Error::config("fourier histogram: not yet implemented"))
    }
}
