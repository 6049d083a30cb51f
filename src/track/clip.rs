//! The tracker seam: the one place that dispatches on [`TrackMethod`]. Whatever tracks a hand
//! (a video file, a gesture's frames in memory, a Teach page take, a live movement) asks here at
//! what size to keep the frames ([`TrackerConfig::frame_size`]) and hands them to
//! [`track_clip`], which runs the tracker the configuration names, with the fallback (the
//! classical tracker where the hand models follow no hand), and says why when no hand was
//! followed ([`TrackedClip::why_not_tracked`]). The default tracker is decided here once
//! ([`default_method`]). A new tracker is a new [`TrackMethod`] and new arms here only.

use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::Instant;

use super::holistic;
use super::learned::{self, Models};
use super::{Track, TrackMethod, TrackStatus, TrackerConfig, to_work_size, track_work_frames};
use crate::frame::RgbFrame;
use crate::util::ms;
use crate::{Error, Result};

/// A clip tracked: its frames as the tracker kept them and the track.
pub struct TrackedClip {
    /// What was tracked (for messages).
    pub source: PathBuf,
    /// The frames the tracker saw, RGB: the classical tracker's working size, or the size the
    /// hand models were given ([`Track::work_size`] says which).
    pub frames: Vec<RgbFrame>,
    pub track: Track,
    /// The tracker that made `track`: the one asked for, or the classical one taking over from
    /// the hand models on a clip where they found no hand.
    pub method: TrackMethod,
    /// Probing, decoding and resizing, ms.
    pub decode_ms: f64,
    /// Tracking alone, ms.
    pub track_ms: f64,
}

impl TrackerConfig {
    /// The size frames of `(w, h)` are kept at for this tracker: the classical tracker's working
    /// size; for the hand models the frames as they are, or `learned_width` wide when given (they
    /// resample a crop to 192 or 224 pixels, so a live stream or a take need not keep more).
    pub fn frame_size(&self, (w, h): (usize, usize), learned_width: Option<usize>) -> (usize, usize) {
        match (self.method, learned_width) {
            (TrackMethod::Classical, _) => self.work_size(w, h),
            (TrackMethod::Learned | TrackMethod::Hybrid | TrackMethod::Holistic, None) => (w, h),
            (TrackMethod::Learned | TrackMethod::Hybrid | TrackMethod::Holistic, Some(width)) => {
                TrackerConfig { work_width: width, ..TrackerConfig::default() }.work_size(w, h)
            }
        }
    }

    /// True for the trackers that run the hand models (learned, hybrid, holistic): they give the 21
    /// landmarks and follow a stream frame by frame as it arrives; the classical tracker gives
    /// neither and takes a movement's frames whole.
    pub fn uses_hand_models(&self) -> bool {
        !matches!(self.method, TrackMethod::Classical)
    }
}

/// The tracker of hand-tracking pipelines when none is asked for: the hybrid where the hand
/// models are installed (it kept 100% of EgoGestAR videos 1-5 and 6-10, where the classical
/// tracker lost the hand before windows and same-coloured doors), else the classical one. The
/// second value is the note to show a user who got the classical one for want of the models.
pub fn default_method() -> (TrackMethod, Option<&'static str>) {
    static CHOICE: OnceLock<TrackMethod> = OnceLock::new();
    let method = *CHOICE.get_or_init(|| match Models::locate(TrackerConfig::default().hand_models()) {
        Ok(_) => TrackMethod::Hybrid,
        Err(_) => TrackMethod::Classical,
    });
    let note = (method == TrackMethod::Classical).then_some(
        "videos are tracked with the classical tracker: the hand models are not installed; run \
         scripts/fetch-models.sh once for the hybrid tracker, which holds up in more rooms",
    );
    (method, note)
}

