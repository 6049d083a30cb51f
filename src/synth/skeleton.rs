//! The performer's skeleton: forward kinematics of a human arm in the lexicon's joint convention,
//! and the camera that projects it onto the image.
//!
//! World frame (metres): origin at the midpoint between the shoulder joints, `x` toward the image's
//! right (the performer's LEFT, since the camera faces the performer), `y` up, `z` from the
//! performer toward the camera. Each arm is solved in its own mirrored frame (lateral = outward,
//! up, forward) so that equal angles on both sides give mirror-image poses, as the lexicon wants.

use crate::lexicon::ArmPose;

/// A point or direction in the world frame (metres): `[x, y, z]`, `x` toward the image's right
/// (the performer's left), `y` up, `z` toward the camera.
pub use crate::util::vec3::Vec3;
use crate::util::vec3::{add, cross, scale};

/// Which arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The performer's left arm (on the image's right).
    Left,
    /// The performer's right arm (on the image's left).
    Right,
}

impl Side {
    /// +1 for the left arm, -1 for the right: the sign of "outward" along world `x`.
    pub fn outward(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

/// Segment lengths of one arm (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmLengths {
    /// Shoulder joint to elbow.
    pub upper: f64,
    /// Elbow to wrist.
    pub forearm: f64,
    /// Wrist to finger tips.
    pub hand: f64,
}

/// The solved arm: joint positions and the hand's orientation, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmPoints {
    /// Shoulder joint.
    pub shoulder: Vec3,
    /// Elbow joint.
    pub elbow: Vec3,
    /// Wrist joint.
    pub wrist: Vec3,
    /// Unit vector from the wrist along the hand toward the finger tips.
    pub hand_axis: Vec3,
    /// Unit vector across the palm toward the thumb.
    pub thumb_side: Vec3,
}

// Rotations in the arm's mirrored frame (l = outward, u = up, f = forward), chained as the joints
// are: pitch about the lateral axis (fixed to the torso), then roll (abduction), then yaw about
// the upper arm, then the elbow. At zero angles the arm points forward and the elbow bends upward.
type Local = Vec3;

fn rot_yaw(v: Local, (s, c): (f64, f64)) -> Local {
    // About the upper arm (forward): up turns toward -lateral, i.e. inward for positive yaw.
    [v[0] * c - v[1] * s, v[1] * c + v[0] * s, v[2]]
}

fn rot_roll(v: Local, (s, c): (f64, f64)) -> Local {
    // About up: forward turns toward lateral (abduction).
    [v[0] * c + v[2] * s, v[1], v[2] * c - v[0] * s]
}

fn rot_pitch(v: Local, (s, c): (f64, f64)) -> Local {
    // About lateral: forward turns toward down, so +90 hangs the arm and -90 raises it.
    [v[0], v[1] * c - v[2] * s, v[2] * c + v[1] * s]
}

/// Solves one arm: the shoulder joint at `shoulder`, angles from `pose` (lexicon convention).
pub fn solve_arm(side: Side, pose: &ArmPose, shoulder: Vec3, len: &ArmLengths) -> ArmPoints {
    let sc = |deg: f64| deg.to_radians().sin_cos();
    let (p, r, w) = (sc(pose.shoulder_pitch), sc(pose.shoulder_roll), sc(pose.shoulder_yaw));
    let chain = |v: Local| rot_pitch(rot_roll(rot_yaw(v, w), r), p);
    let (se, ce) = sc(pose.elbow);
    let (sh, ch) = sc(pose.elbow + pose.wrist);
    let upper = chain([0.0, 0.0, 1.0]);
    let fore = chain([0.0, se, ce]);
    let hand = chain([0.0, sh, ch]);
    // The palm faces the flexion side; the thumb is then on the outer side of a supinated hand.
    let palm = chain([0.0, ch, -sh]);
    let thumb = cross(palm, hand);
    let s = side.outward();
    let world = |v: Local| [s * v[0], v[1], v[2]];
    let elbow = add(shoulder, scale(world(upper), len.upper));
    let wrist = add(elbow, scale(world(fore), len.forearm));
    ArmPoints { shoulder, elbow, wrist, hand_axis: world(hand), thumb_side: world(thumb) }
}

