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
//! runs every `hybrid_max_stride` frames (and when the classical tracker sees the hand move), or,
//! without the classical tracker watching, every [`TrackerConfig::hybrid_search_stride`].

use std::borrow::Borrow;

use super::clip::{assemble, frame_track, same_size};
use super::rect::Rect;
use super::tracker::LearnedTracker;
use crate::frame::RgbFrame;
use crate::track::{FrameTrack, Track, TrackerConfig};
use crate::{Error, Result};

/// Tracks `frames` (full resolution) with the landmark model run as often as needed;
/// `classical` is the classical tracker's track of the same frames (in the same pixels), if it
/// watched them.
pub fn track_frames_hybrid(
    tracker: &mut LearnedTracker,
    frames: &[RgbFrame],
    fps: f64,
    cfg: &TrackerConfig,
    classical: Option<&Track>,
) -> Result<Track> {
    let n = frames.len();
    let mut run = HybridRun::new(tracker, cfg, classical.is_some());
    for (i, frame) in frames.iter().enumerate() {
        let tip = classical.filter(|c| c.frames.len() == n).and_then(|c| c.frames[i].fingertip);
        run.push(tracker, frame, tip)?;
    }
    run.track(tracker, n, fps)
}

/// The hybrid tracker on a clip whose frames arrive one at a time (a live stream), or all at once
/// ([`track_frames_hybrid`]): the decisions are the same either way, since each depends only on
/// the frames up to it. Frames the model skipped are kept (`F` is a frame or a reference to one)
/// until a later run finds the hand, so that a run that loses it can look again between.
#[derive(Debug)]
pub struct HybridRun<F> {
    cfg: TrackerConfig,
    size: Option<(usize, usize)>,
    out: Vec<Option<FrameTrack>>,
    ran: Vec<bool>,
    /// The classical tracker's fingertip in each frame pushed (`None` live, where it does not
    /// run, or where it saw none).
    classical: Vec<Option<[f64; 2]>>,
    /// The frames not yet settled, with the index of the first: from just after the last run
    /// that found the hand, or lost it with no earlier hand to look back to (or from the first
    /// frame), to the newest. At most `hybrid_max_stride` frames or so.
    kept: Vec<F>,
    kept_from: usize,
    /// The next frame to decide on.
    next: usize,
    motion: Motion,
    /// The longest stride until a run finds the hand again: halved by each run after skipped
    /// frames that lost it.
    cap: usize,
    /// The last run: its frame and the crop it left for the next one.
    last: Option<(usize, Option<Rect>)>,
    /// Frames from one palm-detector run to the next while no hand is followed.
    search_stride: usize,
}

impl<F: Borrow<RgbFrame>> HybridRun<F> {
    /// A new clip: `tracker` forgets the hand it tracked. `watched` when the classical tracker's
    /// fingertips will come with the frames (they make the palm detector run when the hand moves,
    /// so that it can wait longer in between).
    pub fn new(tracker: &mut LearnedTracker, cfg: &TrackerConfig, watched: bool) -> HybridRun<F> {
        tracker.reset();
        let search_stride = if watched { cfg.hybrid_max_stride } else { cfg.hybrid_search_stride };
        HybridRun {
            cfg: cfg.clone(),
            size: None,
            out: Vec::new(),
            ran: Vec::new(),
            classical: Vec::new(),
            kept: Vec::new(),
            kept_from: 0,
            next: 0,
            motion: Motion::default(),
            cap: cfg.hybrid_max_stride.max(1),
            last: None,
            search_stride: search_stride.max(1),
        }
    }

    /// Frames pushed so far.
    pub fn len(&self) -> usize {
        self.out.len()
    }

    /// True before the first frame.
    pub fn is_empty(&self) -> bool {
        self.out.is_empty()
    }

    /// The fingertip at the landmark model's latest run while the hand is followed (it skips
    /// frames in between), 0..1 of the frame's width and height.
    pub fn latest_tip(&self) -> Option<[f64; 2]> {
        let (w, h) = self.size?;
        let &(_, tip) = self.motion.seen.last()?;
        Some([tip[0] / w as f64, tip[1] / h as f64])
    }

