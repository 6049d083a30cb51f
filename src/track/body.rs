//! What a body-and-hands tracker finds in a frame: the pose's 33 landmarks and the signer's two
//! hands, each with its 21 landmarks. The holistic tracker writes it into [`Track::body`]
//! (one entry a frame); the sign features read it.
//!
//! Sides are the signer's own, as the pose names them (MediaPipe's `LEFT_WRIST` is landmark 15,
//! the signer's left wrist, which a camera facing the signer shows on the image's right), never
//! the image's.
//!
//! [`Track::body`]: super::Track::body

use serde::{Deserialize, Serialize};

/// Number of pose landmarks (MediaPipe BlazePose order: 0 nose, 11/12 left/right shoulder,
/// 13/14 elbows, 15/16 wrists, 17-22 the hands' pinky, index and thumb points, 23/24 hips, ...).
pub const POSE_LANDMARKS: usize = 33;

/// Pose landmark indices the sign features and the overlay use.
pub mod pose {
    pub const NOSE: usize = 0;
    pub const LEFT_SHOULDER: usize = 11;
    pub const RIGHT_SHOULDER: usize = 12;
    pub const LEFT_ELBOW: usize = 13;
    pub const RIGHT_ELBOW: usize = 14;
    pub const LEFT_WRIST: usize = 15;
    pub const RIGHT_WRIST: usize = 16;
    pub const LEFT_PINKY: usize = 17;
    pub const RIGHT_PINKY: usize = 18;
    pub const LEFT_INDEX: usize = 19;
    pub const RIGHT_INDEX: usize = 20;
    pub const LEFT_HIP: usize = 23;
    pub const RIGHT_HIP: usize = 24;
}

/// Which of the signer's hands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// The other hand.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
}

/// One hand found in a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyHand {
    /// The 21 hand landmarks in MediaPipe's order, image pixels `[x, y]`.
    pub landmarks: Vec<[f32; 2]>,
    /// The same in 3-D, metres about the hand's centre, in the image's axes (x right, y down, z
    /// away from the camera): the landmark model's world landmarks. Empty when unknown (a
    /// keypoint file has only `x y`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub world: Vec<[f32; 3]>,
    /// The landmark model's hand-presence score (0..=1); 1 for keypoints read from a file.
    pub score: f32,
}

/// The body and hands in one frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyFrame {
    /// The 33 pose landmarks, image pixels `[x, y]`; empty when no body was found in the frame.
    pub pose: Vec<[f32; 2]>,
    /// Each pose landmark's visibility (0..=1), as many as `pose`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub visibility: Vec<f32>,
    /// The pose in 3-D, metres about the hips' centre (x right, y down, z away from the
    /// camera); empty when unknown.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pose_world: Vec<[f32; 3]>,
    /// The signer's left hand, when found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left: Option<BodyHand>,
    /// The signer's right hand, when found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right: Option<BodyHand>,
}

/// How far `point` lies below the middle of the shoulders in `pose` (a pose's image points in
/// MediaPipe's order), in shoulder widths, image y down; `None` when the shoulders coincide. A
/// hand whose wrist lies a rest line's distance or more below them rests.
pub fn below_shoulders(pose: &[[f32; 2]], point: [f32; 2]) -> Option<f64> {
    let (l, r) = (pose[pose::LEFT_SHOULDER], pose[pose::RIGHT_SHOULDER]);
    let width = f64::from((l[0] - r[0]).hypot(l[1] - r[1]));
    (width.is_finite() && width > 0.0).then(|| (f64::from(point[1]) - f64::from(l[1] + r[1]) / 2.0) / width)
}

impl BodyFrame {
    /// True when the pose was found.
    pub fn has_pose(&self) -> bool {
        self.pose.len() == POSE_LANDMARKS
    }

    /// The hand of `side`, when found.
    pub fn hand(&self, side: Side) -> Option<&BodyHand> {
        match side {
            Side::Left => self.left.as_ref(),
            Side::Right => self.right.as_ref(),
        }
    }
}
