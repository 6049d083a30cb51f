//! Classical hand and fingertip tracking in egocentric pointing-gesture videos: a video in, a
//! fingertip path out, ready for the series classifiers trained on EgoGestAR's trajectory files.
//!
//! The tracker works on a whole clip at a reduced resolution ([`TrackerConfig::work_width`]):
//!
//! 1. **Background** ([`background`]): each frame is registered to the clip's background by a
//!    translation (phase correlation, for a moving camera); the background is the per-pixel median
//!    of the registered frames. A pixel's *difference* is the sum of its absolute RGB differences
//!    from the background, divided by a per-frame threshold (a multiple of that frame's median
//!    difference, so that noise and exposure drift scale it, never below [`TrackerConfig::diff_min`]).
//! 2. **Colour** ([`colour`]): the largest region of clearly different pixels in every frame trains
//!    a per-clip hand histogram, the rest a background histogram (YCrCb); their log ratio is each
//!    colour's evidence for "hand".
//! 3. **Hand** ([`blob`]): a pixel is hand when `ln(difference) + colour_weight * log ratio > 0`
//!    (and its difference is not negligible); after a 3x3 majority filter, the hand is the largest
//!    8-connected region, regions touching the left, right or bottom edge (where an arm enters)
//!    counting double.
//! 4. **Fingertip** ([`fingertip`]): the mean of the region's topmost pixels. The number of
//!    prominent peaks of its upper profile (fingertip candidates) and its width just below the
//!    tip describe the hand's shape.
//! 5. **Path** ([`path`]): detections are grouped into runs that move at most
//!    [`TrackerConfig::max_step`] per frame; the longest run is kept, its gaps interpolated and the
//!    path smoothed.
//! 6. **Rejection** ([`reject`]): a clip whose 1-NN match is ambiguous and whose hand has a wide
//!    tip (an open hand, not one pointing finger) is not a gesture.
//!
//! Coordinates are ORIGINAL-frame pixels (pixel centres at integers, y growing downward, as in
//! EgoGestAR's trajectory files, whose values span 0..640 x 0..480). The median background needs
//! the whole clip: this is an offline tracker of recorded gestures; live use would need a running
//! background model.

pub mod background;
pub mod blob;
pub mod colour;
pub mod fingertip;
pub mod overlay;
pub mod path;
pub mod reject;

use serde::{Deserialize, Serialize};

use crate::frame::RgbFrame;
use crate::sequence::Sequence;
use crate::source::{self, Input, PixelFormat, Resizer, SourceOptions};
use crate::{Error, Result};

pub use reject::{RejectionRule, reject};

use background::{PhaseCorrelator, median_background};
use blob::{Blob, Labeller, choose_hand, outline};
use colour::ColourModel;

