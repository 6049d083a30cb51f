//! The learned tracker following a movement's frames as they arrive, so that a fingertip model's
//! path is ready when the movement ends: the event then waits only for the classifier, not for
//! the hand models to run over the whole gesture (about a second for a 3 s gesture).
//!
//! The follower starts on the movement's pre-roll frames and takes every frame while it goes
//! on; its track of the frames up to the movement's end is exactly what the clip tracker gives
//! on those frames ([`crate::track::learned::track_frames`]). Where it followed no hand, the
//! engine hands the frames to the clip tracker after all, whose classical fallback takes over.

use crate::Result;
use crate::frame::RgbFrame;
use crate::track::learned::{Follower, LearnedOptions, LearnedTracker, Models};
use crate::track::{Track, TrackMethod, TrackStatus, TrackerConfig};

/// One stream's learned tracker and the movement it follows.
#[derive(Debug)]
pub struct Follow {
    tracker: LearnedTracker,
    cfg: TrackerConfig,
    // The movement under way: its follower and the time of each frame pushed.
    clip: Option<(Follower, Vec<f64>)>,
}

impl Follow {
    /// A follower for `cfg`'s learned tracker (its models planned now), or `None` for the other
    /// methods: the classical and hybrid trackers take the whole movement at its end.
    pub fn for_tracker(cfg: &TrackerConfig) -> Result<Option<Follow>> {
        if cfg.method != TrackMethod::Learned {
            return Ok(None);
        }
        let tracker = LearnedTracker::new(&Models::locate(cfg.hand_models())?, LearnedOptions::default())?;
        Ok(Some(Follow { tracker, cfg: cfg.clone(), clip: None }))
    }

    /// A movement starts: follows `frames` (taken at `times`, the pre-roll up to now).
    pub fn start(&mut self, frames: &[RgbFrame], times: &[f64]) {
        self.clip = Some((Follower::new(&mut self.tracker, &self.cfg), Vec::with_capacity(times.len())));
        for (f, &t) in frames.iter().zip(times) {
            self.push(f, t);
        }
    }

    /// The movement goes on: follows its frame taken at `t`. A frame the tracker refuses ends
    /// the following; the clip tracker will try the frames at the end.
    pub fn push(&mut self, frame: &RgbFrame, t: f64) {
        if let Some((follower, times)) = &mut self.clip {
            if follower.push(&mut self.tracker, frame).is_ok() {
                times.push(t);
            } else {
                self.clip = None;
            }
        }
    }

    /// The movement is over: the track of its frames from the one taken at `first` to `to`, at
    /// `fps`, if it was followed from that frame on and found a hand long enough. Forgets the
    /// movement either way.
    pub fn take(&mut self, first: f64, to: f64, fps: f64) -> Option<Track> {
        let (follower, times) = self.clip.take()?;
        if times.first() != Some(&first) {
            return None;
        }
        let n = times.partition_point(|&t| t <= to);
        let track = follower.track(n, fps).ok()?;
        (track.status == TrackStatus::Tracked).then_some(track)
    }

    /// The movement under way was dropped (too short, overlong).
    pub fn cancel(&mut self) {
        self.clip = None;
    }
}
