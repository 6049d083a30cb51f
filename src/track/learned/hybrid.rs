//! The hybrid tracker: the learned tracker's landmarks, run only as often as the hand's motion
//! needs, with the classical tracker (a fraction of a millisecond a frame) watching the frames
//! in between.
//!
//! While a hand is tracked, the landmark model runs again after `stride` frames, where the
//! stride is the number of frames the fingertip needs, at its last measured speed, to move
//! [`TrackerConfig::hybrid_move`] of the frame diagonal (1 for a fast hand, at most
//! [`TrackerConfig::hybrid_max_stride`] for a still one). It runs at once when the classical
//! tracker's fingertip has moved that far since the last run (the hand sped up), and on the last
//! frame. The fingertip of a skipped frame is interpolated between the runs around it; the rest
//! of its hand (outline, shape) is the earlier run's. Without a hand, the palm detector runs every
//! `hybrid_max_stride` frames.

use super::clip::{assemble, frame_track};
use super::tracker::LearnedTracker;
use crate::frame::RgbFrame;
use crate::track::{FrameTrack, Track, TrackerConfig};
use crate::{Error, Result};

/// A run of the landmark model that found a hand: its frame and the fingertip.
type Seen = (usize, [f64; 2]);

/// Tracks `frames` (full resolution) with the landmark model run as often as needed;
/// `classical` is the classical tracker's track of the same frames (in the same pixels).
pub fn track_frames_hybrid(
    tracker: &mut LearnedTracker,
    frames: &[RgbFrame],
    fps: f64,
    cfg: &TrackerConfig,
    classical: &Track,
) -> Result<Track> {
    let first = frames.first().ok_or_else(|| Error::data("hybrid tracker: no frames to track"))?;
    let (w, h) = (first.width, first.height);
    if let Some(i) = frames.iter().position(|f| (f.width, f.height) != (w, h)) {
        return Err(Error::data(format!("hybrid tracker: frame {i} is not {w}x{h} like frame 0")));
    }
    let n = frames.len();
    let classical_tip =
        |i: usize| (classical.frames.len() == n).then(|| classical.frames[i].fingertip).flatten();
    let reach = cfg.hybrid_move * (w as f64).hypot(h as f64);
    let max_stride = cfg.hybrid_max_stride.max(1);
    tracker.reset();
    let mut out: Vec<Option<FrameTrack>> = vec![None; n];
    let mut ran = vec![false; n];
    // The last two runs that found a hand, as (frame, fingertip), for the speed.
    let (mut last, mut before): (Option<Seen>, Option<Seen>) = (None, None);
    let mut last_run: Option<usize> = None;
    for i in 0..n {
        let run = match last_run {
            None => true,
            Some(j) => {
                let stride = match (tracker.is_tracking(), last, before) {
                    (false, _, _) => max_stride,
                    (true, Some((a, pa)), Some((b, pb))) if a == j => {
                        let speed = dist(pa, pb) / (a - b) as f64;
                        ((reach / speed.max(1e-9)).floor() as usize).clamp(1, max_stride)
                    }
                    _ => 1,
                };
                let sped_up = match (classical_tip(i), classical_tip(j)) {
                    (Some(p), Some(q)) => dist(p, q) > reach,
                    _ => false,
                };
                i + 1 == n || i - j >= stride || sped_up
            }
        };
        if !run {
            continue;
        }
        ran[i] = true;
        last_run = Some(i);
        out[i] = tracker.process(&frames[i])?.map(|hand| frame_track(&hand, (w, h), cfg.tip_width_depth));
        if let Some(tip) = out[i].as_ref().and_then(|f| f.fingertip) {
            before = last;
            last = Some((i, tip));
        }
    }
    fill_skipped(&mut out, &ran);
    Ok(assemble(out, (w, h), fps, cfg))
}

/// Gives every skipped frame between two consecutive runs that both found a hand the earlier
/// run's hand, its fingertip interpolated linearly.
fn fill_skipped(out: &mut [Option<FrameTrack>], ran: &[bool]) {
    let runs: Vec<usize> = (0..out.len()).filter(|&i| ran[i]).collect();
    for pair in runs.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let (Some(fa), Some(fb)) = (&out[a], &out[b]) else { continue };
        let (Some(pa), Some(pb)) = (fa.fingertip, fb.fingertip) else { continue };
        let fa = fa.clone();
        for (k, slot) in out.iter_mut().enumerate().take(b).skip(a + 1) {
            let t = (k - a) as f64 / (b - a) as f64;
            let tip = [pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])];
            // No landmarks: the model did not run on this frame (the overlay shows where it did).
            *slot = Some(FrameTrack { fingertip: Some(tip), landmarks: Vec::new(), ..fa.clone() });
        }
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64) -> Option<FrameTrack> {
        Some(FrameTrack { fingertip: Some([x, 2.0 * x]), in_path: true, ..FrameTrack::none() })
    }

    #[test]
    fn skipped_frames_are_interpolated_between_runs_with_a_hand() {
        let mut out = vec![at(0.0), None, None, at(3.0), None, None, None];
        let ran = [true, false, false, true, false, true, false];
        fill_skipped(&mut out, &ran);
        assert_eq!(out[1].as_ref().unwrap().fingertip, Some([1.0, 2.0]));
        assert_eq!(out[2].as_ref().unwrap().fingertip, Some([2.0, 4.0]));
        // Frame 5 ran and found nothing: frame 4 stays empty, and so does 6 after the last run.
        assert!(out[4].is_none() && out[5].is_none() && out[6].is_none());
    }
}