    /// Takes the clip's next frame (all of one size), with the classical tracker's fingertip in
    /// it if one was seen; runs the model on it (or on kept frames before it) when the hand's
    /// motion asks for it.
    pub fn push(
        &mut self,
        tracker: &mut LearnedTracker,
        frame: F,
        classical: Option<[f64; 2]>,
    ) -> Result<()> {
        same_size(&mut self.size, frame.borrow(), self.out.len(), "hybrid")?;
        self.out.push(None);
        self.ran.push(false);
        self.classical.push(classical);
        self.kept.push(frame);
        self.decide(tracker, self.out.len(), false)
    }

    /// The track of the first `n` frames pushed, the last of them run (unless a later run
    /// already brackets it), at `fps`. Ends the clip: frames pushed after `n` are not tracked.
    pub fn track(mut self, tracker: &mut LearnedTracker, n: usize, fps: f64) -> Result<Track> {
        let size = self.size.ok_or_else(|| Error::data("hybrid tracker: no frames to track"))?;
        if n == 0 || n > self.out.len() {
            return Err(Error::data(format!(
                "hybrid tracker: {n} frames asked for, {} pushed",
                self.out.len()
            )));
        }
        if !self.ran[n - 1] && !self.ran[n..].contains(&true) {
            // No run at or after frame n - 1 brackets it: decide on it again, as the clip's end.
            self.next = n - 1;
            self.decide(tracker, n, true)?;
        }
        fill_skipped(&mut self.out, &self.ran);
        self.out.truncate(n);
        Ok(assemble(self.out, size, fps, &self.cfg))
    }

    /// Decides on frames from `self.next` up to `end` (exclusive); the frame at `end - 1` is run
    /// when it `closes` the clip, skipped or run as the motion says otherwise.
    fn decide(&mut self, tracker: &mut LearnedTracker, end: usize, closes: bool) -> Result<()> {
        let (w, h) = self.size.expect("a frame was pushed");
        let diagonal = (w as f64).hypot(h as f64);
        let (reach, bend) = (self.cfg.hybrid_move * diagonal, self.cfg.hybrid_bend * diagonal);
        let max_stride = self.cfg.hybrid_max_stride.max(1);
        while self.next < end {
            let i = self.next;
            let is_end = closes && i + 1 == end;
            if let Some((j, _)) = self.last {
                let stride = if tracker.is_tracking() {
                    self.motion.stride(bend, self.cap)
                } else {
                    self.search_stride
                };
                let predicted = self.motion.shift_to(i).unwrap_or([0.0, 0.0]);
                let surprised = self.classical_shift(i, j).is_some_and(|seen| dist(seen, predicted) > reach);
                if !is_end && i - j < stride && !surprised {
                    self.next += 1;
                    continue;
                }
            }
            let skipped = self.last.map_or(0, |(j, _)| i - j - 1);
            // After skipped frames, the crop follows the hand: as far as the classical tracker saw
            // its fingertip move, or else as far as the last velocity carries it.
            if let (Some((j, _)), Some(rect)) = (self.last.filter(|_| skipped > 0), tracker.carried())
                && let Some(shift) = self.classical_shift(i, j).or_else(|| self.motion.shift_to(i))
            {
                tracker.carry(Some(rect.moved([shift[0] as f32, shift[1] as f32])));
            }
            self.ran[i] = true;
            let hand = tracker.process(self.kept[i - self.kept_from].borrow())?;
            self.out[i] = hand.map(|hand| frame_track(&hand, (w, h), self.cfg.tip_width_depth));
            match self.out[i].as_ref().and_then(|f| f.fingertip) {
                Some(tip) => self.motion.push(i, tip),
                None => {
                    // The hand was there at the last run: look again from there, half as far.
                    if let Some((j, carried @ Some(_))) = self.last.filter(|_| skipped > 0) {
                        self.ran[i] = false;
                        self.out[i] = None;
                        tracker.carry(carried);
                        self.cap = ((i - j) / 2).max(1);
                        self.next = j + 1;
                        continue;
                    }
                    self.motion = Motion::default();
                }
            }
            self.cap = max_stride;
            // Frames up to this run are decided for good.
            self.kept.drain(..i + 1 - self.kept_from);
            self.kept_from = i + 1;
            self.last = Some((i, tracker.carried()));
            self.next += 1;
        }
        Ok(())
    }

    /// How far the classical tracker saw the fingertip move from frame `j` to frame `i`.
    fn classical_shift(&self, i: usize, j: usize) -> Option<[f64; 2]> {
        match (self.classical[i], self.classical[j]) {
            (Some(p), Some(q)) => Some([p[0] - q[0], p[1] - q[1]]),
            _ => None,
        }
    }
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