/// Parameters of the tracker. Every length is relative to the frame (a fraction of its width,
/// height or diagonal), so a setting means the same at any resolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerConfig {
    /// Width the tracker works at, in pixels (8..=1280); the height keeps the aspect ratio.
    /// 160 (160x120 for 4:3 video) is fast and enough for a pointing finger.
    pub work_width: usize,
    /// At most this many frames, evenly spread, make the median background (>= 1).
    pub background_frames: usize,
    /// Register frames to the background (camera motion). Off for a fixed camera.
    pub align: bool,
    /// Registration passes (1..=3): the first registers against the median of the unregistered
    /// frames (blurred when the camera moves), each further one against the median of the frames
    /// as the previous pass registered them.
    pub align_passes: usize,
    /// Largest camera shift searched, as a fraction of the frame's width and height (0..=0.5).
    pub max_shift: f64,
    /// A pixel differs from the background when its difference exceeds this many times the
    /// frame's median difference ...
    pub diff_noise_k: f64,
    /// ... and at least this much (sum of absolute RGB differences, 0..=765).
    pub diff_min: f64,
    /// Luma bins of the colour model (1..=64).
    pub luma_bins: usize,
    /// Cr and Cb bins of the colour model (2..=128).
    pub chroma_bins: usize,
    /// Weight of the colour log ratio against the log of the relative difference (>= 0; 0 is
    /// background subtraction alone).
    pub colour_weight: f64,
    /// Pixels whose relative difference is below this are never hand, whatever their colour
    /// (0..=1).
    pub diff_floor: f64,
    /// Smallest hand region, as a fraction of the frame's area (0..1).
    pub min_area: f64,
    /// Factor by which a region touching the left, right or bottom edge outweighs others (>= 1).
    pub edge_bonus: f64,
    /// The fingertip is the mean of the region's pixels in this top fraction of the frame height.
    pub tip_depth: f64,
    /// A fingertip candidate is a peak of the region's upper profile at least this prominent, as
    /// a fraction of the frame height.
    pub candidate_prominence: f64,
    /// The tip width is measured over this fraction of the frame height below the tip.
    pub tip_width_depth: f64,
    /// Largest fingertip move between consecutive frames of one run, as a fraction of the frame
    /// diagonal per 1/30 s (scaled by the frame rate).
    pub max_step: f64,
    /// Longest gap (seconds) without a detection inside one run.
    pub max_gap_s: f64,
    /// Moving-average window of the path, in frames (0 or 1: none).
    pub smooth: usize,
    /// A path of fewer frames than this is [`TrackStatus::TooShort`] (>= 2).
    pub min_path_frames: usize,
    /// Most outline points kept per frame (for overlays; 0 keeps none).
    pub outline_points: usize,
    /// Reject "ghosts": pixels that differ from the background only because the background image
    /// holds the hand there (a hand that stayed put long enough to enter the median) and the
    /// frame shows what is really behind it. A pixel is not hand when the background image's
    /// colour at that place is more hand-like (colour log ratio) than the frame's, by more than
    /// this margin (>= 0; a negative value turns the check off).
    pub ghost_margin: f64,
    /// Rounds of colour learning (1..=4): the first learns from the largest moving region, each
    /// further round from the hand regions the previous model (with the ghost check) finds.
    pub colour_rounds: usize,
    /// Express the path in background coordinates (the camera's motion removed) instead of image
    /// coordinates.
    pub stabilise_path: bool,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            work_width: 160,
            background_frames: 32,
            align: true,
            align_passes: 2,
            max_shift: 0.15,
            diff_noise_k: 4.0,
            diff_min: 30.0,
            luma_bins: 4,
            chroma_bins: 32,
            colour_weight: 1.0,
            diff_floor: 0.35,
            min_area: 0.003,
            edge_bonus: 2.0,
            tip_depth: 0.02,
            candidate_prominence: 0.06,
            tip_width_depth: 0.1,
            max_step: 0.08,
            max_gap_s: 0.6,
            smooth: 5,
            min_path_frames: 6,
            outline_points: 200,
            stabilise_path: false,
            ghost_margin: 1.0,
            colour_rounds: 2,
        }
    }
}

impl TrackerConfig {
    /// Checks every parameter; the message names the bad one and its range.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, range: &str, v: String| {
            Err(Error::config(format!("tracker: {name} is {v}; it must be {range}")))
        };
        let in_range = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        if !(8..=1280).contains(&self.work_width) {
            return bad("work_width", "8..=1280 pixels (160 is usual)", self.work_width.to_string());
        }
        if self.background_frames == 0 {
            return bad("background_frames", "at least 1 (64 is usual)", "0".into());
        }
        for (name, v, lo, hi) in [
            ("max_shift", self.max_shift, 0.0, 0.5),
            ("diff_noise_k", self.diff_noise_k, 0.0, 1e3),
            ("diff_min", self.diff_min, 0.0, 765.0),
            ("colour_weight", self.colour_weight, 0.0, 1e3),
            ("diff_floor", self.diff_floor, 0.0, 1.0),
            ("min_area", self.min_area, 0.0, 1.0),
            ("edge_bonus", self.edge_bonus, 1.0, 1e6),
            ("tip_depth", self.tip_depth, 0.0, 1.0),
            ("candidate_prominence", self.candidate_prominence, 0.0, 1.0),
            ("tip_width_depth", self.tip_width_depth, 0.0, 1.0),
            ("max_step", self.max_step, 1e-6, 10.0),
            ("max_gap_s", self.max_gap_s, 0.0, 1e3),
            ("ghost_margin", self.ghost_margin, -1e3, 1e3),
        ] {
            if !in_range(v, lo, hi) {
                return bad(name, &format!("a number in [{lo}, {hi}]"), v.to_string());
            }
        }
        if self.diff_noise_k == 0.0 && self.diff_min == 0.0 {
            return Err(Error::config(
                "tracker: diff_noise_k and diff_min are both 0, so every pixel would differ from \
                 the background; set diff_min (30 is usual)",
            ));
        }
        if !(1..=3).contains(&self.align_passes) {
            return bad("align_passes", "1..=3 (2 is usual)", self.align_passes.to_string());
        }
        if !(1..=4).contains(&self.colour_rounds) {
            return bad("colour_rounds", "1..=4 (2 is usual)", self.colour_rounds.to_string());
        }
        if self.min_path_frames < 2 {
            return bad("min_path_frames", "at least 2 (6 is usual)", self.min_path_frames.to_string());
        }
        ColourModel::new(self.luma_bins, self.chroma_bins).map(|_| ())
    }

    /// The working size for frames of `width` x `height`: `work_width` wide (never wider than the
    /// frame), the height keeping the aspect ratio, both at least 1.
    pub fn work_size(&self, width: usize, height: usize) -> (usize, usize) {
        let w = self.work_width.min(width).max(1);
        let h = ((height as f64 * w as f64 / width.max(1) as f64).round() as usize).max(1);
        (w, h)
    }
}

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
}

