//! How closely the copying robot's arms follow a person's: per frame and arm, the angle between
//! the robot's upper arm and the person's (mapped to the robot's side) and the difference of
//! their elbow flexions, in degrees, from the robot's forward kinematics.

use super::arms::{ArmDirections, Clipped, SeenArms, robot_arms};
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
    /// Which joints a limit stopped in this frame: shoulder pitch, roll, yaw, elbow.
    pub limits: [bool; 4],
    /// How far the robot's upper and fore arms turned since the previous frame (deg, summed).
    pub robot_step_deg: f64,
    /// How far the person's turned (deg, summed).
    pub seen_step_deg: f64,
}

impl FrameFidelity {
    /// True when a joint limit stopped the arm in this frame.
    pub fn clipped(&self) -> bool {
        self.limits.iter().any(|&l| l)
    }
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
    /// The median and 95th percentile (nearest rank) of `v`, as the crate takes them
    /// ([`crate::util::stats::median_p95`]).
    pub fn of(v: Vec<f64>) -> Spread {
        match crate::util::stats::median_p95(&v) {
            Some((median, p95)) => Spread { n: v.len(), median, p95 },
            None => Spread::default(),
        }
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
    /// How far the robot's arms turned over the video against how far the person's did: above 1
    /// the robot moves more than the person (jitter passed on), below 1 less (smoothed away, or
    /// stopped by a limit).
    pub path_ratio: f64,
    /// Every arm-frame compared.
    #[serde(skip)]
    pub frames: Vec<FrameFidelity>,
}

/// The robot's arms in each step, by one forward kinematics a frame: what [`compare_posed`]
/// compares, computed once when the same steps are compared with several truths.
pub fn posed(steps: &[CopyStep]) -> Vec<([ArmDirections; 2], [Clipped; 2])> {
    steps.iter().map(|s| (robot_arms(&s.angles), s.clipped)).collect()
}

/// Compares each step's robot arms with `seen` (the person's arms in the same frames, by the
/// person's sides), skipping the first `settle` frames (the robot's move from neutral to the
/// first pose) and arms not seen.
pub fn compare(steps: &[CopyStep], seen: &[SeenArms], mapping: Mapping, settle: usize) -> Fidelity {
    compare_posed(&posed(steps), seen, mapping, settle)
}

/// [`compare`] on the robot's arms already [`posed`].
pub fn compare_posed(
    robot: &[([ArmDirections; 2], [Clipped; 2])],
    seen: &[SeenArms],
    mapping: Mapping,
    settle: usize,
) -> Fidelity {
    let pairs = robot.iter().zip(seen).map(|((got, clipped), arms)| {
        let person = match mapping {
            Mapping::Anatomical => [arms.left, arms.right],
            Mapping::Mirror => [arms.right.map(|d| d.mirrored()), arms.left.map(|d| d.mirrored())],
        };
        [0, 1].map(|r| person[r].map(|want| (got[r], want, clipped[r])))
    });
    Fidelity::from_frames(rows(pairs.skip(settle), settle))
}

/// The tracker's own arms against the truth, frame by frame (no robot, no limit): how far the
/// world landmarks the robot copies are from the arms drawn.
pub fn compare_seen(seen: &[Option<SeenArms>], truth: &[SeenArms]) -> Fidelity {
    let pairs = seen.iter().zip(truth).map(|(s, t)| {
        let s = s.unwrap_or_default();
        [(s.left, t.left), (s.right, t.right)].map(|(a, b)| Some((a?, b?, Clipped::default())))
    });
    Fidelity::from_frames(rows(pairs, 0))
}

/// One arm in one frame: the arm compared, the truth, the limits that stopped it; `None` where
/// either was not seen.
type ArmPair = Option<(ArmDirections, ArmDirections, Clipped)>;

/// One row per arm compared, the frames numbered from `first`; each row's turning is from the
/// previous frame of the same arm.
fn rows(frames: impl Iterator<Item = [ArmPair; 2]>, first: usize) -> Vec<FrameFidelity> {
    let turn =
        |a: &ArmDirections, b: &ArmDirections| (angle(a.upper, b.upper) + angle(a.fore, b.fore)).to_degrees();
    let mut out = Vec::new();
    // Per arm, the previous frame's (compared, truth) directions.
    let mut prev: [Option<(ArmDirections, ArmDirections)>; 2] = [None, None];
    for (k, pair) in frames.enumerate() {
        for (r, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let Some((got, want, c)) = pair[r] else {
                prev[r] = None;
                continue;
            };
            let (robot_step_deg, seen_step_deg) =
                prev[r].map_or((0.0, 0.0), |(pg, pw)| (turn(&got, &pg), turn(&want, &pw)));
            prev[r] = Some((got, want));
            out.push(FrameFidelity {
                frame: first + k,
                arm: side,
                upper_deg: angle(got.upper, want.upper).to_degrees(),
                flexion_deg: (got.flexion() - want.flexion()).to_degrees(),
                limits: c.joints,
                robot_step_deg,
                seen_step_deg,
            });
        }
    }
    out
}

impl Fidelity {
    /// The figures of `frames` (of one video, or pooled over several).
    pub fn from_frames(frames: Vec<FrameFidelity>) -> Fidelity {
        let pick =
            |f: &dyn Fn(&FrameFidelity) -> Option<f64>| Spread::of(frames.iter().filter_map(f).collect());
        let clipped = frames.iter().filter(|f| f.clipped()).count();
        let mut joints = [0usize; 4];
        for f in &frames {
            for (j, &hit) in f.limits.iter().enumerate() {
                joints[j] += usize::from(hit);
            }
        }
        Fidelity {
            upper_deg: pick(&|f| Some(f.upper_deg)),
            flexion_deg: pick(&|f| Some(f.flexion_deg.abs())),
            upper_free_deg: pick(&|f| (!f.clipped()).then_some(f.upper_deg)),
            flexion_free_deg: pick(&|f| (!f.clipped()).then_some(f.flexion_deg.abs())),
            upper_clipped_deg: pick(&|f| f.clipped().then_some(f.upper_deg)),
            clipped_share: if frames.is_empty() { 0.0 } else { clipped as f64 / frames.len() as f64 },
            clipped_joints: joints,
            path_ratio: path_ratio(&frames),
            frames,
        }
    }
}

/// The robot's summed turning over the person's, 1 when nothing turned.
pub fn path_ratio(frames: &[FrameFidelity]) -> f64 {
    let (r, s) = frames.iter().fold((0.0, 0.0), |(r, s), f| (r + f.robot_step_deg, s + f.seen_step_deg));
    if s > 0.0 { r / s } else { 1.0 }
}
