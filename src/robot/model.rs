//! The HOAP-2 joint table, transcribed from Webots' `Hoap2.proto` (R2025a) via
//! `reference/hoap2_joints.tsv`, so that the binary needs no file at run time.
//!
//! Frame: z up, x forward, y to the robot's left. Every joint is a hinge; all link frames are
//! axis-aligned when every angle is 0 (arms then point straight forward, legs straight down).

/// Number of hinge joints in the model.
pub const JOINT_COUNT: usize = 25;
/// Number of links: the root `torso` plus the child link of every joint.
pub const LINK_COUNT: usize = JOINT_COUNT + 1;
/// Every motor's velocity limit (rad/s).
pub const MAX_VELOCITY: f64 = 5.0;
/// Every motor's torque limit (N m); not used by the kinematic simulation, kept for reference.
pub const MAX_TORQUE: f64 = 9.0;
/// Encoder pulses per degree in the Webots motion files.
pub const PULSES_PER_DEGREE: f64 = 209.0;
/// Height of the robot origin (the torso frame) above the floor in the Webots world (m).
pub const ORIGIN_HEIGHT: f64 = 0.29;
/// Distance from the ankle joint down to the sole (m).
pub const SOLE_DEPTH: f64 = 0.04;

/// A joint angle vector: one angle (rad) per joint, in [`JOINTS`] order.
pub type Angles = [f64; JOINT_COUNT];

/// Sign that converts between encoder pulses and the Webots joint angle:
/// `angle_rad = raw * (pi/180) / (sign * 209)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PulseSign {
    /// `+1`.
    Plus,
    /// `-1`.
    Minus,
}

impl PulseSign {
    /// The sign as a number.
    pub const fn value(self) -> f64 {
        match self {
            PulseSign::Plus => 1.0,
            PulseSign::Minus => -1.0,
        }
    }
}

/// One hinge joint of the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    /// Webots device name, e.g. `larm_joint_1`.
    pub name: &'static str,
    /// Link the joint is anchored in.
    pub parent_link: &'static str,
    /// Link the joint moves.
    pub child_link: &'static str,
    /// Joint anchor (= child frame origin at angle 0) in the parent frame (m).
    pub origin: [f64; 3],
    /// Rotation axis in the parent (= child at angle 0) frame, a unit vector.
    pub axis: [f64; 3],
    /// Lower position limit (rad).
    pub min: f64,
    /// Upper position limit (rad).
    pub max: f64,
    /// 1-based field of the Webots motion file that drives the joint, with its pulse sign;
    /// `None` for joints the sample controller does not drive (head, hands).
    pub csv: Option<(usize, PulseSign)>,
}

/// How far inside its limits a solved angle is kept (rad): a little more than the half pulse the
/// motion file's rounding may add.
pub(crate) const LIMIT_MARGIN: f64 = 1e-3;

impl Joint {
    /// `angle` clamped into the joint's position limits.
    pub fn clamp(&self, angle: f64) -> f64 {
        angle.clamp(self.min, self.max)
    }

    /// `angle` clamped [`LIMIT_MARGIN`] inside the joint's limits (what the solvers move to).
    pub(crate) fn clamp_inside(&self, angle: f64) -> f64 {
        self.clamp(angle).clamp(self.min + LIMIT_MARGIN, self.max - LIMIT_MARGIN)
    }
}

#[allow(clippy::too_many_arguments)] // one argument per column of the reference table
const fn j(
    name: &'static str,
    parent_link: &'static str,
    child_link: &'static str,
    origin: [f64; 3],
    axis: [f64; 3],
    min: f64,
    max: f64,
    csv: Option<(usize, PulseSign)>,
) -> Joint {
    Joint { name, parent_link, child_link, origin, axis, min, max, csv }
}

use PulseSign::{Minus as M, Plus as P};

