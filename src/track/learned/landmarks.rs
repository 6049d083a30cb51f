//! The hand landmark model: MediaPipe's `hand_landmark_full` or `_lite` on the rotated hand crop, its 21
//! landmarks mapped back to image pixels.

use std::path::Path;

use super::crop::{Border, crop_into};
use super::engine::Engine;
use super::rect::Rect;
use crate::frame::RgbFrame;
use crate::{Error, Result};

/// Input side of the landmark model, pixels.
pub const LANDMARK_INPUT: usize = 224;
/// The number of hand landmarks (0 the wrist, 4 the thumb tip, 8 the index fingertip, ...).
pub const NUM_LANDMARKS: usize = 21;
/// The index fingertip.
pub const INDEX_TIP: usize = 8;
/// MediaPipe's scale of the depth coordinate (`normalize_z`).
const NORMALIZE_Z: f32 = 0.4;

/// One hand as the landmark model sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct Hand {
    /// The 21 landmarks `[x, y]` in image pixels.
    pub points: [[f32; 2]; NUM_LANDMARKS],
    /// Relative depth of each landmark, in the crop's width (smaller is nearer the camera; the wrist
    /// is near 0).
    pub depth: [f32; NUM_LANDMARKS],
    /// The 21 world landmarks `[x, y, z]`: metres about the hand's centre, turned from the
    /// crop's axes into the image's (x right, y down, z away from the camera), as MediaPipe's
    /// `WorldLandmarkProjectionCalculator` turns them.
    pub world: [[f32; 3]; NUM_LANDMARKS],
    /// The model's confidence that a hand is in the crop (0..1).
    pub presence: f32,
    /// The model's score that this is a right hand, as a mirrored (selfie) image shows it (0..1).
    pub right_handedness: f32,
    /// The crop the landmarks were found in.
    pub rect: Rect,
}

/// The raw outputs of the landmark model.
#[derive(Clone, Debug, PartialEq)]
pub struct RawLandmarks {
    /// 21 x (x, y, z) in crop pixels (0..224).
    pub landmarks: Vec<f32>,
    /// Hand presence (already a probability).
    pub presence: f32,
    /// Handedness (already a probability).
    pub handedness: f32,
    /// 21 x (x, y, z) world landmarks, metres about the hand's centre.
    pub world: Vec<f32>,
}

/// The landmark model, planned once.
#[derive(Debug)]
pub struct LandmarkModel {
    engine: Engine,
    input: Vec<f32>,
}

impl LandmarkModel {
    /// Loads `hand_landmark_full.tflite` or `hand_landmark_lite.tflite` (the same input and outputs).
    pub fn load(path: &Path) -> Result<LandmarkModel> {
        Ok(LandmarkModel {
            engine: Engine::load(path, &[1, 3, LANDMARK_INPUT, LANDMARK_INPUT])?,
            input: Vec::new(),
        })
    }

    /// The raw outputs for an input tensor (`3 x 224 x 224`, planar RGB in 0..1).
    pub fn infer(&mut self, input: &[f32]) -> Result<RawLandmarks> {
        let mut out = self.engine.run(input)?.into_iter();
        let n = 3 * NUM_LANDMARKS;
        match (out.next(), out.next(), out.next(), out.next()) {
            (Some(landmarks), Some(p), Some(h), Some(world))
                if landmarks.len() == n && p.len() == 1 && h.len() == 1 && world.len() == n =>
            {
                Ok(RawLandmarks { landmarks, presence: p[0], handedness: h[0], world })
            }
            _ => Err(Error::data("landmark model: unexpected outputs (not 63 + 1 + 1 + 63 values)")),
        }
    }

    /// The hand in `rect` of `frame`.
    pub fn run(&mut self, frame: &RgbFrame, rect: &Rect) -> Result<Hand> {
        let mut input = std::mem::take(&mut self.input);
        crop_into(frame, rect, LANDMARK_INPUT, Border::Replicate, &mut input);
        let raw = self.infer(&input);
        self.input = input;
        let raw = raw?;
        let size = LANDMARK_INPUT as f32;
        let mut points = [[0.0; 2]; NUM_LANDMARKS];
        let mut depth = [0.0; NUM_LANDMARKS];
        for (i, (p, z)) in points.iter_mut().zip(depth.iter_mut()).enumerate() {
            let l = &raw.landmarks[3 * i..3 * i + 3];
            *p = rect.to_image(l[0] / size, l[1] / size);
            *z = l[2] / size / NORMALIZE_Z;
        }
        let world = world_in_image(&raw.world, rect.rotation);
        Ok(Hand {
            points,
            depth,
            world,
            presence: raw.presence,
            right_handedness: raw.handedness,
            rect: *rect,
        })
    }
}

/// The model's world landmarks (`21 x (x, y, z)`, in the crop's axes) turned by the crop's
/// `rotation` into the image's axes; depth is left as it is.
pub fn world_in_image(raw: &[f32], rotation: f32) -> [[f32; 3]; NUM_LANDMARKS] {
    let (sin, cos) = rotation.sin_cos();
    let mut world = [[0.0; 3]; NUM_LANDMARKS];
    for (w, l) in world.iter_mut().zip(raw.chunks_exact(3)) {
        *w = [l[0] * cos - l[1] * sin, l[0] * sin + l[1] * cos, l[2]];
    }
    world
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_landmarks_turn_with_the_crop_as_its_pixels_do() {
        // A crop turned a quarter turn: its x axis is the image's y axis, as in Rect::to_image.
        let rect =
            Rect { centre: [0.0, 0.0], width: 2.0, height: 2.0, rotation: std::f32::consts::FRAC_PI_2 };
        let along_x = rect.to_image(1.0, 0.5);
        let mut raw = vec![0.0f32; 63];
        raw[0] = 0.05;
        raw[5] = 0.02;
        let w = world_in_image(&raw, rect.rotation);
        assert!((w[0][0] / 0.05 - along_x[0]).abs() < 1e-6 && (w[0][1] / 0.05 - along_x[1]).abs() < 1e-6);
        assert!(w[0][1] > 0.0499 && w[1][2] == 0.02);
    }
}
