//! The tracker's cost beyond decoding: tracking a clip of frames already at the working size (what
//! ffmpeg delivers when asked to scale while decoding), per clip and per frame.

use super::CLIP;
use crate::frame::RgbFrame;
use crate::source::resize::Resizer;
use crate::source::{self, Input, SourceOptions};
use crate::track::{TrackerConfig, track_work_frames};
use crate::{Error, Result};

/// Runs per figure (median reported).
const RUNS: usize = 7;

/// The tracker's cost on one clip.
#[derive(Clone, Copy, Debug)]
pub struct TrackTiming {
    /// Frames of the clip tracked.
    pub frames: usize,
    /// Median milliseconds to track the whole clip.
    pub gesture_ms: f64,
    /// `gesture_ms` per frame, in microseconds.
    pub frame_us: f64,
}

impl TrackTiming {
    /// The share of one core that tracking a 30 fps stream at this cost takes
    /// (`frame_us / 33333`).
    pub fn core_share_30fps(&self) -> f64 {
        self.frame_us / (1e6 / 30.0)
    }
}

/// Times [`track_work_frames`] with the default config on the bench clip [`CLIP`]
/// (`circlecc/2.mp4`, 640x480) decoded at the working size (the decoding is not timed). Median
/// of 7 runs, after one warm-up. An error says why the clip could not be had (absent, or ffmpeg
/// missing or failing): the clip's figures are then left out, never replaced by others.
pub fn track_timing() -> Result<TrackTiming> {
    let cfg = TrackerConfig::default();
    let original = (640, 480);
    Ok(time_frames(&decoded(cfg.work_size(original.0, original.1))?, original, &cfg))
}

/// The same timing on 90 synthetic frames at the working size (a textured background, a moving
/// skin-coloured blob), for a machine without the bench clip. Its figures are not the clip's:
/// `mudra bench` names them `*_synthetic`.
pub fn synthetic_track_timing() -> TrackTiming {
    let cfg = TrackerConfig::default();
    let original = (640, 480);
    time_frames(&synthetic(cfg.work_size(original.0, original.1), 90), original, &cfg)
}

fn time_frames(frames: &[RgbFrame], original: (usize, usize), cfg: &TrackerConfig) -> TrackTiming {
    let us = super::median_us(1, RUNS, |_| {
        let t = track_work_frames(frames, original, 30.0, cfg);
        std::hint::black_box(&t);
    });
    let n = frames.len().max(1);
    TrackTiming { frames: n, gesture_ms: us / 1e3, frame_us: us / n as f64 }
}

/// Median microseconds to shrink one 640x480 frame to the tracker's working size (the hybrid
/// does this on every frame for its classical watch; ffmpeg does it while decoding for the
/// classical tracker alone).
pub fn resize_frame_us() -> f64 {
    let original = (640, 480);
    let work = TrackerConfig::default().work_size(original.0, original.1);
    let frame: Vec<u8> = (0..3 * original.0 * original.1).map(|i| (i * 7919 % 256) as u8).collect();
    let mut out = vec![0; 3 * work.0 * work.1];
    let mut resizer = Resizer::new(original, work, 3);
    super::median_us(3, 15, |_| {
        for _ in 0..20 {
            resizer.resize(&frame, &mut out);
        }
        std::hint::black_box(&out);
    }) / 20.0
}

/// Median microseconds per frame of [`track_work_frames`] on the bench clip (see
/// [`track_timing`]).
pub fn track_frame_us() -> Result<f64> {
    Ok(track_timing()?.frame_us)
}

fn decoded(work: (usize, usize)) -> Result<Vec<RgbFrame>> {
    if !std::path::Path::new(CLIP).is_file() {
        return Err(Error::input(CLIP, "is absent (the shared EgoGestAR videos beside the repository)"));
    }
    let frames: Vec<RgbFrame> = source::decode_all(
        &Input::File(CLIP.into()),
        &SourceOptions { size: Some(work), ..Default::default() },
    )?;
    if frames.len() < 2 {
        return Err(Error::input(CLIP, "decoded to fewer than two frames: give the shared clip back"));
    }
    Ok(frames)
}

fn synthetic((w, h): (usize, usize), n: usize) -> Vec<RgbFrame> {
    (0..n)
        .map(|i| {
            let mut f = RgbFrame::new(w, h);
            let (cx, cy) = (w as f64 * (0.3 + 0.4 * i as f64 / n as f64), h as f64 * 0.4);
            for y in 0..h {
                for x in 0..w {
                    let k = 3 * (y * w + x);
                    let v = ((x * 7 + y * 13) % 64) as u8;
                    f.data[k..k + 3].copy_from_slice(&[60 + v, 90, 140 - v]);
                    let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                    if (dx * dx / 25.0 + dy * dy / 400.0 <= 1.0) || (dy > 0.0 && dx.abs() < 10.0) {
                        f.data[k..k + 3].copy_from_slice(&[205, 150, 120]);
                    }
                }
            }
            f
        })
        .collect()
}
