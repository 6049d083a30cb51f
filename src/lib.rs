//! # mudra
//!
//! Dynamic hand-gesture recognition from video, in real time on an ordinary CPU, and imitation by a
//! simulated HOAP-2 humanoid. The pipeline runs in one direction:
//!
//! ```text
//! source -> frames -> preprocess -> features -> classifier -> decision -> imitation
//! ```
//!
//! Each stage is a module: [`source`] decodes (through the `ffmpeg` program, or a folder of images),
//! [`preprocess`] resamples in time, resizes and subtracts the background, [`features`] computes one
//! vector per frame, [`classify`] scores a [`Sequence`] against every class.

pub mod bench;
pub mod classify;
pub mod dataset;
pub mod decision;
pub mod demo;
pub mod error;
pub mod evaluate;
pub mod features;
pub mod frame;
pub mod lexicon;
pub mod model;
pub mod pipeline;
pub mod preprocess;
pub mod presets;
pub mod recognize;
pub mod report;
pub mod robot;
pub mod sequence;
pub mod source;
pub mod synth;
pub mod track;
pub mod train;
pub mod util;

pub use error::{Error, Result};
pub use frame::{GrayFrame, RgbFrame};
pub use sequence::Sequence;
