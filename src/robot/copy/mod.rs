//! The HOAP-2 copying a person's arms: each frame's 3-D shoulders, elbows and wrists (the body
//! tracker's world landmarks, [`crate::track::body::BodyFrame::pose_world`]) turned into the
//! robot's shoulder pitch, roll, yaw and elbow on both arms ([`arms`], closed form), steadied
//! by a One Euro filter ([`filter`]), kept inside the joint limits and moved no faster than
//! [`CopyOptions::velocity_fraction`] of the 5 rad/s limit.
//!
//! **Mirror or not** ([`Mapping`]): by default the robot is a mirror, as a person facing it
//! expects: the person's right arm moves the robot's left arm, on the same side of the picture
//! (a person raising the arm on their right sees the robot raise the arm on their right).
//! [`Mapping::Anatomical`] moves the robot's right arm with the person's right arm instead, as a
//! sign must be signed back (the robot signing with its right hand as a right-handed signer
//! does); a taught sign's motion is made that way.
//!
//! **No body**: the last pose is held for [`CopyOptions::hold_s`], then the arms go back to the
//! neutral pose at [`CopyOptions::return_speed`], never in a jump; an arm not seen while the
//! other is holds alone. The wrists (`*_joint_5`) and hands are not moved: the motion file does
//! not drive them.
//!
//! [`Copier`] takes frames as they come (live); [`copy_bodies`] makes a whole video's motion
//! clip, which [`crate::robot::imitate::imitate_copied`] samples, checks and encodes;
//! [`video::copy_video`] does all of it for a video file, tracking included.

pub mod arms;
pub mod fidelity;
pub mod filter;
pub mod video;

pub use arms::{ArmDirections, BodyPoints, SeenArms, arm_angles, robot_arm, robot_arms};
pub use fidelity::{Fidelity, FrameFidelity, Spread, compare};
pub use filter::{OneEuro, OneEuroParams};

use super::model::{Angles, JOINTS, MAX_VELOCITY};
use super::motion::{Clip, JointKeyframe};
use super::retarget::{Retargeted, Side, Stance, ceil_ms, neutral_pose};
use crate::track::body::{BodyFrame, pose};
use crate::{Error, Result};
use arms::ArmPoints;
pub use arms::Clipped;

/// Which of the person's arms moves which of the robot's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mapping {
    /// The robot as a mirror: the person's right arm moves the robot's left arm.
    #[default]
    Mirror,
    /// Side for side: the person's right arm moves the robot's right arm.
    Anatomical,
}

/// Copying settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CopyOptions {
    /// Mirror or side for side.
    pub mapping: Mapping,
    /// The filter on the arms' directions.
    pub filter: OneEuroParams,
    /// Lowest visibility of a shoulder, elbow or wrist for its arm to be read.
    pub min_visibility: f32,
    /// Seconds the last pose is held when no body (or no arm) is seen, before going back to
    /// neutral.
    pub hold_s: f64,
    /// Joint speed going back to neutral (rad/s).
    pub return_speed: f64,
    /// The highest joint speed while copying, as a fraction of the 5 rad/s limit.
    pub velocity_fraction: f64,
    /// Leg pose.
    pub stance: Stance,
}

impl Default for CopyOptions {
    fn default() -> Self {
        CopyOptions {
            mapping: Mapping::Mirror,
            filter: DEFAULT_FILTER,
            min_visibility: 0.5,
            hold_s: 0.5,
            return_speed: 1.5,
            velocity_fraction: 0.9,
            stance: Stance::Walk,
        }
    }
}

/// The filter mudra copies with (see the measurements: chosen on the synthetic performers
/// 0 and 1, reported on the others).
pub const DEFAULT_FILTER: OneEuroParams = OneEuroParams { min_cutoff_hz: 1.5, beta: 2.0, d_cutoff_hz: 1.0 };

impl CopyOptions {
    /// Refuses settings out of range, saying which are allowed.
    pub(crate) fn check(&self) -> Result<()> {
        let ok = self.hold_s.is_finite()
            && self.hold_s >= 0.0
            && self.return_speed > 0.0
            && self.return_speed <= MAX_VELOCITY
            && self.velocity_fraction > 0.0
            && self.velocity_fraction <= 1.0
            && self.filter.min_cutoff_hz > 0.0
            && self.filter.beta >= 0.0
            && self.filter.d_cutoff_hz > 0.0;
        if ok {
            Ok(())
        } else {
            Err(Error::config(
                "copy settings: hold must be >= 0 s, the return speed in (0, 5] rad/s, the velocity \
                 fraction in (0, 1], the filter's cutoffs > 0 Hz and its beta >= 0",
            ))
        }
    }
}

