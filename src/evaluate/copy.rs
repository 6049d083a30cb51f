//! How well the robot copies arms whose angles are known: a lexicon gesture rendered by a
//! synthetic performer (the renderer knows every frame's skeleton), tracked by the holistic
//! tracker like any video, copied by [`crate::robot::copy`], and the robot's arms compared
//! with the rendered ones. Also how far the tracker's own 3-D arms are from the truth, and the
//! delay of the copy (the shift of the truth that fits the robot best).

use crate::lexicon::Gesture;
use crate::pipeline::tracked::track_frames;
use crate::robot::copy::arms::ArmPoints;
use crate::robot::copy::video::SETTLE_S;
use crate::robot::copy::{
    ArmDirections, BodyPoints, CopyOptions, Fidelity, SeenArms, Spread, body_points, compare, copy_bodies,
};
use crate::synth::performer::Performer;
use crate::synth::variation::SampleVariation;
use crate::synth::{RenderConfig, render_clip};
use crate::track::{TrackMethod, TrackerConfig};
use crate::util::vec3::angle;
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
    /// The tracker's 3-D arms against the rendered arms: upper-arm direction error (deg).
    #[serde(skip)]
    pub tracker_upper_deg: Vec<f64>,
    /// The same for the elbow's flexion (absolute, deg).
    #[serde(skip)]
    pub tracker_flexion_deg: Vec<f64>,
    /// Per shift of the truth by 0, 1, 2, ... frames later, the robot's median upper-arm error:
    /// its smallest is the copy's delay.
    #[serde(skip)]
    pub by_shift: Vec<Vec<f64>>,
    /// The robot copying with no filter, speed or joint limit (the tracker's arms as they are),
    /// against the rendered arms: the tracker's own jitter.
    #[serde(skip)]
    pub unfiltered: Vec<crate::robot::copy::FrameFidelity>,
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
    let robot = compare(&copied.steps, &truth, copy.mapping, settle);
    let by_shift = (0..8)
        .map(|d| {
            let shifted: Vec<SeenArms> = (0..truth.len()).map(|i| truth[i.saturating_sub(d)]).collect();
            compare(&copied.steps, &shifted, copy.mapping, settle)
                .frames
                .iter()
                .map(|f| f.upper_deg)
                .collect()
        })
        .collect();
    let (tracker_upper_deg, tracker_flexion_deg) = tracker_error(&seen, &truth);
    let unfiltered = tracker_steps(&seen, &truth);
    Ok(RenderedCopy {
        gesture: gesture.name.clone(),
        performer,
        frames: frames.len(),
        frames_seen: seen.iter().filter(|s| s.is_some_and(|a| a.left.is_some() && a.right.is_some())).count(),
        robot,
        tracker_upper_deg,
        tracker_flexion_deg,
        by_shift,
        unfiltered,
    })
}

/// The tracker's arms against the truth, every arm seen.
fn tracker_error(seen: &[Option<SeenArms>], truth: &[SeenArms]) -> (Vec<f64>, Vec<f64>) {
    let (mut upper, mut flex) = (Vec::new(), Vec::new());
    for (s, t) in seen.iter().zip(truth) {
        let Some(s) = s else { continue };
        for (a, b) in [(s.left, t.left), (s.right, t.right)] {
            if let (Some(a), Some(b)) = (a, b) {
                upper.push(angle(a.upper, b.upper).to_degrees());
                flex.push((a.flexion() - b.flexion()).to_degrees().abs());
            }
        }
    }
    (upper, flex)
}

/// The tracker's arms against the truth as [`FrameFidelity`] rows (their turning from frame to
/// frame, for the path ratio).
fn tracker_steps(seen: &[Option<SeenArms>], truth: &[SeenArms]) -> Vec<crate::robot::copy::FrameFidelity> {
    let mut out = Vec::new();
    let mut prev: [Option<(ArmDirections, ArmDirections)>; 2] = [None, None];
    for (k, (s, t)) in seen.iter().zip(truth).enumerate() {
        for (r, (a, b)) in
            [(s.and_then(|s| s.left), t.left), (s.and_then(|s| s.right), t.right)].into_iter().enumerate()
        {
            let (Some(a), Some(b)) = (a, b) else {
                prev[r] = None;
                continue;
            };
            let turn = |x: &ArmDirections, y: &ArmDirections| {
                (angle(x.upper, y.upper) + angle(x.fore, y.fore)).to_degrees()
            };
            let (rs, ss) = prev[r].map_or((0.0, 0.0), |(pa, pb)| (turn(&a, &pa), turn(&b, &pb)));
            prev[r] = Some((a, b));
            out.push(crate::robot::copy::FrameFidelity {
                frame: k,
                arm: if r == 0 {
                    crate::robot::retarget::Side::Left
                } else {
                    crate::robot::retarget::Side::Right
                },
                upper_deg: angle(a.upper, b.upper).to_degrees(),
                flexion_deg: (a.flexion() - b.flexion()).to_degrees(),
                clipped: false,
                robot_step_deg: rs,
                seen_step_deg: ss,
            });
        }
    }
    out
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
    let all = |f: &dyn Fn(&crate::robot::copy::FrameFidelity) -> Option<f64>| {
        Spread::of(runs.iter().flat_map(|r| r.robot.frames.iter().filter_map(f)).collect())
    };
    let n: usize = runs.iter().map(|r| r.robot.frames.len()).sum();
    let clipped = runs.iter().flat_map(|r| &r.robot.frames).filter(|f| f.clipped).count();
    let mut joints = [0; 4];
    for r in runs {
        for (j, c) in r.robot.clipped_joints.iter().enumerate() {
            joints[j] += c;
        }
    }
    let shifts = runs.first().map_or(0, |r| r.by_shift.len());
    let median_at =
        |d: usize| Spread::of(runs.iter().flat_map(|r| r.by_shift[d].iter().copied()).collect()).median;
    let best = (0..shifts).min_by(|&a, &b| median_at(a).total_cmp(&median_at(b))).unwrap_or(0);
    let tracker = |f: &dyn Fn(&RenderedCopy) -> &Vec<f64>| {
        Spread::of(runs.iter().flat_map(|r| f(r).iter().copied()).collect())
    };
    CopySummary {
        clips: runs.len(),
        robot_upper_deg: all(&|f| Some(f.upper_deg)),
        robot_flexion_deg: all(&|f| Some(f.flexion_deg.abs())),
        robot_upper_free_deg: all(&|f| (!f.clipped).then_some(f.upper_deg)),
        robot_flexion_free_deg: all(&|f| (!f.clipped).then_some(f.flexion_deg.abs())),
        robot_upper_clipped_deg: all(&|f| f.clipped.then_some(f.upper_deg)),
        clipped_share: if n == 0 { 0.0 } else { clipped as f64 / n as f64 },
        clipped_joints: joints,
        tracker_upper_deg: tracker(&|r| &r.tracker_upper_deg),
        tracker_flexion_deg: tracker(&|r| &r.tracker_flexion_deg),
        path_ratio: crate::robot::copy::fidelity::path_ratio(
            &runs.iter().flat_map(|r| r.robot.frames.iter().copied()).collect::<Vec<_>>(),
        ),
        tracker_path_ratio: crate::robot::copy::fidelity::path_ratio(
            &runs.iter().flat_map(|r| r.unfiltered.iter().copied()).collect::<Vec<_>>(),
        ),
        delay_ms: 1000.0 * best as f64 / RENDER_FPS,
    }
}
