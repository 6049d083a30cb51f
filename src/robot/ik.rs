//! Tracing a seen fingertip path with the HOAP-2's right hand: inverse kinematics of the right arm
//! for gestures that have no lexicon motion (a taught or pointing gesture).
//!
//! The path (normalised image points, x right, y down, one every `1 / fps` s) is fitted into a
//! vertical rectangle in front of the right shoulder ([`Workspace`]): its bounding box is scaled,
//! aspect kept, to fill the rectangle, so a small drawing becomes a full-size robot gesture. Image
//! right becomes the robot's left (+y) and image down becomes down (-z): someone facing the
//! robot (and the playback's front view) sees the path as it was drawn in the image, the robot
//! acting as a mirror.
//!
//! The path is resampled every [`KEY_PERIOD_S`] and each point solved by damped least squares
//! (Levenberg-Marquardt) on the right arm's shoulder pitch, roll, yaw and elbow, with the
//! analytic position Jacobian of [`super::kinematics`], every angle kept inside its limits (a
//! joint pressed against a limit leaves the step, the others carry on) and each point started
//! from the previous solution so the arm moves continuously. The keyframes keep the path's own
//! timing, each segment slowed where its minimum-jerk peak speed would pass the velocity limit,
//! and the clip goes from and back to the lexicon's neutral pose, as [`super::retarget`] does:
//! the result is a [`Retargeted`] clip that the motion files, the checker and the playback take
//! unchanged.

use super::kinematics::{Landmark, Pose, Vec3, forward_kinematics};
use super::model::{Angles, JOINTS, LIMIT_MARGIN, MAX_VELOCITY, joint};
use super::motion::{JointKeyframe, MINIMUM_JERK_PEAK};
use super::retarget::{RetargetOptions, Retargeted, ceil_ms, finish_clip, neutral_pose};
use crate::util::vec3::{cross, dot, norm, sub};
use crate::{Error, Result};

/// The joints the solver moves: right shoulder pitch, roll, yaw and elbow.
pub const ARM: [usize; 4] =
    [joint::RARM_SHOULDER_PITCH, joint::RARM_SHOULDER_ROLL, joint::RARM_SHOULDER_YAW, joint::RARM_ELBOW];

/// The point of the body that traces the path.
pub const HAND: Landmark = Landmark::RightHand;

/// Time between keyframes of a traced path (s): the Webots controller's 50 ms control step, so
/// each keyframe is a pose the controller applies.
pub const KEY_PERIOD_S: f64 = 0.05;

/// Longest path accepted (s of the path's own timing), a bound on work and file size.
pub const MAX_PATH_S: f64 = 60.0;

/// The vertical rectangle the path is fitted into, in the robot frame (x forward, y left, z up,
/// origin at the torso; see [`super::model`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Workspace {
    /// Centre of the rectangle (m); the rectangle lies in the plane `x = centre[0]`.
    pub centre: Vec3,
    /// Extent along y (m).
    pub width_m: f64,
    /// Extent along z (m).
    pub height_m: f64,
}

impl Default for Workspace {
    /// 13 cm in front of the right shoulder and 2 cm below it, 16 x 16 cm: every point is
    /// 0.13-0.18 m from the shoulder, inside the arm's 0.108-0.201 m reach (elbow bent 115 deg
    /// to straight) with room to spare, and every point is reached within the joint limits
    /// (tested).
    fn default() -> Self {
        let s = JOINTS[joint::RARM_SHOULDER_PITCH].origin;
        Workspace { centre: [s[0] + 0.13, s[1], s[2] - 0.02], width_m: 0.16, height_m: 0.16 }
    }
}

