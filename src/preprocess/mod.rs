//! The preprocessing stage: a source becomes a [`Clip`] of exactly N frames of one size.
//!
//! Three steps, always in this order: temporal resampling to N frames ([`temporal`], the
//! `round(i * (F - 1) / (N - 1))` convention), resizing to `width` x `height` (inside ffmpeg for
//! videos, with the area filter of [`crate::source::resize`] otherwise), and optionally the
//! static-background subtraction of [`background`].
//!
//! [`load_clip`] reads a source once and keeps only what it needs, so memory stays flat:
//!
//! - **Video file.** Every frame is decoded and scaled by ffmpeg; the small scaled frames are
//!   kept until the end of the file (at most 16 MiB of them), and the N are then chosen exactly
//!   from the true decoded count. Asking the container for a count first would cost a second
//!   program start (`ffprobe`, as long as decoding a short clip) and the header can be wrong
//!   (a truncated file decodes fewer frames than it states). A longer file stops at the limit,
//!   asks `ffprobe` for the count and decodes again with ffmpeg's `select` filter passing only
//!   the N frames (plus a sentinel one past the count, to catch a count that is too small); if
//!   the count turns out wrong it counts the decoded frames and selects again. A file of 16 MiB
//!   or more goes straight to the probe and the `select` pass, and `select` also saves ffmpeg
//!   the scaling of every unsampled frame.
//! - **Stream or camera** (no count, cannot be read twice): the same buffer, which past the limit
//!   decimates (keeps every 2nd, 4th, ... frame); N frames are then uniform to within one stride
//!   and [`Clip::exact`] is `false`.
//! - **Image folder.** The count is the number of files; only the N sampled images are decoded.
//!
//! A truncated file that still decodes in part is used as far as it decodes (the count is what
//! decoded, no warning); one of which nothing decodes is an error.

pub mod background;
pub mod temporal;

use serde::{Deserialize, Serialize};

use crate::frame::{Frame, GrayFrame, RgbFrame};
use crate::source::ffmpeg::FfmpegSource;
use crate::source::{FrameSource, ImageFolder, Input, Resizer, SourceOptions};
use crate::{Error, Result};

use temporal::{DecimatingBuffer, pick, sample_indices};

/// Scaled frames a load may hold before it changes strategy (see the module documentation).
const BUFFER_BYTES: usize = 16 << 20;

/// Files at least this large are probed first and read with `select` at once: at usual bitrates
/// they hold more frames than the buffer, and the probe costs little beside their decoding.
const PROBE_FIRST_BYTES: u64 = 16 << 20;

/// Most frames a clip may keep. It bounds ffmpeg's `select` expression, one term a frame, well
/// below the 128 KiB a single command-line argument may have on Linux.
pub const MAX_FRAMES: usize = 1000;

/// How to subtract a background.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackgroundMode {
    /// Frames are used as they are.
    #[default]
    None,
    /// `|frame - median|`, the median per pixel over the sampled frames (see [`background`]).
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

/// Reads `input` into a grayscale [`Clip`] (see the module documentation for the strategy).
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
    let mut clip = match input {
        Input::Images(dir) => load_images(dir, cfg)?,
        Input::File(_) => load_file(input, cfg)?,
        Input::Stream { .. } => {
            let mut src = FfmpegSource::spawn(input, cfg.size(), F::FORMAT, None)?;
            stream(&mut src, cfg, true)?.ok_or_else(|| {
                Error::data(format!(
                    "internal: the frame buffer for {input} overflowed although it decimates"
                ))
            })?
        }
    };
    if clip.frames.is_empty() {
        return Err(Error::input(
            input.path(),
            "has no frames (nothing decoded): give a video with at least one frame",
        ));
    }
    finish(&mut clip, cfg)?;
    Ok(clip)
}

fn finish<F: Frame>(clip: &mut Clip<F>, cfg: &PreprocessConfig) -> Result<()> {
    if cfg.background == BackgroundMode::Median {
        background::subtract_median(&mut clip.frames)?;
    }
    Ok(())
}

/// Frames of the configured size a load may hold: the byte budget, but never fewer than 2N (a
/// decimated buffer must still hold N after halving).
fn capacity<F: Frame>(cfg: &PreprocessConfig) -> usize {
    let bytes = cfg.width * cfg.height * F::FORMAT.channels();
    (BUFFER_BYTES / bytes.max(1)).max(2 * cfg.frames)
}

