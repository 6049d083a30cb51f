//! How well the robot copies arms whose angles are known: a lexicon gesture rendered by a
//! synthetic performer (the renderer knows every frame's skeleton), tracked by the holistic
//! tracker like any video, copied by [`crate::robot::copy`], and the robot's arms compared
//! with the rendered ones. Also how far the tracker's own 3-D arms are from the truth, and the
//! delay of the copy (the shift of the truth that fits the robot best).

use crate::lexicon::Gesture;
use crate::pipeline::tracked::track_frames;
use crate::robot::copy::arms::ArmPoints;
use crate::robot::copy::fidelity::{compare_posed, compare_seen, posed};
use crate::robot::copy::video::SETTLE_S;
use crate::robot::copy::{BodyPoints, CopyOptions, Fidelity, SeenArms, Spread, body_points, copy_bodies};
use crate::synth::performer::Performer;
use crate::synth::variation::SampleVariation;
use crate::synth::{RenderConfig, render_clip};
use crate::track::{TrackMethod, TrackerConfig};
use crate::{Error, Result};
use serde::Serialize;

/// One rendered clip copied.
#[derive(Clone, Debug, Serialize)]
pub struct RenderedCopy {
    /// The lexicon gesture.
    pub gesture: String,
    /// The performer's index.
    pub performer: usize,
    /// Frames rendered.
    pub frames: usize,
    /// Frames in which the tracker found a body with both arms.
    pub frames_seen: usize,
    /// The robot against the rendered arms.
    pub robot: Fidelity,
    /// Per shift of the truth by 0, 1, 2, ... frames later, the robot's median upper-arm error:
    /// its smallest is the copy's delay.
    #[serde(skip)]
    pub by_shift: Vec<Vec<f64>>,
    /// The tracker's own 3-D arms against the rendered arms (no robot, no filter, no limit):
    /// its error and its jitter.
    #[serde(skip)]
    pub tracker: Fidelity,
}

/// Frame rate the clips are rendered at: a webcam's.
pub const RENDER_FPS: f64 = 30.0;

/// The rendered skeleton of every frame, as arms in the body frame.
fn truth(clip: &crate::synth::Clip) -> Vec<SeenArms> {
    (0..clip.frame_count())
        .map(|i| {
            let b = clip.body_at_frame(i);
            let arm = |a: &crate::synth::skeleton::ArmPoints| ArmPoints {
                shoulder: a.shoulder,
                elbow: a.elbow,
                wrist: a.wrist,
            };
            BodyPoints {
                left: Some(arm(&b.left)),
                right: Some(arm(&b.right)),
                shoulders: [b.left.shoulder, b.right.shoulder],
                hips: None,
            }
            .arms()
            .unwrap_or_default()
        })
        .collect()
}

