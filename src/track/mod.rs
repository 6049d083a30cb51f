//! The tracking stage: a video in, what the hands (and, for signs, the body) do in each frame out.
//! Four methods sit behind one seam ([`TrackMethod`], [`track_clip`]; the track of a clip is a
//! [`Track`] whatever made it):
//!
//! - **classical** (no model files; the default where the hand models are not installed): the
//!   fingertip path of an egocentric pointing-gesture video, ready for the series classifiers
//!   trained on EgoGestAR's trajectory files; described below;
//! - **learned** ([`learned`]): MediaPipe's palm detector and 21 hand landmarks;
//! - **hybrid** (the default for hands where the models are installed, [`default_method`]): the
//!   learned landmarks only as often as the hand's motion needs, the classical tracker in between;
//! - **holistic** ([`holistic`], the default for signs): the body's pose and both hands from it,
//!   as MediaPipe's Holistic graph follows them.
//!
//! The classical tracker works on a whole clip at a reduced resolution ([`TrackerConfig::work_width`]):
//!
//! 1. **Background** (`background`): each frame is registered to the clip's background by a
//!    translation (phase correlation, for a moving camera); the background is the per-pixel median
//!    of the registered frames. A pixel's *difference* is the sum of its absolute RGB differences
//!    from the background, divided by a per-frame threshold (a multiple of that frame's median
//!    difference, so that noise and exposure drift scale it, never below [`TrackerConfig::diff_min`]).
//! 2. **Colour** (`colour`): the largest region of clearly different pixels in every frame trains
//!    a per-clip hand histogram, the rest a background histogram (YCrCb); their log ratio is each
//!    colour's evidence for "hand".
//! 3. **Hand** (`blob`): a pixel is hand when `ln(difference) + colour_weight * log ratio > 0`
//!    (and its difference is not negligible); after a 3x3 majority filter, the hand is the largest
//!    8-connected region, regions touching the left, right or bottom edge (where an arm enters)
//!    counting double.
//! 4. **Fingertip** (`fingertip`): the mean of the region's topmost pixels. The number of
//!    prominent peaks of its upper profile (fingertip candidates) and its width just below the
//!    tip describe the hand's shape.
//! 5. **Path** (`path`): detections are grouped into runs that move at most
//!    [`TrackerConfig::max_step`] per frame; the longest run is kept, its gaps interpolated and the
//!    path smoothed. The hand's shape over the path ([`ShapeCue`]) lets the decision stage reject
//!    clips that are no pointing gesture (`crate::decision::hand`).
//!
//! Coordinates are ORIGINAL-frame pixels (pixel centres at integers, y growing downward, as in
//! EgoGestAR's trajectory files, whose values span 0..640 x 0..480). The median background needs
//! the whole clip: this is an offline tracker of recorded gestures; live use would need a running
//! background model.

pub(crate) mod background;
pub(crate) mod blob;
pub mod body;
pub(crate) mod candidates;
mod clip;
pub(crate) mod colour;
mod config;
pub(crate) mod fingertip;
pub mod hand_shape;
pub mod holistic;
pub mod learned;
pub mod overlay;
pub(crate) mod path;
mod tracker;

use serde::{Deserialize, Serialize};

use crate::frame::RgbFrame;
use crate::sequence::Sequence;
use crate::source::{self, Input, Resizer, SourceOptions};
use crate::{Error, Result};

pub use clip::{TrackedClip, default_method, track_clip, why_not_tracked};
pub use config::{HandModels, ModelSize, TrackMethod, TrackerConfig};

use tracker::Tracker;

/// Bumped whenever a tracker's output for the same frames and settings changes: the track cache
/// (`MUDRA_TRACK_CACHE`) keeps tracks under it, so that older ones are tracked afresh.
pub const TRACKS_REVISION: u32 = 2;

