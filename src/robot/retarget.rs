//! Retargeting a lexicon gesture (both arms' angles in degrees, see [`crate::lexicon`]) to a
//! HOAP-2 motion clip.
//!
//! Sign conventions, derived from the joint axes of [`super::model::JOINTS`] and checked with the
//! forward kinematics in the tests. The HOAP-2 arm chain is pitch (about y) -> roll (about the
//! pitched z) -> yaw (about the upper arm, x) -> elbow (about y):
//! - pitch: both arms `q1 = +pitch` (0 forward, +90 hanging, -90 up, as the lexicon).
//! - roll: the roll axis is always perpendicular to the arm and to the body's side, and a positive
//!   turn about +z carries a forward-pointing arm to +y: so left `q2 = +roll`, right `q2 = -roll`
//!   (matching the limits 0..96 deg on the left, -96..0 on the right).
//! - yaw: about the upper arm pointing away from the shoulder; with the arm hanging and the elbow
//!   bent 90 deg, positive `larm_joint_3` swings the left forearm toward the midline (-y):
//!   left `q3 = +yaw`, right `q3 = -yaw` ("inward" = internal rotation of the upper arm).
//! - elbow: a negative `*_joint_4` turns the forearm toward the upper arm's front face (forward
//!   when hanging, up when the arm points forward): both arms `q4 = -elbow`.
//!
//! **Flexion**, as the human renderer must draw it: the forearm bends toward the side of the upper
//! arm that faces forward when the arm hangs, so elbow 90 with the arm hanging puts the forearm
//! horizontal and pointing forward, and with the arm straight forward (pitch 0) points it up.
//! Shoulder yaw turns that bend plane about the upper arm, inward = toward the body's midline.
//! The lexicon's `wrist` has no HOAP-2 counterpart driven by the motion file (`*_joint_5` rotates
//! about the forearm) and is ignored, as are the hand shapes.

use super::model::{Angles, JOINT_COUNT, JOINTS, MAX_VELOCITY, joint};
use super::motion::{Clip, JointKeyframe, MINIMUM_JERK_PEAK};
use crate::lexicon::{ArmPose, Gesture};
use crate::{Error, Result};
use serde::Serialize;

/// Which arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The robot's left arm (`larm_*`, +y side).
    Left,
    /// The robot's right arm (`rarm_*`, -y side).
    Right,
}

impl Side {
    /// Joint indices of shoulder pitch, roll, yaw and elbow.
    pub fn arm_joints(self) -> [usize; 4] {
        use joint::*;
        match self {
            Side::Left => [LARM_SHOULDER_PITCH, LARM_SHOULDER_ROLL, LARM_SHOULDER_YAW, LARM_ELBOW],
            Side::Right => [RARM_SHOULDER_PITCH, RARM_SHOULDER_ROLL, RARM_SHOULDER_YAW, RARM_ELBOW],
        }
    }
}

/// How the legs stand while the arms gesture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stance {
    /// The legs of the first row of Webots' `walk.csv`: hip pitch -20, knee +40, ankle -22 deg,
    /// the crouch the shipped walk starts from (known to stand in Webots).
    #[default]
    Walk,
    /// Straight legs, every leg joint at 0.
    Straight,
}

/// Retargeting settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RetargetOptions {
    /// Leg pose.
    pub stance: Stance,
    /// Seconds the neutral pose is held at the start and at the end.
    pub hold_s: f64,
    /// Seconds to move from the neutral pose to a first keyframe that differs from it (and back
    /// from a different last keyframe), when the gesture leaves no time for it.
    pub lead_s: f64,
    /// Plan every segment's peak speed at this fraction of the 5 rad/s limit (headroom for the
    /// 1 ms sampling and the pulse rounding of the file).
    pub velocity_fraction: f64,
}

impl Default for RetargetOptions {
    fn default() -> Self {
        RetargetOptions { stance: Stance::Walk, hold_s: 0.3, lead_s: 0.5, velocity_fraction: 0.9 }
    }
}

/// One retargeted angle that fell outside its joint's limits and was clamped.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClampNote {
    /// Index of the gesture keyframe.
    pub keyframe: usize,
    /// Webots joint name.
    pub joint_name: &'static str,
    /// The angle the retargeting asked for (deg).
    pub wanted_deg: f64,
    /// The angle used (deg).
    pub used_deg: f64,
}