/// Renders `gesture` by performer `performer` of `seed` (sample 0's variation) at
/// [`RENDER_FPS`], tracks it with `tracker` (the holistic one), copies it with `copy` and
/// compares.
pub fn copy_rendered(
    gesture: &Gesture,
    performer: usize,
    seed: u64,
    tracker: &TrackerConfig,
    copy: &CopyOptions,
) -> Result<RenderedCopy> {
    if tracker.method != TrackMethod::Holistic {
        return Err(Error::config("copying rendered arms needs the holistic tracker"));
    }
    let who = Performer::new(seed, performer);
    let variation = SampleVariation::new(seed, &gesture.name, performer, 0);
    let clip = render_clip(gesture, &who, &variation, &RenderConfig::new(640, 480, RENDER_FPS))?;
    let mut renderer = crate::synth::render::FrameRenderer::new(640, 480)?;
    let mut frames = Vec::with_capacity(clip.frame_count());
    for i in 0..clip.frame_count() {
        let mut f = crate::frame::RgbFrame::new(640, 480);
        renderer.render_rgb(&clip, i, &mut f)?;
        frames.push(f);
    }
    let tracked =
        track_frames(format!("{}-{performer}", gesture.name).into(), &frames, RENDER_FPS, 0.0, tracker)?;
    let seen: Vec<Option<SeenArms>> = tracked
        .track
        .body
        .iter()
        .map(|b| body_points(b, copy.min_visibility).and_then(|p| p.arms()))
        .collect();
    let truth = truth(&clip);
    let copied = copy_bodies(&gesture.name, &seen, RENDER_FPS, copy)?;
    let settle = (SETTLE_S * RENDER_FPS).ceil() as usize;
    // The robot's arms once, compared with the truth and with it shifted.
    let posed = posed(&copied.steps);
    let robot = compare_posed(&posed, &truth, copy.mapping, settle);
    let by_shift = (0..8)
        .map(|d| {
            let shifted: Vec<SeenArms> = (0..truth.len()).map(|i| truth[i.saturating_sub(d)]).collect();
            compare_posed(&posed, &shifted, copy.mapping, settle).frames.iter().map(|f| f.upper_deg).collect()
        })
        .collect();
    Ok(RenderedCopy {
        gesture: gesture.name.clone(),
        performer,
        frames: frames.len(),
        frames_seen: seen.iter().filter(|s| s.is_some_and(|a| a.left.is_some() && a.right.is_some())).count(),
        robot,
        by_shift,
        tracker: compare_seen(&seen, &truth),
    })
}

/// Several clips' figures together.
#[derive(Clone, Debug, Serialize)]
pub struct CopySummary {
    /// Clips copied.
    pub clips: usize,
    /// The robot against the rendered arms, all arm-frames.
    pub robot_upper_deg: Spread,
    pub robot_flexion_deg: Spread,
    /// Where no limit stopped the arm.
    pub robot_upper_free_deg: Spread,
    pub robot_flexion_free_deg: Spread,
    /// Where a limit stopped it.
    pub robot_upper_clipped_deg: Spread,
    /// Share of arm-frames a limit stopped, and by which joint (pitch, roll, yaw, elbow).
    pub clipped_share: f64,
    pub clipped_joints: [usize; 4],
    /// The tracker's arms against the rendered ones.
    pub tracker_upper_deg: Spread,
    pub tracker_flexion_deg: Spread,
    /// The robot's summed turning over the rendered arms' (1: as much; above, jitter passed on).
    pub path_ratio: f64,
    /// The same for the tracker's arms without the robot (its jitter).
    pub tracker_path_ratio: f64,
    /// The copy's delay: the shift of the truth (frames at [`RENDER_FPS`]) that fits best, in ms.
    pub delay_ms: f64,
}

/// Pools the clips' arm-frames.
pub fn summarise(runs: &[RenderedCopy]) -> CopySummary {
    let pool = |f: &dyn Fn(&RenderedCopy) -> &Fidelity| {
        Fidelity::from_frames(runs.iter().flat_map(|r| f(r).frames.iter().copied()).collect())
    };
    let (robot, tracker) = (pool(&|r| &r.robot), pool(&|r| &r.tracker));
    let shifts = runs.first().map_or(0, |r| r.by_shift.len());
    let median_at =
        |d: usize| Spread::of(runs.iter().flat_map(|r| r.by_shift[d].iter().copied()).collect()).median;
    let best = (0..shifts).min_by(|&a, &b| median_at(a).total_cmp(&median_at(b))).unwrap_or(0);
    CopySummary {
        clips: runs.len(),
        robot_upper_deg: robot.upper_deg,
        robot_flexion_deg: robot.flexion_deg,
        robot_upper_free_deg: robot.upper_free_deg,
        robot_flexion_free_deg: robot.flexion_free_deg,
        robot_upper_clipped_deg: robot.upper_clipped_deg,
        clipped_share: robot.clipped_share,
        clipped_joints: robot.clipped_joints,
        tracker_upper_deg: tracker.upper_deg,
        tracker_flexion_deg: tracker.flexion_deg,
        path_ratio: robot.path_ratio,
        tracker_path_ratio: tracker.path_ratio,
        delay_ms: 1000.0 * best as f64 / RENDER_FPS,
    }
}
