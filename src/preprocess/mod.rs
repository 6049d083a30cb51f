//! The preprocessing stage: a source becomes a [`Clip`] of exactly N frames of one size.
//!
//! Three steps, always in this order: temporal resampling to N frames ([`temporal`], the
//! `round(i * (F - 1) / (N - 1))` convention), resizing to `width` x `height` (by the decoder for
//! videos, with the area filter of `crate::source::resize` otherwise), and optionally the
//! static-background subtraction of `background`.
//!
//! [`load_clip`] only says which frames it wants: [`temporal::sample_indices`] of however many
//! the source turns out to have. [`source::read_sampled`] reads the source once and keeps only
//! those, so memory stays flat; how it does so for files, streams and image folders is explained
//! there. A stream too long for its frame buffer is sampled only approximately uniformly
//! ([`Clip::exact`] is `false`).

pub(crate) mod background;
pub mod temporal;

use serde::{Deserialize, Serialize};

use crate::frame::{Frame, GrayFrame, RgbFrame};
use crate::source::{self, Input, Resizer, SourceOptions};
use crate::{Error, Result};

use temporal::sample_indices;

/// Most frames a clip may keep: as many as one read of a source takes
/// (`source::sampled::MAX_INDICES`).
pub const MAX_FRAMES: usize = source::sampled::MAX_INDICES;

/// How to subtract a background.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackgroundMode {
    /// Frames are used as they are.
    #[default]
    None,
    /// `|frame - median|`, the median per pixel over the sampled frames (see `background`).
    Median,
}

/// What the preprocessing stage makes of a source. Serialised into model files; missing fields
/// take their defaults (30 frames, 150x140, no background subtraction).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PreprocessConfig {
    /// N, the frames kept per gesture.
    pub frames: usize,
    /// Width of every kept frame, in pixels.
    pub width: usize,
    /// Height of every kept frame, in pixels.
    pub height: usize,
    /// Background subtraction.
    pub background: BackgroundMode,
}

impl Default for PreprocessConfig {
    fn default() -> Self {
        PreprocessConfig { frames: 30, width: 150, height: 140, background: BackgroundMode::None }
    }
}

impl PreprocessConfig {
    /// Checks the values: at least one frame (at most [`MAX_FRAMES`]), sides of at least one pixel, a
    /// frame of at most 2^24 pixels.
    pub fn validate(&self) -> Result<()> {
        if self.frames == 0 || self.frames > MAX_FRAMES {
            return Err(Error::config(format!(
                "preprocess frames = {}: keep between 1 and {MAX_FRAMES} frames a gesture (30 is usual)",
                self.frames
            )));
        }
        if self.width == 0 || self.height == 0 || self.width.saturating_mul(self.height) > 1 << 24 {
            return Err(Error::config(format!(
                "preprocess size {}x{}: give a width and height of at least 1 pixel (150x140 is usual)",
                self.width, self.height
            )));
        }
        Ok(())
    }

    fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }
}

/// A preprocessed gesture: exactly `frames` frames of the configured size.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Clip<F = GrayFrame> {
    /// The kept frames, resized and (if configured) background-subtracted.
    pub frames: Vec<F>,
    /// For each kept frame, its index among the source's frames (repeats when the source is
    /// shorter than the clip).
    pub indices: Vec<usize>,
    /// Frames the source actually delivered (decoded, not as stated by a header).
    pub source_frames: usize,
    /// `true` when `indices` follow [`temporal::sample_indices`] exactly; `false` only for a long
    /// stream without a count, which is sampled approximately uniformly.
    pub exact: bool,
}

/// Reads `input` into a grayscale [`Clip`] (see [`source::read_sampled`] for how).
pub fn load_clip(input: &Input, cfg: &PreprocessConfig) -> Result<Clip<GrayFrame>> {
    load(input, cfg)
}

/// [`load_clip`] in colour, for stages that need it (hand tracking). Background subtraction, if
/// configured, works per channel.
pub fn load_clip_rgb(input: &Input, cfg: &PreprocessConfig) -> Result<Clip<RgbFrame>> {
    load(input, cfg)
}

