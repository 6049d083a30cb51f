//! Imitation end to end: a gesture -> retargeted clip -> 1 ms rows -> validated -> Webots motion
//! file and rendered playback. What `mudra mimic` and `recognize --mimic DIR` call.

use super::motion::{ClampReport, Trajectory, Violation};
use super::playback::{GifSummary, PlaybackOptions, write_contact_sheet, write_gif};
use super::retarget::{ClampNote, RetargetOptions, retarget};
use super::webots::{MotionFile, ROW_PERIOD_S};
use super::{model::driven_joints, motion::Tolerance};
use crate::lexicon::{Gesture, Lexicon};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Imitation settings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImitateOptions {
    /// Retargeting.
    pub retarget: RetargetOptions,
    /// Rendering.
    pub playback: PlaybackOptions,
    /// Clamp the sampled rows into the position and velocity limits instead of failing on a
    /// violation.
    pub clamp: bool,
}

/// A gesture ready for the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Imitation {
    /// Gesture name.
    pub name: String,
    /// The encoded motion file (1 ms rows).
    pub file: MotionFile,
    /// The rows as played (decoded from the pulses, so exactly what Webots gets).
    pub trajectory: Trajectory,
    /// Retargeted angles that were clamped into the limits.
    pub clamped_keyframes: Vec<ClampNote>,
    /// What clamping the rows changed (zero unless [`ImitateOptions::clamp`]).
    pub clamped_rows: ClampReport,
    /// Segments slowed down for the velocity limit.
    pub slowed_segments: usize,
    /// Clip duration over the gesture's planned duration.
    pub time_scale: f64,
}

/// Retargets, samples at 1 ms, validates (or clamps, if asked) and encodes `gesture`.
/// Errors list the violations when the rows break a limit and clamping was not asked for.
pub fn imitate(gesture: &Gesture, opts: &ImitateOptions) -> Result<Imitation> {
    let rt = retarget(gesture, &opts.retarget)?;
    let mut rows = rt.clip.sample_rows(ROW_PERIOD_S)?;
    let clamped_rows = if opts.clamp { rows.clamp() } else { ClampReport::default() };
    let violations = rows.validate(Tolerance::EXACT);
    if !violations.is_empty() {
        return Err(violation_error(&gesture.name, &violations));
    }
    let file = MotionFile::from_trajectory(&rows)?;
    let trajectory = file.to_trajectory();
    // Pulse rounding must not push a row past a limit; checked on what Webots will read.
    let violations = trajectory.violations(&driven_joints(), Tolerance::pulses(trajectory.dt_s));
    if !violations.is_empty() {
        return Err(violation_error(&gesture.name, &violations));
    }
    Ok(Imitation {
        name: gesture.name.clone(),
        file,
        trajectory,
        clamped_keyframes: rt.clamped,
        clamped_rows,
        slowed_segments: rt.slowed_segments,
        time_scale: rt.time_scale,
    })
}

fn violation_error(name: &str, v: &[Violation]) -> Error {
    let first: Vec<String> = v.iter().take(5).map(|v| v.to_string()).collect();
    Error::data(format!(
        "motion for {name} breaks the HOAP-2 limits {} times (use --clamp to clamp): {}",
        v.len(),
        first.join("; ")
    ))
}

/// The files [`mimic_to_dir`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct MimicOutput {
    /// The Webots motion file.
    pub csv: PathBuf,
    /// The animation.
    pub gif: PathBuf,
    /// Its size.
    pub gif_summary: GifSummary,
    /// Rows in the motion file.
    pub rows: usize,
}

/// Writes `DIR/<GESTURE>.csv` (Webots motion file) and `DIR/<GESTURE>.gif` (playback) for
/// `gesture`, creating `dir` if needed. The gesture name becomes the file name, so names with a
/// path separator are refused.
pub fn mimic_to_dir(gesture: &Gesture, dir: &Path, opts: &ImitateOptions) -> Result<MimicOutput> {
    let name = &gesture.name;
    if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
        return Err(Error::data(format!("gesture name {name:?} cannot be used as a file name")));
    }
    let im = imitate(gesture, opts)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let csv = dir.join(format!("{name}.csv"));
    let gif = dir.join(format!("{name}.gif"));
    im.file.write(&csv)?;
    let gif_summary = write_gif(&gif, &im.trajectory, name, &opts.playback)?;
    Ok(MimicOutput { csv, gif, gif_summary, rows: im.file.rows.len() })
}

/// What the robot did with a recognised gesture.
#[derive(Clone, Debug, PartialEq)]
pub enum Mimicked {
    /// It imitated the gesture: the files written.
    Moved(MimicOutput),
    /// The label names no gesture of the lexicon (a taught gesture): no motion.
    NotInLexicon(String),
    /// The gesture was unknown: the robot does not move.
    Unknown,
}

/// The step from a recognised label (`None`: unknown gesture) through `lexicon` to the HOAP-2:
/// writes `DIR/<GESTURE>.csv` and `.gif` ([`mimic_to_dir`]) when the label is a lexicon gesture.
pub fn mimic_recognised(
    label: Option<&str>,
    lexicon: &Lexicon,
    dir: &Path,
    opts: &ImitateOptions,
) -> Result<Mimicked> {
    let Some(label) = label else { return Ok(Mimicked::Unknown) };
    match lexicon.get(label) {
        Some(g) => Ok(Mimicked::Moved(mimic_to_dir(g, dir, opts)?)),
        None => Ok(Mimicked::NotInLexicon(label.to_string())),
    }
}

/// Writes the contact sheet of an imitation to `path` (PNG).
pub fn write_sheet(im: &Imitation, path: &Path, opts: &PlaybackOptions) -> Result<()> {
    write_contact_sheet(path, &im.trajectory, &im.name, opts)
}
