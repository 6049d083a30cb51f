//! The tracker's cost beyond decoding: tracking a clip of frames already at the working size (what
//! ffmpeg delivers when asked to scale while decoding), per clip and per frame.

use super::CLIP;
use crate::frame::RgbFrame;
use crate::source::resize::Resizer;
use crate::source::{self, Input, SourceOptions};
use crate::track::{TrackerConfig, track_work_frames};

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

/// Times [`track_work_frames`] with the default config on a 640x480 video's frames decoded at the
/// working size (the decoding is not timed): the shared EgoGestAR clip `circlecc/2.mp4` when it
/// and ffmpeg are present, otherwise 90 synthetic frames (a textured background, a moving
/// skin-coloured blob). Median of 7 runs, after one warm-up.
pub fn track_timing() -> TrackTiming {
    let cfg = TrackerConfig::default();
    let original = (640, 480);
    let work = cfg.work_size(original.0, original.1);
    let frames = decoded(work).unwrap_or_else(|| synthetic(work, 90));
    let us = super::median_us(1, RUNS, |_| {
        let t = track_work_frames(&frames, original, 30.0, &cfg);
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

/// Median microseconds per frame of [`track_work_frames`] (see [`track_timing`]).
pub fn track_frame_us() -> f64 {
    track_timing().frame_us
}

fn decoded(work: (usize, usize)) -> Option<Vec<RgbFrame>> {
    let input = Input::File(CLIP.into());
    if !std::path::Path::new(CLIP).is_file() {
        return None;
    }
    let frames: Vec<RgbFrame> =
        source::decode_all(&input, &SourceOptions { size: Some(work), ..Default::default() }).ok()?;
    (frames.len() > 1).then_some(frames)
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
