//! The tracker's parameters: every length relative to the frame, validated once.

use serde::{Deserialize, Serialize};

use super::colour::ColourModel;
use crate::{Error, Result};

/// Which tracker follows the hand ([`TrackerConfig::method`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackMethod {
    /// Background difference, a per-clip colour model and the hand region's shape
    /// (`track::tracker`): no model files, well under a millisecond a frame.
    #[default]
    Classical,
    /// MediaPipe's palm detector and 21 hand landmarks ([`super::learned`]), on full-size frames;
    /// the classical tracker takes over on a clip where they find no hand for long enough. Needs
    /// the models that `scripts/fetch-models.sh` fetches.
    Learned,
    /// The learned landmarks run only as often as the hand's motion needs, the classical tracker
    /// watching in between and taking over on a clip without a hand ([`super::learned`]'s
    /// `track_frames_hybrid`; [`TrackerConfig::hybrid_max_stride`], [`TrackerConfig::hybrid_move`]).
    Hybrid,
    /// The body and both hands, as MediaPipe's Holistic graph follows them ([`super::holistic`]):
    /// the pose, then each hand from its pose landmarks; the single-hand fields come from the
    /// hand that moves most. Needs the pose models `scripts/fetch-models.sh` fetches; no
    /// classical fallback (a clip without a body is not tracked).
    Holistic,
}

impl TrackMethod {
    /// Its name on the command line and in model files.
    pub fn name(self) -> &'static str {
        match self {
            TrackMethod::Classical => "classical",
            TrackMethod::Learned => "learned",
            TrackMethod::Hybrid => "hybrid",
            TrackMethod::Holistic => "holistic",
        }
    }
}

/// A size of MediaPipe's hand models: `full` is what MediaPipe's `model_complexity` 1 runs, `lite`
/// what 0 runs ([`TrackerConfig::palm_model`], [`TrackerConfig::landmark_model`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelSize {
    /// `palm_detection_full`, `hand_landmark_full`.
    Full,
    /// `palm_detection_lite`, `hand_landmark_lite`: the landmark model has under half the
    /// multiply-adds of the full one.
    Lite,
}

impl ModelSize {
    /// Its name in model files and file names (`full`, `lite`).
    pub fn name(self) -> &'static str {
        match self {
            ModelSize::Full => "full",
            ModelSize::Lite => "lite",
        }
    }
}

/// The sizes of the two hand models a learned tracker runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct HandModels {
    /// The palm detector's.
    pub palm: ModelSize,
    /// The landmark model's.
    pub landmark: ModelSize,
}

impl HandModels {
    /// MediaPipe Hands' `model_complexity` 1 (its default): both full.
    pub const FULL: HandModels = HandModels { palm: ModelSize::Full, landmark: ModelSize::Full };
    /// MediaPipe Hands' `model_complexity` 0: both lite.
    pub const LITE: HandModels = HandModels { palm: ModelSize::Lite, landmark: ModelSize::Lite };
}

