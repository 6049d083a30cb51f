//! A person's arms as directions in their own body frame, and the HOAP-2 arm angles that point
//! the robot's arms the same way, in closed form.
//!
//! **Body frame**: the robot's axes, x forward (out of the chest), y the person's left, z up. It
//! is built from the seen points: left is the right shoulder to the left one; up is the hips'
//! centre to the shoulders' centre when the hips are seen (the torso's own up, so a leaning
//! person's arms are read relative to the torso), else the camera's up; forward completes it.
//!
//! **Closed form** (all four arm axes of [`super::super::model::JOINTS`] are +y, +z, +x, +y on
//! both arms): with shoulder pitch `q1` (about y), roll `q2` (about the pitched z), yaw `q3`
//! (about the upper arm) and elbow `q4` (about y), the upper arm points along
//! `(cos q2 cos q1, sin q2, -cos q2 sin q1)`, so `q2 = asin(u_y)` and `q1 = atan2(-u_z, u_x)`;
//! the forearm, seen in the frame the first two joints leave, is
//! `(cos q4, sin q3 sin q4, -cos q3 sin q4)`, so the flexion is `acos(g_x)`, `q4 = -flexion` and
//! `q3 = atan2(-g_y, g_z)`. Pitch and roll are clamped into the limits first and the forearm is
//! read in the frame of the clamped angles, so that where a limit stops the upper arm the forearm
//! still points as close to the seen direction as the robot can. Where an angle is undefined (a
//! straight arm has no yaw, an arm straight sideways no pitch) the previous one is kept.

use crate::robot::kinematics::{Landmark, Pose, forward_kinematics};
use crate::robot::model::{Angles, JOINTS};
use crate::robot::retarget::Side;
use crate::util::vec3::{Vec3, angle, cross, dot, scale, sub, unit};

/// One arm's directions in the body frame: shoulder to elbow and elbow to wrist, unit length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmDirections {
    /// Upper arm, shoulder to elbow.
    pub upper: Vec3,
    /// Forearm, elbow to wrist.
    pub fore: Vec3,
}

impl ArmDirections {
    /// The elbow's flexion (rad): 0 for a straight arm.
    pub fn flexion(&self) -> f64 {
        angle(self.upper, self.fore)
    }

    /// The same arm seen in a mirror through the body's midline (the lateral axis negated).
    pub fn mirrored(&self) -> ArmDirections {
        let m = |v: Vec3| [v[0], -v[1], v[2]];
        ArmDirections { upper: m(self.upper), fore: m(self.fore) }
    }
}

/// Both of a person's arms in one frame, by the person's own sides; an arm not seen is `None`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SeenArms {
    /// The person's left arm.
    pub left: Option<ArmDirections>,
    /// The person's right arm.
    pub right: Option<ArmDirections>,
}

/// The points of one arm, in a camera frame with x toward the image's right, y up and z toward
/// the camera (metres; any origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmPoints {
    pub shoulder: Vec3,
    pub elbow: Vec3,
    pub wrist: Vec3,
}

/// The body seen in one frame, in the camera frame of [`ArmPoints`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPoints {
    /// The person's left arm (on the image's right), `None` when not seen.
    pub left: Option<ArmPoints>,
    /// The person's right arm.
    pub right: Option<ArmPoints>,
    /// Both shoulders, left then right, which every body needs.
    pub shoulders: [Vec3; 2],
    /// Both hips, left then right, when seen.
    pub hips: Option<[Vec3; 2]>,
}

impl BodyPoints {
    /// The arms as directions in the body frame; `None` when the shoulders give no frame.
    pub fn arms(&self) -> Option<SeenArms> {
        let left = unit(sub(self.shoulders[0], self.shoulders[1]))?;
        let mid = scale([0, 1, 2].map(|i| self.shoulders[0][i] + self.shoulders[1][i]), 0.5);
        let up_seen = self
            .hips
            .and_then(|h| unit(sub(mid, scale([0, 1, 2].map(|i| h[0][i] + h[1][i]), 0.5))))
            .unwrap_or([0.0, 1.0, 0.0]);
        let up = unit(sub(up_seen, scale(left, dot(up_seen, left))))?;
        let forward = cross(left, up);
        let to_body = |v: Vec3| [dot(v, forward), dot(v, left), dot(v, up)];
        let dirs = |a: &ArmPoints| {
            Some(ArmDirections {
                upper: unit(to_body(sub(a.elbow, a.shoulder)))?,
                fore: unit(to_body(sub(a.wrist, a.elbow)))?,
            })
        };
        Some(SeenArms { left: self.left.as_ref().and_then(dirs), right: self.right.as_ref().and_then(dirs) })
    }
}

