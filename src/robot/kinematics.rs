//! Forward kinematics of the HOAP-2: the pose of every link for a joint-angle vector.
//!
//! Each link frame is its parent's frame moved to the joint anchor and turned about the joint
//! axis by the joint angle (`T_child = T_parent * Trans(origin) * Rot(axis, q)`); the table has no
//! fixed rotations, so that is the whole model.

use super::model::{Angles, JOINT_COUNT, JOINTS, LINK_COUNT, PARENT_LINK, SOLE_DEPTH, link_index};

/// A 3-vector (m).
pub use crate::util::vec3::Vec3;
/// A rotation matrix, row-major: `r[i][j]`; column `j` is the link's axis `j` in world coordinates.
pub type Mat3 = [[f64; 3]; 3];

/// The identity rotation.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// A rigid pose: where a link frame is and how it is turned, in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Origin of the link frame (m).
    pub position: Vec3,
    /// Orientation of the link frame.
    pub rotation: Mat3,
}

impl Pose {
    /// The world frame itself.
    pub const IDENTITY: Pose = Pose { position: [0.0; 3], rotation: IDENTITY };

    /// The world coordinates of `p`, given in this link's frame.
    pub fn transform(&self, p: Vec3) -> Vec3 {
        let r = &self.rotation;
        let mut out = self.position;
        for (i, o) in out.iter_mut().enumerate() {
            *o += r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2];
        }
        out
    }

    /// The world direction of `v`, given in this link's frame.
    pub fn rotate(&self, v: Vec3) -> Vec3 {
        let r = &self.rotation;
        [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
    }
}

/// Rotation by `angle` (rad) about the unit `axis` (Rodrigues).
pub fn axis_angle(axis: Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let [x, y, z] = axis;
    [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]
}

fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    out
}

/// Poses of all 26 links (index 0 = torso, `i + 1` = child link of joint `i`), see
/// [`super::model::link_index`].
#[derive(Clone, Debug, PartialEq)]
pub struct LinkPoses {
    /// One pose per link.
    pub links: [Pose; LINK_COUNT],
}

/// A named point of the body, for drawing and for tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Landmark {
    /// Centre of the head (a point 0.045 m above the head-pitch joint).
    Head,
    /// The neck (head-yaw joint).
    Neck,
    /// Left shoulder joint centre.
    LeftShoulder,
    /// Right shoulder joint centre.
    RightShoulder,
    /// Left elbow joint.
    LeftElbow,
    /// Right elbow joint.
    RightElbow,
    /// Left hand (wrist joint, at the end of the 0.1 m forearm).
    LeftHand,
    /// Right hand.
    RightHand,
    /// Left hip joint centre.
    LeftHip,
    /// Right hip joint centre.
    RightHip,
    /// Left knee.
    LeftKnee,
    /// Right knee.
    RightKnee,
    /// Left ankle (foot frame origin).
    LeftAnkle,
    /// Right ankle.
    RightAnkle,
    /// Left sole centre, 0.04 m below the ankle in the foot frame.
    LeftSole,
    /// Right sole centre.
    RightSole,
}

/// Offset of the drawn head centre from the head link origin (m), an estimate of the head's shape.
pub const HEAD_CENTER: Vec3 = [0.005, 0.0, 0.045];

impl Landmark {
    /// Every landmark.
    pub const ALL: [Landmark; 16] = [
        Landmark::Head,
        Landmark::Neck,
        Landmark::LeftShoulder,
        Landmark::RightShoulder,
        Landmark::LeftElbow,
        Landmark::RightElbow,
        Landmark::LeftHand,
        Landmark::RightHand,
        Landmark::LeftHip,
        Landmark::RightHip,
        Landmark::LeftKnee,
        Landmark::RightKnee,
        Landmark::LeftAnkle,
        Landmark::RightAnkle,
        Landmark::LeftSole,
        Landmark::RightSole,
    ];

    /// The link the landmark is fixed in, and its offset in that link's frame.
    pub fn anchor(self) -> (&'static str, Vec3) {
        use Landmark::*;
        match self {
            Head => ("head", HEAD_CENTER),
            Neck => ("neck", [0.0; 3]),
            LeftShoulder => ("l_shoulder_pitch", [0.0; 3]),
            RightShoulder => ("r_shoulder_pitch", [0.0; 3]),
            LeftElbow => ("l_forearm", [0.0; 3]),
            RightElbow => ("r_forearm", [0.0; 3]),
            LeftHand => ("l_hand", [0.0; 3]),
            RightHand => ("r_hand", [0.0; 3]),
            LeftHip => ("l_hip_yaw", [0.0; 3]),
            RightHip => ("r_hip_yaw", [0.0; 3]),
            LeftKnee => ("l_shin", [0.0; 3]),
            RightKnee => ("r_shin", [0.0; 3]),
            LeftAnkle => ("l_foot", [0.0; 3]),
            RightAnkle => ("r_foot", [0.0; 3]),
            LeftSole => ("l_foot", [0.0, 0.0, -SOLE_DEPTH]),
            RightSole => ("r_foot", [0.0, 0.0, -SOLE_DEPTH]),
        }
    }
}

