//! From per-frame fingertip detections to one clean path: jumps rejected, gaps filled, smoothed.
//!
//! A tracker that loses the finger for a frame latches onto clutter, and when the hand leaves the
//! view it jumps to whatever moves next. Detections are therefore grouped into runs, each point
//! joining the run whose last point it is close to (see `reach`); the longest run
//! is the gesture. Frames missing inside it are interpolated linearly, then the path is smoothed
//! with a centred moving average.

/// Which frames to keep: the members of the longest run of `points` (by number of detections,
/// the earliest on a tie). A detection joins the open run whose last point is nearest, if it lies
/// within `reach` of it and at most `max_gap` frames passed without one;
/// otherwise it starts a run of its own.
pub fn longest_run(points: &[Option<[f64; 2]>], max_step: f64, max_gap: usize) -> Vec<bool> {
    struct Run {
        last: usize,
        at: [f64; 2],
        members: Vec<usize>,
    }
    let mut runs: Vec<Run> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let Some(p) = *p else { continue };
        if !(p[0].is_finite() && p[1].is_finite()) {
            continue;
        }
        let mut best: Option<(usize, f64)> = None;
        for (r, run) in runs.iter().enumerate() {
            let elapsed = i - run.last;
            if elapsed > max_gap + 1 {
                continue;
            }
            let d = (p[0] - run.at[0]).hypot(p[1] - run.at[1]);
            if d <= reach(max_step, elapsed) && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((r, d));
            }
        }
        match best {
            Some((r, _)) => {
                let run = &mut runs[r];
                run.last = i;
                run.at = p;
                run.members.push(i);
            }
            None => runs.push(Run { last: i, at: p, members: vec![i] }),
        }
    }
    let mut keep = vec![false; points.len()];
    // max_by_key keeps the last maximum; iterate in reverse so that the earliest wins a tie.
    if let Some(run) = runs.iter().rev().max_by_key(|r| r.members.len()) {
        for &i in &run.members {
            keep[i] = true;
        }
    }
    keep
}

/// How far a detection may be from a run's last point `elapsed` frames later. The per-frame
/// step covers the fingertip's detection jitter, which does not add up over a gap; the hand
/// itself moves at most a quarter of that per frame (for 640x480 at 30 fps, about 480 pixels a
/// second). Growing by the whole step per missed frame would let a run cross the frame during
/// a half-second gap and latch onto clutter.
fn reach(max_step: f64, elapsed: usize) -> f64 {
    const HAND_SHARE: f64 = 0.25;
    max_step * (1.0 + HAND_SHARE * (elapsed.max(1) - 1) as f64)
}

/// The kept points from the first kept frame to the last, every frame in between filled by linear
/// interpolation between its kept neighbours: `(frame index, point)` pairs.
pub fn interpolate(points: &[Option<[f64; 2]>], keep: &[bool]) -> Vec<(usize, [f64; 2])> {
    let kept: Vec<(usize, [f64; 2])> = points
        .iter()
        .zip(keep)
        .enumerate()
        .filter_map(|(i, (p, &k))| if k { p.map(|p| (i, p)) } else { None })
        .collect();
    let mut out = Vec::new();
    for (n, &(i, p)) in kept.iter().enumerate() {
        out.push((i, p));
        if let Some(&(j, q)) = kept.get(n + 1) {
            for f in i + 1..j {
                let t = (f - i) as f64 / (j - i) as f64;
                out.push((f, [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]));
            }
        }
    }
    out
}

/// Centred moving average over `window` points (an even window is made odd by adding one; 0 and 1
/// leave the path as it is). Near the ends the window shrinks symmetrically, so the end points
/// stay where they are.
pub fn smooth(points: &mut [[f64; 2]], window: usize) {
    let half = window / 2;
    if half == 0 || points.len() < 3 {
        return;
    }
    let src = points.to_vec();
    let n = src.len();
    for (i, p) in points.iter_mut().enumerate() {
        let r = half.min(i).min(n - 1 - i);
        let (mut sx, mut sy) = (0.0, 0.0);
        for q in &src[i - r..=i + r] {
            sx += q[0];
            sy += q[1];
        }
        let k = (2 * r + 1) as f64;
        *p = [sx / k, sy / k];
    }
}

