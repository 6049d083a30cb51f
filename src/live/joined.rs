//! A folder of gesture clips joined into one continuous stream, in memory, with the clips' known
//! boundaries as truth.
//!
//! The folder is a dataset of one sub-folder per class (`DIR/<class>/<clip>.mp4`, or frame
//! folders). Clips play in a seeded random order, each after a pause of 1 to 3 s that holds its
//! own first frame (so the scene changes at the start of the pause and is still when the gesture
//! begins); a last pause holds the final frame. Clips of the `unclassified` class (or any class
//! named in [`JoinOptions::negatives`]) become `label: None` segments: movements that are no
//! gesture.
//!
//! The stream has one frame rate and one frame size. Each clip plays at its own rate: stream
//! frame `j` of a clip shows the clip's frame `floor(j * clip_fps / fps)` (repeated or skipped as
//! the rates differ), so a gesture lasts as long as it was recorded. Only the clip being played is
//! open, and only one decoded frame is kept: memory does not grow with the number of clips.

use std::path::Path;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Segment, Truth};
use crate::dataset::{Dataset, SampleData};
use crate::frame::PixelFormat;
use crate::source::{self, FrameSource, Input, SourceOptions};
use crate::{Error, Result, RgbFrame};

/// How to join clips.
#[derive(Clone, Debug, PartialEq)]
pub struct JoinOptions {
    /// Seed of the order and of the pauses.
    pub seed: u64,
    /// Shortest and longest pause before a clip, seconds.
    pub pause_s: (f64, f64),
    /// Stream frame rate.
    pub fps: f64,
    /// Frame size; `None` takes the first clip's.
    pub size: Option<(usize, usize)>,
    /// Classes whose clips are no gesture (`label: None`); `unclassified` always is.
    pub negatives: Vec<String>,
}

impl Default for JoinOptions {
    /// Seed 0, pauses of 1 to 3 s, 30 fps, the first clip's size.
    fn default() -> Self {
        JoinOptions { seed: 0, pause_s: (1.0, 3.0), fps: 30.0, size: None, negatives: Vec::new() }
    }
}

/// One clip's place in the stream.
#[derive(Clone, Debug, PartialEq)]
pub struct JoinedClip {
    /// Where it is read from.
    pub input: Input,
    /// Its class, `None` for a negative class.
    pub label: Option<String>,
    /// Its own frame rate (the stream's when it states none).
    pub clip_fps: f64,
    /// Stream frame at which its pause begins.
    pub pause_start: usize,
    /// Frames of pause before it.
    pub pause_frames: usize,
    /// Stream frames it lasts.
    pub frames: usize,
}

impl JoinedClip {
    /// Stream frame of its first frame.
    pub fn start(&self) -> usize {
        self.pause_start + self.pause_frames
    }
}

/// The plan of a joined stream: which clip plays when. Build with [`Joined::open`], read the
/// truth with [`Joined::truth`], and play with [`Joined::frames`] (as often as wanted).
#[derive(Clone, Debug, PartialEq)]
pub struct Joined {
    clips: Vec<JoinedClip>,
    fps: f64,
    size: (usize, usize),
    tail_frames: usize,
}

impl Joined {
    /// Lists the clips of `dir`, probes each (size, rate, frame count: no decoding unless the
    /// container does not say), shuffles them and plans the pauses.
    pub fn open(dir: &Path, opts: &JoinOptions) -> Result<Joined> {
        let (lo, hi) = opts.pause_s;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi && hi <= 600.0) {
            return Err(Error::config(format!(
                "pauses of {lo} to {hi} s: give 0 <= shortest <= longest <= 600"
            )));
        }
        if !(opts.fps.is_finite() && opts.fps > 0.0 && opts.fps <= 240.0) {
            return Err(Error::config(format!("fps = {} must be in (0, 240]", opts.fps)));
        }
        let ds = Dataset::open(dir)?;
        let mut listed: Vec<(Input, Option<String>)> = Vec::new();
        for s in &ds.samples {
            let input = match &s.data {
                SampleData::Video(p) => Input::File(p.clone()),
                SampleData::Frames(p) => Input::Images(p.clone()),
                _ => return Err(Error::input(dir, format!("{} is not a video or a frame folder", s.name))),
            };
            let class = &ds.classes[s.class];
            let negative = class == crate::dataset::UNCLASSIFIED || opts.negatives.iter().any(|n| n == class);
            listed.push((input, (!negative).then(|| class.clone())));
        }
        if listed.is_empty() {
            return Err(Error::input(dir, "holds no clips: give a folder of class folders of videos"));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        listed.shuffle(&mut rng);
        let mut clips = Vec::with_capacity(listed.len());
        let mut size = opts.size;
        let mut at = 0usize;
        for (input, label) in listed {
            let info = source::probe(&input)?;
            size.get_or_insert((info.width, info.height));
            let clip_fps = info.fps.filter(|f| f.is_finite() && *f > 0.0).unwrap_or(opts.fps);
            let own = match info.frame_count {
                Some(n) if n > 0 => n,
                _ => count_frames(&input)?,
            };
            let frames = ((own as f64 * opts.fps / clip_fps).round() as usize).max(1);
            let pause_frames = (rng.random_range(lo..=hi) * opts.fps).round() as usize;
            clips.push(JoinedClip { input, label, clip_fps, pause_start: at, pause_frames, frames });
            at += pause_frames + frames;
        }
        let tail_frames = (rng.random_range(lo..=hi) * opts.fps).round() as usize;
        let size = size.unwrap_or((640, 480));
        Ok(Joined { clips, fps: opts.fps, size, tail_frames })
    }