impl Workspace {
    /// The robot-frame targets for normalised image points: the points' bounding box scaled
    /// (aspect kept) to fill the rectangle, centred on it. A path without extent (one point
    /// repeated) goes to the centre.
    pub fn place(&self, points: &[[f64; 2]]) -> Vec<Vec3> {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let fit = |extent: f64, room: f64| if extent > 1e-9 { room / extent } else { f64::INFINITY };
        let scale = fit(hi[0] - lo[0], self.width_m).min(fit(hi[1] - lo[1], self.height_m));
        let scale = if scale.is_finite() { scale } else { 0.0 };
        let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        let c = self.centre;
        points
            .iter()
            .map(|p| [c[0], c[1] + scale * (p[0] - mid[0]), c[2] - scale * (p[1] - mid[1])])
            .collect()
    }
}

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveOptions {
    /// Stop when the hand is this close to the target (m).
    pub tolerance_m: f64,
    /// Most iterations for one target.
    pub max_iterations: usize,
    /// Damping (m): keeps steps bounded near a straight arm, where the Jacobian loses rank.
    pub damping_m: f64,
    /// Largest change of one angle in one iteration (rad).
    pub max_step_rad: f64,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions { tolerance_m: 1e-4, max_iterations: 300, damping_m: 0.01, max_step_rad: 0.2 }
    }
}

/// One solved target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solved {
    /// The whole angle vector: the start's, with the four [`ARM`] joints solved.
    pub angles: Angles,
    /// Where the hand is (m, robot frame).
    pub hand: Vec3,
    /// Distance from the hand to the target (m); above the tolerance when the target is out of
    /// reach, the hand then being as close as the arm gets from the start.
    pub error_m: f64,
}

/// `a` with every angle inside its limits, by [`LIMIT_MARGIN`].
fn inside(i: usize, a: f64) -> f64 {
    JOINTS[i].clamp_inside(a)
}

/// `m^-1 v` for a symmetric positive definite 3x3 `m` (Cramer's rule; the damping keeps the
/// determinant away from 0).
fn solve3(m: [[f64; 3]; 3], v: Vec3) -> Vec3 {
    let det = dot(m[0], cross(m[1], m[2]));
    let cols = [cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1])];
    // The inverse of a symmetric matrix is the adjugate (these cross products) over det.
    [dot(cols[0], v) / det, dot(cols[1], v) / det, dot(cols[2], v) / det]
}

/// The hand's position and its Jacobian over [`ARM`]: joint `i` turns the hand about its world
/// axis through its anchor, so its column is `axis x (hand - anchor)`.
pub fn hand_jacobian(q: &Angles) -> (Vec3, [Vec3; 4]) {
    let fk = forward_kinematics(q, &Pose::IDENTITY);
    let hand = fk.point(HAND);
    let cols = ARM.map(|i| {
        let link = &fk.links[i + 1];
        cross(link.rotate(JOINTS[i].axis), sub(hand, link.position))
    });
    (hand, cols)
}