/// Each interior point replaced by the median of itself and its two neighbours, per coordinate:
/// a one-frame jump (a blurred fingertip the landmark model put elsewhere) is removed, while a
/// stroke's corners, where the neighbours agree, stay. The end points are kept.
pub fn despike(points: &mut [[f64; 2]]) {
    if points.len() < 3 {
        return;
    }
    let src = points.to_vec();
    let med = |a: f64, b: f64, c: f64| a.max(b).min(a.min(b).max(c));
    for i in 1..src.len() - 1 {
        let (a, b, c) = (src[i - 1], src[i], src[i + 1]);
        points[i] = [med(a[0], b[0], c[0]), med(a[1], b[1], c[1])];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn despiking_removes_one_frame_jumps_and_keeps_corners() {
        let mut pts: Vec<[f64; 2]> = (0..6).map(|i| [10.0 * i as f64, 0.0]).collect();
        // A corner: the path turns down at x = 50.
        pts.extend((1..4).map(|i| [50.0, 10.0 * i as f64]));
        let corner = pts.clone();
        despike(&mut pts);
        assert_eq!(pts, corner, "a clean path with a corner is unchanged");
        pts[2] = [20.0, 35.0];
        despike(&mut pts);
        assert_eq!(pts[2], [20.0, 0.0], "the spike is gone");
        assert_eq!(pts, corner);
    }

    #[test]
    fn a_spike_and_a_jump_to_clutter_are_dropped() {
        let mut pts: Vec<Option<[f64; 2]>> = (0..10).map(|i| Some([3.0 * i as f64, 50.0])).collect();
        pts[4] = Some([300.0, 300.0]); // one-frame spike
        pts[6] = None; // a miss
        // The hand leaves: the tracker jumps to clutter far away for three frames.
        pts.extend([Some([500.0, 10.0]), Some([502.0, 11.0]), Some([501.0, 12.0])]);
        let keep = longest_run(&pts, 15.0, 3);
        let kept: Vec<usize> = (0..pts.len()).filter(|&i| keep[i]).collect();
        assert_eq!(kept, vec![0, 1, 2, 3, 5, 7, 8, 9]);
        let path = interpolate(&pts, &keep);
        assert_eq!(path.len(), 10);
        assert_eq!(path[4], (4, [12.0, 50.0]));
        assert_eq!(path[6], (6, [18.0, 50.0]));
    }

    #[test]
    fn a_gap_does_not_let_a_run_cross_the_frame() {
        // A still hand for 5 frames, lost for 10, then something 100 pixels away: jitter of up to
        // 15 a frame does not add up to 100 over the gap.
        let mut pts: Vec<Option<[f64; 2]>> = vec![None; 16];
        (0..5).for_each(|i| pts[i] = Some([0.0, 0.0]));
        pts[15] = Some([100.0, 0.0]);
        let keep = longest_run(&pts, 15.0, 12);
        assert!(!keep[15] && keep[0]);
        // Within reach: 15 * (1 + 0.25 * 10) = 52.5.
        pts[15] = Some([50.0, 0.0]);
        assert!(longest_run(&pts, 15.0, 12)[15]);
    }

    #[test]
    fn a_long_gap_splits_runs() {
        let mut pts = vec![None; 20];
        for (i, p) in pts.iter_mut().enumerate() {
            if i < 3 || (10..15).contains(&i) {
                *p = Some([i as f64, 0.0]);
            }
        }
        let keep = longest_run(&pts, 5.0, 4);
        assert_eq!(keep.iter().filter(|k| **k).count(), 5);
        assert!(keep[10] && !keep[0]);
        assert!(longest_run(&[None, None], 5.0, 4).iter().all(|k| !k));
        assert!(interpolate(&[None], &[false]).is_empty());
    }

    #[test]
    fn smoothing_keeps_lines_and_ends() {
        let mut line: Vec<[f64; 2]> = (0..7).map(|i| [i as f64, 2.0 * i as f64]).collect();
        let want = line.clone();
        smooth(&mut line, 5);
        for (a, b) in line.iter().zip(&want) {
            assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        }
        let mut zig = vec![[0.0, 0.0], [1.0, 3.0], [2.0, 0.0], [3.0, 3.0], [4.0, 0.0]];
        smooth(&mut zig, 3);
        assert_eq!(zig[0], [0.0, 0.0]);
        assert_eq!(zig[2], [2.0, 2.0]);
    }
}