    /// The clips in playing order.
    pub fn clips(&self) -> &[JoinedClip] {
        &self.clips
    }

    /// Frames per second of the stream.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// Frame size `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        self.size
    }

    /// Frames in the whole stream.
    pub fn frame_count(&self) -> usize {
        self.clips.last().map_or(0, |c| c.start() + c.frames) + self.tail_frames
    }

    /// Length in seconds.
    pub fn duration_s(&self) -> f64 {
        self.frame_count() as f64 / self.fps
    }

    /// One segment per clip, from its first to its last frame.
    pub fn truth(&self) -> Vec<Segment> {
        self.clips
            .iter()
            .map(|c| Segment {
                start: c.start() as f64 / self.fps,
                end: (c.start() + c.frames - 1) as f64 / self.fps,
                label: c.label.clone(),
                source: Some(c.input.to_string()),
            })
            .collect()
    }

    /// The truth as a truth file's contents.
    pub fn truth_file(&self) -> Result<Truth> {
        Truth::new(self.fps, self.duration_s(), self.truth())
    }

    /// Plays the stream: every frame with its time `k / fps`, decoding one clip at a time.
    pub fn frames(&self) -> JoinedFrames<'_> {
        JoinedFrames { plan: self, k: 0, clip: 0, source: None, held: RgbFrame::new(0, 0), decoded: 0 }
    }
}

/// Counts a clip's frames by reading it (for containers that do not say).
fn count_frames(input: &Input) -> Result<usize> {
    let mut src = source::open(input, &SourceOptions { size: Some((16, 16)), format: PixelFormat::Gray })?;
    let mut n = 0;
    while src.skip()? {
        n += 1;
    }
    if n == 0 {
        return Err(Error::input(input.path(), "no frames decoded: give a clip with at least one frame"));
    }
    Ok(n)
}

/// The frames of a [`Joined`] stream, one at a time (see [`Joined::frames`]).
pub struct JoinedFrames<'a> {
    plan: &'a Joined,
    k: usize,
    clip: usize,
    source: Option<Box<dyn FrameSource>>,
    held: RgbFrame,
    // Clip frames read so far; `held` is frame `decoded - 1`.
    decoded: usize,
}

impl JoinedFrames<'_> {
    /// Opens clip `c` and reads its first frame into `held`.
    fn open(&mut self, c: usize) -> Result<()> {
        let clip = &self.plan.clips[c];
        let opts = SourceOptions { size: Some(self.plan.size), format: PixelFormat::Rgb };
        let mut src = source::open(&clip.input, &opts)?;
        if !src.read_rgb(&mut self.held)? {
            return Err(Error::input(
                clip.input.path(),
                "no frames decoded: give a clip with at least one frame",
            ));
        }
        self.source = Some(src);
        self.clip = c;
        self.decoded = 1;
        Ok(())
    }

    /// Advances the open clip to its frame `index`; a clip shorter than announced holds its last.
    fn seek(&mut self, index: usize) -> Result<()> {
        while self.decoded <= index {
            let Some(src) = self.source.as_mut() else { return Ok(()) };
            if !src.read_rgb(&mut self.held)? {
                self.source = None;
                return Ok(());
            }
            self.decoded += 1;
        }
        Ok(())
    }

    fn frame(&mut self) -> Result<RgbFrame> {
        let plan = self.plan;
        // The clip whose pause or play holds frame k (the tail holds the last clip's last frame).
        let mut c = self.clip;
        while c + 1 < plan.clips.len() && self.k >= plan.clips[c + 1].pause_start {
            c += 1;
        }
        if self.decoded == 0 || c != self.clip {
            self.source = None;
            self.open(c)?;
        }
        let clip = &plan.clips[c];
        if self.k >= clip.start() {
            let j = self.k - clip.start();
            let index = if j >= clip.frames {
                usize::MAX
            } else {
                (j as f64 * clip.clip_fps / plan.fps + 1e-9).floor() as usize
            };
            self.seek(index)?;
        }
        Ok(self.held.clone())
    }
}

impl Iterator for JoinedFrames<'_> {
    type Item = Result<(RgbFrame, f64)>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.k >= self.plan.frame_count() || self.plan.clips.is_empty() {
            return None;
        }
        let item = self.frame().map(|f| (f, self.k as f64 / self.plan.fps));
        if item.is_err() {
            // A broken clip ends the stream: the error is the last item.
            self.k = usize::MAX;
        } else {
            self.k += 1;
        }
        Some(item)
    }
}
