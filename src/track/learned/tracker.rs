//! Frame-to-frame tracking of one hand, as MediaPipe's hand-tracking graph does it: the palm
//! detector runs only while no hand is tracked; a tracked hand's landmarks place the next crop.

use super::Models;
use super::landmarks::{Hand, LandmarkModel};
use super::palm::{PalmDetector, PalmOptions};
use super::rect::{Rect, Transform};
use crate::frame::RgbFrame;
use crate::{Error, Result};

/// Settings of the learned tracker (the MediaPipe Hands solution's defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LearnedOptions {
    /// Palm detector settings (`min_detection_confidence` 0.5).
    pub palm: PalmOptions,
    /// Lowest hand-presence score that keeps a hand (`min_tracking_confidence` 0.5).
    pub min_presence: f32,
}

impl Default for LearnedOptions {
    fn default() -> Self {
        LearnedOptions { palm: PalmOptions::default(), min_presence: 0.5 }
    }
}

impl LearnedOptions {
    /// Checks the thresholds are probabilities.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("min_detection", self.palm.min_score),
            ("nms_iou", self.palm.nms_iou),
            ("min_presence", self.min_presence),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::config(format!("learned tracker: {name} = {v} is not in 0..=1")));
            }
        }
        Ok(())
    }
}

/// The learned tracker: both models planned once, and the crop carried from frame to frame.
#[derive(Debug)]
pub struct LearnedTracker {
    palm: PalmDetector,
    landmarks: LandmarkModel,
    opts: LearnedOptions,
    next: Option<Rect>,
    detector_runs: usize,
    landmark_runs: usize,
}

impl LearnedTracker {
    /// Loads and plans both models.
    pub fn new(models: &Models, opts: LearnedOptions) -> Result<LearnedTracker> {
        opts.validate()?;
        Ok(LearnedTracker {
            palm: PalmDetector::load(&models.palm, opts.palm)?,
            landmarks: LandmarkModel::load(&models.landmark)?,
            opts,
            next: None,
            detector_runs: 0,
            landmark_runs: 0,
        })
    }

    /// The hand in the next frame of a video, or `None`. Tracks from the previous call's hand.
    pub fn process(&mut self, frame: &RgbFrame) -> Result<Option<Hand>> {
        let rect = match self.next.take() {
            Some(rect) => Some(rect),
            None => self.detect_rect(frame)?,
        };
        let Some(rect) = rect else { return Ok(None) };
        let hand = self.landmarks_in(frame, &rect)?;
        if let Some(h) = &hand {
            let next = Rect::around_landmarks(&h.points).transformed(&Transform::LANDMARKS_TO_HAND);
            self.next = next.is_valid().then_some(next);
        }
        Ok(hand)
    }

    /// The hand in a still image: the detector always runs, nothing is carried over.
    pub fn detect(&mut self, frame: &RgbFrame) -> Result<Option<Hand>> {
        match self.detect_rect(frame)? {
            Some(rect) => self.landmarks_in(frame, &rect),
            None => Ok(None),
        }
    }

    /// True while a hand is tracked: the next frame's crop comes from its landmarks, without the
    /// palm detector.
    pub fn is_tracking(&self) -> bool {
        self.next.is_some()
    }

    /// The crop the next frame will be searched in, carried from the last hand found.
    pub fn carried(&self) -> Option<Rect> {
        self.next
    }

    /// Replaces the carried crop: `None` makes the next frame run the palm detector. The hybrid
    /// tracker moves the crop to where the hand is predicted after frames it skipped, and puts
    /// back an earlier crop when it retraces frames.
    pub fn carry(&mut self, rect: Option<Rect>) {
        self.next = rect.filter(Rect::is_valid);
    }

    /// Forgets the tracked hand (a new video starts).
    pub fn reset(&mut self) {
        self.next = None;
    }

    /// How many times the palm detector and the landmark model have run.
    pub fn runs(&self) -> (usize, usize) {
        (self.detector_runs, self.landmark_runs)
    }

    fn detect_rect(&mut self, frame: &RgbFrame) -> Result<Option<Rect>> {
        frame.check("learned tracker")?;
        self.detector_runs += 1;
        let palms = self.palm.detect(frame)?;
        Ok(palms.first().map(|p| p.hand_rect()).filter(Rect::is_valid))
    }

    fn landmarks_in(&mut self, frame: &RgbFrame, rect: &Rect) -> Result<Option<Hand>> {
        frame.check("learned tracker")?;
        self.landmark_runs += 1;
        let hand = self.landmarks.run(frame, rect)?;
        Ok((hand.presence >= self.opts.min_presence).then_some(hand))
    }
}
