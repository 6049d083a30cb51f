//! A video's arms copied by the HOAP-2 ([`crate::robot::copy`]): decoded, tracked by the
//! holistic tracker, each frame's arms read from its 3-D world landmarks, the copy made,
//! sampled, checked and encoded, and compared with what was seen.

use super::{Copied, CopyOptions, Fidelity, SeenArms, body_points, compare, copy_bodies};
use crate::pipeline::tracked::track_input;
use crate::robot::imitate::{ImitateOptions, Imitation, imitate_copied};
use crate::source::Input;
use crate::track::{TrackMethod, TrackedClip, TrackerConfig};
use crate::{Error, Result};

/// Seconds at the start of a copy that the comparison leaves out: the robot coming from its
/// neutral pose to the person's first pose at its speed limit.
pub const SETTLE_S: f64 = 0.5;

/// A copied video.
pub struct CopiedVideo {
    /// The video's name (its file stem), the motion's.
    pub name: String,
    /// What the tracker saw (its frames, for drawing the person beside the robot).
    pub clip: TrackedClip,
    /// Each frame's arms as seen, unfiltered (`None`: no body).
    pub seen: Vec<Option<SeenArms>>,
    /// The copy, frame by frame.
    pub copied: Copied,
    /// The motion as Webots plays it.
    pub imitation: Imitation,
    /// How closely the robot followed the arms seen, after [`SETTLE_S`].
    pub fidelity: Fidelity,
}

impl CopiedVideo {
    /// Frames in which a body was seen.
    pub fn frames_with_body(&self) -> usize {
        self.seen.iter().filter(|s| s.is_some()).count()
    }
}

/// Tracks `input` with `tracker` (which must be the holistic one) and copies its arms. A video
/// in which no body is found is an error that says so.
pub fn copy_video(
    input: &Input,
    tracker: &TrackerConfig,
    copy: &CopyOptions,
    imitate: &ImitateOptions,
) -> Result<CopiedVideo> {
    if tracker.method != TrackMethod::Holistic {
        return Err(Error::config(format!(
            "copying arms needs the holistic tracker's 3-D body landmarks, not the {} tracker's",
            tracker.method.name()
        )));
    }
    let clip = track_input(input, tracker)?;
    let name =
        input.path().file_stem().map_or_else(|| "copy".to_string(), |s| s.to_string_lossy().into_owned());
    let seen: Vec<Option<SeenArms>> =
        clip.track.body.iter().map(|b| body_points(b, copy.min_visibility).and_then(|p| p.arms())).collect();
    if seen.iter().all(|s| s.is_none()) {
        return Err(Error::input(
            input.path(),
            "no body was found in any frame: the camera must see the person's head, shoulders and arms \
             (step back so that the upper body is in the picture, and light the person from the front)",
        ));
    }
    let fps = clip.track.fps;
    let copied = copy_bodies(&name, &seen, fps, copy)?;
    let imitation = imitate_copied(&name, copied.retargeted.clone(), imitate)?;
    let truth: Vec<SeenArms> = seen.iter().map(|s| s.unwrap_or_default()).collect();
    let settle = (SETTLE_S * fps).ceil() as usize;
    let fidelity = compare(&copied.steps, &truth, copy.mapping, settle);
    Ok(CopiedVideo { name, clip, seen, copied, imitation, fidelity })
}