/// The 25 joints in the order of `hoap2_joints.tsv` (a parent always precedes its children).
// The limits are transcribed digit for digit from Webots, not meant as pi/2 or pi/3.
#[allow(clippy::approx_constant)]
#[rustfmt::skip]
pub const JOINTS: [Joint; JOINT_COUNT] = [
    j("body_joint_1", "torso", "pelvis", [0.0, 0.0, 0.0], [0.0, -1.0, 0.0], -0.017453, 1.5708, Some((23, P))),
    j("lleg_joint_1", "pelvis", "l_hip_yaw", [-0.034, 0.039, -0.055], [0.0, 0.0, 1.0], -0.541052, 1.58825, Some((13, P))),
    j("lleg_joint_3", "l_hip_yaw", "l_hip_pitch", [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], -1.43117, 1.23918, Some((15, P))),
    j("lleg_joint_2", "l_hip_pitch", "l_thigh", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], -0.36652, 0.541052, Some((14, P))),
    j("lleg_joint_4", "l_thigh", "l_shin", [0.0, 0.0, -0.1], [0.0, 1.0, 0.0], -0.017453, 2.26893, Some((16, M))),
    j("lleg_joint_5", "l_shin", "l_ankle", [0.0, 0.0, -0.1], [0.0, 1.0, 0.0], -1.06465, 1.06465, Some((17, M))),
    j("lleg_joint_6", "l_ankle", "l_foot", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], -0.43633, 0.43633, Some((18, M))),
    j("rleg_joint_1", "pelvis", "r_hip_yaw", [-0.034, -0.039, -0.055], [0.0, 0.0, 1.0], -1.58825, 0.541052, Some((3, P))),
    j("rleg_joint_3", "r_hip_yaw", "r_hip_pitch", [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], -1.43117, 1.23918, Some((5, M))),
    j("rleg_joint_2", "r_hip_pitch", "r_thigh", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], -0.541052, 0.36652, Some((4, P))),
    j("rleg_joint_4", "r_thigh", "r_shin", [0.0, 0.0, -0.1], [0.0, 1.0, 0.0], -0.017453, 2.26893, Some((6, P))),
    j("rleg_joint_5", "r_shin", "r_ankle", [0.0, 0.0, -0.1], [0.0, 1.0, 0.0], -1.06465, 1.06465, Some((7, P))),
    j("rleg_joint_6", "r_ankle", "r_foot", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], -0.43633, 0.43633, Some((8, M))),
    j("larm_joint_1", "torso", "l_shoulder_pitch", [-0.034, 0.0995, 0.09], [0.0, 1.0, 0.0], -1.5882, 2.6354, Some((19, M))),
    j("larm_joint_2", "l_shoulder_pitch", "l_shoulder_roll", [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], -0.0175, 1.6755, Some((20, P))),
    j("larm_joint_3", "l_shoulder_roll", "l_upper_arm", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], -1.5882, 1.5882, Some((21, M))),
    j("larm_joint_4", "l_upper_arm", "l_forearm", [0.101, 0.0, 0.0], [0.0, 1.0, 0.0], -2.0071, 0.01745, Some((22, P))),
    j("larm_joint_5", "l_forearm", "l_hand", [0.1, 0.0, 0.0], [1.0, 0.0, 0.0], -1.0472, 1.0472, None),
    j("rarm_joint_1", "torso", "r_shoulder_pitch", [-0.034, -0.0995, 0.09], [0.0, 1.0, 0.0], -1.5882, 2.6354, Some((9, P))),
    j("rarm_joint_2", "r_shoulder_pitch", "r_shoulder_roll", [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], -1.6755, 0.0175, Some((10, P))),
    j("rarm_joint_3", "r_shoulder_roll", "r_upper_arm", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], -1.5882, 1.5882, Some((11, M))),
    j("rarm_joint_4", "r_upper_arm", "r_forearm", [0.101, 0.0, 0.0], [0.0, 1.0, 0.0], -2.0071, 0.01745, Some((12, M))),
    j("rarm_joint_5", "r_forearm", "r_hand", [0.1, 0.0, 0.0], [1.0, 0.0, 0.0], -1.0472, 1.0472, None),
    j("head_joint_1", "torso", "neck", [-0.034, 0.0, 0.09], [0.0, 0.0, 1.0], -1.0472, 1.0472, None),
    j("head_joint_2", "neck", "head", [0.008, 0.0, 0.081], [0.0, 1.0, 0.0], -0.2618, 1.0472, None),
];