impl Track {
    /// The path as a 2-column [`Sequence`] of `x y` rows (empty when nothing was tracked), the
    /// input of [`crate::series::SeriesFeature::Path`].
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
    let mut src = source::open(input, &SourceOptions { size: Some(work), format: PixelFormat::Rgb })?;
    let mut frames = Vec::with_capacity(info.frame_count.unwrap_or(64).min(10_000));
    loop {
        let mut f = RgbFrame::new(work.0, work.1);
        if !src.read_rgb(&mut f)? {
            break;
        }
        frames.push(f);
    }
    if frames.is_empty() {
        return Err(Error::input(input.path(), "no frames decoded: is it a video?"));
    }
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
    let work = cfg.work_size(w, h);
    let mut resizer = Resizer::new((w, h), work, 3);
    let small: Vec<RgbFrame> = frames
        .iter()
        .map(|f| {
            let mut out = RgbFrame::new(work.0, work.1);
            resizer.resize(&f.data, &mut out.data);
            out
        })
        .collect();
    track_work_frames(&small, (w, h), fps, cfg)
}

/// Buffers of one clip's tracking at the working size, allocated once.
struct Tracker<'a> {
    cfg: &'a TrackerConfig,
    w: usize,
    h: usize,
    orig: (usize, usize),
    fps: f64,
    colsum: Vec<u8>,
    coloured: Vec<u8>,
    mask: Vec<u8>,
    filtered: Vec<u8>,
    labeller: Labeller,
    profile: Vec<usize>,
    hist: Vec<u32>,
}

impl<'a> Tracker<'a> {
    fn new(cfg: &'a TrackerConfig, work: (usize, usize), orig: (usize, usize), fps: f64) -> Result<Self> {
        let (w, h) = work;
        Ok(Tracker {
            cfg,
            w,
            h,
            orig,
            fps,
            colsum: vec![0; w * h],
            coloured: vec![0; w * h],
            mask: vec![0; w * h],
            filtered: vec![0; w * h],
            labeller: Labeller::default(),
            profile: Vec::with_capacity(w),
            hist: vec![0; 766],
        })
    }