/// A gesture turned into a HOAP-2 clip, with what had to change.
#[derive(Clone, Debug, PartialEq)]
pub struct Retargeted {
    /// The clip: neutral -> gesture keyframes -> neutral.
    pub clip: Clip,
    /// Every clamped angle (empty when the gesture fits the robot).
    pub clamped: Vec<ClampNote>,
    /// Segments that had to be slowed down to respect the velocity limit.
    pub slowed_segments: usize,
    /// Clip duration over the duration planned from the gesture's own timing (1 = no slowing).
    pub time_scale: f64,
}

/// The four HOAP-2 arm angles (rad, in [`Side::arm_joints`] order, not clamped) for a lexicon
/// arm pose (degrees).
pub fn arm_to_joints(side: Side, pose: &ArmPose) -> [f64; 4] {
    let s = match side {
        Side::Left => 1.0,
        Side::Right => -1.0,
    };
    [
        pose.shoulder_pitch.to_radians(),
        s * pose.shoulder_roll.to_radians(),
        s * pose.shoulder_yaw.to_radians(),
        -pose.elbow.to_radians(),
    ]
}

/// Legs, waist and head of a stance; arms at zero.
pub fn stance_pose(stance: Stance) -> Angles {
    let mut q = [0.0; JOINT_COUNT];
    if stance == Stance::Walk {
        use joint::*;
        for (p, k, a) in
            [(LLEG_HIP_PITCH, LLEG_KNEE, LLEG_ANKLE_PITCH), (RLEG_HIP_PITCH, RLEG_KNEE, RLEG_ANKLE_PITCH)]
        {
            q[p] = (-20f64).to_radians();
            q[k] = 40f64.to_radians();
            q[a] = (-22f64).to_radians();
        }
    }
    q
}

/// The neutral pose every motion starts and ends in: the stance with both arms at
/// [`ArmPose::REST`] (hanging).
pub fn neutral_pose(stance: Stance) -> Angles {
    let mut q = stance_pose(stance);
    set_arms(&mut q, &ArmPose::REST, &ArmPose::REST, usize::MAX, &mut Vec::new());
    q
}

fn set_arms(q: &mut Angles, left: &ArmPose, right: &ArmPose, kf: usize, notes: &mut Vec<ClampNote>) {
    for (side, pose) in [(Side::Left, left), (Side::Right, right)] {
        for (&i, a) in side.arm_joints().iter().zip(arm_to_joints(side, pose)) {
            let c = JOINTS[i].clamp(a);
            if c != a {
                notes.push(ClampNote {
                    keyframe: kf,
                    joint_name: JOINTS[i].name,
                    wanted_deg: a.to_degrees(),
                    used_deg: c.to_degrees(),
                });
            }
            q[i] = c;
        }
    }
}

fn check_gesture(g: &Gesture) -> Result<()> {
    let bad = |m: String| Err(Error::data(format!("gesture {}: {m}", g.name)));
    if !(g.duration_s.is_finite() && g.duration_s > 0.0) {
        return bad(format!("duration {} s must be a positive number", g.duration_s));
    }
    if g.keyframes.is_empty() {
        return bad("has no keyframes".into());
    }
    for (k, kf) in g.keyframes.iter().enumerate() {
        let arms = [kf.left, kf.right];
        let angles = arms.iter().flat_map(|a| [a.shoulder_pitch, a.shoulder_roll, a.shoulder_yaw, a.elbow]);
        if !(0.0..=1.0).contains(&kf.t) || angles.into_iter().any(|a| !a.is_finite()) {
            return bad(format!("keyframe {k} needs t in [0, 1] and finite angles"));
        }
        if k > 0 && kf.t < g.keyframes[k - 1].t {
            return bad(format!("keyframe {k} (t = {}) comes before keyframe {}", kf.t, k - 1));
        }
    }
    Ok(())
}