/// What the tracker found in one frame. Coordinates are original-frame pixels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameTrack {
    /// The detected fingertip `[x, y]`, `None` when no hand region was found.
    pub fingertip: Option<[f64; 2]>,
    /// Share (0..=1) of the hand region's pixels whose colour is more likely hand than background;
    /// 0 without a region.
    pub confidence: f64,
    /// The hand region's bounding box `[x0, y0, x1, y1]` (pixel edges, not centres).
    pub bbox: Option<[f64; 4]>,
    /// The hand region's outline, a closed polygon (at most `outline_points` points).
    pub outline: Vec<[f32; 2]>,
    /// Hand region area as a fraction of the frame.
    pub area: f64,
    /// Fingertip candidates: prominent peaks of the region's upper profile (1 for a pointing
    /// finger, more for an open hand or spread fingers, 0 without a region).
    pub candidates: usize,
    /// Width of the region just below its top ([`TrackerConfig::tip_width_depth`]), as a
    /// fraction of the frame width: small for one finger, large for an open hand.
    pub tip_width: f64,
    /// Camera shift of this frame against the background `[dx, dy]`: the frame shows the
    /// background moved by this much.
    pub shift: [f64; 2],
    /// True when this frame's detection is part of the kept path.
    pub in_path: bool,
    /// The 21 hand landmarks in MediaPipe's order (wrist, then each finger from its base to its
    /// tip), image pixels, when a learned tracker ran the landmark model on this frame; empty
    /// otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub landmarks: Vec<[f32; 2]>,
    /// The same landmarks in 3-D, metres about the hand's centre, in the image's axes (x right,
    /// y down, z away from the camera): the landmark model's world landmarks, which
    /// [`hand_shape`] reads the hand's shape from. Empty where `landmarks` is.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub world: Vec<[f32; 3]>,
}

impl FrameTrack {
    /// A frame in which no hand was found.
    pub fn none() -> FrameTrack {
        FrameTrack {
            fingertip: None,
            confidence: 0.0,
            bbox: None,
            outline: Vec::new(),
            area: 0.0,
            candidates: 0,
            tip_width: 0.0,
            shift: [0.0, 0.0],
            in_path: false,
            landmarks: Vec::new(),
            world: Vec::new(),
        }
    }
}

/// How tracking went, overall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackStatus {
    /// A path of at least `min_path_frames` frames.
    Tracked,
    /// A path was found but is shorter than `min_path_frames`: probably not a gesture.
    TooShort,
    /// No hand region in any frame (no motion, a black video, nothing hand-coloured).
    NoHand,
    /// The clip has a single frame: with no motion there is no background to subtract.
    SingleFrame,
}

/// Shape of the hand over the kept path, a cue for rejecting hands that are not pointing.
///
/// The unclassified clips of EgoGestAR are open-hand or several-finger waves; a topmost-point
/// tracker turns them into short wiggles that look like gestures. A pointing hand has one
/// fingertip candidate in most frames and a narrow tip.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ShapeCue {
    /// Frames with a detection in the kept path.
    pub frames: usize,
    /// Share of those frames with exactly one fingertip candidate.
    pub pointing_share: f64,
    /// Mean number of fingertip candidates over those frames.
    pub mean_candidates: f64,
    /// Median tip width (fraction of the frame width) over those frames.
    pub median_tip_width: f64,
    /// True when the shape comes from the learned tracker's 21 landmarks: a "fingertip
    /// candidate" is then an extended finger, so `pointing_share` is the share of frames in which
    /// one finger alone (the thumb aside) is extended.
    #[serde(default)]
    pub landmarks: bool,
}

impl ShapeCue {
    /// True when the hand points: at least `min_share` of its frames show exactly one fingertip
    /// candidate (0.5 is a sensible rule).
    pub fn is_pointing(&self, min_share: f64) -> bool {
        self.frames > 0 && self.pointing_share >= min_share
    }
}

/// The tracking of one clip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// Original frame width, pixels.
    pub width: usize,
    /// Original frame height, pixels.
    pub height: usize,
    /// Frame rate used for the time-based settings.
    pub fps: f64,
    /// The size the tracker worked at.
    pub work_size: (usize, usize),
    /// One entry per frame.
    pub frames: Vec<FrameTrack>,
    /// Frame indices of the path points, consecutive.
    pub path_frames: Vec<usize>,
    /// The post-processed fingertip path (original pixels; background coordinates when
    /// `stabilise_path`), one point per entry of `path_frames`.
    pub path_points: Vec<[f64; 2]>,
    /// Overall outcome.
    pub status: TrackStatus,
    /// Hand shape over the kept path.
    pub shape: ShapeCue,
    /// The body and both hands in each frame, from the holistic tracker (one entry a frame);
    /// empty from the hand trackers.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub body: Vec<body::BodyFrame>,
}

