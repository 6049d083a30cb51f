//! The gesture lexicon: every sign as timed keyframes of both arms' joint angles and hand shapes.
//!
//! One lexicon feeds both the synthetic-video renderer (a performer's arms follow the keyframes)
//! and the robot (the same keyframes retargeted to HOAP-2 joints), so it is kept in joint angles,
//! not pixels.
//!
//! Angle conventions (degrees), the same for both arms (mirror-symmetric, so that a symmetric sign
//! has equal numbers on both sides); they follow the HOAP-2 arm so that retargeting is a matter of
//! per-side signs and limits:
//! - `shoulder_pitch`: 0 = arm straight forward, +90 = hanging at the side, -90 = straight up.
//! - `shoulder_roll`: abduction, 0 = in the sagittal plane, positive = away from the body (sideways).
//! - `shoulder_yaw`: rotation of the upper arm about its own axis, positive = inward.
//! - `elbow`: flexion, 0 = straight, positive bends the forearm (up to about 115).
//! - `wrist`: flexion of the hand, positive = palm-ward.

use serde::{Deserialize, Serialize};

/// The shape of a hand at a keyframe.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HandShape {
    /// Flat open hand, fingers together.
    #[default]
    Open,
    /// Closed fist.
    Fist,
    /// Index finger extended.
    Point,
}

/// One arm's joint angles (degrees) and hand shape at a keyframe.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmPose {
    pub shoulder_pitch: f64,
    pub shoulder_roll: f64,
    pub shoulder_yaw: f64,
    pub elbow: f64,
    #[serde(default)]
    pub wrist: f64,
    #[serde(default)]
    pub hand: HandShape,
}

impl ArmPose {
    /// Arm hanging relaxed at the side: the neutral pose every gesture starts and ends in.
    pub const REST: ArmPose = ArmPose {
        shoulder_pitch: 90.0,
        shoulder_roll: 8.0,
        shoulder_yaw: 0.0,
        elbow: 10.0,
        wrist: 0.0,
        hand: HandShape::Open,
    };
}

/// Both arms at one instant. `t` is the fraction of the gesture's duration, in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Keyframe {
    pub t: f64,
    pub left: ArmPose,
    pub right: ArmPose,
}

/// One sign: a name, a nominal duration and keyframes in increasing `t`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gesture {
    /// Upper-case gloss, e.g. `ABOVE`.
    pub name: String,
    /// A sentence describing the sign, as a dictionary would.
    #[serde(default)]
    pub description: String,
    /// Nominal duration in seconds.
    pub duration_s: f64,
    pub keyframes: Vec<Keyframe>,
}

/// A named set of gestures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lexicon {
    pub gestures: Vec<Gesture>,
}

impl Lexicon {
    /// The gesture called `name` (case-insensitive).
    pub fn get(&self, name: &str) -> Option<&Gesture> {
        self.gestures.iter().find(|g| g.name.eq_ignore_ascii_case(name))
    }
}