/// Moves the right hand to `target` (m, robot frame) from the angles `start`, keeping every arm
/// angle inside its limits. An unreachable target gives the closest point the arm reaches from
/// there. Errors only for a non-finite target or start.
pub fn solve(target: Vec3, start: &Angles, opts: &SolveOptions) -> Result<Solved> {
    if target.iter().any(|v| !v.is_finite()) || start.iter().any(|v| !v.is_finite()) {
        return Err(Error::data("inverse kinematics needs a finite target and start pose"));
    }
    let o = opts;
    if !(o.tolerance_m >= 0.0 && o.damping_m.is_finite() && o.damping_m >= 0.0 && o.max_step_rad > 0.0) {
        return Err(Error::config(
            "inverse kinematics needs tolerance_m >= 0, damping_m >= 0, max_step_rad > 0",
        ));
    }
    let mut q = *start;
    for &i in &ARM {
        q[i] = inside(i, q[i]);
    }
    let lambda2 = opts.damping_m * opts.damping_m;
    let (mut hand, mut cols) = hand_jacobian(&q);
    for _ in 0..opts.max_iterations {
        let e = sub(target, hand);
        if norm(e) < opts.tolerance_m {
            break;
        }
        // Damped least squares over the joints that are free to move: dq = J^T (J J^T + l^2 I)^-1 e.
        // A joint at a limit that the step would push further is taken out, and the step redone.
        let mut free = [true; 4];
        let mut dq = [0.0; 4];
        for _ in 0..ARM.len() {
            let mut m = [[0.0; 3]; 3];
            for (r, row) in m.iter_mut().enumerate() {
                row[r] = lambda2;
                for (c, v) in row.iter_mut().enumerate() {
                    *v += (0..4).filter(|&j| free[j]).map(|j| cols[j][r] * cols[j][c]).sum::<f64>();
                }
            }
            let y = solve3(m, e);
            let mut changed = false;
            for (j, &i) in ARM.iter().enumerate() {
                dq[j] = if free[j] { dot(cols[j], y) } else { 0.0 };
                let jt = &JOINTS[i];
                let pressed = (q[i] <= jt.min + LIMIT_MARGIN && dq[j] < 0.0)
                    || (q[i] >= jt.max - LIMIT_MARGIN && dq[j] > 0.0);
                if free[j] && pressed {
                    free[j] = false;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        if dq.iter().any(|d| !d.is_finite()) {
            break; // a degenerate system: keep the last good angles
        }
        let biggest = dq.iter().fold(0.0f64, |a, d| a.max(d.abs()));
        let shrink = if biggest > opts.max_step_rad { opts.max_step_rad / biggest } else { 1.0 };
        let mut moved = 0.0f64;
        for (j, &i) in ARM.iter().enumerate() {
            let a = inside(i, q[i] + dq[j] * shrink);
            moved = moved.max((a - q[i]).abs());
            q[i] = a;
        }
        let (h, c) = hand_jacobian(&q);
        hand = h;
        cols = c;
        if moved < 1e-10 {
            // Stuck against the limits or at the edge of the reach: this is as close as it gets.
            break;
        }
    }
    let e = sub(target, hand);
    Ok(Solved { angles: q, hand, error_m: norm(e) })
}

/// Settings for [`trace`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceOptions {
    /// Where the path is drawn.
    pub workspace: Workspace,
    /// The solver.
    pub solve: SolveOptions,
}

/// A path traced by the right hand.
#[derive(Clone, Debug, PartialEq)]
pub struct Traced {
    /// The clip (neutral -> the path -> neutral) with its slowing, as lexicon motions have it.
    pub retargeted: Retargeted,
    /// The resampled targets, one per traced keyframe (m, robot frame).
    pub targets: Vec<Vec3>,
    /// Where the hand is at each of those keyframes.
    pub hands: Vec<Vec3>,
    /// The largest distance between the two (m).
    pub max_error_m: f64,
}

/// The finite points with their times (`i / fps`), resampled every [`KEY_PERIOD_S`] at most
/// (evenly, the last point kept) by linear interpolation, with the spacing (s). Non-finite points
/// are dropped.
fn resample(points: &[[f64; 2]], fps: f64) -> Result<(Vec<[f64; 2]>, f64)> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::data(format!("a fingertip path needs a positive frame rate, not {fps}")));
    }
    let timed: Vec<(f64, [f64; 2])> = points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.iter().all(|v| v.is_finite()))
        .map(|(i, p)| (i as f64 / fps, *p))
        .collect();
    if timed.len() < 2 {
        return Err(Error::data(format!(
            "a fingertip path needs at least two finite points to trace, it has {}",
            timed.len()
        )));
    }
    let (t0, t1) = (timed[0].0, timed[timed.len() - 1].0);
    if t1 - t0 > MAX_PATH_S {
        return Err(Error::data(format!(
            "a fingertip path of {:.1} s is longer than the {MAX_PATH_S} s the robot traces",
            t1 - t0
        )));
    }
    let n = ((t1 - t0) / KEY_PERIOD_S - 1e-9).ceil().max(1.0) as usize;
    let mut out = Vec::with_capacity(n + 1);
    let mut k = 0;
    for s in 0..=n {
        let t = t0 + (t1 - t0) * s as f64 / n as f64;
        while k + 2 < timed.len() && timed[k + 1].0 <= t {
            k += 1;
        }
        let ((ta, a), (tb, b)) = (timed[k], timed[k + 1]);
        let w = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
        out.push([a[0] + (b[0] - a[0]) * w, a[1] + (b[1] - a[1]) * w]);
    }
    Ok((out, (t1 - t0) / n as f64))
}

