//! 3-vectors as plain `[f64; 3]` arrays and the few operations on them that the robot's
//! kinematics, the synthetic performer's skeleton and the hand-shape features share.

/// A point or direction in 3-D; what its axes mean is the caller's frame.
pub type Vec3 = [f64; 3];

pub(crate) fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn scale(a: Vec3, k: f64) -> Vec3 {
    a.map(|v| v * k)
}

pub(crate) fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The Euclidean length.
pub(crate) fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// `a` scaled to length 1; `None` when it has no direction (length under 1e-12, or not finite).
pub(crate) fn unit(a: Vec3) -> Option<Vec3> {
    let n = norm(a);
    (n > 1e-12 && n.is_finite()).then(|| a.map(|v| v / n))
}

/// The angle between two nonzero vectors, radians in [0, pi] (atan2 of the cross and dot
/// products: accurate near 0 and pi, where acos is not).
pub(crate) fn angle(a: Vec3, b: Vec3) -> f64 {
    norm(cross(a, b)).atan2(dot(a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_lengths_and_angles() {
        let (x, y) = ([1.0, 0.0, 0.0], [0.0, 2.0, 0.0]);
        assert_eq!(cross(x, y), [0.0, 0.0, 2.0]);
        assert_eq!(dot(add(x, y), sub(x, y)), -3.0);
        assert_eq!(scale(y, 0.5), [0.0, 1.0, 0.0]);
        assert_eq!(unit(y), Some([0.0, 1.0, 0.0]));
        assert_eq!(unit([0.0; 3]), None);
        assert!((angle(x, y) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((norm([3.0, 4.0, 12.0]) - 13.0).abs() < 1e-15);
    }
}
