//! The feature stage: one vector per frame.
//!
//! Two published features live here, one file each: the orientation histogram of System A
//! (`orientation`) and the Fourier-filtered angle histogram of System B (`fourier`), both built
//! on the 3x3 Sobel gradients of `sobel` and the binning machinery of `bins`. A [`FeatureConfig`] is the validated, serialisable
//! description; [`FeatureConfig::build`] plans an extractor for one frame size (FFT plans and
//! scratch buffers are made there, once, never per frame).

pub(crate) mod bins;
pub(crate) mod fourier;
pub mod handshape;
pub(crate) mod orientation;
pub(crate) mod polyline;
pub mod series;
pub mod sign;
pub mod sign_keypoints;
pub(crate) mod sobel;
pub(crate) mod transit;

use serde::{Deserialize, Serialize};

use crate::Result;
use crate::frame::GrayFrame;

pub use fourier::{FilterConfig, FilterShape, FourierConfig, FourierHistogram};
pub use orientation::{OrientationConfig, OrientationHistogram};

/// Computes one feature vector from one grayscale frame of the size it was built for.
///
/// Extractors own their scratch buffers, hence `&mut self`; build one per worker thread.
pub trait FrameFeature: Send {
    /// Length of the vector `extract` writes.
    fn dim(&self) -> usize;
    /// Writes the feature of `frame` into `out` (`out.len() == self.dim()`). The frame must have
    /// the size the extractor was built for; otherwise an error, not a panic.
    fn extract(&mut self, frame: &GrayFrame, out: &mut [f64]) -> Result<()>;
}

/// Which feature to compute per frame, with its parameters. Serialised into model files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FeatureConfig {
    /// System A: Sobel orientation histogram, folded into [-pi/2, pi/2).
    Orientation(OrientationConfig),
    /// System B: 2-D FFT filter, then an atan2 angle histogram over [-pi, pi).
    Fourier(FourierConfig),
}

impl FeatureConfig {
    /// Short name used on the command line and in reports (`orientation`, `fourier`).
    pub fn name(&self) -> &'static str {
        match self {
            FeatureConfig::Orientation(_) => "orientation",
            FeatureConfig::Fourier(_) => "fourier",
        }
    }

    /// Checks every parameter; called before any work is done.
    pub fn validate(&self) -> Result<()> {
        match self {
            FeatureConfig::Orientation(c) => c.validate(),
            FeatureConfig::Fourier(c) => c.validate(),
        }
    }

    /// Plans an extractor for frames of `width` x `height`.
    pub fn build(&self, width: usize, height: usize) -> Result<Box<dyn FrameFeature>> {
        Ok(match self {
            FeatureConfig::Orientation(c) => Box::new(OrientationHistogram::new(c.clone(), width, height)?),
            FeatureConfig::Fourier(c) => Box::new(FourierHistogram::new(c.clone(), width, height)?),
        })
    }

    /// Length of the per-frame vector.
    pub fn dim(&self) -> usize {
        match self {
            FeatureConfig::Orientation(c) => c.bins,
            FeatureConfig::Fourier(c) => c.bins,
        }
    }
}