fn max_delta(a: &Angles, b: &Angles) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Traces `points` (normalised image coordinates, x right, y down, one every `1 / fps` s) with
/// the right hand: the clip holds the neutral pose, moves to the path's first point, follows
/// the path at its own pace (slowed where a joint would pass the velocity limit), returns and
/// holds. Errors on fewer than two finite points, a bad frame rate or bad timing options.
pub fn trace(
    name: &str,
    points: &[[f64; 2]],
    fps: f64,
    opts: &TraceOptions,
    timing: &RetargetOptions,
) -> Result<Traced> {
    let o = timing;
    if !(o.hold_s.is_finite() && o.hold_s >= 0.0 && o.lead_s.is_finite() && o.lead_s > 0.0) {
        return Err(Error::config("retarget hold_s must be >= 0 and lead_s > 0 seconds"));
    }
    if !(o.velocity_fraction > 0.0 && o.velocity_fraction <= 1.0) {
        return Err(Error::config("retarget velocity_fraction must be in (0, 1]"));
    }
    let (path, period) = resample(points, fps)?;
    let targets = opts.workspace.place(&path);
    let neutral = neutral_pose(o.stance);
    let mut poses = Vec::with_capacity(targets.len());
    let mut hands = Vec::with_capacity(targets.len());
    let mut max_error_m = 0.0f64;
    let mut q = neutral;
    for &t in &targets {
        let s = solve(t, &q, &opts.solve)?;
        q = s.angles;
        max_error_m = max_error_m.max(s.error_m);
        hands.push(s.hand);
        poses.push(q);
    }

    let v_plan = o.velocity_fraction * MAX_VELOCITY;
    let seg_time = |from: &Angles, to: &Angles, want: f64| -> (f64, bool) {
        let t_min = MINIMUM_JERK_PEAK * max_delta(from, to) / v_plan;
        (ceil_ms(want.max(t_min)).max(0.001), t_min > want)
    };
    let mut keyframes = vec![JointKeyframe { time_s: 0.0, angles: neutral }];
    if o.hold_s > 0.0 {
        keyframes.push(JointKeyframe { time_s: ceil_ms(o.hold_s), angles: neutral });
    }
    let (mut planned, mut actual, mut slowed) = (0.0, 0.0, 0usize);
    let steps = std::iter::once((o.lead_s, poses[0]))
        .chain(poses[1..].iter().map(|p| (period, *p)))
        .chain(std::iter::once((o.lead_s, neutral)));
    for (want, q) in steps {
        let last = keyframes[keyframes.len() - 1];
        let (seg, was_slowed) = seg_time(&last.angles, &q, want);
        slowed += usize::from(was_slowed);
        planned += want;
        actual += seg;
        keyframes.push(JointKeyframe { time_s: last.time_s + seg, angles: q });
    }
    let (clip, time_scale) = finish_clip(name.into(), keyframes, neutral, o, (planned, actual))?;
    Ok(Traced {
        retargeted: Retargeted { clip, clamped: Vec::new(), slowed_segments: slowed, time_scale },
        targets,
        hands,
        max_error_m,
    })
}

#[cfg(test)]
mod tests {
    use super::super::kinematics::Landmark;
    use super::super::model::walk_standing_pose;
    use super::super::motion::Tolerance;
    use super::super::webots::ROW_PERIOD_S;
    use super::*;

    /// Tolerance for a reachable target (m).
    const REACH_TOL: f64 = 0.01;

    fn dist(a: Vec3, b: Vec3) -> f64 {
        let d = sub(a, b);
        norm(d)
    }

