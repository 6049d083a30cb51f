//! Frame-to-frame tracking of a body and both hands, as MediaPipe's Holistic graph does it: the
//! body first ([`PoseStage`]), then both hands from it ([`HandStage`]).

use super::HolisticModels;
use super::hand_stage::{HandStage, HolisticFrame};
use super::options::HolisticOptions;
use super::pose_stage::PoseStage;
use crate::Result;
use crate::frame::RgbFrame;
use crate::track::body::BodyFrame;

/// How many times each model has run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HolisticRuns {
    pub pose_detector: usize,
    pub pose_landmarks: usize,
    pub recrop: usize,
    pub hand_landmarks: usize,
    pub palm_detector: usize,
}

/// The holistic tracker: the four models planned once, and what is carried between frames. Its
/// two stages (the body, then the hands from the body) keep their own state, so that a clip's
/// poses can be tracked on one thread while its hands follow on another (`holistic::clip`).
#[derive(Debug)]
pub struct HolisticTracker {
    body: PoseStage,
    hands: HandStage,
}

impl HolisticTracker {
    /// Loads and plans the four models (five with the palm fallback).
    pub fn new(models: &HolisticModels, opts: HolisticOptions) -> Result<HolisticTracker> {
        Ok(HolisticTracker {
            // Checks `opts` first.
            body: PoseStage::new(models, &opts)?,
            hands: HandStage::new(models, opts)?,
        })
    }

    /// The body and hands in the next frame of a video, tracked from the previous call's.
    pub fn process(&mut self, frame: &RgbFrame) -> Result<HolisticFrame> {
        self.run(frame, true)
    }

    /// The body and hands in a still image: the detectors always run, nothing is carried over
    /// (MediaPipe's `static_image_mode`).
    pub fn detect(&mut self, frame: &RgbFrame) -> Result<HolisticFrame> {
        self.reset();
        let found = self.run(frame, false);
        self.reset();
        found
    }

    /// The body alone (no hands) in the next frame of a video, tracked from the previous call's:
    /// what copying the arms needs, at the pose model's cost alone.
    pub fn process_pose(&mut self, frame: &RgbFrame) -> Result<BodyFrame> {
        self.body.process_pose(frame)
    }

    /// Forgets the tracked body and hands (a new video starts).
    pub fn reset(&mut self) {
        self.body.reset();
        self.hands.reset();
    }

    /// How many times each model has run.
    pub fn runs(&self) -> HolisticRuns {
        HolisticRuns {
            pose_detector: self.body.detector_runs,
            pose_landmarks: self.body.landmark_runs,
            recrop: self.hands.recrop_runs,
            hand_landmarks: self.hands.landmark_runs,
            palm_detector: self.hands.palm_runs,
        }
    }

    /// The two stages, to be run apart (a clip's poses ahead of its hands).
    pub(crate) fn stages(&mut self) -> (&mut PoseStage, &mut HandStage) {
        (&mut self.body, &mut self.hands)
    }

    fn run(&mut self, frame: &RgbFrame, track: bool) -> Result<HolisticFrame> {
        frame.check("holistic tracker")?;
        let pose = self.body.find_pose(frame, track)?;
        self.hands.hands_with(frame, pose.as_ref(), track)
    }
}
