//! Motion clips: timed joint targets (keyframes) over the 25 joints, interpolated with
//! minimum-jerk segments, sampled into rows (1 ms for Webots), validated against the joint limits.
//!
//! Interpolation: between two consecutive keyframes every joint follows the rest-to-rest
//! minimum-jerk profile `q(s) = q0 + (q1 - q0) (10 s^3 - 15 s^4 + 6 s^5)`, `s = (t - t0) / T`
//! (Flash & Hogan 1985). Velocity and acceleration are zero at every keyframe, so a clip never
//! jerks at a keyframe, and the peak speed of a segment has the closed form
//! `1.875 |q1 - q0| / T`, which is what time-scaling uses to respect the 5 rad/s motor limit.

use super::model::{Angles, JOINT_COUNT, JOINTS, MAX_VELOCITY, PULSES_PER_DEGREE};
use crate::{Error, Result};
use serde::Serialize;

/// Most rows [`Clip::sample_rows`] makes (about 17 minutes at 1 ms), to bound memory.
pub const MAX_ROWS: usize = 1_000_000;

/// Peak of the minimum-jerk velocity profile relative to the mean speed (`ds/dt` at `s = 1/2`).
pub const MINIMUM_JERK_PEAK: f64 = 1.875;

/// The minimum-jerk blend `10 s^3 - 15 s^4 + 6 s^5` for `s` in [0, 1] (clamped outside).
pub fn minimum_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
}

/// One joint target: all 25 angles (rad) at a time (s) from the start of the clip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointKeyframe {
    /// Time from the start of the clip (s).
    pub time_s: f64,
    /// Target angles (rad), in [`JOINTS`] order.
    pub angles: Angles,
}

/// A validated motion clip: keyframes in strictly increasing time, the first at 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    name: String,
    keyframes: Vec<JointKeyframe>,
    // Straight lines between keyframes instead of minimum-jerk blends: for keyframes as dense
    // as a video's frames, where a blend would stop the arm at every frame.
    linear: bool,
}

impl Clip {
    /// A clip from keyframes. Errors when there are none, when a time or angle is not finite,
    /// when the first time is not 0 or when times do not strictly increase.
    pub fn new(name: impl Into<String>, keyframes: Vec<JointKeyframe>) -> Result<Clip> {
        let name = name.into();
        let Some(first) = keyframes.first() else {
            return Err(Error::data(format!("motion clip {name}: no keyframes; give at least one")));
        };
        if first.time_s != 0.0 {
            return Err(Error::data(format!(
                "motion clip {name}: first keyframe at {} s; clips start at 0 s",
                first.time_s
            )));
        }
        for (k, kf) in keyframes.iter().enumerate() {
            if !kf.time_s.is_finite() || kf.angles.iter().any(|a| !a.is_finite()) {
                return Err(Error::data(format!(
                    "motion clip {name}: keyframe {k} has a non-finite time or angle"
                )));
            }
            if k > 0 && kf.time_s <= keyframes[k - 1].time_s {
                return Err(Error::data(format!(
                    "motion clip {name}: keyframe {k} at {} s does not come after keyframe {} at {} s",
                    kf.time_s,
                    k - 1,
                    keyframes[k - 1].time_s
                )));
            }
        }
        Ok(Clip { name, keyframes, linear: false })
    }

    /// A clip that moves in straight lines (constant speed) between its keyframes, validated as
    /// [`Clip::new`]: for keyframes as dense as a video's frames (a copied movement), whose
    /// speed between two keyframes is then exactly their difference over their interval.
    pub fn linear(name: impl Into<String>, keyframes: Vec<JointKeyframe>) -> Result<Clip> {
        Ok(Clip { linear: true, ..Clip::new(name, keyframes)? })
    }

    /// The clip's name (the gesture's gloss for retargeted clips).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The keyframes, in time order.
    pub fn keyframes(&self) -> &[JointKeyframe] {
        &self.keyframes
    }

    /// Time of the last keyframe (s).
    pub fn duration_s(&self) -> f64 {
        self.keyframes.last().map_or(0.0, |k| k.time_s)
    }

