//! Playing a motion without Webots: the sample controller's loop emulated on the kinematic model,
//! rendered as an animated GIF (front and side views side by side) and a PNG contact sheet.
//!
//! The emulation follows `hoap2.c`: every control step (50 ms) it takes the last of the step's
//! rows as the position target of every driven motor; a motor moves toward its target no faster
//! than 5 rad/s and stays inside its limits (Webots' position control; dynamics are not
//! simulated: the torso stays upright and the feet rest on the floor). The controller's initial
//! 50-step wait is skipped, so playback starts with the first row. One GIF frame is drawn per
//! control step (20 frames/s at 50 ms), so the animation runs at the robot's real rate.

use super::model::{Angles, JOINTS, MAX_VELOCITY};
use super::motion::Trajectory;
use crate::util::animation::{GifWriter, TRANSPARENT};
use crate::util::atomic_write;
use crate::{Error, Result};

mod beside;
mod draw;
#[cfg(test)]
mod tests;

pub use beside::{BesideVideo, render_beside_gif, write_beside_gif};
pub use draw::{Renderer, standing_fk};

/// The motor state after each control step.
#[derive(Clone, Debug, PartialEq)]
pub struct SimFrame {
    /// Time at the end of the step (s); the first frame is the initial pose at 0.
    pub time_s: f64,
    /// Motor positions (rad).
    pub angles: Angles,
}

/// Runs the controller emulation over `traj` with a control step of `control_step_s` seconds and
/// returns the initial pose plus the state after every step until the last row has been applied.
pub fn simulate(traj: &Trajectory, control_step_s: f64) -> Result<Vec<SimFrame>> {
    if traj.rows.is_empty() {
        return Err(Error::data("cannot play an empty motion (no rows)"));
    }
    if !(control_step_s.is_finite() && control_step_s >= traj.dt_s && traj.dt_s > 0.0) {
        return Err(Error::config(format!(
            "control step {control_step_s} s must be at least the row period {} s",
            traj.dt_s
        )));
    }
    let rows_per_step = (control_step_s / traj.dt_s).round().max(1.0) as usize;
    let max_step = MAX_VELOCITY * control_step_s;
    let clamp_row =
        |row: &Angles| -> Angles {
            std::array::from_fn(|i| {
                if row[i].is_finite() { JOINTS[i].clamp(row[i]) } else { JOINTS[i].clamp(0.0) }
            })
        };
    let mut q = clamp_row(&traj.rows[0]);
    let mut out = vec![SimFrame { time_s: 0.0, angles: q }];
    let n = traj.rows.len();
    let steps = (n - 1).div_ceil(rows_per_step);
    for k in 1..=steps {
        let target = clamp_row(&traj.rows[(k * rows_per_step).min(n - 1)]);
        for i in 0..q.len() {
            let d = target[i] - q[i];
            q[i] += d.clamp(-max_step, max_step);
        }
        out.push(SimFrame { time_s: k as f64 * control_step_s, angles: q });
    }
    Ok(out)
}

/// Rendering settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaybackOptions {
    /// Frame width (px), both views together.
    pub width: u32,
    /// Frame height (px).
    pub height: u32,
    /// The controller's control step (s): 0.05 as `hoap2.c`, 0.064 for its "sumo" mode.
    pub control_step_s: f64,
    /// Control steps per GIF frame (1 = one frame per step, 20 fps at 50 ms).
    pub steps_per_frame: usize,
    /// Frames on the contact sheet.
    pub sheet_frames: usize,
    /// Columns of the contact sheet.
    pub sheet_columns: usize,
}

impl Default for PlaybackOptions {
    fn default() -> Self {
        PlaybackOptions {
            width: 480,
            height: 270,
            control_step_s: 0.05,
            steps_per_frame: 1,
            sheet_frames: 12,
            sheet_columns: 4,
        }
    }
}

impl PlaybackOptions {
    fn check(&self) -> Result<()> {
        if !(160..=4096).contains(&self.width) || !(120..=4096).contains(&self.height) {
            return Err(Error::config(format!(
                "frame size {}x{} must be within 160x120 .. 4096x4096 pixels",
                self.width, self.height
            )));
        }
        if self.steps_per_frame == 0 || self.sheet_frames == 0 || self.sheet_columns == 0 {
            return Err(Error::config("steps per frame, sheet frames and sheet columns must be at least 1"));
        }
        if !(self.control_step_s.is_finite() && self.control_step_s > 0.0 && self.control_step_s <= 1.0) {
            return Err(Error::config("control step must be in (0, 1] seconds"));
        }
        Ok(())
    }
}

/// Size and frame count of an encoded animation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GifSummary {
    /// Frames in the animation.
    pub frames: usize,
    /// Encoded bytes.
    pub bytes: usize,
    /// Frame size (px).
    pub width: u32,
    /// Frame size (px).
    pub height: u32,
}

/// A 255-colour palette learned (NeuQuant) from a few frames (the 256th index is the writer's
/// [`TRANSPARENT`]), with a cache from colour to index.
struct Palette {
    nq: color_quant::NeuQuant,
    rgb: Vec<u8>,
    cache: std::collections::HashMap<u32, u8>,
}

impl Palette {
    fn learn(samples: &[u8]) -> Palette {
        let nq = color_quant::NeuQuant::new(10, 255, samples);
        let mut rgb = nq.color_map_rgb();
        rgb.resize(256 * 3, 0);
        Palette { nq, rgb, cache: std::collections::HashMap::new() }
    }

