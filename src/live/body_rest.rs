//! Whether a signer's hands rest, as the body tracker's pose sees them: the end-of-sign cue of
//! sign models. A sign ends with the hands brought down (in the lap, on the table, out of view);
//! a hold in the middle of a sign keeps at least one raised. The whole-frame rest check cannot
//! tell the two apart once the scene has shifted (the signer sits a little differently, the light
//! changed), so the engine asks the pose, on the few still frames where a movement waits for
//! its rest, instead of waiting `hold_max_s`.

use crate::Result;
use crate::frame::RgbFrame;
use crate::track::body::{BodyFrame, below_shoulders, pose};
use crate::track::holistic::{HolisticModels, HolisticOptions, PoseStage};

/// Below this visibility a pose wrist is no measurement (the sign feature's own rule): the hand
/// is out of view, which is resting.
const MIN_WRIST_VISIBILITY: f32 = 0.5;

/// True when `body` has a pose and neither wrist lies above the line `line` shoulder widths
/// below the shoulders' middle (a wrist not visible counts as below). No pose is no answer, so
/// false: a body the tracker lost for a frame does not end a sign.
pub fn hands_rest(body: &BodyFrame, line: f64) -> bool {
    if !body.has_pose() {
        return false;
    }
    [pose::LEFT_WRIST, pose::RIGHT_WRIST].into_iter().all(|w| {
        // Shoulders that coincide are no pose: no answer.
        let Some(below) = below_shoulders(&body.pose, body.pose[w]) else { return false };
        let seen = body.visibility.get(w).is_none_or(|&v| v >= MIN_WRIST_VISIBILITY);
        !seen || below >= line
    })
}

/// The body tracker the engine asks, its pose models planned once.
pub struct BodyRest {
    tracker: PoseStage,
    line: f64,
}

impl BodyRest {
    /// A check against the rest line `line` (shoulder widths below the shoulders), with the body
    /// models `scripts/fetch-models.sh` installs (an error names the missing one).
    pub fn new(line: f64) -> Result<BodyRest> {
        let tracker = PoseStage::new(&HolisticModels::locate()?, &HolisticOptions::default())?;
        Ok(BodyRest { tracker, line })
    }

    /// Whether the hands rest in `frame` (the stream's frame at its own size).
    pub fn check(&mut self, frame: &RgbFrame) -> Result<bool> {
        Ok(hands_rest(&self.tracker.process_pose(frame)?, self.line))
    }

    /// A new movement: the pose tracked at the last question is stale.
    pub fn reset(&mut self) {
        self.tracker.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body with its shoulders 100 px apart at y = 200 and its wrists at `left_y`, `right_y`.
    fn body(left_y: f32, right_y: f32, visibility: f32) -> BodyFrame {
        let mut pose_points = vec![[0.0f32, 0.0]; crate::track::body::POSE_LANDMARKS];
        pose_points[pose::LEFT_SHOULDER] = [350.0, 200.0];
        pose_points[pose::RIGHT_SHOULDER] = [250.0, 200.0];
        pose_points[pose::LEFT_WRIST] = [360.0, left_y];
        pose_points[pose::RIGHT_WRIST] = [240.0, right_y];
        let mut vis = vec![1.0; pose_points.len()];
        vis[pose::LEFT_WRIST] = visibility;
        BodyFrame { pose: pose_points, visibility: vis, ..BodyFrame::default() }
    }

    #[test]
    fn both_wrists_below_the_line_rest_and_one_raised_does_not() {
        // The line 0.85 shoulder widths below the shoulders: y = 285.
        assert!(hands_rest(&body(300.0, 290.0, 1.0), 0.85));
        assert!(!hands_rest(&body(300.0, 250.0, 1.0), 0.85), "the right hand is raised");
        assert!(!hands_rest(&body(150.0, 300.0, 1.0), 0.85), "the left hand is raised");
        // A raised wrist the pose cannot see is out of view: resting.
        assert!(hands_rest(&body(150.0, 300.0, 0.2), 0.85));
        // A lower line makes the same wrists raised.
        assert!(!hands_rest(&body(300.0, 290.0, 1.0), 1.0));
        // No body found is no answer.
        assert!(!hands_rest(&BodyFrame::default(), 0.85));
    }
}
