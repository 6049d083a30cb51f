//! The motion files that the Webots HOAP-2 sample controller (`hoap2.c`) plays.
//!
//! Plain text, no header, one row per millisecond, 27 comma-separated fields, mirroring the shipped
//! `walk.csv` exactly: field 1 is `sampling` (the controller reads it from the first row; the
//! shipped rows all carry `1`), field 2 is unused (the shipped rows all carry `2`), fields 3..=23
//! are the driven joints as integer encoder pulses `round(angle_deg * 209 * sign)` (see
//! [`super::model::Joint::csv`]), fields 24..=27 are unused and hold `60,R,R,R`.

use super::model::{Angles, JOINT_COUNT, JOINTS, PULSES_PER_DEGREE, driven_joints};
use super::motion::{Tolerance, Trajectory, Violation, ViolationRun, summarize};
use crate::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// Fields in a row.
pub const FIELDS: usize = 27;
/// Joint fields in a row (3..=23).
pub const JOINT_FIELDS: usize = 21;
/// Time between rows at `sampling = 1` (s).
pub const ROW_PERIOD_S: f64 = 0.001;
/// What mudra writes in field 1 of every row (rows per millisecond), as the shipped files do.
pub const SAMPLING: u32 = 1;
/// What the shipped files hold in the unused field 2.
pub const FIELD_2: &str = "2";
/// What the shipped files hold in the unused fields 24..=27.
pub const TRAILER: [&str; 4] = ["60", "R", "R", "R"];

/// Encoder pulses for `angle` (rad) of joint `joint`; `None` for joints the file does not drive
/// or an angle that is not finite or does not fit.
pub fn angle_to_pulses(joint: usize, angle: f64) -> Option<i32> {
    let (_, sign) = JOINTS.get(joint)?.csv?;
    let p = (angle.to_degrees() * PULSES_PER_DEGREE * sign.value()).round();
    (p.is_finite() && p.abs() < i32::MAX as f64).then_some(p as i32)
}

/// Angle (rad) of joint `joint` for `raw` pulses; `None` for joints the file does not drive.
pub fn pulses_to_angle(joint: usize, raw: i32) -> Option<f64> {
    let (_, sign) = JOINTS.get(joint)?.csv?;
    Some((raw as f64 / (sign.value() * PULSES_PER_DEGREE)).to_radians())
}

/// A decoded motion file: the pulses as stored.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MotionFile {
    /// Field 1 of the first row: rows per millisecond.
    pub sampling: u32,
    /// Fields 3..=23 of every row.
    pub rows: Vec<[i32; JOINT_FIELDS]>,
}

impl MotionFile {
    /// Encodes a trajectory sampled at 1 ms. Errors on another period or an angle that cannot be
    /// encoded; joints the file does not drive are dropped.
    pub fn from_trajectory(traj: &Trajectory) -> Result<MotionFile> {
        if (traj.dt_s - ROW_PERIOD_S).abs() > 1e-12 {
            return Err(Error::config(format!(
                "a Webots motion file has one row per millisecond; this trajectory has {} s rows \
                 (sample the clip with Clip::sample_rows(0.001))",
                traj.dt_s
            )));
        }
        let driven = driven_joints();
        let mut rows = Vec::with_capacity(traj.rows.len());
        for (r, q) in traj.rows.iter().enumerate() {
            let mut row = [0i32; JOINT_FIELDS];
            for (f, &i) in driven.iter().enumerate() {
                row[f] = angle_to_pulses(i, q[i]).ok_or_else(|| {
                    Error::data(format!("row {r}: {} = {} rad cannot be encoded", JOINTS[i].name, q[i]))
                })?;
            }
            rows.push(row);
        }
        Ok(MotionFile { sampling: SAMPLING, rows })
    }

    /// Decodes to angles; joints the file does not drive (head, hands) are 0.
    pub fn to_trajectory(&self) -> Trajectory {
        let driven = driven_joints();
        let rows = self
            .rows
            .iter()
            .map(|row| {
                let mut q: Angles = [0.0; JOINT_COUNT];
                for (f, &i) in driven.iter().enumerate() {
                    q[i] = pulses_to_angle(i, row[f]).unwrap_or(0.0);
                }
                q
            })
            .collect();
        Trajectory { dt_s: ROW_PERIOD_S / self.sampling as f64, rows }
    }

    /// The file's text.
    pub fn to_text(&self) -> String {
        let mut s = String::with_capacity(self.rows.len() * 130);
        for row in &self.rows {
            use std::fmt::Write as _;
            let _ = write!(s, "{},{}", self.sampling, FIELD_2);
            for p in row {
                let _ = write!(s, ",{p}");
            }
            for t in TRAILER {
                s.push(',');
                s.push_str(t);
            }
            s.push('\n');
        }
        s
    }

