//! How closely the copying robot's arms follow a person's: per frame and arm, the angle between
//! the robot's upper arm and the person's (mapped to the robot's side) and the difference of
//! their elbow flexions, in degrees, from the robot's forward kinematics.

use super::arms::{SeenArms, robot_arm};
use super::{CopyStep, Mapping};
use crate::robot::retarget::Side;
use crate::util::vec3::angle;
use serde::Serialize;

/// One robot arm in one frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrameFidelity {
    /// The frame's index.
    pub frame: usize,
    /// The robot's arm.
    pub arm: Side,
    /// Angle between the robot's upper arm and the person's (deg).
    pub upper_deg: f64,
    /// Robot's elbow flexion minus the person's (deg).
    pub flexion_deg: f64,
    /// True when a joint limit stopped the arm in this frame.
    pub clipped: bool,
}

/// Median and 95th percentile (deg) over some frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Arm-frames counted.
    pub n: usize,
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
}

impl Spread {
    fn of(mut v: Vec<f64>) -> Spread {
        if v.is_empty() {
            return Spread::default();
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        Spread { n: v.len(), median: q(0.5), p95: q(0.95) }
    }
}

/// The comparison over a whole video.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Fidelity {
    /// Upper-arm direction error, every arm-frame compared.
    pub upper_deg: Spread,
    /// Elbow flexion error (absolute), every arm-frame compared.
    pub flexion_deg: Spread,
    /// Upper-arm error where no limit stopped the arm.
    pub upper_free_deg: Spread,
    /// Elbow error where no limit stopped the arm.
    pub flexion_free_deg: Spread,
    /// Upper-arm error where a limit stopped the arm.
    pub upper_clipped_deg: Spread,
    /// Share of the arm-frames a limit stopped.
    pub clipped_share: f64,
    /// Which joints stopped how many arm-frames: shoulder pitch, roll, yaw, elbow.
    pub clipped_joints: [usize; 4],
    /// Every arm-frame compared.
    #[serde(skip)]
    pub frames: Vec<FrameFidelity>,
}

/// Compares each step's robot arms with `seen` (the person's arms in the same frames, by the
/// person's sides), skipping the first `settle` frames (the robot's move from neutral to the
/// first pose) and arms not seen.
pub fn compare(steps: &[CopyStep], seen: &[SeenArms], mapping: Mapping, settle: usize) -> Fidelity {
    let mut frames = Vec::new();
    let mut joints = [0usize; 4];
    for (k, (step, arms)) in steps.iter().zip(seen).enumerate().skip(settle) {
        let person = match mapping {
            Mapping::Anatomical => [arms.left, arms.right],
            Mapping::Mirror => [arms.right.map(|d| d.mirrored()), arms.left.map(|d| d.mirrored())],
        };
        for (r, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let Some(want) = person[r] else { continue };
            let got = robot_arm(&step.angles, side);
            let c = step.clipped[r];
            for (j, &hit) in c.joints.iter().enumerate() {
                joints[j] += usize::from(hit);
            }
            frames.push(FrameFidelity {
                frame: k,
                arm: side,
                upper_deg: angle(got.upper, want.upper).to_degrees(),
                flexion_deg: (got.flexion() - want.flexion()).to_degrees(),
                clipped: c.any(),
            });
        }
    }
    let pick = |f: &dyn Fn(&FrameFidelity) -> Option<f64>| Spread::of(frames.iter().filter_map(f).collect());
    let clipped = frames.iter().filter(|f| f.clipped).count();
    Fidelity {
        upper_deg: pick(&|f| Some(f.upper_deg)),
        flexion_deg: pick(&|f| Some(f.flexion_deg.abs())),
        upper_free_deg: pick(&|f| (!f.clipped).then_some(f.upper_deg)),
        flexion_free_deg: pick(&|f| (!f.clipped).then_some(f.flexion_deg.abs())),
        upper_clipped_deg: pick(&|f| f.clipped.then_some(f.upper_deg)),
        clipped_share: if frames.is_empty() { 0.0 } else { clipped as f64 / frames.len() as f64 },
        clipped_joints: joints,
        frames,
    }
}
