//! System A's orientation histogram (see DESIGN.md, "Orientation histogram").

use serde::{Deserialize, Serialize};

use crate::frame::GrayFrame;
use crate::{Error, Result};

use super::FrameFeature;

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
        if self.bins == 0 {
            return Err(Error::config("orientation histogram: bins must be at least 1 (18 or 36 are usual)"));
        }
        if !(self.threshold.is_finite() && self.threshold >= 0.0) {
            return Err(Error::config("orientation histogram: threshold must be a finite number >= 0"));
        }
        Ok(())
    }
}

/// A planned orientation-histogram extractor for one frame size.
pub struct OrientationHistogram {
    cfg: OrientationConfig,
    width: usize,
    height: usize,
}

impl OrientationHistogram {
    /// Validates `cfg` and plans for `width` x `height` frames.
    pub fn new(cfg: OrientationConfig, width: usize, height: usize) -> Result<Self> {
        cfg.validate()?;
        Ok(OrientationHistogram { cfg, width, height })
    }
}

impl FrameFeature for OrientationHistogram {
    fn dim(&self) -> usize {
        self.cfg.bins
    }

    fn extract(&mut self, frame: &GrayFrame, out: &mut [f64]) -> Result<()> {
        let _ = (frame, out, self.width, self.height);
        Err(Error::config("orientation histogram: not yet implemented"))
    }
}