    /// Angles at time `t_s` (held before 0 and after the end).
    pub fn sample(&self, t_s: f64) -> Angles {
        let kf = &self.keyframes;
        // First keyframe strictly after t; the segment is the one ending there.
        let next = kf.partition_point(|k| k.time_s <= t_s);
        if next == 0 {
            return kf[0].angles;
        }
        if next == kf.len() {
            return kf[kf.len() - 1].angles;
        }
        let (a, b) = (&kf[next - 1], &kf[next]);
        let s = (t_s - a.time_s) / (b.time_s - a.time_s);
        let w = if self.linear { s } else { minimum_jerk(s) };
        std::array::from_fn(|i| a.angles[i] + (b.angles[i] - a.angles[i]) * w)
    }

    /// The clip's highest joint speed (rad/s), from the minimum-jerk closed form (or the
    /// straight line's), with the joint.
    pub fn peak_velocity(&self) -> (f64, usize) {
        let peak = if self.linear { 1.0 } else { MINIMUM_JERK_PEAK };
        let mut best = (0.0, 0);
        for w in self.keyframes.windows(2) {
            let dt = w[1].time_s - w[0].time_s;
            for i in 0..JOINT_COUNT {
                let v = peak * (w[1].angles[i] - w[0].angles[i]).abs() / dt;
                if v > best.0 {
                    best = (v, i);
                }
            }
        }
        best
    }

    /// Rows every `dt_s` seconds from 0 to the end (the last row is the final keyframe).
    pub fn sample_rows(&self, dt_s: f64) -> Result<Trajectory> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::config(format!("row period {dt_s} s must be a positive number")));
        }
        let dur = self.duration_s();
        let steps = (dur / dt_s - 1e-9).ceil().max(0.0) as usize;
        if steps > MAX_ROWS {
            return Err(Error::config(format!(
                "motion clip {} of {dur} s at {dt_s} s a row needs {steps} rows; use a longer period",
                self.name
            )));
        }
        let rows = (0..=steps).map(|k| self.sample((k as f64 * dt_s).min(dur))).collect();
        Ok(Trajectory { dt_s, rows })
    }
}

/// Angles sampled at a fixed period: what a motion file holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Time between rows (s): 0.001 for Webots motion files.
    pub dt_s: f64,
    /// One angle vector (rad) per row.
    pub rows: Vec<Angles>,
}

/// How much a value may exceed a limit before it counts as a violation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tolerance {
    /// Position slack (rad).
    pub position: f64,
    /// Velocity slack (rad/s).
    pub velocity: f64,
}

impl Tolerance {
    /// No slack beyond float rounding.
    pub const EXACT: Tolerance = Tolerance { position: 1e-9, velocity: 1e-9 };

    /// The slack that integer encoder pulses need: half a pulse of position, and the speed of one
    /// pulse per row (two half-pulse roundings in a finite difference).
    pub fn pulses(dt_s: f64) -> Tolerance {
        let pulse = (1.0 / PULSES_PER_DEGREE).to_radians();
        Tolerance { position: 0.5 * pulse + 1e-9, velocity: pulse / dt_s + 1e-9 }
    }
}

/// Which limit a value broke.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ViolationKind {
    /// Below the lower position limit.
    BelowMin,
    /// Above the upper position limit.
    AboveMax,
    /// Faster than the velocity limit (either direction).
    Velocity,
}

/// One broken limit at one row.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Violation {
    /// Joint index in [`JOINTS`].
    pub joint: usize,
    /// Webots joint name.
    pub joint_name: &'static str,
    /// 0-based row (for a motion file, row `r` is on line `r + 1`).
    pub row: usize,
    /// Time of the row (s).
    pub time_s: f64,
    /// Which limit.
    pub kind: ViolationKind,
    /// The offending angle (rad) or speed (rad/s, signed).
    pub value: f64,
    /// The limit it broke (rad or rad/s, signed like the value).
    pub limit: f64,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = match self.kind {
            ViolationKind::BelowMin => "below its lower limit",
            ViolationKind::AboveMax => "above its upper limit",
            ViolationKind::Velocity => "faster than its velocity limit",
        };
        match self.kind {
            ViolationKind::Velocity => write!(
                f,
                "{} at row {} (line {}, t = {:.3} s): {:.3} rad/s, {what} {:.3} rad/s",
                self.joint_name,
                self.row,
                self.row + 1,
                self.time_s,
                self.value,
                self.limit
            ),
            _ => write!(
                f,
                "{} at row {} (line {}, t = {:.3} s): {:.4} rad ({:.2} deg), {what} {:.4} rad ({:.2} deg)",
                self.joint_name,
                self.row,
                self.row + 1,
                self.time_s,
                self.value,
                self.value.to_degrees(),
                self.limit,
                self.limit.to_degrees()
            ),
        }
    }
}