    fn run(mut self, frames: &[&[u8]]) -> Result<Track> {
        let (w, h) = (self.w, self.h);
        let n = frames.len();
        let cfg = self.cfg;
        let mut track = Track {
            width: self.orig.0,
            height: self.orig.1,
            fps: self.fps,
            work_size: (w, h),
            frames: Vec::with_capacity(n),
            path_frames: Vec::new(),
            path_points: Vec::new(),
            status: TrackStatus::NoHand,
            shape: ShapeCue::default(),
        };
        let empty = FrameTrack {
            fingertip: None,
            confidence: 0.0,
            bbox: None,
            outline: Vec::new(),
            area: 0.0,
            candidates: 0,
            tip_width: 0.0,
            shift: [0.0, 0.0],
            in_path: false,
        };
        if n == 1 {
            track.frames.push(empty);
            track.status = TrackStatus::SingleFrame;
            return Ok(track);
        }

        // 1. Background and camera shifts: the camera's shifts are found against the median of
        // the unregistered frames, then against the median of the registered ones; the background
        // is the median of the registered frames.
        let px = w * h;
        let step = n.div_ceil(cfg.background_frames);
        let sample: Vec<usize> = (0..n).step_by(step.max(1)).collect();
        let refs: Vec<&[u8]> = sample.iter().map(|&i| frames[i]).collect();
        let mut shifts = vec![(0i32, 0i32); n];
        if cfg.align {
            let mut gray = vec![0u8; px];
            let mut reference = vec![0u8; px];
            let max =
                ((cfg.max_shift * w as f64).round() as usize, (cfg.max_shift * h as f64).round() as usize);
            let mut pc = PhaseCorrelator::new(w, h);
            let mut previous: Vec<(i32, i32)> = Vec::new();
            for pass in 0..cfg.align_passes {
                let sub: Vec<(i32, i32)> = sample.iter().map(|&i| shifts[i]).collect();
                // Unchanged sample shifts give the same reference and so the same shifts again:
                // a still camera costs one pass.
                if pass > 0 && sub == previous {
                    break;
                }
                previous.clone_from(&sub);
                source::rgb_to_gray(&median_background(&refs, &sub, w, h, 3), &mut reference);
                pc.set_reference(&reference);
                for (s, f) in shifts.iter_mut().zip(frames) {
                    source::rgb_to_gray(f, &mut gray);
                    let (dx, dy, _) = pc.shift(&gray, max);
                    *s = (dx, dy);
                }
            }
        }
        let sub: Vec<(i32, i32)> = sample.iter().map(|&i| shifts[i]).collect();
        let bg = median_background(&refs, &sub, w, h, 3);

        // 2. Every frame's difference and colour bins, computed once for all passes.
        let mut model = ColourModel::new(cfg.luma_bins, cfg.chroma_bins)?;
        let mut diffs = vec![0f32; n * px];
        let mut bins = vec![0u32; n * px];
        for (((f, &s), d), fb) in
            frames.iter().zip(&shifts).zip(diffs.chunks_exact_mut(px)).zip(bins.chunks_exact_mut(px))
        {
            self.difference(f, &bg, s, d);
            for (b, p) in fb.iter_mut().zip(f.chunks_exact(3)) {
                *b = model.bin(p) as u32;
            }
        }
        let bg_bins: Vec<u32> = bg.chunks_exact(3).map(|p| model.bin(p) as u32).collect();

        // Colour model: first from the largest clearly-moving region of every frame, then
        // (`colour_rounds` > 1) again from the hand regions that model and the ghost check find,
        // which drops ghosts and clutter that only differ from the background.
        let min_area = (cfg.min_area * px as f64).ceil() as usize;
        let mut use_colour = false;
        let mut bg_lr = vec![0f32; px];
        for round in 0..cfg.colour_rounds.max(1) {
            let mut next = ColourModel::new(cfg.luma_bins, cfg.chroma_bins)?;
            // The background-sample frames are enough to learn colours from.
            for i in 0..n {
                let (d, fb) = (&diffs[i * px..(i + 1) * px], &bins[i * px..(i + 1) * px]);
                let colour = (round > 0 && use_colour).then_some((&model, bg_lr.as_slice()));
                let hand = self.segment(d, fb, shifts[i], colour, min_area).map(|b| b.label);
                let labels = self.labeller.labels();
                for k in 0..px {
                    if Some(labels[k]) == hand {
                        next.add_hand(fb[k] as usize);
                    } else if k % 3 == 0 && self.filtered[k] == 0 {
                        next.add_background(fb[k] as usize, 3.0);
                    }
                }
            }
            if next.hand_samples() == 0.0 {
                break;
            }
            next.finish();
            model = next;
            use_colour = cfg.colour_weight > 0.0;
            for (l, &b) in bg_lr.iter_mut().zip(&bg_bins) {
                *l = model.log_ratio(b as usize);
            }
        }

        // 3-4. Hand region and fingertip in every frame.
        let (sx, sy) = (self.orig.0 as f64 / w as f64, self.orig.1 as f64 / h as f64);
        let to_orig = |x: f64, y: f64| [(x + 0.5) * sx - 0.5, (y + 0.5) * sy - 0.5];
        let tip_rows = (cfg.tip_depth * h as f64).round() as usize;
        let prominence = (cfg.candidate_prominence * h as f64).round().max(1.0) as usize;
        let width_rows = (cfg.tip_width_depth * h as f64).round() as usize;
        for i in 0..n {
            let (d, fb, s) = (&diffs[i * px..(i + 1) * px], &bins[i * px..(i + 1) * px], shifts[i]);
            let colour = use_colour.then_some((&model, bg_lr.as_slice()));
            let mut ft = FrameTrack { shift: [s.0 as f64 * sx, s.1 as f64 * sy], ..empty.clone() };
            if let Some(b) = self.segment(d, fb, s, colour, min_area) {
                let labels = self.labeller.labels();
                let tip = fingertip::topmost(labels, w, &b, tip_rows);
                fingertip::upper_profile(labels, w, &b, &mut self.profile);
                let coloured =
                    labels.iter().zip(&self.coloured).filter(|(l, c)| **l == b.label && **c == 1).count();
                let [x0, y0, x1, y1] = b.bbox;
                ft.fingertip = Some(to_orig(tip[0], tip[1]));
                ft.confidence = coloured as f64 / b.area as f64;
                ft.bbox = Some([x0 as f64 * sx, y0 as f64 * sy, (x1 + 1) as f64 * sx, (y1 + 1) as f64 * sy]);
                ft.area = b.area as f64 / px as f64;
                ft.candidates = fingertip::count_peaks(&self.profile, prominence);
                ft.tip_width = fingertip::tip_width(labels, w, &b, width_rows) as f64 / w as f64;
                if cfg.outline_points > 0 {
                    ft.outline = outline(labels, w, h, b.label, cfg.outline_points)
                        .into_iter()
                        .map(|p| {
                            let o = to_orig(p[0] as f64, p[1] as f64);
                            [o[0] as f32, o[1] as f32]
                        })
                        .collect();
                }
            }
            track.frames.push(ft);
        }

        // 5. Path.
        let tips: Vec<Option<[f64; 2]>> = track
            .frames
            .iter()
            .map(|f| {
                f.fingertip
                    .map(|p| if cfg.stabilise_path { [p[0] - f.shift[0], p[1] - f.shift[1]] } else { p })
            })
            .collect();
        if tips.iter().all(Option::is_none) {
            track.status = TrackStatus::NoHand;
            return Ok(track);
        }
        let diag = (self.orig.0 as f64).hypot(self.orig.1 as f64);
        let max_step = cfg.max_step * diag * 30.0 / self.fps;
        let max_gap = (cfg.max_gap_s * self.fps).round() as usize;
        let keep = path::longest_run(&tips, max_step, max_gap);
        let filled = path::interpolate(&tips, &keep);
        track.path_frames = filled.iter().map(|p| p.0).collect();
        track.path_points = filled.iter().map(|p| p.1).collect();
        path::smooth(&mut track.path_points, cfg.smooth);
        let mut kept = Vec::new();
        for (f, &k) in track.frames.iter_mut().zip(&keep) {
            f.in_path = k;
            if k {
                kept.push((f.candidates, f.tip_width));
            }
        }
        let m = kept.len();
        let mut widths: Vec<f64> = kept.iter().map(|k| k.1).collect();
        track.shape = ShapeCue {
            frames: m,
            pointing_share: kept.iter().filter(|k| k.0 == 1).count() as f64 / m.max(1) as f64,
            mean_candidates: kept.iter().map(|k| k.0 as f64).sum::<f64>() / m.max(1) as f64,
            median_tip_width: crate::bench::median(&mut widths),
        };
        track.status = if track.path_points.len() >= cfg.min_path_frames {
            TrackStatus::Tracked
        } else {
            TrackStatus::TooShort
        };
        Ok(track)
    }