/// The body seen in one frame as [`BodyPoints`], from the tracker's world landmarks (image axes
/// x right, y down, z away, turned to x right, y up, z toward the camera); `None` without a
/// pose, its world landmarks or both shoulders.
pub fn body_points(frame: &BodyFrame, min_visibility: f32) -> Option<BodyPoints> {
    let w = &frame.pose_world;
    if w.len() <= pose::RIGHT_HIP {
        return None;
    }
    let seen = |i: usize| frame.visibility.get(i).is_none_or(|&v| v >= min_visibility);
    let p = |i: usize| {
        let v = w[i];
        [v[0] as f64, -(v[1] as f64), -(v[2] as f64)]
    };
    if !(seen(pose::LEFT_SHOULDER) && seen(pose::RIGHT_SHOULDER)) {
        return None;
    }
    let arm = |s: usize, e: usize, h: usize| {
        (seen(e) && seen(h)).then(|| ArmPoints { shoulder: p(s), elbow: p(e), wrist: p(h) })
    };
    let hips =
        (seen(pose::LEFT_HIP) && seen(pose::RIGHT_HIP)).then(|| [p(pose::LEFT_HIP), p(pose::RIGHT_HIP)]);
    Some(BodyPoints {
        left: arm(pose::LEFT_SHOULDER, pose::LEFT_ELBOW, pose::LEFT_WRIST),
        right: arm(pose::RIGHT_SHOULDER, pose::RIGHT_ELBOW, pose::RIGHT_WRIST),
        shoulders: [p(pose::LEFT_SHOULDER), p(pose::RIGHT_SHOULDER)],
        hips,
    })
}

/// What one frame made of the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CopyStep {
    /// The frame's time (s).
    pub t: f64,
    /// The robot's pose (rad), within the limits and the speed limit from the last step.
    pub angles: Angles,
    /// The robot arms' wanted directions (filtered, mapped to the robot's sides), left then
    /// right; `None` for an arm not seen.
    pub wanted: [Option<ArmDirections>; 2],
    /// Per robot arm, left then right, the joints the limits stopped.
    pub clipped: [Clipped; 2],
}

/// Copies a person's arms frame by frame.
#[derive(Clone, Debug)]
pub struct Copier {
    opts: CopyOptions,
    neutral: Angles,
    pose: Angles,
    // Per person arm (left, right): the filter over [upper, fore] and when it was last seen.
    filters: [OneEuro<6>; 2],
    seen_at: [Option<f64>; 2],
    last_t: Option<f64>,
}

impl Copier {
    /// A copier whose robot stands in the neutral pose.
    pub fn new(opts: CopyOptions) -> Result<Copier> {
        opts.check()?;
        let neutral = neutral_pose(opts.stance);
        Ok(Copier {
            opts,
            neutral,
            pose: neutral,
            filters: [OneEuro::new(opts.filter); 2],
            seen_at: [None; 2],
            last_t: None,
        })
    }

    /// The settings.
    pub fn options(&self) -> &CopyOptions {
        &self.opts
    }

    /// The robot's pose now.
    pub fn pose(&self) -> &Angles {
        &self.pose
    }

    /// The neutral pose it starts in and goes back to.
    pub fn neutral(&self) -> &Angles {
        &self.neutral
    }

    /// The frame taken at `t` (s, increasing): `body` is what the tracker found in it (`None`
    /// when it found no body). Times that do not increase are refused.
    pub fn push(&mut self, t: f64, body: Option<&BodyFrame>) -> Result<CopyStep> {
        let arms = body.and_then(|b| body_points(b, self.opts.min_visibility)).and_then(|b| b.arms());
        self.push_arms(t, arms.unwrap_or_default())
    }