/// Reads all of `src`, keeping scaled frames in a [`DecimatingBuffer`]. Without `decimate`,
/// returns `None` as soon as the buffer would have to drop frames.
fn stream<F: Frame>(
    src: &mut dyn FrameSource,
    cfg: &PreprocessConfig,
    decimate: bool,
) -> Result<Option<Clip<F>>> {
    let cap = capacity::<F>(cfg);
    let mut buf: DecimatingBuffer<F> = DecimatingBuffer::new(cfg.size(), cap);
    loop {
        if !decimate && buf.kept() + 1 >= cap {
            return Ok(None);
        }
        if buf.wants_next() {
            if !crate::source::read_frame(src, buf.slot())? {
                break;
            }
            buf.commit();
        } else {
            if !src.skip()? {
                break;
            }
            buf.skipped();
        }
    }
    let source_frames = buf.seen();
    let exact = !buf.is_decimated();
    let (frames, indices) = buf.finish(cfg.frames);
    Ok(Some(Clip { frames, indices, source_frames, exact }))
}

fn load_file<F: Frame>(input: &Input, cfg: &PreprocessConfig) -> Result<Clip<F>> {
    let bytes = match input {
        Input::File(path) => std::fs::metadata(path).map(|m| m.len()).unwrap_or(0),
        _ => 0,
    };
    if bytes < PROBE_FIRST_BYTES {
        let mut src = FfmpegSource::spawn(input, cfg.size(), F::FORMAT, None)?;
        if let Some(clip) = stream(&mut src, cfg, false)? {
            return Ok(clip);
        }
        // Dropping the source here kills the first ffmpeg before the next one starts.
    }
    let mut count = crate::source::ffmpeg::probe(input)?.frame_count;
    for _ in 0..2 {
        let n = match count {
            Some(n) => n,
            None => count_frames(input)?,
        };
        if n == 0 {
            return Err(Error::input(
                input.path(),
                "has no frames (nothing decoded): give a video with at least one frame",
            ));
        }
        if let Some(clip) = select_pass(input, cfg, n)? {
            return Ok(clip);
        }
        count = None;
    }
    Err(Error::input(
        input.path(),
        "ffmpeg decoded a different number of frames on each pass: re-encode the file (ffmpeg -i IN OUT.mp4)",
    ))
}

/// Decodes `input` once, keeping only the frames at `sample_indices(count, N)`. `None` when the
/// file does not have exactly `count` frames.
fn select_pass<F: Frame>(input: &Input, cfg: &PreprocessConfig, count: usize) -> Result<Option<Clip<F>>> {
    let indices = sample_indices(count, cfg.frames);
    let mut wanted = indices.clone();
    wanted.dedup();
    // The sentinel: a frame numbered `count` exists only if the count was too small.
    let mut select = wanted.clone();
    select.push(count);
    let mut src = FfmpegSource::spawn(input, cfg.size(), F::FORMAT, Some(&select))?;
    let mut frames = Vec::with_capacity(wanted.len());
    for _ in 0..wanted.len() {
        let mut f = F::blank(cfg.width, cfg.height);
        if !crate::source::read_frame(&mut src, &mut f)? {
            return Ok(None);
        }
        frames.push(f);
    }
    if src.skip()? {
        return Ok(None);
    }
    let picks: Vec<usize> = indices.iter().map(|i| wanted.partition_point(|w| w < i)).collect();
    Ok(Some(Clip { frames: pick(frames, &picks), indices, source_frames: count, exact: true }))
}

/// Frames that decode from `input`, counted through a 1x1 pipe (decoding, no real scaling).
fn count_frames(input: &Input) -> Result<usize> {
    let mut src = FfmpegSource::spawn(input, (1, 1), crate::frame::PixelFormat::Gray, None)?;
    let mut n = 0;
    while src.skip()? {
        n += 1;
    }
    Ok(n)
}

fn load_images<F: Frame>(dir: &std::path::Path, cfg: &PreprocessConfig) -> Result<Clip<F>> {
    let opts = SourceOptions { size: Some(cfg.size()), format: F::FORMAT };
    let mut src = ImageFolder::open(dir, &opts)?;
    let count = src.files().len();
    let indices = sample_indices(count, cfg.frames);
    let mut wanted = indices.clone();
    wanted.dedup();
    let mut frames = Vec::with_capacity(wanted.len());
    let mut next = 0;
    for &w in &wanted {
        while next < w {
            src.skip()?;
            next += 1;
        }
        let mut f = F::blank(cfg.width, cfg.height);
        if !crate::source::read_frame(&mut src, &mut f)? {
            return Err(Error::input(dir, "the folder changed while it was read: read it again"));
        }
        next += 1;
        frames.push(f);
    }
    let picks: Vec<usize> = indices.iter().map(|i| wanted.partition_point(|w| w < i)).collect();
    Ok(Clip { frames: pick(frames, &picks), indices, source_frames: count, exact: true })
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
