//! The learned tracker's cost per 640x480 frame beyond decoding: the whole tracker on a clip (the
//! palm detector runs only when the hand is lost), the hybrid, and each model alone.

use super::CLIP;
use crate::frame::RgbFrame;
use crate::source::{self, Input, SourceOptions};
use crate::track::HandModels;
use crate::track::learned::{LearnedOptions, LearnedTracker, Models, track_frames, track_frames_hybrid};
use crate::track::{TrackerConfig, to_work_size, track_work_frames};
use crate::{Error, Result};

/// Runs per figure (median reported).
const RUNS: usize = 3;

/// The learned tracker's cost.
#[derive(Clone, Copy, Debug)]
pub struct LearnedTiming {
    /// Frames of the clip tracked.
    pub frames: usize,
    /// Median microseconds per frame of tracking the whole clip (`track_frame_us_learned`).
    pub frame_us: f64,
    /// The same for the hybrid tracker (`track_frame_us_hybrid`): the frames scaled to the
    /// classical tracker's working size, the classical tracker, and the landmark model as often
    /// as the hand's motion needs.
    pub hybrid_frame_us: f64,
    /// Landmark-model runs of the hybrid in one pass over the clip.
    pub hybrid_landmark_runs: usize,
    /// Palm-detector runs in one pass over the clip.
    pub detector_runs: usize,
    /// Median microseconds of a still-image detection on a full frame: the palm detector, then
    /// the landmark model on its crop (`learned_detect_us`).
    pub palm_us: f64,
    /// Median microseconds of one tracked frame without the detector: the landmark model on the
    /// crop from the last landmarks (`hand_landmark_us`).
    pub landmark_us: f64,
}

/// Times the learned tracker on the shared clip `circlecc/2.mp4` decoded at 640x480 (an error
/// when it or ffmpeg is absent: the cost depends on finding a hand). `Ok(None)` without the
/// model files.
pub fn learned_timing(sizes: HandModels) -> Result<Option<LearnedTiming>> {
    let Ok(models) = Models::locate(sizes) else { return Ok(None) };
    let mut tracker = LearnedTracker::new(&models, LearnedOptions::default())?;
    let frames: Vec<RgbFrame> = source::decode_all(&Input::File(CLIP.into()), &SourceOptions::default())?;
    let Some(first) = frames.first() else { return Err(Error::data(format!("{CLIP} has no frames"))) };
    let cfg =
        TrackerConfig { palm_model: sizes.palm, landmark_model: sizes.landmark, ..TrackerConfig::default() };
    let mut failed = None;
    let mut detector_runs = 0;
    let us = super::median_us(1, RUNS, |_| {
        let before = tracker.runs().0;
        if let Err(e) = track_frames(&mut tracker, &frames, 30.0, &cfg) {
            failed = Some(e);
        }
        detector_runs = tracker.runs().0 - before;
    });
    if let Some(e) = failed {
        return Err(e);
    }
    let mut failed = None;
    let mut hybrid_landmark_runs = 0;
    let hybrid_us = super::median_us(1, RUNS, |_| {
        let before = tracker.runs().1;
        let small = to_work_size(&frames, &cfg);
        let run = track_work_frames(&small, (first.width, first.height), 30.0, &cfg)
            .and_then(|watch| track_frames_hybrid(&mut tracker, &frames, 30.0, &cfg, Some(&watch)));
        if let Err(e) = run {
            failed = Some(e);
        }
        hybrid_landmark_runs = tracker.runs().1 - before;
    });
    if let Some(e) = failed {
        return Err(e);
    }
    let mut failed = None;
    let palm_us = super::median_us(1, 2 * RUNS, |_| {
        if let Err(e) = tracker.detect(first) {
            failed = Some(e);
        }
    });
    // The landmark model alone: tracking from the hand found in a frame, the detector out of it.
    let hand_frame = &frames[frames.len() / 2];
    tracker.reset();
    let found = tracker.process(hand_frame)?.is_some();
    let landmark_us = super::median_us(1, 2 * RUNS, |_| match tracker.process(hand_frame) {
        Ok(_) => {}
        Err(e) => failed = Some(e),
    });
    if let Some(e) = failed {
        return Err(e);
    }
    if !found {
        return Err(Error::data(format!(
            "{CLIP}: no hand in frame {}; the landmark timing needs one",
            frames.len() / 2
        )));
    }
    let n = frames.len() as f64;
    Ok(Some(LearnedTiming {
        frames: frames.len(),
        frame_us: us / n,
        hybrid_frame_us: hybrid_us / n,
        hybrid_landmark_runs,
        detector_runs,
        palm_us,
        landmark_us,
    }))
}
