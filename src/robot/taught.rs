//! A taught sign's own motion: each take that taught it copied side for side
//! ([`super::copy::Mapping::Anatomical`]: the robot signs with its right hand where the signer
//! used theirs, as a signer would sign it back), time-normalised to [`KEYS`] poses and averaged
//! in joint space over the takes. The model keeps it ([`crate::model::Model::motions`]), so that
//! recognising the sign later makes the robot sign it as it was taught, whether or not the
//! lexicon knows the sign.

use serde::{Deserialize, Serialize};

use super::copy::{Copier, CopyOptions, Mapping};
use super::imitate::{ImitateOptions, Imitation, imitate_copied};
use super::model::{Angles, JOINTS, MAX_VELOCITY};
use super::motion::{Clip, JointKeyframe};
use super::retarget::{RetargetOptions, Retargeted, Side, ceil_ms, max_delta, neutral_pose};
use crate::track::body::BodyFrame;
use crate::{Error, Result};

/// Poses a taught motion keeps, evenly spaced over its duration.
pub const KEYS: usize = 24;

/// The arm joints a taught motion moves: left shoulder pitch, roll, yaw, elbow, then the right's.
fn arm_joints() -> [usize; 8] {
    let (l, r) = (Side::Left.arm_joints(), Side::Right.arm_joints());
    [l[0], l[1], l[2], l[3], r[0], r[1], r[2], r[3]]
}

/// One take's arms as the robot copied them, frame by frame.
#[derive(Clone, Debug, PartialEq)]
pub struct TakeArms {
    /// The take's frame rate.
    pub fps: f64,
    /// Per frame, the eight arm angles (rad) in the order of the arm joints.
    pub frames: Vec<[f64; 8]>,
}

/// The take's arms from the body the tracker found in each of its frames (at `fps`), copied
/// side for side with the default filter; `None` when no frame has a body.
pub fn take_arms(bodies: &[BodyFrame], fps: f64) -> Option<TakeArms> {
    if !(fps.is_finite() && fps > 0.0 && bodies.iter().any(BodyFrame::has_pose)) {
        return None;
    }
    let opts = CopyOptions { mapping: Mapping::Anatomical, ..CopyOptions::default() };
    let mut copier = Copier::new(opts).ok()?;
    let idx = arm_joints();
    let mut frames = Vec::with_capacity(bodies.len());
    for (k, b) in bodies.iter().enumerate() {
        let step = copier.push(k as f64 / fps, b.has_pose().then_some(b)).ok()?;
        frames.push(idx.map(|i| step.angles[i]));
    }
    Some(TakeArms { fps, frames })
}

/// A sign's motion, as the model keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaughtMotion {
    /// The mean duration of the takes (s).
    pub duration_s: f64,
    /// Takes averaged.
    pub takes: usize,
    /// [`KEYS`] poses evenly spaced over the duration, each the eight arm angles (rad: left
    /// shoulder pitch, roll, yaw, elbow, then the right's), the legs and head standing.
    pub poses: Vec<[f64; 8]>,
}

impl TaughtMotion {
    /// The mean of `takes` in joint space, each resampled to [`KEYS`] poses by linear
    /// interpolation over its own duration; `None` without a take of two frames or more.
    pub fn from_takes(takes: &[TakeArms]) -> Option<TaughtMotion> {
        let takes: Vec<&TakeArms> = takes.iter().filter(|t| t.frames.len() >= 2).collect();
        if takes.is_empty() {
            return None;
        }
        let mut poses = vec![[0.0; 8]; KEYS];
        for t in &takes {
            let last = (t.frames.len() - 1) as f64;
            for (k, pose) in poses.iter_mut().enumerate() {
                let x = last * k as f64 / (KEYS - 1) as f64;
                let (i, w) = (x.floor() as usize, x.fract());
                let (a, b) = (t.frames[i], t.frames[(i + 1).min(t.frames.len() - 1)]);
                for j in 0..8 {
                    pose[j] += (a[j] + (b[j] - a[j]) * w) / takes.len() as f64;
                }
            }
        }
        let duration_s =
            takes.iter().map(|t| (t.frames.len() - 1) as f64 / t.fps).sum::<f64>() / takes.len() as f64;
        Some(TaughtMotion { duration_s, takes: takes.len(), poses })
    }