/// The same preprocessing for frames already in memory (e.g. rendered ones), of any count and
/// size: resample to `cfg.frames`, resize to `cfg.width` x `cfg.height`, subtract the background.
pub fn preprocess_frames<F: Frame>(frames: &[F], cfg: &PreprocessConfig) -> Result<Clip<F>> {
    cfg.validate()?;
    if frames.is_empty() {
        return Err(Error::data("no frames to preprocess: give at least one frame"));
    }
    let indices = sample_indices(frames.len(), cfg.frames);
    let mut resizer: Option<Resizer> = None;
    let mut out = Vec::with_capacity(indices.len());
    for &i in &indices {
        let src = &frames[i];
        let (w, h) = src.size();
        if w == 0 || h == 0 || !src.is_consistent() {
            return Err(Error::data(format!(
                "frame {i} is {w}x{h} with {} bytes: not a usable image",
                src.bytes().len()
            )));
        }
        let mut dst = F::blank(cfg.width, cfg.height);
        if resizer.as_ref().is_none_or(|r| r.src() != (w, h)) {
            resizer = Some(Resizer::new((w, h), cfg.size(), F::FORMAT.channels()));
        }
        if let Some(r) = resizer.as_mut() {
            r.resize(src.bytes(), dst.bytes_mut());
        }
        out.push(dst);
    }
    let mut clip = Clip { frames: out, indices, source_frames: frames.len(), exact: true };
    finish(&mut clip, cfg)?;
    Ok(clip)
}

fn load<F: Frame>(input: &Input, cfg: &PreprocessConfig) -> Result<Clip<F>> {
    cfg.validate()?;
    let opts = SourceOptions { size: Some(cfg.size()), format: F::FORMAT };
    let read = source::read_sampled::<F>(input, &opts, cfg.frames, sample_indices)?;
    let mut clip = Clip {
        frames: read.frames,
        indices: read.indices,
        source_frames: read.source_frames,
        exact: read.exact,
    };
    finish(&mut clip, cfg)?;
    Ok(clip)
}

fn finish<F: Frame>(clip: &mut Clip<F>, cfg: &PreprocessConfig) -> Result<()> {
    if cfg.background == BackgroundMode::Median {
        background::subtract_median(&mut clip.frames)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_defaults_and_validation() {
        let c = PreprocessConfig::default();
        assert_eq!((c.frames, c.width, c.height, c.background), (30, 150, 140, BackgroundMode::None));
        c.validate().unwrap();
        for bad in [
            PreprocessConfig { frames: 0, ..c.clone() },
            PreprocessConfig { frames: MAX_FRAMES + 1, ..c.clone() },
            PreprocessConfig { width: 0, ..c.clone() },
            PreprocessConfig { height: 0, ..c.clone() },
        ] {
            assert!(matches!(bad.validate(), Err(Error::Config(_))));
        }
    }

    #[test]
    fn config_serde_fills_missing_fields() {
        let c: PreprocessConfig = serde_json::from_str(r#"{"frames": 20, "background": "median"}"#).unwrap();
        assert_eq!(
            c,
            PreprocessConfig { frames: 20, background: BackgroundMode::Median, ..Default::default() }
        );
        let back: PreprocessConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
        assert!(serde_json::from_str::<PreprocessConfig>(r#"{"frame": 20}"#).is_err());
    }

    #[test]
    fn in_memory_frames_are_resampled_and_resized() {
        let frames: Vec<GrayFrame> = (0..10).map(|i| GrayFrame::from_vec(4, 2, vec![i * 10; 8])).collect();
        let cfg = PreprocessConfig { frames: 4, width: 2, height: 1, background: BackgroundMode::None };
        let clip = preprocess_frames(&frames, &cfg).unwrap();
        assert_eq!(clip.indices, vec![0, 3, 6, 9]);
        assert_eq!(
            clip.frames.iter().map(|f| f.data.clone()).collect::<Vec<_>>(),
            vec![vec![0, 0], vec![30, 30], vec![60, 60], vec![90, 90]]
        );
        assert!(preprocess_frames::<GrayFrame>(&[], &cfg).is_err());
        let broken = vec![GrayFrame { width: 3, height: 3, data: vec![0; 2] }];
        assert!(preprocess_frames(&broken, &cfg).is_err());
    }
}