impl LinkPoses {
    /// Pose of the link called `name`, `None` for an unknown name.
    pub fn link(&self, name: &str) -> Option<&Pose> {
        link_index(name).map(|i| &self.links[i])
    }

    /// World position of a landmark.
    pub fn point(&self, landmark: Landmark) -> Vec3 {
        let (link, offset) = landmark.anchor();
        // The anchors name links of the built-in table, so the lookup cannot fail.
        let i = link_index(link).unwrap_or(0);
        self.links[i].transform(offset)
    }
}

/// Forward kinematics with the torso at `base` (use [`Pose::IDENTITY`] for the robot frame).
/// Angles are taken as given (no clamping); a non-finite angle gives non-finite poses, so callers
/// validate clips first.
pub fn forward_kinematics(q: &Angles, base: &Pose) -> LinkPoses {
    let mut links = [*base; LINK_COUNT];
    for i in 0..JOINT_COUNT {
        let jt = &JOINTS[i];
        let parent = links[PARENT_LINK[i]];
        let position = parent.transform(jt.origin);
        let rotation = mat_mul(&parent.rotation, &axis_angle(jt.axis, q[i]));
        links[i + 1] = Pose { position, rotation };
    }
    LinkPoses { links }
}

#[cfg(test)]
mod tests {
    use super::super::model::joint;
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn close(a: Vec3, b: Vec3, tol: f64) -> bool {
        a.iter().zip(b.iter()).all(|(x, y)| (x - y).abs() < tol)
    }

    #[test]
    fn zero_pose_hands_are_0_201_in_front_of_shoulders() {
        let fk = forward_kinematics(&[0.0; JOINT_COUNT], &Pose::IDENTITY);
        for (s, h) in
            [(Landmark::LeftShoulder, Landmark::LeftHand), (Landmark::RightShoulder, Landmark::RightHand)]
        {
            let (s, h) = (fk.point(s), fk.point(h));
            assert!(close(h, [s[0] + 0.201, s[1], s[2]], 1e-12), "{s:?} {h:?}");
        }
        assert!(close(fk.point(Landmark::LeftShoulder), [-0.034, 0.0995, 0.09], 1e-12));
        // Straight legs: sole = hip - 0.2 - 0.04.
        let hip = fk.point(Landmark::LeftHip);
        assert!(close(fk.point(Landmark::LeftSole), [hip[0], hip[1], hip[2] - 0.24], 1e-12));
    }

    #[test]
    fn hanging_arms_put_hands_0_201_below_shoulders() {
        let mut q = [0.0; JOINT_COUNT];
        q[joint::LARM_SHOULDER_PITCH] = FRAC_PI_2;
        q[joint::RARM_SHOULDER_PITCH] = FRAC_PI_2;
        let fk = forward_kinematics(&q, &Pose::IDENTITY);
        for (s, h) in
            [(Landmark::LeftShoulder, Landmark::LeftHand), (Landmark::RightShoulder, Landmark::RightHand)]
        {
            let (s, h) = (fk.point(s), fk.point(h));
            assert!(close(h, [s[0], s[1], s[2] - 0.201], 1e-12), "{s:?} {h:?}");
        }
    }

    #[test]
    fn rotations_stay_orthonormal() {
        let q: Angles = std::array::from_fn(|i| 0.3 * (i as f64 + 1.0).sin());
        let fk = forward_kinematics(&q, &Pose::IDENTITY);
        for p in &fk.links {
            for a in 0..3 {
                for b in 0..3 {
                    let d: f64 = (0..3).map(|k| p.rotation[k][a] * p.rotation[k][b]).sum();
                    assert!((d - if a == b { 1.0 } else { 0.0 }).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn walk_pose_keeps_ankle_under_hip() {
        let fk = forward_kinematics(&super::super::model::walk_standing_pose(), &Pose::IDENTITY);
        let (h, a) = (fk.point(Landmark::LeftHip), fk.point(Landmark::LeftAnkle));
        // Thigh forward by 20 deg, shin back by 20 deg: the ankle is straight below the hip.
        assert!((h[0] - a[0]).abs() < 1e-12 && (h[2] - a[2] - 0.2 * 20f64.to_radians().cos()).abs() < 1e-12);
    }
}