/// Name of the root link.
pub const ROOT_LINK: &str = "torso";

/// Joint indices by role, so that code reads `joint::LARM_ELBOW` instead of a bare number.
pub mod joint {
    /// Waist pitch (`body_joint_1`).
    pub const WAIST: usize = 0;
    /// Left hip yaw (`lleg_joint_1`).
    pub const LLEG_HIP_YAW: usize = 1;
    /// Left hip pitch (`lleg_joint_3`).
    pub const LLEG_HIP_PITCH: usize = 2;
    /// Left hip roll (`lleg_joint_2`).
    pub const LLEG_HIP_ROLL: usize = 3;
    /// Left knee (`lleg_joint_4`).
    pub const LLEG_KNEE: usize = 4;
    /// Left ankle pitch (`lleg_joint_5`).
    pub const LLEG_ANKLE_PITCH: usize = 5;
    /// Left ankle roll (`lleg_joint_6`).
    pub const LLEG_ANKLE_ROLL: usize = 6;
    /// Right hip yaw (`rleg_joint_1`).
    pub const RLEG_HIP_YAW: usize = 7;
    /// Right hip pitch (`rleg_joint_3`).
    pub const RLEG_HIP_PITCH: usize = 8;
    /// Right hip roll (`rleg_joint_2`).
    pub const RLEG_HIP_ROLL: usize = 9;
    /// Right knee (`rleg_joint_4`).
    pub const RLEG_KNEE: usize = 10;
    /// Right ankle pitch (`rleg_joint_5`).
    pub const RLEG_ANKLE_PITCH: usize = 11;
    /// Right ankle roll (`rleg_joint_6`).
    pub const RLEG_ANKLE_ROLL: usize = 12;
    /// Left shoulder pitch (`larm_joint_1`).
    pub const LARM_SHOULDER_PITCH: usize = 13;
    /// Left shoulder roll (`larm_joint_2`).
    pub const LARM_SHOULDER_ROLL: usize = 14;
    /// Left shoulder yaw (`larm_joint_3`).
    pub const LARM_SHOULDER_YAW: usize = 15;
    /// Left elbow (`larm_joint_4`).
    pub const LARM_ELBOW: usize = 16;
    /// Left wrist (`larm_joint_5`).
    pub const LARM_WRIST: usize = 17;
    /// Right shoulder pitch (`rarm_joint_1`).
    pub const RARM_SHOULDER_PITCH: usize = 18;
    /// Right shoulder roll (`rarm_joint_2`).
    pub const RARM_SHOULDER_ROLL: usize = 19;
    /// Right shoulder yaw (`rarm_joint_3`).
    pub const RARM_SHOULDER_YAW: usize = 20;
    /// Right elbow (`rarm_joint_4`).
    pub const RARM_ELBOW: usize = 21;
    /// Right wrist (`rarm_joint_5`).
    pub const RARM_WRIST: usize = 22;
    /// Head yaw (`head_joint_1`).
    pub const HEAD_YAW: usize = 23;
    /// Head pitch (`head_joint_2`).
    pub const HEAD_PITCH: usize = 24;
}

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Link index of every joint's parent link: 0 is the torso, `i + 1` the child link of joint `i`.
/// Computed at compile time from the names, so a transcription slip fails the build.
pub const PARENT_LINK: [usize; JOINT_COUNT] = {
    let mut out = [0usize; JOINT_COUNT];
    let mut i = 0;
    while i < JOINT_COUNT {
        let parent = JOINTS[i].parent_link;
        if str_eq(parent, ROOT_LINK) {
            out[i] = 0;
        } else {
            let mut k = 0;
            let mut found = false;
            while k < i {
                if str_eq(JOINTS[k].child_link, parent) {
                    out[i] = k + 1;
                    found = true;
                }
                k += 1;
            }
            assert!(found, "a joint's parent link must be the child of an earlier joint");
        }
        i += 1;
    }
    out
};

