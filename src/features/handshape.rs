//! Hand-shape features from the 21 hand landmarks: the hand's shape in each sampled frame
//! ([`HandShape`]: which fingers are extended, how each joint bends, how far the fingers
//! spread) and, for signs, where shape is half the meaning, the palm's orientation and path.

use serde::{Deserialize, Serialize};

use crate::preprocess::temporal::sample_indices;
use crate::sequence::Sequence;
use crate::track::hand_shape::{HandShape, palm_axes};
use crate::track::{FrameTrack, Track};
use crate::{Error, Result};

/// Values per frame of the shape alone: 5 extensions, 15 joint bends, 4 spreads.
pub const SHAPE_DIM: usize = 24;

/// Values per frame added by the orientation and path: the palm's normal (3), the hand's
/// direction from the wrist to the middle finger's base (3), the palm centre's position (2).
pub const POSE_DIM: usize = 8;

/// The hand-shape feature stage of a tracked video: one row per sampled frame with landmarks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandShapeFeature {
    /// Frames kept, equally spaced over the frames whose landmarks were read
    /// (`round(i (F - 1) / (N - 1))`; default 16).
    #[serde(default = "default_frames")]
    pub frames: usize,
    /// Adds the palm's orientation and the palm centre's path ([`POSE_DIM`] values a row): what
    /// a sign's movement and place add to its hand shape.
    #[serde(default)]
    pub pose: bool,
}

fn default_frames() -> usize {
    16
}

/// Most frames a hand-shape sequence may keep (a bound on what a model file can ask for).
pub const MAX_FRAMES: usize = 1024;

impl Default for HandShapeFeature {
    fn default() -> Self {
        HandShapeFeature { frames: default_frames(), pose: false }
    }
}

impl HandShapeFeature {
    /// `handshape`, or `handshape-pose` with the orientation and path.
    pub fn name(&self) -> &'static str {
        if self.pose { "handshape-pose" } else { "handshape" }
    }

    /// Checks the number of frames.
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_FRAMES).contains(&self.frames) {
            return Err(Error::config(format!(
                "{}: frames must be 1 to {MAX_FRAMES} (got {}; 16 is usual)",
                self.name(),
                self.frames
            )));
        }
        Ok(())
    }

    /// Values per row.
    pub fn dim(&self) -> usize {
        SHAPE_DIM + if self.pose { POSE_DIM } else { 0 }
    }

    /// The feature sequence of a track: the frames of its kept path where the landmark model
    /// ran and gave a readable shape, `frames` of them equally spaced.
    pub fn apply(&self, track: &Track) -> Result<Sequence> {
        self.validate()?;
        let read: Vec<(&FrameTrack, HandShape)> = track
            .frames
            .iter()
            .filter(|f| f.in_path)
            .filter_map(|f| HandShape::of(&f.world).map(|s| (f, s)))
            .collect();
        if read.is_empty() {
            return Err(Error::data(
                "no frame of the tracked hand has its 21 landmarks (the hand models found no hand \
                 long enough here, or the classical tracker ran): hand-shape features need the \
                 learned or hybrid tracker (--tracker learned) and a hand the palm detector finds",
            ));
        }
        let picked = sample_indices(read.len(), self.frames);
        // The palm centre's path, centred on its mean and in units of the hand's median size
        // (wrist to middle-finger base), so that it reads the same at any distance.
        let centres: Vec<[f64; 2]> = read.iter().map(|(f, _)| palm_centre(&f.landmarks)).collect();
        let mut sizes: Vec<f64> = read.iter().map(|(f, _)| palm_size(&f.landmarks)).collect();
        sizes.sort_by(f64::total_cmp);
        let size = sizes[sizes.len() / 2].max(1.0);
        let n = centres.len() as f64;
        let mean = [0, 1].map(|k| centres.iter().map(|c| c[k]).sum::<f64>() / n);
        let mut data = Vec::with_capacity(self.frames * self.dim());
        for &i in &picked {
            let (f, shape) = &read[i];
            data.extend(shape.values());
            if self.pose {
                let (normal, direction) = palm_axes(&f.world).unwrap_or(([0.0; 3], [0.0; 3]));
                data.extend(normal);
                data.extend(direction);
                data.extend([0, 1].map(|k| (centres[i][k] - mean[k]) / size));
            }
        }
        Sequence::from_vec(self.dim(), data)
    }
}

/// The mean of the wrist and the four finger bases (image pixels), or the origin without
/// landmarks.
fn palm_centre(points: &[[f32; 2]]) -> [f64; 2] {
    if points.len() != 21 {
        return [0.0, 0.0];
    }
    let idx = [0, 5, 9, 13, 17];
    [0, 1].map(|k| idx.iter().map(|&i| points[i][k] as f64).sum::<f64>() / idx.len() as f64)
}

/// Wrist to the middle finger's base, image pixels.
fn palm_size(points: &[[f32; 2]]) -> f64 {
    if points.len() != 21 {
        return 0.0;
    }
    ((points[9][0] - points[0][0]) as f64).hypot((points[9][1] - points[0][1]) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::FrameTrack;
    use crate::track::hand_shape::tests::{frame, hand, track_of};

    #[test]
    fn a_track_gives_one_row_per_sampled_frame_with_landmarks() {
        let open = hand([[0.0; 3]; 5]);
        let fist = hand([[1.4, 1.2, 0.6]; 5]);
        let mut frames = vec![frame(open.clone(), [100.0, 100.0]), FrameTrack::none()];
        frames.extend((0..5).map(|k| frame(fist.clone(), [100.0 + 10.0 * k as f32, 100.0])));
        let track = track_of(frames);
        let shape = HandShapeFeature { frames: 3, pose: false }.apply(&track).unwrap();
        assert_eq!((shape.len(), shape.dim()), (3, SHAPE_DIM));
        assert!((shape.row(0)[0] - 1.0).abs() < 1e-6, "the open hand first");
        assert!(shape.row(2)[1] < 0.7, "the fist last");
        let pose = HandShapeFeature { frames: 6, pose: true }.apply(&track).unwrap();
        assert_eq!(pose.dim(), SHAPE_DIM + POSE_DIM);
        // The palm's path: centred, in palm sizes, moving right.
        let x: Vec<f64> = pose.rows().map(|r| r[SHAPE_DIM + 6]).collect();
        assert!(x.windows(2).all(|w| w[1] >= w[0]), "{x:?}");
        assert!(x.iter().sum::<f64>().abs() < 1e-9);
        assert!(pose.rows().flatten().all(|v| v.is_finite()));
    }

    #[test]
    fn a_track_without_landmarks_is_refused_with_the_cure() {
        let track = track_of(vec![FrameTrack { in_path: true, ..FrameTrack::none() }; 4]);
        let err = HandShapeFeature::default().apply(&track).unwrap_err().to_string();
        assert!(err.contains("--tracker learned"), "{err}");
        assert!(HandShapeFeature { frames: 0, pose: false }.validate().is_err());
    }
}
