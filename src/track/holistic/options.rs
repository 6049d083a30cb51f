//! Settings of the holistic tracker, checked before any model is planned.

use crate::{Error, Result};

/// Settings of the holistic tracker (MediaPipe Holistic's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HolisticOptions {
    /// Lowest pose presence that keeps a body (0.5).
    pub min_pose_presence: f32,
    /// Lowest visibility of a pose wrist for its hand to be looked for (0.1).
    pub min_wrist_visibility: f32,
    /// Lowest hand presence that keeps a hand (0.5).
    pub min_hand_presence: f32,
    /// In a video, a hand whose pose wrist lies this many shoulder widths or more below the
    /// shoulders rests (in the lap, on a table) and is not looked for (1.0; `None` looks for
    /// every hand, as MediaPipe does). The sign features read a hand below 0.85 as resting
    /// anyway, so this saves the hand models' runs on resting hands and changes no sign.
    pub rest_line: Option<f32>,
    /// Run the re-crop model on every frame and keep a followed hand's crop only when it agrees
    /// with the re-crop's, as MediaPipe's `RoiTrackingCalculator` does; off (the default), a
    /// followed hand is checked against its pose landmarks alone and the re-crop model runs only
    /// when the hand is lost.
    pub recrop_every_frame: bool,
    /// Where the pose's crop finds no hand, look for it with the palm detector over the whole
    /// frame (once a frame at most) and keep the palm nearest that side's pose wrist: a hand
    /// moving fast, or pressed to the other, that the pose's wrist point does not lead to.
    /// MediaPipe's Holistic has no such fallback.
    pub palm_fallback: bool,
}

impl Default for HolisticOptions {
    fn default() -> Self {
        HolisticOptions {
            min_pose_presence: 0.5,
            min_wrist_visibility: 0.1,
            min_hand_presence: 0.5,
            rest_line: Some(1.0),
            recrop_every_frame: false,
            palm_fallback: false,
        }
    }
}

impl HolisticOptions {
    /// Checks every setting; the message names the bad one.
    pub(super) fn check(&self) -> Result<()> {
        for (name, v) in [
            ("min_pose_presence", self.min_pose_presence),
            ("min_wrist_visibility", self.min_wrist_visibility),
            ("min_hand_presence", self.min_hand_presence),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::config(format!("holistic tracker: {name} = {v} is not in 0..=1")));
            }
        }
        if let Some(line) = self.rest_line.filter(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(Error::config(format!(
                "holistic tracker: rest_line = {line} shoulder widths: give a number above 0 (1.0 is usual)"
            )));
        }
        Ok(())
    }
}