impl Track {
    /// The path as a 2-column [`Sequence`] of `x y` rows (empty when nothing was tracked), the
    /// input of [`crate::features::series::SeriesFeature::Path`].
    pub fn path(&self) -> Sequence {
        let data = self.path_points.iter().flat_map(|p| *p).collect();
        Sequence::from_vec(2, data).unwrap_or_else(|_| Sequence::new(2))
    }

    /// True when the path is long enough to classify.
    pub fn is_tracked(&self) -> bool {
        self.status == TrackStatus::Tracked
    }
}

/// Decodes `input` at the tracker's working size (ffmpeg scales while decoding) and tracks it.
/// Coordinates come back in the input's own pixel size.
pub fn track_video(input: &Input, cfg: &TrackerConfig) -> Result<Track> {
    cfg.validate()?;
    let info = source::probe(input)?;
    let work = cfg.work_size(info.width, info.height);
    let frames: Vec<RgbFrame> =
        source::decode_all(input, &SourceOptions { size: Some(work), ..Default::default() })?;
    track_work_frames(&frames, (info.width, info.height), info.fps.unwrap_or(30.0), cfg)
}

/// Tracks frames already at the working size ([`TrackerConfig::work_size`] of `original`), e.g.
/// decoded small by ffmpeg; coordinates come back in `original` pixels. This is the tracking cost
/// alone, without decoding or resizing.
pub fn track_work_frames(
    frames: &[RgbFrame],
    original: (usize, usize),
    fps: f64,
    cfg: &TrackerConfig,
) -> Result<Track> {
    cfg.validate()?;
    if original.0 == 0 || original.1 == 0 {
        return Err(Error::data(format!("tracker: original size {}x{} is empty", original.0, original.1)));
    }
    let work = cfg.work_size(original.0, original.1);
    let data: Vec<&[u8]> = frames.iter().map(|f| f.data.as_slice()).collect();
    for (i, f) in frames.iter().enumerate() {
        if (f.width, f.height) != work || f.data.len() != 3 * work.0 * work.1 {
            return Err(Error::data(format!(
                "tracker: frame {i} is {}x{} ({} bytes), the working size for {}x{} is {}x{}",
                f.width,
                f.height,
                f.data.len(),
                original.0,
                original.1,
                work.0,
                work.1
            )));
        }
    }
    if data.is_empty() {
        return Err(Error::data("tracker: no frames to track; give at least one"));
    }
    let fps = if fps.is_finite() && fps > 0.0 { fps } else { 30.0 };
    Tracker::new(cfg, work, original, fps)?.run(&data)
}

/// Tracks frames already in memory (all of one size), shrinking them to the working size first.
/// `fps` scales the time-based settings (30 if not a positive number).
pub fn track_frames(frames: &[RgbFrame], fps: f64, cfg: &TrackerConfig) -> Result<Track> {
    cfg.validate()?;
    let Some(first) = frames.first() else {
        return Err(Error::data("tracker: no frames to track; give at least one"));
    };
    let (w, h) = (first.width, first.height);
    for (i, f) in frames.iter().enumerate() {
        if f.width != w || f.height != h || f.data.len() != 3 * w * h || w == 0 || h == 0 {
            return Err(Error::data(format!(
                "tracker: frame {i} is {}x{} with {} bytes, frame 0 is {w}x{h}: give frames of \
                 one size (RGB, 3 bytes a pixel)",
                f.width,
                f.height,
                f.data.len()
            )));
        }
    }
    track_work_frames(&to_work_size(frames, cfg), (w, h), fps, cfg)
}

/// Frames of one size shrunk to the tracker's working size ([`TrackerConfig::work_size`]).
pub fn to_work_size(frames: &[RgbFrame], cfg: &TrackerConfig) -> Vec<RgbFrame> {
    let Some(first) = frames.first() else { return Vec::new() };
    let size = (first.width, first.height);
    let work = cfg.work_size(size.0, size.1);
    let mut resizer = Resizer::new(size, work, 3);
    frames
        .iter()
        .map(|f| {
            let mut out = RgbFrame::new(work.0, work.1);
            resizer.resize(&f.data, &mut out.data);
            out
        })
        .collect()
}