    fn index(&mut self, px: &[u8]) -> u8 {
        let key = u32::from_le_bytes([px[0], px[1], px[2], 0]);
        let nq = &self.nq;
        *self
            .cache
            .entry(key)
            .or_insert_with(|| nq.index_of(&[px[0], px[1], px[2], 255]).min(TRANSPARENT as usize - 1) as u8)
    }
}

fn frames_for(sim: &[SimFrame], every: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..sim.len()).step_by(every).collect();
    if idx.last() != Some(&(sim.len() - 1)) {
        idx.push(sim.len() - 1);
    }
    idx
}

/// Plays `traj` (emulated controller, see [`simulate`]) and encodes it as a looping GIF titled
/// `title` (by `GifWriter`: frames after the first store only the rectangle that changed).
pub fn render_gif(traj: &Trajectory, title: &str, opts: &PlaybackOptions) -> Result<(Vec<u8>, GifSummary)> {
    opts.check()?;
    let sim = simulate(traj, opts.control_step_s)?;
    let idx = frames_for(&sim, opts.steps_per_frame);
    let mut r = Renderer::new(opts.width, opts.height)?;
    let (w, h) = (opts.width as usize, opts.height as usize);
    encode_frames(idx.len(), (w, h), opts, |k, out| {
        let f = &sim[idx[k]];
        out.copy_from_slice(r.render(&f.angles, title, f.time_s));
    })
}

/// Encodes `count` RGBA frames of `w x h`, each drawn into the buffer by `draw(k, buf)`, as a
/// looping GIF at the control rate of `opts`: a palette learned from up to 8 frames spread over
/// them, then `GifWriter`'s changed-rectangle frames.
pub(crate) fn encode_frames(
    count: usize,
    (w, h): (usize, usize),
    opts: &PlaybackOptions,
    mut draw: impl FnMut(usize, &mut [u8]),
) -> Result<(Vec<u8>, GifSummary)> {
    if count == 0 {
        return Err(Error::data("cannot draw an animation of no frames"));
    }
    let mut rgba = vec![0u8; w * h * 4];
    let mut samples = Vec::with_capacity(8 * w * h * 4);
    let m = 8.min(count);
    for k in 0..m {
        draw(k * (count - 1) / (m - 1).max(1), &mut rgba);
        samples.extend_from_slice(&rgba);
    }
    let mut pal = Palette::learn(&samples);
    drop(samples);

    let delay = (opts.control_step_s * opts.steps_per_frame as f64 * 100.0).round().max(1.0) as u16;
    let mut gif = GifWriter::new("playback", w, h, &pal.rgb, delay)?;
    let mut cur = vec![0u8; w * h];
    for k in 0..count {
        draw(k, &mut rgba);
        for (c, px) in cur.iter_mut().zip(rgba.chunks_exact(4)) {
            *c = pal.index(px);
        }
        gif.frame(&cur)?;
    }
    let out = gif.finish()?;
    let summary = GifSummary { frames: count, bytes: out.len(), width: w as u32, height: h as u32 };
    Ok((out, summary))
}

/// [`render_gif`] written atomically to `path`.
pub fn write_gif(
    path: &std::path::Path,
    traj: &Trajectory,
    title: &str,
    opts: &PlaybackOptions,
) -> Result<GifSummary> {
    let (bytes, summary) = render_gif(traj, title, opts)?;
    atomic_write(path, &bytes)?;
    Ok(summary)
}

/// A grid of `opts.sheet_frames` frames spread evenly over the played motion, left to right then
/// top to bottom, each labelled with its time.
pub fn render_contact_sheet(
    traj: &Trajectory,
    title: &str,
    opts: &PlaybackOptions,
) -> Result<image::RgbaImage> {
    opts.check()?;
    let sim = simulate(traj, opts.control_step_s)?;
    let n = opts.sheet_frames.min(sim.len());
    let cols = opts.sheet_columns.min(n);
    let rows = n.div_ceil(cols);
    let (w, h) = (opts.width, opts.height);
    let mut sheet = image::RgbaImage::new(w * cols as u32, h * rows as u32);
    let mut r = Renderer::new(w, h)?;
    for k in 0..n {
        let fi = if n == 1 { 0 } else { k * (sim.len() - 1) / (n - 1) };
        let f = &sim[fi];
        let rgba = r.render(&f.angles, title, f.time_s);
        let (ox, oy) = ((k % cols) as u32 * w, (k / cols) as u32 * h);
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 4) as usize;
                sheet.put_pixel(ox + x, oy + y, image::Rgba([rgba[i], rgba[i + 1], rgba[i + 2], 255]));
            }
        }
    }
    Ok(sheet)
}

/// [`render_contact_sheet`] written atomically to `path` as PNG.
pub fn write_contact_sheet(
    path: &std::path::Path,
    traj: &Trajectory,
    title: &str,
    opts: &PlaybackOptions,
) -> Result<()> {
    let sheet = render_contact_sheet(traj, title, opts)?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    sheet
        .write_to(&mut bytes, image::ImageFormat::Png)
        .map_err(|e| Error::data(format!("PNG encoding failed: {e}")))?;
    atomic_write(path, bytes.get_ref())
}
