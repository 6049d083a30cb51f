//! The rotated hand rectangle MediaPipe crops for its landmark model, in image pixels: made from a
//! palm detection or from the last frame's landmarks, then grown and shifted as MediaPipe's
//! `RectTransformationCalculator` does.
//!
//! MediaPipe works in coordinates normalised by the image size; with the image size at hand the
//! same formulas are written here in pixels, which keeps rotations of non-square images exact.

use std::f32::consts::{FRAC_PI_2, PI};

/// A rectangle of `width` x `height` pixels centred on `centre`, rotated by `rotation` radians
/// (clockwise on screen, since y grows downward; 0 is upright).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Centre `[x, y]`, pixels.
    pub centre: [f32; 2],
    /// Width, pixels (along the rectangle's own x axis).
    pub width: f32,
    /// Height, pixels.
    pub height: f32,
    /// Rotation, radians in [-pi, pi).
    pub rotation: f32,
}

/// How a rectangle is grown and shifted (MediaPipe's `RectTransformationCalculatorOptions`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Scale of the width and the height.
    pub scale: (f32, f32),
    /// Shift along the rectangle's own axes, in its width and height.
    pub shift: (f32, f32),
    /// Make the rectangle square, of its longer side, before scaling.
    pub square_long: bool,
}

impl Transform {
    /// From a palm to the whole hand (`palm_detection_detection_to_roi`): the palm box grows 2.6
    /// times and moves half its height towards the fingers.
    pub const PALM_TO_HAND: Transform =
        Transform { scale: (2.6, 2.6), shift: (0.0, -0.5), square_long: true };
    /// From the last frame's landmarks to this frame's crop (`hand_landmark_landmarks_to_roi`).
    pub const LANDMARKS_TO_HAND: Transform =
        Transform { scale: (2.0, 2.0), shift: (0.0, -0.1), square_long: true };
}

/// `angle` wrapped into [-pi, pi).
pub fn normalize_radians(angle: f32) -> f32 {
    angle - 2.0 * PI * ((angle + PI) / (2.0 * PI)).floor()
}

/// The rotation that turns the direction `from -> to` (pixels) upright, as MediaPipe computes it
/// for the wrist and the middle of the fingers' base (target angle 90 degrees).
pub fn upright_rotation(from: [f32; 2], to: [f32; 2]) -> f32 {
    normalize_radians(FRAC_PI_2 - (-(to[1] - from[1])).atan2(to[0] - from[0]))
}

impl Rect {
    /// The rectangle's point at `(u, v)` of its own extent (0..1 from its top-left corner to its
    /// bottom-right, before rotation), in image pixels.
    pub fn to_image(self, u: f32, v: f32) -> [f32; 2] {
        let (sin, cos) = self.rotation.sin_cos();
        let (a, b) = ((u - 0.5) * self.width, (v - 0.5) * self.height);
        [self.centre[0] + a * cos - b * sin, self.centre[1] + a * sin + b * cos]
    }

    /// Grows and shifts the rectangle by `t`, as MediaPipe does (shift along the rotated axes,
    /// then squaring, then scaling).
    pub fn transformed(&self, t: &Transform) -> Rect {
        let (sin, cos) = self.rotation.sin_cos();
        let (dx, dy) = (self.width * t.shift.0, self.height * t.shift.1);
        let centre = [self.centre[0] + dx * cos - dy * sin, self.centre[1] + dx * sin + dy * cos];
        let (mut width, mut height) = (self.width, self.height);
        if t.square_long {
            let side = width.max(height);
            (width, height) = (side, side);
        }
        Rect { centre, width: width * t.scale.0, height: height * t.scale.1, rotation: self.rotation }
    }

    /// The rectangle around landmarks (pixels), rotated so that the wrist (landmark 0) lies below
    /// the base of the middle fingers, as MediaPipe's `HandLandmarksToRectCalculator` does: the
    /// rotation from the wrist to the mean of the index and ring MCPs averaged with the middle
    /// MCP, the extent from the landmarks that move little with the fingers (the palm and the
    /// first joints), measured along the rotated axes.
    pub fn around_landmarks(points: &[[f32; 2]; 21]) -> Rect {
        const PARTIAL: [usize; 12] = [0, 1, 2, 3, 5, 6, 9, 10, 13, 14, 17, 18];
        let (wrist, index, middle, ring) = (points[0], points[5], points[9], points[13]);
        let base =
            [((index[0] + ring[0]) / 2.0 + middle[0]) / 2.0, ((index[1] + ring[1]) / 2.0 + middle[1]) / 2.0];
        let rotation = upright_rotation(wrist, base);
        let partial = PARTIAL.map(|i| points[i]);
        let (lo, hi) = bounds(partial.iter().copied());
        let aligned = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        // Extent along the rectangle's axes, about the axis-aligned centre.
        let (sin, cos) = (-rotation).sin_cos();
        let (plo, phi) = bounds(partial.iter().map(|p| {
            let (x, y) = (p[0] - aligned[0], p[1] - aligned[1]);
            [x * cos - y * sin, x * sin + y * cos]
        }));
        let mid = [(plo[0] + phi[0]) / 2.0, (plo[1] + phi[1]) / 2.0];
        let (sin, cos) = rotation.sin_cos();
        Rect {
            centre: [aligned[0] + mid[0] * cos - mid[1] * sin, aligned[1] + mid[0] * sin + mid[1] * cos],
            width: phi[0] - plo[0],
            height: phi[1] - plo[1],
            rotation,
        }
    }

