//! The person and the robot side by side: each control step of the played motion drawn beside
//! the video frame the robot was copying at that moment, so that one can see whether the robot
//! moves as the person did.

use super::{GifSummary, PlaybackOptions, Renderer, encode_frames, simulate};
use crate::frame::RgbFrame;
use crate::robot::motion::Trajectory;
use crate::source::resize::Resizer;
use crate::util::atomic_write;
use crate::{Error, Result};

/// The video the robot copied.
#[derive(Clone, Copy, Debug)]
pub struct BesideVideo<'a> {
    /// Its frames, all of one size.
    pub frames: &'a [RgbFrame],
    /// Its frame rate.
    pub fps: f64,
    /// Time of its first frame on the motion's clock (s).
    pub start_s: f64,
}

/// Plays `traj` as [`super::render_gif`] does, each frame with the video frame of the same
/// moment on its left (scaled to the animation's height; the first and last frames are held
/// before and after the video).
pub fn render_beside_gif(
    video: BesideVideo<'_>,
    traj: &Trajectory,
    title: &str,
    opts: &PlaybackOptions,
) -> Result<(Vec<u8>, GifSummary)> {
    opts.check()?;
    let first =
        video.frames.first().ok_or_else(|| Error::data("no video frames to draw beside the robot"))?;
    if video.frames.iter().any(|f| (f.width, f.height) != (first.width, first.height)) {
        return Err(Error::data("the video's frames differ in size"));
    }
    if !(video.fps.is_finite() && video.fps > 0.0) {
        return Err(Error::config(format!("video frame rate {} must be a positive number", video.fps)));
    }
    let sim = simulate(traj, opts.control_step_s)?;
    let h = opts.height as usize;
    let pw = ((first.width * h) as f64 / first.height as f64).round().max(2.0) as usize;
    let (rw, width) = (opts.width as usize, pw + opts.width as usize);
    let mut robot = Renderer::new(opts.width, opts.height)?;
    let mut resizer = Resizer::new((first.width, first.height), (pw, h), 3);
    let mut person = vec![0u8; pw * h * 3];
    let n = video.frames.len();
    encode_frames(sim.len(), (width, h), opts, |k, out| {
        let f = &sim[k];
        let i = ((f.time_s - video.start_s) * video.fps).round().clamp(0.0, (n - 1) as f64) as usize;
        resizer.resize(&video.frames[i].data, &mut person);
        let r = robot.render(&f.angles, title, f.time_s);
        for y in 0..h {
            let row = &mut out[y * width * 4..(y + 1) * width * 4];
            for x in 0..pw {
                let p = &person[(y * pw + x) * 3..][..3];
                row[x * 4..x * 4 + 4].copy_from_slice(&[p[0], p[1], p[2], 255]);
            }
            row[pw * 4..].copy_from_slice(&r[y * rw * 4..(y + 1) * rw * 4]);
        }
    })
}

/// [`render_beside_gif`] written atomically to `path`.
pub fn write_beside_gif(
    path: &std::path::Path,
    video: BesideVideo<'_>,
    traj: &Trajectory,
    title: &str,
    opts: &PlaybackOptions,
) -> Result<GifSummary> {
    let (bytes, summary) = render_beside_gif(video, traj, title, opts)?;
    atomic_write(path, &bytes)?;
    Ok(summary)
}
