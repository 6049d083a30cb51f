//! The tracker's cost per frame, beyond decoding: tracking a clip of frames already at the working
//! size (what ffmpeg delivers when asked to scale while decoding), divided by its frame count.

use crate::frame::RgbFrame;
use crate::source::{self, Input, PixelFormat, SourceOptions};
use crate::track::{TrackerConfig, track_work_frames};

/// The shared EgoGestAR video the benchmark tracks when it is present.
const VIDEO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/egogestar/videos/circlecc/2.mp4");

/// Median microseconds per frame of [`track_work_frames`] with the default config, on a 640x480
/// video's frames decoded at the working size: the shared EgoGestAR clip when it and ffmpeg are
/// present, otherwise 90 synthetic frames (a textured background, a moving skin-coloured blob).
pub fn track_frame_us() -> f64 {
    let cfg = TrackerConfig::default();
    let original = (640, 480);
    let work = cfg.work_size(original.0, original.1);
    let frames = decoded(work).unwrap_or_else(|| synthetic(work, 90));
    let n = frames.len().max(1) as f64;
    super::median_us(1, 5, |_| {
        let t = track_work_frames(&frames, original, 30.0, &cfg);
        std::hint::black_box(&t);
    }) / n
}

fn decoded(work: (usize, usize)) -> Option<Vec<RgbFrame>> {
    let input = Input::File(VIDEO.into());
    if !std::path::Path::new(VIDEO).is_file() {
        return None;
    }
    let mut src = source::open(&input, &SourceOptions { size: Some(work), format: PixelFormat::Rgb }).ok()?;
    let mut frames = Vec::new();
    loop {
        let mut f = RgbFrame::new(work.0, work.1);
        match src.read_rgb(&mut f) {
            Ok(true) => frames.push(f),
            Ok(false) => break,
            Err(_) => return None,
        }
    }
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