    /// The same rectangle with its centre moved by `shift` pixels.
    pub fn moved(&self, shift: [f32; 2]) -> Rect {
        Rect { centre: [self.centre[0] + shift[0], self.centre[1] + shift[1]], ..*self }
    }

    /// True when the rectangle has a usable, finite size.
    pub fn is_valid(&self) -> bool {
        let finite =
            self.centre.iter().chain([&self.width, &self.height, &self.rotation]).all(|v| v.is_finite());
        finite && self.width > 1.0 && self.height > 1.0
    }
}

/// Smallest and largest coordinates of points.
fn bounds(points: impl Iterator<Item = [f32; 2]>) -> ([f32; 2], [f32; 2]) {
    points.fold(([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]), |(lo, hi), p| {
        ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f32; 2], b: [f32; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-3 && (a[1] - b[1]).abs() < 1e-3
    }

    #[test]
    fn upright_rotation_is_zero_for_a_hand_pointing_up_and_quarter_turns_otherwise() {
        assert!(upright_rotation([0.0, 10.0], [0.0, 0.0]).abs() < 1e-6);
        // Fingers to the right of the wrist: the crop turns a quarter clockwise on screen.
        assert!((upright_rotation([0.0, 0.0], [10.0, 0.0]) - FRAC_PI_2).abs() < 1e-6);
        assert!((upright_rotation([10.0, 0.0], [0.0, 0.0]) + FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn to_image_maps_corners_through_the_rotation() {
        let r = Rect { centre: [100.0, 50.0], width: 20.0, height: 10.0, rotation: 0.0 };
        assert!(close(r.to_image(0.0, 0.0), [90.0, 45.0]));
        assert!(close(r.to_image(1.0, 1.0), [110.0, 55.0]));
        let q = Rect { rotation: FRAC_PI_2, ..r };
        // A quarter turn clockwise: the rectangle's top-left corner goes to the top-right.
        assert!(close(q.to_image(0.0, 0.0), [105.0, 40.0]));
        assert!(close(q.to_image(0.5, 0.0), [105.0, 50.0]));
    }

    #[test]
    fn transform_shifts_along_the_rotated_axis_then_squares_and_scales() {
        let r = Rect { centre: [100.0, 100.0], width: 20.0, height: 10.0, rotation: 0.0 };
        let t = r.transformed(&Transform::PALM_TO_HAND);
        assert!(close(t.centre, [100.0, 95.0]));
        assert!((t.width - 52.0).abs() < 1e-4 && (t.height - 52.0).abs() < 1e-4);
        // Rotated a quarter turn, "up" in the rectangle is +x on screen.
        let q = Rect { rotation: -FRAC_PI_2, ..r }.transformed(&Transform::PALM_TO_HAND);
        assert!(close(q.centre, [95.0, 100.0]), "{:?}", q.centre);
    }

    #[test]
    fn around_landmarks_of_an_upright_hand_is_axis_aligned() {
        // A hand drawn upright: wrist at the bottom, the partial landmarks spanning 40 x 60.
        let mut p = [[0.0f32; 2]; 21];
        for (i, q) in p.iter_mut().enumerate() {
            *q = [100.0 + (i % 5) as f32 * 10.0, 200.0 - (i / 5) as f32 * 15.0];
        }
        p[0] = [120.0, 200.0];
        p[5] = [110.0, 140.0];
        p[9] = [120.0, 140.0];
        p[13] = [130.0, 140.0];
        let r = Rect::around_landmarks(&p);
        assert!(r.rotation.abs() < 1e-6);
        let partial = [0, 1, 2, 3, 5, 6, 9, 10, 13, 14, 17, 18].map(|i| p[i]);
        let (lo, hi) = bounds(partial.into_iter());
        assert!(close(r.centre, [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0]));
        assert!((r.width - (hi[0] - lo[0])).abs() < 1e-4 && (r.height - (hi[1] - lo[1])).abs() < 1e-4);
    }
}
