//! A whole clip through the holistic tracker, as the [`Track`] every tracker gives: the body and
//! both hands in [`Track::body`], and the single-hand fields (fingertip path, landmarks, shape)
//! from the hand that moves most, so that what was built for one hand reads a signer's
//! dominant hand.

use super::pose_landmarks::Pose;
use super::{HolisticFrame, HolisticTracker, PoseStage};
use crate::frame::RgbFrame;
use crate::track::body::Side;
use crate::track::learned::clip::{assemble, frame_track, same_size};
use crate::track::{Track, TrackerConfig};
use crate::{Error, Result};

/// Tracks `frames` (full resolution, RGB) from a fresh start. `cfg` gives
/// `holistic_pose_stride` and, as for the learned tracker, `min_path_frames`,
/// `tip_width_depth` and `despike_landmark_path`.
///
/// The poses are tracked on a thread of their own, a stride or so ahead of the hands, which
/// follow on the calling thread: the hands of a frame need its pose, never the other way round,
/// so the two stages overlap and the track is the one a single thread gives.
pub fn track_frames(
    tracker: &mut HolisticTracker,
    frames: &[RgbFrame],
    fps: f64,
    cfg: &TrackerConfig,
) -> Result<Track> {
    if frames.is_empty() {
        return Err(Error::data("holistic tracker: no frames to track"));
    }
    tracker.reset();
    let mut size = None;
    for (i, f) in frames.iter().enumerate() {
        same_size(&mut size, f, i, "holistic")?;
    }
    let size = size.unwrap_or((frames[0].width, frames[0].height));
    let stride = cfg.holistic_pose_stride.max(1);
    let (body, hands) = tracker.stages();
    let found = std::thread::scope(|s| -> Result<Vec<HolisticFrame>> {
        // Bounded: the pose stage runs at most a few strides ahead.
        let (send, receive) = std::sync::mpsc::sync_channel::<Option<Pose>>(4 * stride);
        let posing = s.spawn(move || poses(body, frames, stride, |pose| send.send(pose).is_ok()));
        let mut found = Vec::with_capacity(frames.len());
        for (f, pose) in frames.iter().zip(receive.iter()) {
            match hands.hands_with(f, pose.as_ref(), true) {
                Ok(h) => found.push(h),
                // Dropping the receiver stops the pose stage at its next frame.
                Err(e) => return Err(e),
            }
        }
        drop(receive);
        posing.join().map_err(|_| Error::data("holistic tracker: the pose stage panicked"))??;
        Ok(found)
    })?;
    if found.len() != frames.len() {
        return Err(Error::data("holistic tracker: the pose stage stopped before the clip's end"));
    }
    tracker.reset();
    Ok(assemble_track(found, size, fps, cfg))
}

/// The pose in every frame, in order, to `emit` (which answers false to stop): tracked by the
/// pose model on every `stride`-th frame (and the last), the frames between on the straight
/// line between their neighbours' poses, or, next to a frame without a body, by the pose model
/// in the crop its neighbour's pose places.
fn poses(
    stage: &mut PoseStage,
    frames: &[RgbFrame],
    stride: usize,
    mut emit: impl FnMut(Option<Pose>) -> bool,
) -> Result<()> {
    let n = frames.len();
    let last = (!(n - 1).is_multiple_of(stride)).then_some(n - 1);
    let keys: Vec<usize> = (0..n).step_by(stride).chain(last).collect();
    let mut before = stage.pose_in(&frames[keys[0]])?;
    if !emit(before.clone()) {
        return Ok(());
    }
    for pair in keys.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let after = stage.pose_in(&frames[b])?;
        for (i, frame) in frames.iter().enumerate().take(b).skip(a + 1) {
            let pose = match (&before, &after) {
                (Some(pa), Some(pb)) => Some(pa.lerp(pb, (i - a) as f32 / (b - a) as f32)),
                (Some(near), None) | (None, Some(near)) => stage.pose_near(frame, near)?,
                (None, None) => None,
            };
            if !emit(pose) {
                return Ok(());
            }
        }
        if !emit(after.clone()) {
            return Ok(());
        }
        before = after;
    }
    Ok(())
}

/// The track of a clip from what the tracker found in each frame.
pub(crate) fn assemble_track(
    found: Vec<HolisticFrame>,
    size: (usize, usize),
    fps: f64,
    cfg: &TrackerConfig,
) -> Track {
    let side = dominant_side(&found);
    let out = found
        .iter()
        .map(|f| side.and_then(|s| f.hand(s)).map(|h| frame_track(h, size, cfg.tip_width_depth)))
        .collect();
    let mut track = assemble(out, size, fps, cfg);
    if cfg.despike_landmark_path {
        crate::track::path::despike(&mut track.path_points);
    }
    track.body = found.into_iter().map(|f| f.body).collect();
    track
}

/// The hand that moves most over `frames` (the summed motion of its wrist between consecutive
/// frames where it was found), or the one found more often when neither moves; `None` when no
/// hand was found.
pub fn dominant_side(frames: &[HolisticFrame]) -> Option<Side> {
    let score = |side: Side| {
        let mut motion = 0.0f64;
        let mut seen = 0usize;
        let mut last: Option<[f32; 2]> = None;
        for f in frames {
            let wrist = f.hand(side).map(|h| h.points[0]);
            if let (Some(a), Some(b)) = (last, wrist) {
                motion += (a[0] - b[0]).hypot(a[1] - b[1]) as f64;
            }
            seen += wrist.is_some() as usize;
            last = wrist;
        }
        (motion, seen)
    };
    let (left, right) = (score(Side::Left), score(Side::Right));
    match (left.1, right.1) {
        (0, 0) => None,
        _ if (left.0, left.1) >= (right.0, right.1) => Some(Side::Left),
        _ => Some(Side::Right),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::learned::Hand;
    use crate::track::learned::rect::Rect;

    fn hand(x: f32) -> Hand {
        Hand {
            points: [[x, 100.0]; 21],
            depth: [0.0; 21],
            world: [[0.0; 3]; 21],
            presence: 0.9,
            right_handedness: 0.5,
            rect: Rect { centre: [x, 100.0], width: 50.0, height: 50.0, rotation: 0.0 },
        }
    }

    #[test]
    fn the_dominant_hand_is_the_one_that_moves_most() {
        let frames: Vec<HolisticFrame> = (0..5)
            .map(|i| HolisticFrame {
                hands: [Some(hand(10.0)), Some(hand(100.0 + 10.0 * i as f32))],
                ..Default::default()
            })
            .collect();
        assert_eq!(dominant_side(&frames), Some(Side::Right));
        assert_eq!(dominant_side(&frames[..1]), Some(Side::Left), "no motion: a tie, left first");
        assert_eq!(dominant_side(&[HolisticFrame::default()]), None);
        let track = assemble_track(frames, (640, 480), 30.0, &TrackerConfig::default());
        assert_eq!(track.body.len(), 5);
        assert_eq!(track.path_points.len(), 5);
        assert_eq!(track.path_points[4], [140.0, 100.0]);
    }
}