/// Tracks a clip's `frames` (at any size; [`TrackerConfig::frame_size`] saves work) from a video
/// of `original` size with the tracker `tracker` names. Coordinates come back in `original`
/// pixels from the classical tracker, in the frames' own from the hand models (and from the
/// classical tracker taking over from them). `followed` is the track the hand models
/// already made of these frames as they arrived (live), used as it is. The learned and hybrid
/// trackers hand over to the classical one on the same frames where they follow no hand for long
/// enough (a hand the palm detector never finds: only a finger in view, a glove, motion blur).
pub fn track_clip(
    source: PathBuf,
    frames: Vec<RgbFrame>,
    original: (usize, usize),
    fps: f64,
    decode_ms: f64,
    tracker: &TrackerConfig,
    followed: Option<Track>,
) -> Result<TrackedClip> {
    tracker.validate()?;
    let first = frames.first().ok_or_else(|| Error::data("no frames: a gesture needs at least one"))?;
    let size = (first.width, first.height);
    // A live follower runs the hand models alone: the holistic tracker takes the frames whole.
    let follows = tracker.uses_hand_models() && tracker.method != TrackMethod::Holistic;
    if let Some(track) = followed.filter(|_| follows) {
        let method = tracker.method;
        return Ok(TrackedClip { source, frames, track, method, decode_ms, track_ms: 0.0 });
    }
    let t = Instant::now();
    let (track, watched) = match tracker.method {
        TrackMethod::Classical => {
            return classical(source, frames, original, fps, decode_ms, tracker);
        }
        TrackMethod::Hybrid if tracker.hybrid_watch => {
            let small = to_work_size(&frames, tracker);
            let watch = track_work_frames(&small, size, fps, tracker)?;
            let track = learned::with_pooled(tracker.hand_models(), |lt| {
                learned::track_frames_hybrid(lt, &frames, fps, tracker, Some(&watch))
            })?;
            (track, Some((small, watch)))
        }
        TrackMethod::Hybrid => (
            learned::with_pooled(tracker.hand_models(), |lt| {
                learned::track_frames_hybrid(lt, &frames, fps, tracker, None)
            })?,
            None,
        ),
        TrackMethod::Learned => (
            learned::with_pooled(tracker.hand_models(), |lt| {
                learned::track_frames(lt, &frames, fps, tracker)
            })?,
            None,
        ),
        TrackMethod::Holistic => {
            // The body is what this tracker is for: no classical fallback, whatever it found.
            let opts = holistic::HolisticOptions {
                palm_fallback: tracker.holistic_palm_fallback,
                ..holistic::HolisticOptions::default()
            };
            let track = holistic::with_pooled(tracker.landmark_model, opts, |ht| {
                holistic::track_frames(ht, &frames, fps, tracker)
            })?;
            let method = tracker.method;
            return Ok(TrackedClip { source, frames, track, method, decode_ms, track_ms: ms(t) });
        }
    };
    if track.status == TrackStatus::Tracked {
        let method = tracker.method;
        return Ok(TrackedClip { source, frames, track, method, decode_ms, track_ms: ms(t) });
    }
    // The classical tracker takes over (in the hybrid, it has already watched the clip).
    match watched {
        Some((small, track)) => {
            let method = TrackMethod::Classical;
            Ok(TrackedClip { source, frames: small, track, method, decode_ms, track_ms: ms(t) })
        }
        None => {
            let mut clip = classical(source, frames, size, fps, decode_ms, tracker)?;
            clip.track_ms += ms(t);
            Ok(clip)
        }
    }
}

/// The classical tracker on `frames`, shrunk to its working size first unless they are.
fn classical(
    source: PathBuf,
    frames: Vec<RgbFrame>,
    original: (usize, usize),
    fps: f64,
    mut decode_ms: f64,
    tracker: &TrackerConfig,
) -> Result<TrackedClip> {
    let size = frames.first().map_or((0, 0), |f| (f.width, f.height));
    let frames = if size == tracker.work_size(original.0, original.1) {
        frames
    } else {
        let t = Instant::now();
        let small = to_work_size(&frames, tracker);
        decode_ms += ms(t);
        small
    };
    let t = Instant::now();
    let track = track_work_frames(&frames, original, fps, tracker)?;
    let method = TrackMethod::Classical;
    Ok(TrackedClip { source, frames, track, method, decode_ms, track_ms: ms(t) })
}

impl TrackedClip {
    /// An error that names the clip and says what the tracker saw, unless a hand was followed
    /// long enough for a gesture.
    pub fn require_tracked(&self) -> Result<()> {
        self.why_not_tracked().map_or(Ok(()), |why| Err(Error::input(&self.source, why)))
    }

    /// What the tracker saw when it followed no hand long enough for a gesture; `None` when it did.
    pub fn why_not_tracked(&self) -> Option<String> {
        why_not_tracked(&self.track)
    }
}

/// What a track says when it followed no hand long enough for a gesture; `None` when it did.
pub fn why_not_tracked(track: &Track) -> Option<String> {
    // The holistic tracker's: a body, and a signing hand followed too briefly or not at all.
    if !track.body.is_empty() && track.status != TrackStatus::Tracked {
        let bodies = track.body.iter().filter(|b| b.has_pose()).count();
        return Some(if bodies == 0 {
            "no signer's body was found in any frame (is the upper body in view?)".to_string()
        } else {
            format!(
                "a hand was followed in only {} of the {} frames with a body, too few for a sign: are \
                 the hands in view?",
                track.path_points.len(),
                bodies
            )
        });
    }
    match track.status {
        TrackStatus::Tracked => None,
        TrackStatus::NoHand => {
            Some("no moving hand was found in any frame (a still or black video?)".to_string())
        }
        TrackStatus::SingleFrame => {
            Some("has a single frame: tracking needs the hand to move against a background".to_string())
        }
        TrackStatus::TooShort => Some(format!(
            "the hand was followed for only {} frames, too few for a gesture: is one pointing hand \
             moving in view?",
            track.path_points.len()
        )),
    }
}
