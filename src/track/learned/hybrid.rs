//! The hybrid tracker: the learned tracker's landmarks, run only as often as the hand's motion
//! needs, with the classical tracker (about a millisecond a frame) watching the frames in
//! between.
//!
//! The fingertip of a skipped frame is interpolated on the straight line between the runs around
//! it, so what limits a skip is how far the hand bends away from that line: for a hand
//! accelerating at `a` pixels a frame², `k` frames stray `a k² / 8` from the chord. The stride is
//! the longest that keeps this under [`TrackerConfig::hybrid_bend`] of the frame diagonal, from
//! the acceleration of the last three runs (1 until there are three; at most
//! [`TrackerConfig::hybrid_max_stride`]). Before a run after skipped frames, the crop carried from
//! the last run moves as far as the classical tracker saw the fingertip move (or, without its
//! fingertip, as the hand's last velocity carries it). The model runs at once when the classical
//! tracker's fingertip strays [`TrackerConfig::hybrid_move`] of the diagonal from where the last
//! velocity puts it (the hand stopped or turned), and on the last frame. A run after skipped
//! frames that loses the hand is retried from the run before with half the stride. The rest of a
//! skipped frame's hand (outline, shape) is the earlier run's. Without a hand, the palm detector
//! runs every `hybrid_max_stride` frames.

use super::clip::{assemble, frame_track};
use super::rect::Rect;
use super::tracker::LearnedTracker;
use crate::frame::RgbFrame;
use crate::track::{FrameTrack, Track, TrackerConfig};
use crate::{Error, Result};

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
    // How far the classical tracker saw the fingertip move from frame `j` to frame `i`.
    let classical_shift = |i: usize, j: usize| match (classical_tip(i), classical_tip(j)) {
        (Some(p), Some(q)) => Some([p[0] - q[0], p[1] - q[1]]),
        _ => None,
    };
    let diagonal = (w as f64).hypot(h as f64);
    let (reach, bend) = (cfg.hybrid_move * diagonal, cfg.hybrid_bend * diagonal);
    let max_stride = cfg.hybrid_max_stride.max(1);
    tracker.reset();
    let mut out: Vec<Option<FrameTrack>> = vec![None; n];
    let mut ran = vec![false; n];
    let mut motion = Motion::default();
    // The longest stride until a run finds the hand again: halved by each run after skipped
    // frames that lost it.
    let mut cap = max_stride;
    // The last run: its frame and the crop it left for the next one.
    let mut last: Option<(usize, Option<Rect>)> = None;
    let mut i = 0;
    while i < n {
        if let Some((j, _)) = last {
            let stride = if tracker.is_tracking() { motion.stride(bend, cap) } else { max_stride };
            let predicted = motion.shift_to(i).unwrap_or([0.0, 0.0]);
            let surprised = classical_shift(i, j).is_some_and(|seen| dist(seen, predicted) > reach);
            if i + 1 < n && i - j < stride && !surprised {
                i += 1;
                continue;
            }
        }
        let skipped = last.map_or(0, |(j, _)| i - j - 1);
        // After skipped frames, the crop follows the hand: as far as the classical tracker saw
        // its fingertip move, or else as far as the last velocity carries it.
        if let (Some((j, _)), Some(rect)) = (last.filter(|_| skipped > 0), tracker.carried())
            && let Some(shift) = classical_shift(i, j).or_else(|| motion.shift_to(i))
        {
            tracker.carry(Some(rect.moved([shift[0] as f32, shift[1] as f32])));
        }
        ran[i] = true;
        out[i] = tracker.process(&frames[i])?.map(|hand| frame_track(&hand, (w, h), cfg.tip_width_depth));
        match out[i].as_ref().and_then(|f| f.fingertip) {
            Some(tip) => {
                motion.push(i, tip);
                cap = max_stride;
            }
            None => {
                // The hand was there at the last run: look again from there, half as far.
                if let Some((j, carried @ Some(_))) = last.filter(|_| skipped > 0) {
                    ran[i] = false;
                    out[i] = None;
                    tracker.carry(carried);
                    cap = ((i - j) / 2).max(1);
                    i = j + 1;
                    continue;
                }
                motion = Motion::default();
                cap = max_stride;
            }
        }
        last = Some((i, tracker.carried()));
        i += 1;
    }
    fill_skipped(&mut out, &ran);
    Ok(assemble(out, (w, h), fps, cfg))
}

