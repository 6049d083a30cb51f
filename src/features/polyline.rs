//! Polylines of 2-D points: their arc lengths, resampling by arc length, and bounding boxes.
//! The path features (`series`) and the transit cutter (`transit`) both build on these.

/// Cumulative arc length at every input point.
pub(crate) fn arc_lengths(pts: &[[f64; 2]]) -> Vec<f64> {
    let mut s = Vec::with_capacity(pts.len());
    let mut acc = 0.0;
    s.push(0.0);
    for w in pts.windows(2) {
        acc += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        s.push(acc);
    }
    s
}

/// `count` points equally spaced along the polyline `pts` (>= 1 point), from its first point to
/// its last. Repeated points are zero-length segments and simply skipped; a path of zero length
/// gives `count` copies of its point.
pub(crate) fn resample(pts: &[[f64; 2]], count: usize) -> Vec<[f64; 2]> {
    let s = arc_lengths(pts);
    let total = s[s.len() - 1];
    let mut out = Vec::with_capacity(count);
    if total <= 0.0 || pts.len() == 1 {
        out.resize(count, pts[0]);
        return out;
    }
    let mut seg = 0;
    for k in 0..count {
        let target = if count == 1 { 0.0 } else { total * k as f64 / (count - 1) as f64 };
        // Advance to the segment [s[seg], s[seg+1]] that contains the target.
        while seg + 2 < s.len() && s[seg + 1] < target {
            seg += 1;
        }
        let len = s[seg + 1] - s[seg];
        let t = if len > 0.0 { ((target - s[seg]) / len).clamp(0.0, 1.0) } else { 0.0 };
        let (a, b) = (pts[seg], pts[seg + 1]);
        out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
    }
    // Land exactly on the end point, whatever the rounding of the cumulative sums.
    if count > 1 {
        out[count - 1] = pts[pts.len() - 1];
    }
    out
}

/// Centre and scale of the bounding box: (cx, cy, longest side).
pub(crate) fn bbox(pts: &[[f64; 2]]) -> (f64, f64, f64) {
    let (mut x0, mut y0, mut x1, mut y1) =
        (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in pts {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    (0.5 * (x0 + x1), 0.5 * (y0 + y1), (x1 - x0).max(y1 - y0))
}