/// Which joint of an arm a limit stopped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Clipped {
    /// Shoulder pitch, roll, yaw, elbow: true where the wanted angle lay outside the limits.
    pub joints: [bool; 4],
}

impl Clipped {
    /// True when any joint was clamped.
    pub fn any(&self) -> bool {
        self.joints.iter().any(|&c| c)
    }
}

/// Below this sine an angle is undefined and the previous one is kept.
const SINGULAR: f64 = 1e-3;

fn clamp_joint(i: usize, a: f64) -> (f64, bool) {
    let c = JOINTS[i].clamp_inside(a);
    (c, (c - a).abs() > 1e-9)
}

/// The four angles of the robot arm `side` (shoulder pitch, roll, yaw, elbow, rad, within the
/// limits) that point it along `dirs` (body frame), `prev` giving the angles kept where one is
/// undefined; with which joints the limits stopped.
pub fn arm_angles(side: Side, dirs: &ArmDirections, prev: [f64; 4]) -> ([f64; 4], Clipped) {
    let idx = side.arm_joints();
    let u = dirs.upper;
    let mut clipped = Clipped::default();
    let q2 = u[1].clamp(-1.0, 1.0).asin();
    let q1 = if u[0].hypot(u[2]) < SINGULAR { prev[0] } else { (-u[2]).atan2(u[0]) };
    let (q1, c1) = clamp_joint(idx[0], q1);
    let (q2, c2) = clamp_joint(idx[1], q2);
    // The forearm in the frame pitch and roll leave: R_z(q2)^T R_y(q1)^T f.
    let f = dirs.fore;
    let (s1, k1) = q1.sin_cos();
    let (s2, k2) = q2.sin_cos();
    let a = [f[0] * k1 - f[2] * s1, f[1], f[0] * s1 + f[2] * k1];
    let g = [a[0] * k2 + a[1] * s2, -a[0] * s2 + a[1] * k2, a[2]];
    let flexion = g[0].clamp(-1.0, 1.0).acos();
    let q3 = if flexion.sin() < SINGULAR { prev[2] } else { (-g[1]).atan2(g[2]) };
    let (q3, c3) = clamp_joint(idx[2], q3);
    let (q4, c4) = clamp_joint(idx[3], -flexion);
    clipped.joints = [c1, c2, c3, c4];
    ([q1, q2, q3, q4], clipped)
}

/// The robot's arms, left then right, as directions in its torso frame (the body frame), by
/// one forward kinematics of `q`.
pub fn robot_arms(q: &Angles) -> [ArmDirections; 2] {
    let fk = forward_kinematics(q, &Pose::IDENTITY);
    let dir = |a: Vec3, b: Vec3| unit(sub(b, a)).unwrap_or([1.0, 0.0, 0.0]);
    [
        (Landmark::LeftShoulder, Landmark::LeftElbow, Landmark::LeftHand),
        (Landmark::RightShoulder, Landmark::RightElbow, Landmark::RightHand),
    ]
    .map(|(s, e, h)| {
        let (s, e, h) = (fk.point(s), fk.point(e), fk.point(h));
        ArmDirections { upper: dir(s, e), fore: dir(e, h) }
    })
}