/// The fingertip at the last three runs of the landmark model that found the hand, oldest
/// first, since it was last lost.
#[derive(Debug, Default)]
struct Motion {
    seen: Vec<(usize, [f64; 2])>,
}

impl Motion {
    fn push(&mut self, frame: usize, tip: [f64; 2]) {
        if self.seen.len() == 3 {
            self.seen.remove(0);
        }
        self.seen.push((frame, tip));
    }

    /// Pixels a frame between the last two runs.
    fn velocity(&self) -> Option<[f64; 2]> {
        let [.., (b, pb), (a, pa)] = self.seen[..] else { return None };
        let dt = (a - b) as f64;
        Some([(pa[0] - pb[0]) / dt, (pa[1] - pb[1]) / dt])
    }

    /// Pixels a frame², from the change of velocity over the last three runs.
    fn acceleration(&self) -> Option<f64> {
        let [(c, pc), (b, pb), (a, pa)] = self.seen[..] else { return None };
        let (d1, d2) = ((b - c) as f64, (a - b) as f64);
        let half = (a - c) as f64 / 2.0;
        let dv = [0, 1].map(|k| ((pa[k] - pb[k]) / d2 - (pb[k] - pc[k]) / d1) / half);
        Some(dv[0].hypot(dv[1]))
    }

    /// The most frames from one run to the next that keeps the skipped fingertips within `bend`
    /// pixels of the chord between the runs (1 while the acceleration is unknown).
    fn stride(&self, bend: f64, max: usize) -> usize {
        match self.acceleration() {
            Some(a) if a > 0.0 => ((8.0 * bend / a).sqrt().floor().min(max as f64) as usize).max(1),
            Some(_) => max,
            None => 1,
        }
    }

    /// How far the last velocity carries the hand from the last run that found it (the last
    /// run, while it is tracked) to `frame`. (A parabola through the last three runs was tried:
    /// its acceleration, from runs a frame or two apart, is too noisy, and it threw the crop off
    /// the hand.)
    fn shift_to(&self, frame: usize) -> Option<[f64; 2]> {
        let (a, _) = *self.seen.last()?;
        let v = self.velocity()?;
        let dt = frame.checked_sub(a)? as f64;
        Some([v[0] * dt, v[1] * dt])
    }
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
            *slot = Some(FrameTrack {
                fingertip: Some(tip),
                landmarks: Vec::new(),
                world: Vec::new(),
                ..fa.clone()
            });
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

    #[test]
    fn the_stride_follows_the_bend_of_the_path() {
        let mut m = Motion::default();
        assert_eq!(m.stride(4.0, 6), 1, "no runs yet");
        // A straight line at constant speed: no bend, the longest stride.
        for (f, x) in [(0, 0.0), (1, 10.0), (3, 30.0)] {
            m.push(f, [x, 5.0]);
        }
        assert_eq!(m.stride(4.0, 6), 6);
        assert_eq!(m.velocity(), Some([10.0, 0.0]));
        assert_eq!(m.shift_to(5), Some([20.0, 0.0]));
        // A circle of radius 150 px, 60 frames a turn: a = v^2 / r = 1.64 px/frame^2, and
        // 8 * 4 / 1.64 = 19.5, so 4 frames keep within 4 px of the chord.
        let mut c = Motion::default();
        for f in [0, 1, 2] {
            let t = f as f64 * std::f64::consts::TAU / 60.0;
            c.push(f, [150.0 * t.cos(), 150.0 * t.sin()]);
        }
        let a = c.acceleration().unwrap();
        assert!((a - 1.644).abs() < 0.01, "{a}");
        assert_eq!(c.stride(4.0, 6), 4);
        // Only three runs are kept: the oldest goes.
        c.push(5, [0.0, 0.0]);
        assert_eq!(c.seen.len(), 3);
        assert_eq!(c.seen[0].0, 1);
    }
}