/// Parameters of the tracker. Every length is relative to the frame (a fraction of its width,
/// height or diagonal), so a setting means the same at any resolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerConfig {
    /// Which tracker follows the hand: the classical colour-and-motion tracker (the default, and
    /// what model files without this field used) or MediaPipe's learned hand models
    /// ([`super::learned`]), which fall back to the classical tracker on a clip where they find
    /// no hand. The other settings are the classical tracker's, except `min_path_frames` and
    /// `tip_width_depth`, which both use.
    pub method: TrackMethod,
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
    /// A path of fewer frames than this is [`TooShort`](super::TrackStatus::TooShort) (>= 2).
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
    /// Hand candidates kept per frame (1..=8): the best-scoring regions, among which the path
    /// over the whole clip chooses (`super::candidates`); 1 takes each frame's best alone.
    pub hand_candidates: usize,
    /// A pixel's difference is from the nearest-coloured background pixel within this many
    /// working pixels (0: the registered pixel alone; 1..=3). 1 forgives background edges that
    /// registration misses by a pixel (parallax of a near door frame or shelf).
    pub diff_radius: usize,
    /// Penalty per squared `max_step` of fingertip motion between consecutive detections, in
    /// units of a region's log area (0: frames are judged alone).
    pub jump_weight: f64,
    /// The most one jump can cost, in squared `max_step`s (a hand that really moves on pays
    /// this once).
    pub jump_cap: f64,
    /// Penalty per unit of |ln(area ratio)| between consecutive detections.
    pub area_change_weight: f64,
    /// Score per unit of a region's colour share (the part of its pixels whose colour says hand).
    pub colour_share_weight: f64,
    /// Hybrid tracker: the most frames between two runs of the landmark model (1..=8; 1 runs
    /// it on every frame, as the learned tracker does).
    pub hybrid_max_stride: usize,
    /// Hybrid tracker: how far the classical tracker's fingertip may stray from where the hand's
    /// last velocity puts it before the landmark model runs at once (the hand stopped or
    /// turned), as a fraction of the frame diagonal (0..=1).
    pub hybrid_move: f64,
    /// Hybrid tracker: how far the skipped frames' fingertips, interpolated on the chord between
    /// two runs of the landmark model, may stray from the hand's curving path, as a fraction of
    /// the frame diagonal (0..=1); the stride follows from the hand's acceleration.
    pub hybrid_bend: f64,
    /// Hybrid tracker: the classical tracker watches the frames between the landmark model's
    /// runs (its fingertip moves the crop and makes the model run at once when the hand turns);
    /// off, the runs follow the hand's own motion alone, as a live stream's do, and the
    /// classical tracker runs only on a clip where the models find no hand.
    pub hybrid_watch: bool,
    /// Hybrid tracker without the classical watch (a live stream's movements, or `hybrid_watch`
    /// off): the frames from one palm-detector run to the next while no hand is followed
    /// (1..=8). With the watch, the detector waits `hybrid_max_stride` frames, or runs at once
    /// when the watch sees the hand move.
    pub hybrid_search_stride: usize,
    /// Learned tracker: replace each point of the fingertip path by the median of it and its two
    /// neighbours, removing one-frame jumps where the landmark model misplaced a blurred
    /// fingertip. (Not the hybrid: its skipped frames are already interpolated, and there the
    /// median cut real corners, on videos 1-5 of EgoGestAR where this was chosen.)
    pub despike_landmark_path: bool,
    /// Learned and hybrid trackers: the palm detector's size. It runs only while no hand is
    /// tracked, and the lite one missed hands that the full one finds (EgoGestAR videos 1-5).
    pub palm_model: ModelSize,
    /// Learned, hybrid and holistic trackers: the hand landmark model's size, which runs on every
    /// tracked frame (MediaPipe's Holistic runs the full one; the lite one halves the hands' cost).
    /// The lite one, at half the cost, was as accurate as the full one on EgoGestAR videos 1-5.
    pub landmark_model: ModelSize,
    /// Holistic tracker: the pose model runs on every `holistic_pose_stride`-th frame of a clip
    /// (1..=4; 1 on every frame, as MediaPipe's Holistic), the frames between taking the pose on
    /// the line between their neighbours'; the hands are found on every frame. The pose model
    /// costs three hand models. 3, the default, brings the tracker to 0.40 of MediaPipe
    /// Holistic's time; it cost the 2-D sign features 1.2 points of leave-one-signer-out
    /// accuracy against 2 (79.3% against 80.5%, with the rest line; docs/MEASUREMENTS.md).
    pub holistic_pose_stride: usize,
    /// Holistic tracker: where the pose's crop finds no hand, look for it with the full palm
    /// detector over the frame and keep the palm nearest that side's pose wrist (a hand moving
    /// fast, or pressed to the other, that the pose does not lead to). MediaPipe's Holistic
    /// has no such fallback.
    pub holistic_palm_fallback: bool,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            method: TrackMethod::Classical,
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
            hand_candidates: 1,
            diff_radius: 0,
            jump_weight: 0.0,
            jump_cap: 25.0,
            area_change_weight: 0.0,
            colour_share_weight: 0.0,
            hybrid_max_stride: 8,
            hybrid_move: 0.06,
            hybrid_bend: 0.01,
            hybrid_watch: true,
            // Chosen on EgoGestAR videos 1-5 joined (seed 1), followed as a live stream: 8 gave
            // event F1 0.920 (hands found late: down/4 taken for tick, circlecc/4 for left), 2,
            // 4 and 6 all 0.959.
            hybrid_search_stride: 4,
            despike_landmark_path: true,
            palm_model: ModelSize::Full,
            landmark_model: ModelSize::Lite,
            holistic_pose_stride: 3,
            holistic_palm_fallback: false,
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
            ("jump_weight", self.jump_weight, 0.0, 1e3),
            ("jump_cap", self.jump_cap, 0.0, 1e6),
            ("area_change_weight", self.area_change_weight, 0.0, 1e3),
            ("colour_share_weight", self.colour_share_weight, 0.0, 1e3),
            ("hybrid_move", self.hybrid_move, 0.0, 1.0),
            ("hybrid_bend", self.hybrid_bend, 0.0, 1.0),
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
            return bad("colour_rounds", "1..=4 (3 is usual)", self.colour_rounds.to_string());
        }
        if self.diff_radius > 3 {
            return bad("diff_radius", "0..=3 (1 is usual)", self.diff_radius.to_string());
        }
        if !(1..=8).contains(&self.hand_candidates) {
            return bad("hand_candidates", "1..=8 (3 is usual)", self.hand_candidates.to_string());
        }
        if !(1..=8).contains(&self.hybrid_search_stride) {
            return bad("hybrid_search_stride", "1..=8 (4 is usual)", self.hybrid_search_stride.to_string());
        }
        if !(1..=8).contains(&self.hybrid_max_stride) {
            return bad("hybrid_max_stride", "1..=8 (8 is usual)", self.hybrid_max_stride.to_string());
        }
        if !(1..=4).contains(&self.holistic_pose_stride) {
            return bad("holistic_pose_stride", "1..=4 (3 is usual)", self.holistic_pose_stride.to_string());
        }
        if self.min_path_frames < 2 {
            return bad("min_path_frames", "at least 2 (6 is usual)", self.min_path_frames.to_string());
        }
        ColourModel::new(self.luma_bins, self.chroma_bins).map(|_| ())
    }

    /// The sizes of the hand models the learned and hybrid trackers run.
    pub fn hand_models(&self) -> HandModels {
        HandModels { palm: self.palm_model, landmark: self.landmark_model }
    }

    /// The working size for frames of `width` x `height`: `work_width` wide (never wider than the
    /// frame), the height keeping the aspect ratio, both at least 1.
    pub fn work_size(&self, width: usize, height: usize) -> (usize, usize) {
        let w = self.work_width.min(width).max(1);
        let h = ((height as f64 * w as f64 / width.max(1) as f64).round() as usize).max(1);
        (w, h)
    }
}