/// The largest change of any joint from `a` to `b` (rad).
pub(crate) fn max_delta(a: &Angles, b: &Angles) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Ends a clip that has come back to `neutral`: holds it for `o.hold_s`, and gives the clip with
/// its time scale (the segments' `actual` time over the `planned` one).
pub(crate) fn finish_clip(
    name: String,
    mut keyframes: Vec<JointKeyframe>,
    neutral: Angles,
    o: &RetargetOptions,
    (planned, actual): (f64, f64),
) -> Result<(Clip, f64)> {
    if o.hold_s > 0.0 {
        let last = keyframes[keyframes.len() - 1].time_s;
        keyframes.push(JointKeyframe { time_s: last + ceil_ms(o.hold_s), angles: neutral });
    }
    let time_scale = if planned > 0.0 { actual / planned } else { 1.0 };
    Ok((Clip::new(name, keyframes)?, time_scale))
}

/// `t` rounded up to whole milliseconds, so keyframes fall on motion-file rows.
pub(crate) fn ceil_ms(t: f64) -> f64 {
    (t * 1000.0 - 1e-6).ceil() / 1000.0
}

/// Retargets `gesture` to a HOAP-2 clip: hold neutral, move through the gesture's keyframes at
/// their own timing (each segment slowed down where its minimum-jerk peak speed would pass
/// `velocity_fraction * 5 rad/s`), return to neutral, hold. Keyframe times are whole
/// milliseconds, so they fall on motion-file rows. Angles outside the limits are clamped and
/// listed in [`Retargeted::clamped`].
pub fn retarget(gesture: &Gesture, opts: &RetargetOptions) -> Result<Retargeted> {
    check_gesture(gesture)?;
    let o = opts;
    if !(o.hold_s.is_finite() && o.hold_s >= 0.0 && o.lead_s.is_finite() && o.lead_s > 0.0) {
        return Err(Error::config("retarget hold_s must be >= 0 and lead_s > 0 seconds"));
    }
    if !(o.velocity_fraction > 0.0 && o.velocity_fraction <= 1.0) {
        return Err(Error::config("retarget velocity_fraction must be in (0, 1]"));
    }
    let neutral = neutral_pose(o.stance);
    let mut clamped = Vec::new();
    // (nominal segment duration before this pose, pose)
    let mut poses: Vec<(f64, Angles)> = Vec::new();
    let first_t = gesture.keyframes[0].t;
    let last_t = gesture.keyframes[gesture.keyframes.len() - 1].t;
    let mut prev_t = first_t;
    for (k, kf) in gesture.keyframes.iter().enumerate() {
        let mut q = stance_pose(o.stance);
        set_arms(&mut q, &kf.left, &kf.right, k, &mut clamped);
        let nominal =
            if k == 0 { first_t * gesture.duration_s } else { (kf.t - prev_t) * gesture.duration_s };
        prev_t = kf.t;
        poses.push((nominal, q));
    }
    poses.push(((1.0 - last_t) * gesture.duration_s, neutral));

    let v_plan = o.velocity_fraction * MAX_VELOCITY;
    let mut keyframes = vec![JointKeyframe { time_s: 0.0, angles: neutral }];
    if o.hold_s > 0.0 {
        keyframes.push(JointKeyframe { time_s: ceil_ms(o.hold_s), angles: neutral });
    }
    let (mut planned, mut actual, mut slowed) = (0.0, 0.0, 0usize);
    for (nominal, q) in poses {
        let last = keyframes[keyframes.len() - 1];
        let delta = max_delta(&last.angles, &q);
        if delta < 1e-12 {
            // Same pose again: keep the gesture's pause, if any.
            if nominal > 0.0 {
                let t = last.time_s + ceil_ms(nominal);
                keyframes.push(JointKeyframe { time_s: t, angles: q });
                planned += nominal;
                actual += t - last.time_s;
            }
            continue;
        }
        let want = if nominal > 0.0 { nominal } else { o.lead_s };
        let t_min = MINIMUM_JERK_PEAK * delta / v_plan;
        if t_min > want {
            slowed += 1;
        }
        let seg = ceil_ms(want.max(t_min)).max(0.001);
        planned += want;
        actual += seg;
        keyframes.push(JointKeyframe { time_s: last.time_s + seg, angles: q });
    }
    let (clip, time_scale) = finish_clip(gesture.name.clone(), keyframes, neutral, o, (planned, actual))?;
    Ok(Retargeted { clip, clamped, slowed_segments: slowed, time_scale })
}
