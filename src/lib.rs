//! # mudra
//!
//! Dynamic hand-gesture recognition from video, in real time on an ordinary CPU, and imitation by a
//! simulated HOAP-2 humanoid. The pipeline runs in one direction:
//!
//! ```text
//! source -> frames -> preprocess -> features -> classifier -> decision -> imitation
//! ```
//!
//! Each stage is a module, and no stage imports a later one:
//!
//! - [`source`] decodes (through the `ffmpeg` program, or a folder of images) and decides which
//!   frames to decode (`source::sampled`); [`frame`] holds the frame types;
//! - [`preprocess`] resamples in time, resizes and subtracts the background;
//! - [`features`] computes one vector per frame (orientation and Fourier histograms) or transforms a
//!   series ([`features::series`]); [`track`] follows the hand and fingertip in cluttered rooms;
//! - [`classify`] scores a [`Sequence`] against every class (Bhattacharyya, nearest neighbour,
//!   HMMs over an LBG codebook, DTW), and only scores;
//! - [`decision`] turns scores into a label or "unknown gesture", with the reason;
//! - [`robot`] makes the HOAP-2 imitate a recognised gesture of the [`lexicon`].
//!
//! [`pipeline`] runs source -> features for one sample as a [`model::Model`] configures it. The
//! workflows sit on top: [`train`] (a dataset to a model), [`recognize`] (a
//! [`recognize::Recognizer`], planned once, fed inputs or frames), [`evaluate`] (features x
//! classifiers on folds), [`report`] (HTML and figures), [`demo`] (the embedded default), [`synth`]
//! (synthetic sign videos), [`bench`](mod@bench); [`presets`] names the configurations the command line
//! offers. Shared helpers (atomic writes, quantiles, 2-D FFT plans, text drawing, CPU checks) are in
//! [`util`].

pub mod bench;
pub mod classify;
pub mod dataset;
pub mod decision;
pub mod demo;
pub(crate) mod error;
pub mod evaluate;
pub mod features;
pub mod frame;
pub mod lexicon;
pub mod live;
pub mod model;
pub mod pipeline;
pub mod preprocess;
pub mod presets;
pub mod recognize;
pub mod report;
pub mod robot;
pub mod sequence;
pub mod serve;
pub mod source;
pub mod synth;
pub mod track;
pub mod train;
pub mod util;

// The tests' one way to require ffmpeg, the shared data, the models or chromium (shared with
// `tests/`).
#[cfg(test)]
#[path = "../tests/common/require.rs"]
mod require;

pub use error::{Error, Result};
pub use frame::{GrayFrame, RgbFrame};
pub use sequence::Sequence;
