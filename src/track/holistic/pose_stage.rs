//! The holistic tracker's first stage: the body. The pose detector runs only while no body is
//! tracked; the pose's auxiliary landmarks place the next frame's crop.

use super::HolisticModels;
use super::options::HolisticOptions;
use super::pose_detect::PoseDetector;
use super::pose_landmarks::{AUX_CENTRE, AUX_SCALE, Pose, PoseLandmarkModel};
use super::roi::pose_rect;
use crate::Result;
use crate::frame::RgbFrame;
use crate::track::body::BodyFrame;
use crate::track::learned::rect::Rect;

/// The pose detector and landmark model, and the crop carried to the next frame.
#[derive(Debug)]
pub(crate) struct PoseStage {
    detector: PoseDetector,
    pose: PoseLandmarkModel,
    min_presence: f32,
    next_pose: Option<Rect>,
    pub(super) detector_runs: usize,
    pub(super) landmark_runs: usize,
}

impl PoseStage {
    /// The pose models of `models` alone, planned (the body without the hands: what copying the
    /// arms and the live end-of-sign check need); `opts` is checked whole.
    pub(crate) fn new(models: &HolisticModels, opts: &HolisticOptions) -> Result<PoseStage> {
        opts.check()?;
        Ok(PoseStage {
            detector: PoseDetector::load(&models.pose_detection)?,
            pose: PoseLandmarkModel::load(&models.pose_landmark)?,
            min_presence: opts.min_pose_presence,
            next_pose: None,
            detector_runs: 0,
            landmark_runs: 0,
        })
    }

    /// The body alone in the next frame of a video, tracked from the previous call's.
    pub(crate) fn process_pose(&mut self, frame: &RgbFrame) -> Result<BodyFrame> {
        let Some(pose) = self.pose_in(frame)? else {
            return Ok(BodyFrame::default());
        };
        Ok(body_of(&pose))
    }

    /// Forgets the tracked body.
    pub(crate) fn reset(&mut self) {
        self.next_pose = None;
    }

    /// The pose in the next frame of a video, tracked from the last one this found (the
    /// hands' pass, [`HandStage::hands_with`], comes after).
    pub(crate) fn pose_in(&mut self, frame: &RgbFrame) -> Result<Option<Pose>> {
        frame.check("holistic tracker")?;
        self.find_pose(frame, true)
    }

    /// The pose in `frame` in the crop `prev`'s auxiliary landmarks place, leaving the tracked
    /// state alone (a frame between two the pose was tracked in).
    pub(crate) fn pose_near(&mut self, frame: &RgbFrame, prev: &Pose) -> Result<Option<Pose>> {
        frame.check("holistic tracker")?;
        let rect = pose_rect(prev.points[AUX_CENTRE], prev.points[AUX_SCALE]);
        if !rect.is_valid() {
            return Ok(None);
        }
        self.landmark_runs += 1;
        let pose = self.pose.run(frame, &rect)?;
        Ok((pose.presence >= self.min_presence).then_some(pose))
    }

    /// The pose: in the crop carried from the last frame, else in the detector's.
    pub(super) fn find_pose(&mut self, frame: &RgbFrame, track: bool) -> Result<Option<Pose>> {
        let rect = match self.next_pose.take().filter(|_| track) {
            Some(rect) => rect,
            None => {
                self.detector_runs += 1;
                let found = self.detector.detect(frame)?;
                match found.first().map(|d| pose_rect(d.keypoints[0], d.keypoints[1])) {
                    Some(rect) if rect.is_valid() => rect,
                    _ => return Ok(None),
                }
            }
        };
        self.landmark_runs += 1;
        let pose = self.pose.run(frame, &rect)?;
        if pose.presence < self.min_presence {
            self.next_pose = None;
            return Ok(None);
        }
        let next = pose_rect(pose.points[AUX_CENTRE], pose.points[AUX_SCALE]);
        self.next_pose = next.is_valid().then_some(next);
        Ok(Some(pose))
    }
}

/// The body of a pose, no hands yet.
pub(super) fn body_of(pose: &Pose) -> BodyFrame {
    BodyFrame {
        pose: pose.pose_points().to_vec(),
        visibility: pose.visibility[..pose.pose_points().len()].to_vec(),
        pose_world: pose.world.clone(),
        left: None,
        right: None,
    }
}