    /// [`Copier::push`] with the arms already read (the synthetic performer's known skeleton).
    pub fn push_arms(&mut self, t: f64, seen: SeenArms) -> Result<CopyStep> {
        let dt = match self.last_t {
            Some(last) if t.is_nan() || t <= last => {
                return Err(Error::data(format!("copy: frame time {t} s does not follow {last} s")));
            }
            Some(last) => t - last,
            None => 0.0,
        };
        self.last_t = Some(t);
        // Per person arm: filtered directions, when seen.
        let mut person: [Option<ArmDirections>; 2] = [None, None];
        for (k, dirs) in [seen.left, seen.right].into_iter().enumerate() {
            match dirs {
                Some(d) => {
                    if self.seen_at[k].is_none_or(|s| t - s > self.opts.hold_s) {
                        self.filters[k].reset();
                    }
                    let (u, f) = (d.upper, d.fore);
                    let f = self.filters[k].filter(t, [u[0], u[1], u[2], f[0], f[1], f[2]]);
                    let unit = |a: &[f64]| crate::util::vec3::unit([a[0], a[1], a[2]]);
                    person[k] = match (unit(&f[..3]), unit(&f[3..])) {
                        (Some(upper), Some(fore)) => Some(ArmDirections { upper, fore }),
                        _ => Some(d),
                    };
                    self.seen_at[k] = Some(t);
                }
                None => person[k] = None,
            }
        }
        // Robot arm (left, right) <- person arm.
        let wanted = match self.opts.mapping {
            Mapping::Anatomical => person,
            Mapping::Mirror => [person[1].map(|d| d.mirrored()), person[0].map(|d| d.mirrored())],
        };
        let source = |robot: usize| match self.opts.mapping {
            Mapping::Anatomical => robot,
            Mapping::Mirror => 1 - robot,
        };
        let mut clipped = [Clipped::default(); 2];
        let mut next = self.pose;
        for (r, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let idx = side.arm_joints();
            let (target, speed) = match wanted[r] {
                Some(d) => {
                    let prev = idx.map(|i| self.pose[i]);
                    let (q, c) = arm_angles(side, &d, prev);
                    clipped[r] = c;
                    (q, self.opts.velocity_fraction * MAX_VELOCITY)
                }
                None => {
                    let held = self.seen_at[source(r)].is_some_and(|s| t - s <= self.opts.hold_s);
                    if held {
                        (idx.map(|i| self.pose[i]), 0.0)
                    } else {
                        (idx.map(|i| self.neutral[i]), self.opts.return_speed)
                    }
                }
            };
            // The first frame (dt 0) starts from the neutral pose: nothing moves yet.
            let step = speed * dt;
            for (&i, q) in idx.iter().zip(target) {
                let d = (q - self.pose[i]).clamp(-step, step);
                next[i] = JOINTS[i].clamp(self.pose[i] + d);
            }
        }
        self.pose = next;
        Ok(CopyStep { t, angles: next, wanted, clipped })
    }

    /// Goes back to the neutral pose from `t` on, one step each `dt` s at the return speed:
    /// the steps after the last frame of a video.
    pub fn settle(&mut self, mut t: f64, dt: f64) -> Result<Vec<CopyStep>> {
        self.seen_at = [None; 2];
        let mut steps = Vec::new();
        while self.pose != self.neutral {
            t += dt;
            steps.push(self.push_arms(t, SeenArms::default())?);
            if steps.len() > 10_000 {
                break;
            }
        }
        Ok(steps)
    }
}

/// A whole video's copy: the clip and each frame's step.
#[derive(Clone, Debug, PartialEq)]
pub struct Copied {
    /// The motion: neutral, the frames, back to neutral (straight lines between keyframes).
    pub retargeted: Retargeted,
    /// Each video frame's step, in order (the clip's keyframes after the opening hold).
    pub steps: Vec<CopyStep>,
}

/// Seconds the neutral pose is held before the first frame and after the return.
pub const COPY_HOLD_S: f64 = 0.3;

/// The robot copying `frames` (one per video frame at `fps`; `None` where no body was found):
/// neutral for [`COPY_HOLD_S`], then one keyframe a frame (times rounded up to whole ms, so they
/// fall on motion-file rows), then back to neutral and a hold.
pub fn copy_bodies(name: &str, frames: &[Option<SeenArms>], fps: f64, opts: &CopyOptions) -> Result<Copied> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::config(format!("copy: frame rate {fps} must be a positive number")));
    }
    if frames.is_empty() {
        return Err(Error::data(format!("copy {name}: the video has no frames")));
    }
    let mut copier = Copier::new(*opts)?;
    let neutral = *copier.neutral();
    let mut keyframes = vec![JointKeyframe { time_s: 0.0, angles: neutral }];
    let mut steps = Vec::with_capacity(frames.len());
    for (k, arms) in frames.iter().enumerate() {
        let t = ceil_ms(COPY_HOLD_S + k as f64 / fps);
        let step = copier.push_arms(t, arms.unwrap_or_default())?;
        keyframes.push(JointKeyframe { time_s: t, angles: step.angles });
        steps.push(step);
    }
    let last = keyframes[keyframes.len() - 1].time_s;
    for s in copier.settle(last, 0.05)? {
        keyframes.push(JointKeyframe { time_s: ceil_ms(s.t), angles: s.angles });
    }
    let end = keyframes[keyframes.len() - 1].time_s;
    keyframes.push(JointKeyframe { time_s: end + COPY_HOLD_S, angles: neutral });
    let clip = Clip::linear(name, keyframes)?;
    Ok(Copied {
        retargeted: Retargeted { clip, clamped: Vec::new(), slowed_segments: 0, time_scale: 1.0 },
        steps,
    })
}

#[cfg(test)]
mod tests;