/// What [`Trajectory::clamp`] changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ClampReport {
    /// Values moved into their position limits.
    pub positions: usize,
    /// Values held back to respect the velocity limit.
    pub velocities: usize,
}

impl Trajectory {
    /// The highest joint speed between consecutive rows (rad/s), with the joint's index.
    pub fn peak_velocity(&self) -> (f64, usize) {
        let mut best = (0.0, 0);
        for w in self.rows.windows(2) {
            for (i, (b, a)) in w[1].iter().zip(&w[0]).enumerate() {
                let v = ((b - a) / self.dt_s).abs();
                if v > best.0 {
                    best = (v, i);
                }
            }
        }
        best
    }

    /// Duration from the first to the last row (s).
    pub fn duration_s(&self) -> f64 {
        self.rows.len().saturating_sub(1) as f64 * self.dt_s
    }

    /// Every position and velocity violation of the joints in `joints` (velocity from the finite
    /// difference of consecutive rows, limit [`MAX_VELOCITY`]), in row order.
    pub fn violations(&self, joints: &[usize], tol: Tolerance) -> Vec<Violation> {
        let mut out = Vec::new();
        for (r, row) in self.rows.iter().enumerate() {
            let time_s = r as f64 * self.dt_s;
            for &i in joints {
                let jt = &JOINTS[i];
                let mk = |kind, value, limit| Violation {
                    joint: i,
                    joint_name: jt.name,
                    row: r,
                    time_s,
                    kind,
                    value,
                    limit,
                };
                let a = row[i];
                if !a.is_finite() || a < jt.min - tol.position {
                    out.push(mk(ViolationKind::BelowMin, a, jt.min));
                } else if a > jt.max + tol.position {
                    out.push(mk(ViolationKind::AboveMax, a, jt.max));
                }
                if r > 0 {
                    let v = (a - self.rows[r - 1][i]) / self.dt_s;
                    if v.abs() > MAX_VELOCITY + tol.velocity {
                        out.push(mk(ViolationKind::Velocity, v, MAX_VELOCITY.copysign(v)));
                    }
                }
            }
        }
        out
    }

    /// Every violation over all 25 joints.
    pub fn validate(&self, tol: Tolerance) -> Vec<Violation> {
        let all: Vec<usize> = (0..JOINT_COUNT).collect();
        self.violations(&all, tol)
    }

    /// Moves every angle into its position limits, then holds back every step faster than
    /// [`MAX_VELOCITY`] (a forward pass, as a velocity-limited position servo would follow it;
    /// that keeps positions inside the limits because each step moves toward a target that is).
    pub fn clamp(&mut self) -> ClampReport {
        let mut rep = ClampReport::default();
        let max_step = MAX_VELOCITY * self.dt_s;
        let mut prev: Option<Angles> = None;
        for row in &mut self.rows {
            for (i, a) in row.iter_mut().enumerate() {
                let c = if a.is_finite() { JOINTS[i].clamp(*a) } else { JOINTS[i].clamp(0.0) };
                if c != *a {
                    rep.positions += 1;
                    *a = c;
                }
                if let Some(p) = prev {
                    let d = *a - p[i];
                    if d.abs() > max_step {
                        rep.velocities += 1;
                        *a = p[i] + max_step.copysign(d);
                    }
                }
            }
            prev = Some(*row);
        }
        rep
    }
}

/// Consecutive violations of one joint and kind, for a readable report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViolationRun {
    /// Webots joint name.
    pub joint_name: &'static str,
    /// Which limit.
    pub kind: ViolationKind,
    /// First and last row of the run (0-based).
    pub rows: (usize, usize),
    /// The value farthest past the limit.
    pub worst: f64,
    /// The limit.
    pub limit: f64,
}