    fn circle(n: usize) -> Vec<[f64; 2]> {
        // Counter-clockwise on the screen (y down), closed: the last point is the first.
        (0..=n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                [0.5 + 0.2 * a.cos(), 0.5 - 0.2 * a.sin()]
            })
            .collect()
    }

    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        let q = walk_standing_pose();
        let (_, cols) = hand_jacobian(&q);
        let h = 1e-6;
        for (j, &i) in ARM.iter().enumerate() {
            let (mut a, mut b) = (q, q);
            a[i] += h;
            b[i] -= h;
            let pa = forward_kinematics(&a, &Pose::IDENTITY).point(HAND);
            let pb = forward_kinematics(&b, &Pose::IDENTITY).point(HAND);
            for k in 0..3 {
                assert!(((pa[k] - pb[k]) / (2.0 * h) - cols[j][k]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn every_point_of_the_workspace_is_reached_within_1_cm() {
        let ws = Workspace::default();
        let grid: Vec<[f64; 2]> =
            (0..=10).flat_map(|i| (0..=10).map(move |k| [i as f64 / 10.0, k as f64 / 10.0])).collect();
        let targets = ws.place(&grid);
        let start = neutral_pose(Default::default());
        for t in targets {
            // From the neutral pose, the hardest start.
            let s = solve(t, &start, &SolveOptions::default()).unwrap();
            assert!(s.error_m < REACH_TOL, "{t:?}: {} m", s.error_m);
            let fk = forward_kinematics(&s.angles, &Pose::IDENTITY).point(HAND);
            assert!(dist(fk, t) < REACH_TOL);
            for &i in &ARM {
                assert!(s.angles[i] >= JOINTS[i].min && s.angles[i] <= JOINTS[i].max);
            }
        }
    }

    #[test]
    fn unreachable_targets_give_the_closest_reach_and_no_nan() {
        let start = neutral_pose(Default::default());
        let shoulder = JOINTS[joint::RARM_SHOULDER_PITCH].origin;
        // Half a metre straight ahead: the arm points at it, straight.
        let far = [shoulder[0] + 0.5, shoulder[1], shoulder[2]];
        let s = solve(far, &start, &SolveOptions::default()).unwrap();
        assert!(s.angles.iter().all(|a| a.is_finite()));
        let reach = dist(s.hand, shoulder);
        assert!(reach > 0.199 && reach < 0.2015, "{reach}");
        assert!((s.error_m - (0.5 - reach)).abs() < 2e-3, "{}", s.error_m);
        // Behind the back, past the joint limits; and far to the left, across the body.
        for t in [[-0.5, shoulder[1], shoulder[2]], [0.0, 0.8, 0.0], [0.0, 0.0, 5.0]] {
            let s = solve(t, &start, &SolveOptions::default()).unwrap();
            assert!(s.angles.iter().chain(&s.hand).all(|a| a.is_finite()));
            let from_start = dist(forward_kinematics(&start, &Pose::IDENTITY).point(HAND), t);
            assert!(s.error_m <= from_start + 1e-9);
            for &i in &ARM {
                assert!(s.angles[i] >= JOINTS[i].min && s.angles[i] <= JOINTS[i].max);
            }
        }
        assert!(solve([f64::NAN, 0.0, 0.0], &start, &SolveOptions::default()).is_err());
        // Without damping at a straight arm the system is singular: still no NaN.
        let mut straight = start;
        straight[joint::RARM_SHOULDER_PITCH] = 0.0;
        straight[joint::RARM_SHOULDER_ROLL] = 0.0;
        straight[joint::RARM_ELBOW] = 0.0;
        let undamped = SolveOptions { damping_m: 0.0, ..SolveOptions::default() };
        let s = solve(far, &straight, &undamped).unwrap();
        assert!(s.angles.iter().chain(&s.hand).all(|a| a.is_finite()) && s.error_m.is_finite());
        let bad = SolveOptions { max_step_rad: f64::NAN, ..SolveOptions::default() };
        assert!(solve(far, &start, &bad).is_err());
    }

    #[test]
    fn bad_paths_are_refused_with_a_reason() {
        let t = |p: &[[f64; 2]], fps: f64| trace("x", p, fps, &Default::default(), &Default::default());
        assert!(t(&[], 30.0).is_err());
        assert!(t(&[[0.5, 0.5]], 30.0).is_err());
        assert!(t(&[[f64::NAN, 0.5], [0.5, f64::INFINITY]], 30.0).is_err());
        assert!(t(&[[0.1, 0.5], [0.5, 0.5]], 0.0).is_err());
        assert!(t(&[[0.1, 0.5], [0.5, 0.5]], f64::NAN).is_err());
        // NaN points among good ones are dropped; a still path goes to the centre.
        let ok = t(&[[0.1, 0.5], [f64::NAN, 0.0], [0.5, 0.5]], 30.0).unwrap();
        assert!(ok.max_error_m < REACH_TOL);
        let still = t(&[[0.3, 0.3]; 5], 30.0).unwrap();
        let c = Workspace::default().centre;
        assert!(still.hands.iter().all(|h| dist(*h, c) < REACH_TOL));
    }

    #[test]
    fn a_circle_gives_a_closed_loop_within_the_limits() {
        let traced = trace("circle", &circle(60), 30.0, &Default::default(), &Default::default()).unwrap();
        let ws = Workspace::default();
        assert!(traced.max_error_m < REACH_TOL, "{}", traced.max_error_m);
        let hands = &traced.hands;
        assert!(hands.len() >= 40, "{}", hands.len());
        assert!(dist(hands[0], hands[hands.len() - 1]) < REACH_TOL);
        // Every keyframe on the circle filling the workspace, and once round it, counter-clockwise
        // as the front view shows it (y to the right, z up).
        let radius = ws.width_m / 2.0;
        let mut turned = 0.0;
        let mut prev: Option<f64> = None;
        for h in hands {
            let (dy, dz) = (h[1] - ws.centre[1], h[2] - ws.centre[2]);
            assert!(
                ((dy * dy + dz * dz).sqrt() - radius).abs() < REACH_TOL
                    && (h[0] - ws.centre[0]).abs() < REACH_TOL
            );
            let a = dz.atan2(dy);
            if let Some(p) = prev {
                let mut d = a - p;
                d -= std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
                turned += d;
            }
            prev = Some(a);
        }
        assert!((turned - std::f64::consts::TAU).abs() < 0.3, "{turned}");

        // The rows as played stay within the limits, start and end standing, and the hand
        // between keyframes stays near the circle too.
        let clip = &traced.retargeted.clip;
        let rows = clip.sample_rows(ROW_PERIOD_S).unwrap();
        assert!(rows.validate(Tolerance::EXACT).is_empty());
        let neutral = neutral_pose(Default::default());
        assert_eq!(rows.rows[0], neutral);
        assert_eq!(rows.rows[rows.rows.len() - 1], neutral);
        let kf = clip.keyframes();
        let (from, to) = (kf[2].time_s, kf[kf.len() - 3].time_s);
        for (r, q) in rows.rows.iter().enumerate() {
            let t = r as f64 * ROW_PERIOD_S;
            if t >= from && t <= to {
                let h = forward_kinematics(q, &Pose::IDENTITY).point(Landmark::RightHand);
                let (dy, dz) = (h[1] - ws.centre[1], h[2] - ws.centre[2]);
                assert!(((dy * dy + dz * dz).sqrt() - radius).abs() < REACH_TOL, "row {r}");
            }
        }
    }

    #[test]
    fn a_fast_path_is_slowed_to_the_velocity_limit() {
        // The whole circle in a fifth of a second: far too fast for 5 rad/s.
        let traced = trace("fast", &circle(6), 30.0, &Default::default(), &Default::default()).unwrap();
        let rt = &traced.retargeted;
        assert!(rt.slowed_segments > 0 && rt.time_scale > 1.0);
        let rows = rt.clip.sample_rows(ROW_PERIOD_S).unwrap();
        assert!(rows.validate(Tolerance::EXACT).is_empty());
        assert!(rows.peak_velocity().0 <= MAX_VELOCITY);
    }
}