    /// The hand region of one frame: pixels that differ from the background (`diff`, relative)
    /// and, with a colour model, whose difference and colour evidence together say hand and that
    /// are no ghost; majority-filtered, labelled (into `self.labeller`), the best region chosen.
    /// Also fills `self.coloured` (the colour alone says hand).
    fn segment(
        &mut self,
        diff: &[f32],
        bins: &[u32],
        (dx, dy): (i32, i32),
        colour: Option<(&ColourModel, &[f32])>,
        min_area: usize,
    ) -> Option<Blob> {
        let (w, h) = (self.w, self.h);
        match colour {
            None => {
                for ((m, c), &d) in self.mask.iter_mut().zip(&mut self.coloured).zip(diff) {
                    *m = u8::from(d > 1.0);
                    *c = 0;
                }
            }
            Some((model, bg_lr)) => {
                let floor = self.cfg.diff_floor as f32;
                let weight = self.cfg.colour_weight as f32;
                let ghosts = self.cfg.ghost_margin >= 0.0;
                let margin = self.cfg.ghost_margin as f32;
                for y in 0..h {
                    // The frame at (x, y) shows the background at (x - dx, y - dy).
                    let by = y as i32 - dy;
                    for x in 0..w {
                        let k = y * w + x;
                        let lr = model.log_ratio(bins[k] as usize);
                        self.coloured[k] = u8::from(lr > 0.0);
                        let d = diff[k];
                        let mut hand = d > floor && d.max(1e-6).ln() + weight * lr > 0.0;
                        let bx = x as i32 - dx;
                        if hand && ghosts && bx >= 0 && by >= 0 && (bx as usize) < w && (by as usize) < h {
                            // A ghost: the background image there is more hand-like than the frame.
                            let g = bg_lr[by as usize * w + bx as usize];
                            hand = !(g > 0.0 && g - lr > margin);
                        }
                        self.mask[k] = u8::from(hand);
                    }
                }
            }
        }
        majority(&self.mask, &mut self.filtered, &mut self.colsum, w, h);
        let blobs = self.labeller.label(&self.filtered, w, h);
        choose_hand(blobs, min_area, self.cfg.edge_bonus)
    }