/// The robot's arm `side` ([`robot_arms`]).
pub fn robot_arm(q: &Angles, side: Side) -> ArmDirections {
    robot_arms(q)[usize::from(side == Side::Right)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::retarget::Stance;
    use crate::robot::retarget::neutral_pose;

    fn set(q: &mut Angles, side: Side, a: [f64; 4]) {
        for (&i, v) in side.arm_joints().iter().zip(a) {
            q[i] = v;
        }
    }

    #[test]
    fn the_closed_form_inverts_the_forward_kinematics_inside_the_limits() {
        // A grid of angles inside every arm joint's limits: FK, then back.
        let mut worst: f64 = 0.0;
        for side in [Side::Left, Side::Right] {
            let idx = side.arm_joints();
            let lim = |k: usize, t: f64| {
                let j = &JOINTS[idx[k]];
                j.min + 0.01 + (j.max - j.min - 0.02) * t
            };
            for a in 0..6 {
                for b in 0..5 {
                    for c in 0..5 {
                        for d in 1..5 {
                            // Roll past 90 degrees is the same direction as a pitch turned by pi: kept below.
                            let roll = lim(1, b as f64 / 4.0).clamp(-1.48, 1.48);
                            let want = [
                                lim(0, a as f64 / 5.0),
                                roll,
                                lim(2, c as f64 / 4.0),
                                lim(3, d as f64 / 5.0),
                            ];
                            let mut q = neutral_pose(Stance::Walk);
                            set(&mut q, side, want);
                            let dirs = robot_arm(&q, side);
                            let (got, clipped) = arm_angles(side, &dirs, [0.0; 4]);
                            assert!(!clipped.any(), "{want:?} -> {got:?}");
                            let mut back = q;
                            set(&mut back, side, got);
                            let seen = robot_arm(&back, side);
                            worst = worst.max(angle(seen.upper, dirs.upper)).max(angle(seen.fore, dirs.fore));
                        }
                    }
                }
            }
        }
        assert!(worst < 1e-9, "worst direction error {worst} rad");
    }

    #[test]
    fn hanging_arms_and_a_forward_point_read_as_the_robot_names_them() {
        let down = ArmDirections { upper: [0.0, 0.0, -1.0], fore: [0.0, 0.0, -1.0] };
        let (q, _) = arm_angles(Side::Left, &down, [0.0; 4]);
        assert!((q[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-9 && q[1].abs() < 1e-9);
        // Hanging, elbow at 90 degrees, forearm forward: the elbow bends -90, no yaw.
        let bent = ArmDirections { upper: [0.0, 0.0, -1.0], fore: [1.0, 0.0, 0.0] };
        let (q, _) = arm_angles(Side::Right, &bent, [0.0; 4]);
        assert!((q[3] + std::f64::consts::FRAC_PI_2).abs() < 1e-9 && q[2].abs() < 1e-9, "{q:?}");
    }

    #[test]
    fn a_limit_stops_the_upper_arm_and_the_forearm_still_points_the_nearest_way() {
        // The left elbow in front of the chest, across the midline: the roll stops at its limit.
        let across =
            ArmDirections { upper: unit([0.6, -0.5, -0.6]).unwrap(), fore: unit([0.2, -0.9, 0.3]).unwrap() };
        let (q, clipped) = arm_angles(Side::Left, &across, [0.0; 4]);
        assert!(clipped.joints[1], "{clipped:?}");
        let mut pose = neutral_pose(Stance::Walk);
        set(&mut pose, Side::Left, q);
        let seen = robot_arm(&pose, Side::Left);
        assert!(angle(seen.upper, across.upper) < 0.6);
        assert!(q.iter().all(|a| a.is_finite()));
    }

    #[test]
    fn the_body_frame_reads_a_person_facing_the_camera() {
        // Camera frame: the person's left on the image's right (+x), up +y, toward the camera +z.
        let arm = |s: f64| ArmPoints {
            shoulder: [0.2 * s, 0.0, 0.0],
            elbow: [0.2 * s, -0.3, 0.0],
            wrist: [0.2 * s, -0.3, 0.25],
        };
        let body = BodyPoints {
            left: Some(arm(1.0)),
            right: Some(arm(-1.0)),
            shoulders: [[0.2, 0.0, 0.0], [-0.2, 0.0, 0.0]],
            hips: Some([[0.15, -0.5, 0.0], [-0.15, -0.5, 0.0]]),
        };
        let arms = body.arms().unwrap();
        let l = arms.left.unwrap();
        assert!(angle(l.upper, [0.0, 0.0, -1.0]) < 1e-9);
        assert!(angle(l.fore, [1.0, 0.0, 0.0]) < 1e-9, "forearm toward the camera is forward");
        assert!((l.flexion() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }
}