    /// Checks a motion read from a model file.
    pub fn check(&self, name: &str) -> Result<()> {
        let ok = self.duration_s.is_finite()
            && self.duration_s > 0.0
            && self.poses.len() >= 2
            && self.poses.iter().flatten().all(|a| a.is_finite());
        if ok {
            Ok(())
        } else {
            Err(Error::data(format!(
                "the taught motion of {name} needs a positive duration and two or more finite poses"
            )))
        }
    }

    /// The motion sampled, checked and encoded as the robot plays it, named `name`.
    pub fn imitate(&self, name: &str, opts: &ImitateOptions) -> Result<Imitation> {
        self.retarget(name, &opts.retarget).and_then(|rt| imitate_copied(name, rt, opts))
    }

    /// The motion as a clip: neutral, then the poses at their times (a segment slowed where it
    /// would pass `opts.velocity_fraction` of the speed limit, straight lines between), back
    /// to neutral, and a hold; every angle within its limits.
    pub fn retarget(&self, name: &str, opts: &RetargetOptions) -> Result<Retargeted> {
        self.check(name)?;
        let neutral = neutral_pose(opts.stance);
        let idx = arm_joints();
        let pose_of = |p: &[f64; 8]| -> Angles {
            let mut q = neutral;
            for (&i, &a) in idx.iter().zip(p) {
                q[i] = JOINTS[i].clamp(a);
            }
            q
        };
        let v = opts.velocity_fraction * MAX_VELOCITY;
        let step = self.duration_s / (self.poses.len() - 1) as f64;
        let mut keyframes = vec![JointKeyframe { time_s: 0.0, angles: neutral }];
        let hold = ceil_ms(opts.hold_s);
        if hold > 0.0 {
            keyframes.push(JointKeyframe { time_s: hold, angles: neutral });
        }
        let (mut planned, mut actual, mut slowed) = (0.0, 0.0, 0);
        let targets = self.poses.iter().map(pose_of).chain(std::iter::once(neutral));
        for (k, q) in targets.enumerate() {
            let last = keyframes[keyframes.len() - 1];
            let far = max_delta(&last.angles, &q);
            // The first pose and the return are reached at the planned speed, the rest at the takes'.
            let want = if k == 0 || k == self.poses.len() { far / v } else { step };
            let need = far / v;
            if need > want + 1e-12 {
                slowed += 1;
            }
            let seg = ceil_ms(want.max(need)).max(0.001);
            planned += want;
            actual += seg;
            keyframes.push(JointKeyframe { time_s: last.time_s + seg, angles: q });
        }
        let end = keyframes[keyframes.len() - 1].time_s;
        keyframes.push(JointKeyframe { time_s: end + hold.max(0.001), angles: neutral });
        let clip = Clip::linear(name, keyframes)?;
        let time_scale = if planned > 0.0 { actual / planned } else { 1.0 };
        Ok(Retargeted { clip, clamped: Vec::new(), slowed_segments: slowed, time_scale })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn take(n: usize, fps: f64, elbow: f64) -> TakeArms {
        let frames = (0..n)
            .map(|k| {
                let s = k as f64 / (n - 1) as f64;
                [1.5, 0.2, 0.0, -elbow * s, 1.5, -0.2, 0.0, -0.3]
            })
            .collect();
        TakeArms { fps, frames }
    }

    #[test]
    fn takes_of_different_lengths_are_averaged_over_their_own_time() {
        let m = TaughtMotion::from_takes(&[take(31, 30.0, 1.0), take(61, 30.0, 2.0)]).unwrap();
        assert_eq!(m.takes, 2);
        assert!((m.duration_s - 1.5).abs() < 1e-9);
        assert!((m.poses[KEYS - 1][3] + 1.5).abs() < 1e-9, "{:?}", m.poses[KEYS - 1]);
        assert!(m.poses[0][3].abs() < 1e-9);
        assert!(TaughtMotion::from_takes(&[TakeArms { fps: 30.0, frames: vec![[0.0; 8]] }]).is_none());
    }

    #[test]
    fn a_taught_motion_plays_within_the_limits_and_passes_the_check() {
        let m = TaughtMotion::from_takes(&[take(20, 30.0, 2.0)]).unwrap();
        let rt = m.retarget("taught", &RetargetOptions::default()).unwrap();
        let im = imitate_copied("taught", rt, &ImitateOptions::default()).unwrap();
        let q = im.trajectory.rows[im.trajectory.rows.len() / 2];
        assert!(q[crate::robot::model::joint::LARM_ELBOW] < -0.5, "the left elbow bends");
        let bad = TaughtMotion { duration_s: f64::NAN, ..m };
        assert!(bad.retarget("bad", &RetargetOptions::default()).is_err());
    }
}