    /// Parses a file's text; `path` only names the file in errors. Every malformed row is an error
    /// naming its line: a row without exactly 27 fields, a field 1..=23 that is not an integer, a
    /// `sampling` below 1. Blank lines are allowed only at the end.
    pub fn parse(text: &str, path: &Path) -> Result<MotionFile> {
        let mut rows = Vec::new();
        let mut sampling = 0u32;
        let mut blank_at: Option<usize> = None;
        for (n, line) in text.lines().enumerate() {
            let lineno = n + 1;
            let line = line.trim_end_matches('\r');
            if line.trim().is_empty() {
                blank_at.get_or_insert(lineno);
                continue;
            }
            if let Some(b) = blank_at {
                return Err(Error::input(path, format!("line {b}: blank line inside the motion data")));
            }
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != FIELDS {
                return Err(Error::input(
                    path,
                    format!("line {lineno}: {} fields; a HOAP-2 motion row has {FIELDS}", fields.len()),
                ));
            }
            let int = |f: usize| -> Result<i64> {
                fields[f].trim().parse::<i64>().map_err(|_| {
                    Error::input(
                        path,
                        format!("line {lineno}, field {}: {:?} is not an integer", f + 1, fields[f]),
                    )
                })
            };
            if rows.is_empty() {
                let s = int(0)?;
                if !(1..=1000).contains(&s) {
                    return Err(Error::input(
                        path,
                        format!("line {lineno}, field 1: sampling {s} must be 1..1000 rows per millisecond"),
                    ));
                }
                sampling = s as u32;
            } else {
                int(0)?;
            }
            int(1)?;
            let mut row = [0i32; JOINT_FIELDS];
            for (k, r) in row.iter_mut().enumerate() {
                let v = int(k + 2)?;
                *r = i32::try_from(v).map_err(|_| {
                    Error::input(path, format!("line {lineno}, field {}: {v} pulses is out of range", k + 3))
                })?;
            }
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(Error::input(
                path,
                "no motion rows; a HOAP-2 motion file has one row per millisecond",
            ));
        }
        Ok(MotionFile { sampling, rows })
    }

    /// Reads and parses a file.
    pub fn read(path: &Path) -> Result<MotionFile> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        MotionFile::parse(&text, path)
    }

    /// Writes the file atomically: to a temporary file beside it, then renamed over `path`, so a
    /// reader (or Webots) never sees half a file.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::util::atomic_write(path, self.to_text().as_bytes())
    }
}

/// Encodes `traj` (1 ms rows) and writes it atomically to `path`.
pub fn write_trajectory(path: &Path, traj: &Trajectory) -> Result<()> {
    MotionFile::from_trajectory(traj)?.write(path)
}

/// The result of checking a motion file against the HOAP-2 limits.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotionCheck {
    /// Field 1 of the first row.
    pub sampling: u32,
    /// Rows in the file.
    pub rows: usize,
    /// Duration (s) from the first to the last row.
    pub duration_s: f64,
    /// Highest joint speed in the file (rad/s) and its joint.
    pub peak_velocity: (f64, &'static str),
    /// Every position and velocity violation of the driven joints, with the pulse-rounding slack
    /// of [`Tolerance::pulses`].
    pub violations: Vec<Violation>,
    /// The violations grouped into runs of consecutive rows.
    pub runs: Vec<ViolationRun>,
}

impl MotionCheck {
    /// True when nothing breaks a limit.
    pub fn ok(&self) -> bool {
        self.violations.is_empty()
    }
}

/// Decodes `path` and checks every row of the driven joints against the position limits and the
/// 5 rad/s velocity limit.
pub fn check_file(path: &Path) -> Result<MotionCheck> {
    let file = MotionFile::read(path)?;
    let traj = file.to_trajectory();
    let driven = driven_joints();
    let violations = traj.violations(&driven, Tolerance::pulses(traj.dt_s));
    let mut peak = (0.0, JOINTS[driven[0]].name);
    for w in traj.rows.windows(2) {
        for &i in &driven {
            let v = ((w[1][i] - w[0][i]) / traj.dt_s).abs();
            if v > peak.0 {
                peak = (v, JOINTS[i].name);
            }
        }
    }
    Ok(MotionCheck {
        sampling: file.sampling,
        rows: file.rows.len(),
        duration_s: traj.duration_s(),
        peak_velocity: peak,
        runs: summarize(&violations),
        violations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::model::joint;

    #[test]
    fn pulses_round_trip_and_signs() {
        // larm_joint_1 has sign -1: +90 deg is -18810 pulses.
        assert_eq!(angle_to_pulses(joint::LARM_SHOULDER_PITCH, 90f64.to_radians()), Some(-18810));
        assert_eq!(angle_to_pulses(joint::RARM_SHOULDER_PITCH, 90f64.to_radians()), Some(18810));
        assert_eq!(angle_to_pulses(joint::HEAD_YAW, 0.1), None);
        assert_eq!(angle_to_pulses(joint::LARM_ELBOW, f64::NAN), None);
        for p in [-5228, 0, 1, 18807] {
            let a = pulses_to_angle(joint::LLEG_KNEE, p).unwrap();
            assert_eq!(angle_to_pulses(joint::LLEG_KNEE, a), Some(p));
        }
    }

    #[test]
    fn parse_errors_name_the_line() {
        let good = format!("1,2{},60,R,R,R\n", ",0".repeat(21));
        let short = format!("1,2{},60,R,R\n", ",0".repeat(21));
        let text = format!("{good}{short}");
        let e = MotionFile::parse(&text, Path::new("m.csv")).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("26 fields"), "{e}");
        let nan = good.replacen(",0,", ",x,", 1);
        let e = MotionFile::parse(&format!("{good}{nan}"), Path::new("m.csv")).unwrap_err().to_string();
        assert!(e.contains("line 2, field 3") && e.contains("not an integer"), "{e}");
        assert!(MotionFile::parse("", Path::new("m.csv")).is_err());
        assert!(MotionFile::parse(&format!("{good}\n{good}"), Path::new("m.csv")).is_err());
        assert_eq!(
            MotionFile::parse(&format!("{good}{good}\n\n"), Path::new("m.csv")).unwrap().rows.len(),
            2
        );
    }
}