/// Index of the joint called `name` (exact Webots name).
pub fn joint_index(name: &str) -> Option<usize> {
    JOINTS.iter().position(|j| j.name == name)
}

/// Index of the link called `name`: 0 for `torso`, `i + 1` for the child link of joint `i`.
pub fn link_index(name: &str) -> Option<usize> {
    if name == ROOT_LINK {
        return Some(0);
    }
    JOINTS.iter().position(|j| j.child_link == name).map(|i| i + 1)
}

/// Name of link `index` (see [`link_index`]); `None` past the last link.
pub fn link_name(index: usize) -> Option<&'static str> {
    match index {
        0 => Some(ROOT_LINK),
        i if i <= JOINT_COUNT => Some(JOINTS[i - 1].child_link),
        _ => None,
    }
}

/// Indices of the joints the Webots motion file drives, in file-field order (fields 3..=23).
pub fn driven_joints() -> [usize; 21] {
    let mut out = [0usize; 21];
    for (i, jt) in JOINTS.iter().enumerate() {
        if let Some((col, _)) = jt.csv {
            out[col - 3] = i;
        }
    }
    out
}

/// Standing pose (rad): the first row of the shipped `walk.csv` (hip pitch -20 deg, knee +40 deg,
/// ankle -22 deg, arms hanging with roll 10 deg, yaw 10 deg outward and elbows bent 25 deg), exact
/// degrees rather than the file's pulse-rounded values.
pub fn walk_standing_pose() -> Angles {
    use joint::*;
    let mut q = [0.0; JOINT_COUNT];
    let d = f64::to_radians;
    for (pitch, knee, ankle) in
        [(LLEG_HIP_PITCH, LLEG_KNEE, LLEG_ANKLE_PITCH), (RLEG_HIP_PITCH, RLEG_KNEE, RLEG_ANKLE_PITCH)]
    {
        q[pitch] = d(-20.0);
        q[knee] = d(40.0);
        q[ankle] = d(-22.0);
    }
    q[LARM_SHOULDER_PITCH] = d(90.0);
    q[RARM_SHOULDER_PITCH] = d(90.0);
    q[LARM_SHOULDER_ROLL] = d(10.0);
    q[RARM_SHOULDER_ROLL] = d(-10.0);
    q[LARM_SHOULDER_YAW] = d(-10.0);
    q[RARM_SHOULDER_YAW] = d(10.0);
    q[LARM_ELBOW] = d(-25.0);
    q[RARM_ELBOW] = d(-25.0);
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_resolve_and_names_are_unique() {
        assert_eq!(PARENT_LINK[joint::LLEG_HIP_YAW], 1);
        assert_eq!(PARENT_LINK[joint::LARM_ELBOW], joint::LARM_SHOULDER_YAW + 1);
        for (i, a) in JOINTS.iter().enumerate() {
            assert_eq!(joint_index(a.name), Some(i));
            assert_eq!(link_index(a.child_link), Some(i + 1));
            assert_eq!(link_name(i + 1), Some(a.child_link));
            let n = crate::util::vec3::norm(a.axis);
            assert!((n - 1.0).abs() < 1e-12 && a.min < a.max);
        }
    }

    #[test]
    fn driven_joints_cover_fields_3_to_23() {
        let d = driven_joints();
        for (k, &i) in d.iter().enumerate() {
            assert_eq!(JOINTS[i].csv.unwrap().0, k + 3);
        }
        assert_eq!(JOINTS.iter().filter(|j| j.csv.is_none()).count(), 4);
    }

    #[test]
    fn walk_pose_is_inside_limits() {
        for (a, jt) in walk_standing_pose().iter().zip(JOINTS.iter()) {
            assert!(*a >= jt.min && *a <= jt.max, "{}", jt.name);
        }
    }
}