/// Groups violations into runs of consecutive rows per joint and kind.
pub fn summarize(violations: &[Violation]) -> Vec<ViolationRun> {
    let mut runs: Vec<ViolationRun> = Vec::new();
    let mut open: Vec<(usize, ViolationKind, usize)> = Vec::new(); // (joint, kind, run index)
    for v in violations {
        let slot = open.iter_mut().find(|(j, k, _)| *j == v.joint && *k == v.kind);
        if let Some((_, _, ri)) = slot {
            let run = &mut runs[*ri];
            if run.rows.1 + 1 == v.row {
                run.rows.1 = v.row;
                if (v.value - v.limit).abs() > (run.worst - run.limit).abs() {
                    run.worst = v.value;
                    run.limit = v.limit;
                }
                continue;
            }
            *ri = runs.len();
        } else {
            open.push((v.joint, v.kind, runs.len()));
        }
        runs.push(ViolationRun {
            joint_name: v.joint_name,
            kind: v.kind,
            rows: (v.row, v.row),
            worst: v.value,
            limit: v.limit,
        });
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::super::model::joint;
    use super::*;

    fn kf(t: f64, elbow: f64) -> JointKeyframe {
        let mut angles = [0.0; JOINT_COUNT];
        angles[joint::LARM_ELBOW] = elbow;
        JointKeyframe { time_s: t, angles }
    }

    #[test]
    fn minimum_jerk_endpoints_and_peak() {
        assert_eq!(minimum_jerk(0.0), 0.0);
        assert_eq!(minimum_jerk(1.0), 1.0);
        assert!((minimum_jerk(0.5) - 0.5).abs() < 1e-15);
        let h = 1e-6;
        let slope = (minimum_jerk(0.5 + h) - minimum_jerk(0.5 - h)) / (2.0 * h);
        assert!((slope - MINIMUM_JERK_PEAK).abs() < 1e-6);
    }

    #[test]
    fn clip_rejects_bad_keyframes() {
        assert!(Clip::new("x", vec![]).is_err());
        assert!(Clip::new("x", vec![kf(0.5, 0.0)]).is_err());
        assert!(Clip::new("x", vec![kf(0.0, 0.0), kf(0.0, 0.1)]).is_err());
        assert!(Clip::new("x", vec![kf(0.0, f64::NAN)]).is_err());
    }

    #[test]
    fn sampled_velocity_matches_closed_form_and_validation_finds_it() {
        let clip = Clip::new("x", vec![kf(0.0, 0.0), kf(0.5, -2.0)]).unwrap();
        let (peak, j) = clip.peak_velocity();
        assert_eq!(j, joint::LARM_ELBOW);
        assert!((peak - 7.5).abs() < 1e-12);
        let traj = clip.sample_rows(0.001).unwrap();
        assert_eq!(traj.rows.len(), 501);
        assert_eq!(traj.rows[500][joint::LARM_ELBOW], -2.0);
        let v = traj.validate(Tolerance::EXACT);
        assert!(!v.is_empty() && v.iter().all(|v| v.kind == ViolationKind::Velocity));
        assert!(v.iter().all(|v| v.joint_name == "larm_joint_4" && v.limit == -5.0));
        let runs = summarize(&v);
        assert_eq!(runs.len(), 1);
        assert!((runs[0].worst + 7.5).abs() < 1e-3);
        let mut c = traj.clone();
        let rep = c.clamp();
        assert!(rep.velocities > 0 && rep.positions == 0);
        assert!(c.validate(Tolerance::EXACT).is_empty());
    }

    #[test]
    fn position_violations_and_clamping() {
        let clip = Clip::new("x", vec![kf(0.0, 0.0), kf(2.0, 0.5)]).unwrap();
        let mut traj = clip.sample_rows(0.01).unwrap();
        let v = traj.validate(Tolerance::EXACT);
        assert!(v.iter().all(|v| v.kind == ViolationKind::AboveMax && v.limit == 0.01745));
        assert!(!v.is_empty());
        let rep = traj.clamp();
        assert_eq!(rep.positions, v.len());
        assert!(traj.validate(Tolerance::EXACT).is_empty());
    }
}