/// A pinhole camera looking along -z at the performer, with the image's `y` pointing down.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Image position (pixels) of the world origin.
    pub cx: f64,
    /// Image row (pixels) of the world origin.
    pub cy: f64,
    /// Pixels per metre at the depth of the shoulders.
    pub px_per_m: f64,
    /// Distance from the camera to the shoulder plane (metres); a point nearer the camera looks
    /// larger by `distance / (distance - z)`, the foreshortening of an arm pointing forward.
    pub distance: f64,
}

impl Camera {
    /// Image position (x right, y down, pixels) of a world point.
    pub fn project(&self, p: Vec3) -> (f64, f64) {
        // Never divide by ~0 or flip: a point at or behind the camera is held at 1/20 distance.
        let depth = (self.distance - p[2]).max(0.05 * self.distance);
        let k = self.px_per_m * self.distance / depth;
        (self.cx + p[0] * k, self.cy - p[1] * k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lexicon::HandShape;

    const LEN: ArmLengths = ArmLengths { upper: 0.3, forearm: 0.25, hand: 0.18 };

    fn pose(p: f64, r: f64, y: f64, e: f64) -> ArmPose {
        ArmPose {
            shoulder_pitch: p,
            shoulder_roll: r,
            shoulder_yaw: y,
            elbow: e,
            wrist: 0.0,
            hand: HandShape::Open,
        }
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-9)
    }

    #[test]
    fn closed_form_poses() {
        let o = [0.0; 3];
        // Hanging, straight.
        let a = solve_arm(Side::Left, &pose(90.0, 0.0, 0.0, 0.0), o, &LEN);
        assert!(close(a.wrist, [0.0, -0.55, 0.0]));
        // Straight up.
        let a = solve_arm(Side::Right, &pose(-90.0, 0.0, 0.0, 0.0), o, &LEN);
        assert!(close(a.wrist, [0.0, 0.55, 0.0]));
        // Forward, straight: toward the camera.
        let a = solve_arm(Side::Left, &pose(0.0, 0.0, 0.0, 0.0), o, &LEN);
        assert!(close(a.wrist, [0.0, 0.0, 0.55]));
        // Abducted 90 from hanging: sideways, outward (left arm to +x, right arm to -x).
        let a = solve_arm(Side::Left, &pose(90.0, 90.0, 0.0, 0.0), o, &LEN);
        assert!(close(a.wrist, [0.55, 0.0, 0.0]));
        let a = solve_arm(Side::Right, &pose(90.0, 90.0, 0.0, 0.0), o, &LEN);
        assert!(close(a.wrist, [-0.55, 0.0, 0.0]));
        // Hanging with the elbow at 90: forearm forward; with yaw 90 inward: across the body.
        let a = solve_arm(Side::Left, &pose(90.0, 0.0, 0.0, 90.0), o, &LEN);
        assert!(close(a.wrist, [0.0, -0.3, 0.25]));
        let a = solve_arm(Side::Left, &pose(90.0, 0.0, 90.0, 90.0), o, &LEN);
        assert!(close(a.wrist, [-0.25, -0.3, 0.0]));
        let a = solve_arm(Side::Right, &pose(90.0, 0.0, 90.0, 90.0), o, &LEN);
        assert!(close(a.wrist, [0.25, -0.3, 0.0]));
        // Forward with the palm up: the thumb points outward.
        let a = solve_arm(Side::Left, &pose(0.0, 0.0, 0.0, 0.0), o, &LEN);
        assert!(close(a.thumb_side, [1.0, 0.0, 0.0]));
        assert!(close(a.hand_axis, [0.0, 0.0, 1.0]));
    }

    #[test]
    fn projection_foreshortens_toward_camera() {
        let cam = Camera { cx: 100.0, cy: 50.0, px_per_m: 200.0, distance: 3.0 };
        assert_eq!(cam.project([0.0, 0.0, 0.0]), (100.0, 50.0));
        assert_eq!(cam.project([0.5, 0.5, 0.0]), (200.0, -50.0));
        let (x, _) = cam.project([0.5, 0.0, 1.0]);
        assert!((x - (100.0 + 0.5 * 200.0 * 1.5)).abs() < 1e-9);
        let (x, y) = cam.project([1.0, 1.0, 10.0]);
        assert!(x.is_finite() && y.is_finite());
    }
}
