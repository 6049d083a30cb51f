//! Transit strokes: the parts of a recorded path that are no part of the gesture.
//!
//! A drawn stroke moves at a speed that varies a few-fold at most; a hand moving into place, a
//! return to the start, or a recorder that starts a new take jumps much farther in one sample.
//! Steps longer than `jump` times the path's median step are such transits: the path is cut
//! there into pieces, and the longest piece (by arc length) is the gesture. On EgoGestAR's
//! training paths (`trajectories/train`), every step of a path drawn once is within 9.8 median
//! steps (99.9% within 3.8); the paths that hold a take twice jump 17 to 50 median steps between
//! the takes. [`DEFAULT_JUMP`] lies in that gap.
//!
//! A closed gesture (a square, a circle) recorded twice ends where it starts, so no step is a
//! transit; [`one_take`] finds such repeats by shape instead: a split point where the part after
//! it retraces the part before it, in place. A path drawn once never retraces itself like that (a
//! line's halves lie side by side, a circle's halves face each other): on the training paths drawn
//! once, the closest retrace is 0.19 of the path's size, against 0 for the 45 exact repeats.
//! [`DEFAULT_RETRACE`] is half of that.

use super::polyline::{bbox, resample};

/// Default transit threshold, in median steps (chosen on EgoGestAR's training paths only).
pub const DEFAULT_JUMP: f64 = 12.0;

/// Default retrace tolerance, as a share of the path's size (chosen on EgoGestAR's training
/// paths only).
pub const DEFAULT_RETRACE: f64 = 0.1;

/// Points the two parts are resampled to when compared.
const RETRACE_POINTS: usize = 32;

/// The first take of a path recorded twice: the prefix `pts[..m]` when, for a split `m` in the
/// middle third, `pts[m..]` retraces it within `tol` (mean distance of the two parts resampled
/// by arc length, over the path's bounding-box side); else the whole path.
pub fn one_take(pts: &[[f64; 2]], tol: f64) -> &[[f64; 2]] {
    let n = pts.len();
    let (_, _, side) = bbox(pts);
    if n < 6 || side <= 0.0 {
        return pts;
    }
    let mut best = (f64::INFINITY, n);
    for m in (n / 3).max(2)..=(2 * n / 3).min(n - 2) {
        let (a, b) = (resample(&pts[..m], RETRACE_POINTS), resample(&pts[m..], RETRACE_POINTS));
        let d = a.iter().zip(&b).map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1])).sum::<f64>()
            / (RETRACE_POINTS as f64 * side);
        if d < best.0 {
            best = (d, m);
        }
    }
    if best.0 <= tol { &pts[..best.1] } else { pts }
}

/// The longest piece of `pts` between transit steps (steps longer than `jump` times the median
/// non-zero step). A path without transits is returned whole; ties go to the earlier piece.
pub fn longest_drawn_piece(pts: &[[f64; 2]], jump: f64) -> &[[f64; 2]] {
    if pts.len() < 3 {
        return pts;
    }
    let steps: Vec<f64> = pts.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).collect();
    let mut moving: Vec<f64> = steps.iter().copied().filter(|s| *s > 0.0).collect();
    if moving.is_empty() {
        return pts;
    }
    moving.sort_by(f64::total_cmp);
    let median = moving[moving.len() / 2];
    let limit = jump * median;
    // Pieces are runs of points joined by ordinary steps; step i joins points i and i + 1.
    let (mut best, mut best_len) = ((0, pts.len()), -1.0);
    let (mut start, mut len) = (0, 0.0);
    for (i, &s) in steps.iter().enumerate() {
        if s > limit {
            if len > best_len {
                (best, best_len) = ((start, i + 1), len);
            }
            (start, len) = (i + 1, 0.0);
        } else {
            len += s;
        }
    }
    if len > best_len {
        best = (start, pts.len());
    }
    &pts[best.0..best.1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_without_transits_is_whole() {
        let p = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [4.0, 0.0], [5.0, 0.0]];
        assert_eq!(longest_drawn_piece(&p, 3.0), &p[..]);
    }

    #[test]
    fn a_take_recorded_twice_keeps_one() {
        // An L drawn, a jump back to its start, the same L again: the first take wins the tie.
        let take = [[0.0, 0.0], [0.0, 1.0], [0.0, 2.0], [1.0, 2.0], [2.0, 2.0]];
        let twice: Vec<[f64; 2]> = take.iter().chain(take.iter()).copied().collect();
        assert_eq!(longest_drawn_piece(&twice, 2.0), &take[..]);
    }

    #[test]
    fn approach_stroke_is_cut() {
        // A fast approach (one step of 10) then a slow stroke of 4 unit steps.
        let p = [[10.0, 0.0], [0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [4.0, 0.0]];
        assert_eq!(longest_drawn_piece(&p, 5.0), &p[1..]);
    }

    #[test]
    fn a_closed_take_recorded_twice_keeps_one() {
        // A square drawn twice, as the recorder stores it: each take closed, the second starting
        // where the first ended, so no step is a transit.
        let take = [
            [0.0, 0.0],
            [1.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [2.0, 2.0],
            [1.0, 2.0],
            [0.0, 2.0],
            [0.0, 1.0],
            [0.0, 0.0],
        ];
        let twice: Vec<[f64; 2]> = take.iter().chain(take.iter()).copied().collect();
        assert_eq!(longest_drawn_piece(&twice, 12.0), &twice[..]);
        assert_eq!(one_take(&twice, 0.1), &take[..]);
        // Drawn once, it never retraces itself.
        assert_eq!(one_take(&take, 0.1), &take[..]);
        // Nor does a straight line: its halves lie side by side.
        let line: Vec<[f64; 2]> = (0..10).map(|i| [i as f64, 0.0]).collect();
        assert_eq!(one_take(&line, 0.1).len(), 10);
    }

    #[test]
    fn still_and_tiny_paths() {
        let p = [[1.0, 1.0]; 4];
        assert_eq!(longest_drawn_piece(&p, 2.0).len(), 4);
        assert_eq!(longest_drawn_piece(&p[..1], 2.0).len(), 1);
        assert_eq!(one_take(&p, 0.1).len(), 4);
    }
}
