//! Imitation end to end: a gesture -> retargeted clip -> 1 ms rows -> validated -> Webots motion
//! file and rendered playback. What `mudra mimic` and `recognize --mimic DIR` call. A gesture the
//! lexicon lacks but whose fingertip path was seen goes the same way through [`imitate_traced`].

use super::ik::{TraceOptions, trace};
use super::motion::{ClampReport, Trajectory, Violation};
use super::playback::{GifSummary, PlaybackOptions, write_contact_sheet, write_gif};
use super::retarget::{ClampNote, RetargetOptions, Retargeted, retarget};
use super::webots::{MotionFile, ROW_PERIOD_S};
use super::{model::driven_joints, motion::Tolerance};
use crate::lexicon::Gesture;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Imitation settings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImitateOptions {
    /// Retargeting (also the timing of traced paths).
    pub retarget: RetargetOptions,
    /// Tracing a fingertip path ([`imitate_traced`]).
    pub trace: TraceOptions,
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
    imitate_retargeted(&gesture.name, rt, opts)
}

/// The right hand tracing a seen fingertip path (`super::ik::trace`: normalised image points,
/// x right, y down, one every `1 / fps` s), sampled, validated and encoded as [`imitate`] does
/// for a lexicon gesture. Errors on a path too short or broken to trace.
pub fn imitate_traced(name: &str, points: &[[f64; 2]], fps: f64, opts: &ImitateOptions) -> Result<Imitation> {
    let traced = trace(name, points, fps, &opts.trace, &opts.retarget)?;
    imitate_retargeted(name, traced.retargeted, opts)
}

/// A copied movement ([`super::copy::copy_bodies`]) sampled, validated and encoded as
/// [`imitate`] does for a lexicon gesture.
pub fn imitate_copied(name: &str, rt: Retargeted, opts: &ImitateOptions) -> Result<Imitation> {
    imitate_retargeted(name, rt, opts)
}

fn imitate_retargeted(name: &str, rt: Retargeted, opts: &ImitateOptions) -> Result<Imitation> {
    let mut rows = rt.clip.sample_rows(ROW_PERIOD_S)?;
    let clamped_rows = if opts.clamp { rows.clamp() } else { ClampReport::default() };
    let violations = rows.validate(Tolerance::EXACT);
    if !violations.is_empty() {
        return Err(violation_error(name, &violations));
    }
    let file = MotionFile::from_trajectory(&rows)?;
    let trajectory = file.to_trajectory();
    // Pulse rounding must not push a row past a limit; checked on what Webots will read.
    let violations = trajectory.violations(&driven_joints(), Tolerance::pulses(trajectory.dt_s));
    if !violations.is_empty() {
        return Err(violation_error(name, &violations));
    }
    Ok(Imitation {
        name: name.to_string(),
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
    check_file_name(&gesture.name)?;
    write_to_dir(&imitate(gesture, opts)?, dir, opts)
}

pub(crate) fn check_file_name(name: &str) -> Result<()> {
    if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
        return Err(Error::data(format!("gesture name {name:?} cannot be used as a file name")));
    }
    Ok(())
}

/// Writes `im` as `DIR/<NAME>.csv` and `DIR/<NAME>.gif`, creating `dir` if needed.
pub(crate) fn write_to_dir(im: &Imitation, dir: &Path, opts: &ImitateOptions) -> Result<MimicOutput> {
    let name = &im.name;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let csv = dir.join(format!("{name}.csv"));
    let gif = dir.join(format!("{name}.gif"));
    im.file.write(&csv)?;
    let gif_summary = write_gif(&gif, &im.trajectory, name, &opts.playback)?;
    Ok(MimicOutput { csv, gif, gif_summary, rows: im.file.rows.len() })
}

/// Writes the contact sheet of an imitation to `path` (PNG).
pub fn write_sheet(im: &Imitation, path: &Path, opts: &PlaybackOptions) -> Result<()> {
    write_contact_sheet(path, &im.trajectory, &im.name, opts)
}

#[cfg(test)]
mod tests {
    use super::super::webots::check_file;
    use super::*;

    #[test]
    fn a_traced_circle_passes_the_motion_check_and_plays() {
        let circle: Vec<[f64; 2]> = (0..=45)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 45.0;
                [0.5 + 0.15 * a.cos(), 0.4 - 0.15 * a.sin()]
            })
            .collect();
        let opts = ImitateOptions::default();
        let im = imitate_traced("circle", &circle, 30.0, &opts).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let csv = tmp.path().join("circle.csv");
        im.file.write(&csv).unwrap();
        // What `mudra motion check` runs on the file.
        let c = check_file(&csv).unwrap();
        assert!(c.ok() && c.violations.is_empty(), "{:?}", c.runs);
        assert!(c.duration_s > 1.5);
        let gif = tmp.path().join("circle.gif");
        let summary = write_gif(&gif, &im.trajectory, &im.name, &opts.playback).unwrap();
        assert!(summary.frames > 20 && std::fs::metadata(&gif).unwrap().len() > 1000);
        assert!(imitate_traced("none", &[], 30.0, &opts).is_err());
    }
}