    /// Fills `diff` with every pixel's difference from the background relative to the frame's
    /// threshold; pixels whose background is outside the view (camera shift) get 0.
    fn difference(&mut self, f: &[u8], bg: &[u8], (dx, dy): (i32, i32), diff: &mut [f32]) {
        let (w, h) = (self.w as i32, self.h as i32);
        self.hist.iter_mut().for_each(|c| *c = 0);
        let mut valid = 0u32;
        for y in 0..h {
            let by = y - dy;
            for x in 0..w {
                let k = (y * w + x) as usize;
                // The frame at (x, y) shows the background at (x - dx, y - dy).
                let bx = x - dx;
                if bx < 0 || by < 0 || bx >= w || by >= h {
                    diff[k] = -1.0;
                    continue;
                }
                let b = 3 * (by * w + bx) as usize;
                let (p, q) = (&f[3 * k..3 * k + 3], &bg[b..b + 3]);
                let d = p[0].abs_diff(q[0]) as usize
                    + p[1].abs_diff(q[1]) as usize
                    + p[2].abs_diff(q[2]) as usize;
                diff[k] = d as f32;
                self.hist[d] += 1;
                valid += 1;
            }
        }
        // The median difference by counting: most pixels are background, so it measures noise.
        let (mut acc, mut median) = (0u32, 0usize);
        for (v, &c) in self.hist.iter().enumerate() {
            acc += c;
            if 2 * acc >= valid {
                median = v;
                break;
            }
        }
        let t = (self.cfg.diff_noise_k * median as f64).max(self.cfg.diff_min).max(1.0) as f32;
        for d in diff.iter_mut() {
            *d = if *d < 0.0 { 0.0 } else { *d / t };
        }
    }
}

/// 3x3 majority filter of a binary mask (a pixel is set when at least 5 of the 9 are; outside
/// the image counts as unset): removes speckle and fills pinholes, keeps regions 2 pixels wide.
/// `colsum` is a `w * h` scratch buffer (vertical 3-sums, so each pixel costs 6 additions).
fn majority(src: &[u8], dst: &mut [u8], colsum: &mut [u8], w: usize, h: usize) {
    for y in 0..h {
        let (up, down) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            let mut v = src[y * w + x];
            if up != y {
                v += src[up * w + x];
            }
            if down != y {
                v += src[down * w + x];
            }
            colsum[y * w + x] = v;
        }
    }
    for y in 0..h {
        let row = &colsum[y * w..y * w + w];
        for x in 0..w {
            let mut n = row[x] as u32;
            if x > 0 {
                n += row[x - 1] as u32;
            }
            if x + 1 < w {
                n += row[x + 1] as u32;
            }
            dst[y * w + x] = u8::from(n >= 5);
        }
    }
}
