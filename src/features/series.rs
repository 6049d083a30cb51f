//! Feature stages for gestures that arrive as series of vectors rather than video: data gloves,
//! accelerometers, tracked fingertip paths. A [`SeriesFeature`] turns one [`Sequence`] into
//! another (the classifier's input) and is serialised into model files, so that recognition
//! repeats the training pipeline exactly.
//!
//! Path conventions (EgoGestAR and image coordinates): a path is a 2-column sequence of `x y`
//! points, y grows DOWNWARD as in image rows and is never flipped (flipping it turns `up` into
//! `down`).

use serde::{Deserialize, Serialize};

use super::polyline::{arc_lengths, bbox, resample};
use super::sign::SignFeature;
use super::sign_keypoints::keypoint_frames;
use super::transit::{DEFAULT_JUMP, DEFAULT_RETRACE, longest_drawn_piece, one_take};
use crate::sequence::Sequence;
use crate::{Error, Result};

/// Default number of resampled points of a path (the EgoGestAR prototype's choice).
pub const DEFAULT_POINTS: usize = 32;
/// Default number of chain-code directions (Freeman's 8-neighbourhood).
pub const DEFAULT_DIRECTIONS: usize = 8;

fn default_points() -> usize {
    DEFAULT_POINTS
}

fn default_directions() -> usize {
    DEFAULT_DIRECTIONS
}

fn default_jump() -> f64 {
    DEFAULT_JUMP
}

fn default_retrace() -> f64 {
    DEFAULT_RETRACE
}

/// One series feature stage, with its parameters.
/// Most points a path may be resampled to: far beyond any gesture's detail, and a bound on what a
/// (corrupt or hostile) model file can make recognition allocate.
pub const MAX_POINTS: usize = 4096;

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SeriesFeature {
    /// The series unchanged.
    #[default]
    Raw,
    /// Every channel shifted to mean 0 and scaled to (population) standard deviation 1; a constant
    /// channel becomes all zeros.
    ZNormalised,
    /// Every channel joined with its derivative, estimated as Keogh and Pazzani do for derivative
    /// DTW: d_i = ((q_i - q_{i-1}) + (q_{i+1} - q_{i-1}) / 2) / 2, the ends copying their
    /// neighbour. Shape, not level, then drives the match. Output: `2 * dim` columns (the values,
    /// then the derivatives).
    WithDerivative,
    /// A 2-D path resampled by arc length to `points` points (>= 2), then centred on its bounding
    /// box and divided by the box's longest side, so that it lies in [-0.5, 0.5]^2 with the longer
    /// side spanning exactly 1. Output: `points` rows of `x y`.
    Path {
        /// Number of resampled points (default 32).
        #[serde(default = "default_points")]
        points: usize,
    },
    /// The normalised path of [`SeriesFeature::Path`] plus, per point, the unit direction of motion
    /// `cos sin` (towards the next point; the last point repeats the previous direction; `0 0` for
    /// a path of zero length) and the speed: the length of the ORIGINAL step that the point lies
    /// on, in normalised units per input row (arc-length resampling alone would make the speed
    /// constant). Output: `points` rows of `x y cos sin speed`.
    PathMotion {
        /// Number of resampled points (default 32).
        #[serde(default = "default_points")]
        points: usize,
    },
    /// The path of [`SeriesFeature::Path`] after its transit strokes are cut away: the path is
    /// split at steps longer than `jump` times its median step (a hand moving into place, a
    /// return to the start, a take recorded twice) and only the longest piece is kept; a path
    /// whose second part retraces its first within `retrace` of its size is cut to its first
    /// take before that (`super::transit`). Output: `points` rows of `x y`.
    PathTrimmed {
        /// Number of resampled points (default 32).
        #[serde(default = "default_points")]
        points: usize,
        /// Transit threshold in median steps (> 1, default 12).
        #[serde(default = "default_jump")]
        jump: f64,
        /// Retrace tolerance, a share of the path's size (>= 0, default 0.1; 0 cuts exact
        /// repeats only).
        #[serde(default = "default_retrace")]
        retrace: f64,
    },
    /// Freeman chain code: the path resampled by arc length to `points + 1` points, and the
    /// direction of each of the `points` steps quantised to `directions` codes. Code 0 is +x (to
    /// the right), codes increase towards +y (downward in image coordinates, so clockwise on the
    /// screen), code k is centred on the angle `k * 2 pi / directions`. A step of zero length
    /// repeats the previous code (0 at the start). Output: `points` rows of one symbol, as f64.
    ChainCode {
        /// Number of direction codes (>= 2, default 8).
        #[serde(default = "default_directions")]
        directions: usize,
        /// Number of codes (steps) per path (>= 1, default 32).
        #[serde(default = "default_points")]
        points: usize,
    },
    /// MediaPipe Holistic keypoint rows (98 values: 7 pose points and both hands,
    /// [`super::sign_keypoints`]) read as body frames, then the sign feature
    /// ([`SignFeature`]): what a holistic tracker's frames give, from files.
    SignKeypoints(SignFeature),
}

impl SeriesFeature {
    /// Short name for the command line and reports.
    pub fn name(&self) -> &'static str {
        match self {
            SeriesFeature::Raw => "raw",
            SeriesFeature::ZNormalised => "znorm",
            SeriesFeature::WithDerivative => "derivative",
            SeriesFeature::Path { .. } => "path",
            SeriesFeature::PathMotion { .. } => "path-motion",
            SeriesFeature::PathTrimmed { .. } => "path-trim",
            SeriesFeature::ChainCode { .. } => "chain",
            SeriesFeature::SignKeypoints(_) => "sign-keypoints",
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        match *self {
            SeriesFeature::Raw | SeriesFeature::ZNormalised | SeriesFeature::WithDerivative => Ok(()),
            SeriesFeature::Path { points } | SeriesFeature::PathMotion { points } => {
                if !(2..=MAX_POINTS).contains(&points) {
                    return Err(Error::config(format!(
                        "series feature {}: points must be 2 to {MAX_POINTS} (got {points}; 32 is usual)",
                        self.name()
                    )));
                }
                Ok(())
            }
            SeriesFeature::PathTrimmed { points, jump, retrace } => {
                SeriesFeature::Path { points }.validate()?;
                if !(retrace.is_finite() && retrace >= 0.0) {
                    return Err(Error::config(format!(
                        "series feature path-trim: retrace must be a finite number >= 0 (got {retrace}; 0.1 is usual)"
                    )));
                }
                if !(jump.is_finite() && jump > 1.0) {
                    return Err(Error::config(format!(
                        "series feature path-trim: jump must be a finite number above 1 (got {jump}; 12 is usual)"
                    )));
                }
                Ok(())
            }
            SeriesFeature::ChainCode { directions, points } => {
                if directions < 2 {
                    return Err(Error::config(format!(
                        "series feature chain_code: directions must be at least 2 (got {directions}; 8 is usual)"
                    )));
                }
                if !(1..=MAX_POINTS).contains(&points) {
                    return Err(Error::config(format!(
                        "series feature chain_code: points must be 1 to {MAX_POINTS} (got {points}; 32 is usual)"
                    )));
                }
                Ok(())
            }
            SeriesFeature::SignKeypoints(ref f) => f.validate(),
        }
    }

    /// Computes the feature of `seq`. Errors on invalid parameters, an empty sequence, non-finite
    /// values, or (for the path kinds) a sequence that is not 2 columns wide.
    pub fn apply(&self, seq: &Sequence) -> Result<Sequence> {
        self.validate()?;
        if seq.is_empty() {
            return Err(Error::data(format!("series feature {}: the sequence is empty", self.name())));
        }
        if seq.as_slice().iter().any(|v| !v.is_finite()) {
            return Err(Error::data(format!(
                "series feature {}: the sequence holds a NaN or infinite value",
                self.name()
            )));
        }
        match *self {
            SeriesFeature::Raw => Ok(seq.clone()),
            SeriesFeature::ZNormalised => Ok(znormalise(seq)),
            SeriesFeature::WithDerivative => Ok(with_derivative(seq)),
            SeriesFeature::Path { points } => {
                let pts = as_points(seq, self.name())?;
                let path = normalise(&resample(&pts, points));
                rows_to_sequence(2, path.iter().flat_map(|p| *p))
            }
            SeriesFeature::PathTrimmed { points, jump, retrace } => {
                let pts = as_points(seq, self.name())?;
                let take = longest_drawn_piece(one_take(&pts, retrace), jump);
                let path = normalise(&resample(take, points));
                rows_to_sequence(2, path.iter().flat_map(|p| *p))
            }
            SeriesFeature::PathMotion { points } => path_motion(&as_points(seq, self.name())?, points),
            SeriesFeature::ChainCode { directions, points } => {
                let pts = as_points(seq, self.name())?;
                let path = resample(&pts, points + 1);
                let mut codes = Vec::with_capacity(points);
                let mut last = 0.0;
                let step = std::f64::consts::TAU / directions as f64;
                for w in path.windows(2) {
                    let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
                    if dx != 0.0 || dy != 0.0 {
                        // Round to the nearest code centre; rem_euclid folds negative angles.
                        let k = (dy.atan2(dx) / step).round().rem_euclid(directions as f64);
                        // `+ 0.0` turns the -0 that rounding a tiny negative angle gives into 0.
                        last = k + 0.0;
                    }
                    codes.push(last);
                }
                Sequence::from_vec(1, codes)
            }
            SeriesFeature::SignKeypoints(ref f) => f.apply(&keypoint_frames(seq)?),
        }
    }
}

/// `seq` with the Keogh-Pazzani derivative estimate of every channel appended (see
/// [`SeriesFeature::WithDerivative`]).
pub fn with_derivative(seq: &Sequence) -> Sequence {
    let (n, d) = (seq.len(), seq.dim());
    let mut out = Sequence::new(2 * d);
    let mut row = vec![0.0; 2 * d];
    for i in 0..n {
        for c in 0..d {
            row[c] = seq.row(i)[c];
            row[d + c] = if n < 3 {
                0.0
            } else {
                let j = i.clamp(1, n - 2);
                let (a, b, e) = (seq.row(j - 1)[c], seq.row(j)[c], seq.row(j + 1)[c]);
                ((b - a) + (e - a) / 2.0) / 2.0
            };
        }
        out.push(&row);
    }
    out
}

/// Z-normalises every channel of `seq` over time (population standard deviation); a constant
/// channel becomes zeros rather than NaN.
pub fn znormalise(seq: &Sequence) -> Sequence {
    let mut data = seq.as_slice().to_vec();
    znormalise_in_place(&mut data, seq.dim());
    // The shape is unchanged, so this cannot fail; fall back to the input to stay panic-free.
    Sequence::from_vec(seq.dim(), data).unwrap_or_else(|_| seq.clone())
}

/// Z-normalises row-major `data` of `dim` columns in place, per column.
pub(crate) fn znormalise_in_place(data: &mut [f64], dim: usize) {
    if dim == 0 || data.is_empty() {
        return;
    }
    let n = (data.len() / dim) as f64;
    for c in 0..dim {
        let mean = data.iter().skip(c).step_by(dim).sum::<f64>() / n;
        let var = data.iter().skip(c).step_by(dim).map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        let sd = var.sqrt();
        // A channel whose spread is rounding noise of its level is constant: zeros, not noise
        // blown up to unit variance.
        let constant = sd <= 1e-12 * mean.abs().max(1e-300);
        for v in data.iter_mut().skip(c).step_by(dim) {
            *v = if constant { 0.0 } else { (*v - mean) / sd };
        }
    }
}

fn as_points(seq: &Sequence, name: &str) -> Result<Vec<[f64; 2]>> {
    if seq.dim() != 2 {
        return Err(Error::data(format!(
            "series feature {name}: a path needs 2 columns (x y), the sequence has {}",
            seq.dim()
        )));
    }
    Ok(seq.rows().map(|r| [r[0], r[1]]).collect())
}

fn rows_to_sequence(dim: usize, values: impl Iterator<Item = f64>) -> Result<Sequence> {
    Sequence::from_vec(dim, values.collect())
}

/// Centres on the bounding box and divides by its longest side (a point stays at the origin).
fn normalise(pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let (cx, cy, side) = bbox(pts);
    let scale = if side > 0.0 { 1.0 / side } else { 0.0 };
    pts.iter().map(|p| [(p[0] - cx) * scale, (p[1] - cy) * scale]).collect()
}

fn path_motion(pts: &[[f64; 2]], points: usize) -> Result<Sequence> {
    let res = resample(pts, points);
    let (_, _, side) = bbox(&res);
    let scale = if side > 0.0 { 1.0 / side } else { 0.0 };
    let path = normalise(&res);
    let s = arc_lengths(pts);
    let total = s[s.len() - 1];
    let mut out = Vec::with_capacity(points * 5);
    let mut dir = [0.0, 0.0];
    let mut seg = 0;
    for k in 0..points {
        if k + 1 < points {
            let (dx, dy) = (path[k + 1][0] - path[k][0], path[k + 1][1] - path[k][1]);
            let len = dx.hypot(dy);
            if len > 0.0 {
                dir = [dx / len, dy / len];
            }
        }
        // The original step (one input row to the next) on which this point lies; zero-length
        // steps (the finger at rest) are skipped, as the resampled point lies on a moving one.
        let target = total * k as f64 / (points - 1) as f64;
        while seg + 2 < s.len() && (s[seg + 1] < target || s[seg + 1] <= s[seg]) {
            seg += 1;
        }
        let speed = if pts.len() > 1 { (s[seg + 1] - s[seg]) * scale } else { 0.0 };
        out.extend_from_slice(&[path[k][0], path[k][1], dir[0], dir[1], speed]);
    }
    // The last point repeats the previous direction: nothing to do, `dir` carries over. The first
    // point of a path whose first steps are all zero gets the first non-zero direction instead of
    // 0 0, so fix the leading zeros.
    let first = (0..points).map(|k| [out[k * 5 + 2], out[k * 5 + 3]]).find(|d| d[0] != 0.0 || d[1] != 0.0);
    if let Some(d) = first {
        for k in 0..points {
            if out[k * 5 + 2] != 0.0 || out[k * 5 + 3] != 0.0 {
                break;
            }
            out[k * 5 + 2] = d[0];
            out[k * 5 + 3] = d[1];
        }
    }
    Sequence::from_vec(5, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq(rows: &[[f64; 2]]) -> Sequence {
        Sequence::from_rows(&rows.iter().map(|r| r.to_vec()).collect::<Vec<_>>()).unwrap()
    }

    #[test]
    fn path_is_translation_and_scale_invariant() {
        let base = [[0.0, 0.0], [1.0, 0.5], [1.0, 0.5], [3.0, 2.0], [2.0, 4.0], [0.5, 3.0]];
        let moved: Vec<[f64; 2]> = base.iter().map(|p| [p[0] * 7.5 + 100.0, p[1] * 7.5 - 40.0]).collect();
        let f = SeriesFeature::Path { points: 16 };
        let a = f.apply(&seq(&base)).unwrap();
        let b = f.apply(&seq(&moved)).unwrap();
        assert_eq!(a.len(), 16);
        for (x, y) in a.as_slice().iter().zip(b.as_slice()) {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
        // The longer side spans exactly 1, centred on 0.
        let ys: Vec<f64> = a.rows().map(|r| r[1]).collect();
        let (lo, hi) = ys.iter().fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
        assert!((hi - lo - 1.0).abs() < 1e-12 && (hi + lo).abs() < 1e-12);
    }

    #[test]
    fn trimmed_path_of_a_repeated_take_is_the_take() {
        let take = [[0.0, 0.0], [0.0, 1.0], [0.0, 2.0], [1.0, 2.0], [2.0, 2.0], [2.0, 3.0]];
        let twice: Vec<[f64; 2]> = take.iter().chain(take.iter()).copied().collect();
        let f = SeriesFeature::PathTrimmed { points: 9, jump: 2.0, retrace: 0.1 };
        let once = SeriesFeature::Path { points: 9 }.apply(&seq(&take)).unwrap();
        assert_eq!(f.apply(&seq(&twice)).unwrap(), once);
        // Without a transit the trimmed path is the plain path.
        assert_eq!(f.apply(&seq(&take)).unwrap(), once);
        assert!(SeriesFeature::PathTrimmed { points: 9, jump: 1.0, retrace: 0.1 }.validate().is_err());
        assert!(SeriesFeature::PathTrimmed { points: 9, jump: 2.0, retrace: -1.0 }.validate().is_err());
        let d: SeriesFeature = serde_json::from_str(r#"{"kind":"path_trimmed"}"#).unwrap();
        assert_eq!(d, SeriesFeature::PathTrimmed { points: 32, jump: 12.0, retrace: 0.1 });
    }

    #[test]
    fn resampled_points_are_equally_spaced() {
        let f = SeriesFeature::Path { points: 5 };
        let p = f.apply(&seq(&[[0.0, 0.0], [3.0, 0.0], [3.0, 1.0]])).unwrap();
        // Length 4 in steps of 1: (0,0) (1,0) (2,0) (3,0) (3,1), then normalised by side 3.
        let want = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [3.0, 1.0]];
        for (r, w) in p.rows().zip(want) {
            assert!((r[0] - (w[0] - 1.5) / 3.0).abs() < 1e-12 && (r[1] - (w[1] - 0.5) / 3.0).abs() < 1e-12);
        }
    }

    #[test]
    fn zero_length_path_is_zeros() {
        let f = SeriesFeature::PathMotion { points: 4 };
        let p = f.apply(&seq(&[[5.0, 5.0], [5.0, 5.0]])).unwrap();
        assert!(p.as_slice().iter().all(|v| *v == 0.0));
        let c = SeriesFeature::ChainCode { directions: 8, points: 3 }.apply(&seq(&[[1.0, 1.0]])).unwrap();
        assert_eq!(c.as_slice(), &[0.0, 0.0, 0.0]);
    }

    #[test]
    fn chain_codes_of_lines() {
        let f = SeriesFeature::ChainCode { directions: 8, points: 10 };
        let right: Vec<[f64; 2]> = (0..20).map(|i| [i as f64, 2.0]).collect();
        assert!(f.apply(&seq(&right)).unwrap().as_slice().iter().all(|v| *v == 0.0));
        // y grows downward: moving down the image is +y, code 2; up is code 6; left is 4.
        let down: Vec<[f64; 2]> = (0..20).map(|i| [0.0, i as f64]).collect();
        assert!(f.apply(&seq(&down)).unwrap().as_slice().iter().all(|v| *v == 2.0));
        let up: Vec<[f64; 2]> = (0..20).map(|i| [0.0, -(i as f64)]).collect();
        assert!(f.apply(&seq(&up)).unwrap().as_slice().iter().all(|v| *v == 6.0));
        let left: Vec<[f64; 2]> = (0..20).map(|i| [-(i as f64), 0.0]).collect();
        assert!(f.apply(&seq(&left)).unwrap().as_slice().iter().all(|v| *v == 4.0));
        // Just below +x (angle -> 2 pi) folds to code 0, never `directions`.
        let c = f.apply(&seq(&[[0.0, 0.0], [1.0, -1e-9]])).unwrap();
        assert!(c.as_slice().iter().all(|v| *v == 0.0));
    }

    #[test]
    fn path_motion_directions_and_speed() {
        // Rows 0..4 move right one unit per row, then rest.
        let rows: Vec<[f64; 2]> = (0..5).map(|i| [i as f64, 0.0]).chain([[4.0, 0.0]; 3]).collect();
        let p = SeriesFeature::PathMotion { points: 5 }.apply(&seq(&rows)).unwrap();
        assert_eq!(p.dim(), 5);
        for r in p.rows() {
            assert_eq!((r[2], r[3]), (1.0, 0.0));
            assert!((r[4] - 0.25).abs() < 1e-12, "speed {}", r[4]);
        }
    }

    #[test]
    fn znorm_constant_channel_is_zero() {
        let s = Sequence::from_rows(&[vec![3.0, 1.0], vec![3.0, 2.0], vec![3.0, 3.0]]).unwrap();
        let z = SeriesFeature::ZNormalised.apply(&s).unwrap();
        let d = SeriesFeature::WithDerivative.apply(&s).unwrap();
        assert_eq!(d.dim(), 2 * s.dim());
        assert!(d.as_slice().iter().all(|v| v.is_finite()));
        assert!(z.rows().all(|r| r[0] == 0.0));
        let col: Vec<f64> = z.rows().map(|r| r[1]).collect();
        let sd = (2.0f64 / 3.0).sqrt();
        assert!((col[0] + 1.0 / sd).abs() < 1e-12 && col[1].abs() < 1e-12);
    }

    #[test]
    fn bad_parameters_and_inputs() {
        assert!(matches!(SeriesFeature::Path { points: 0 }.validate(), Err(Error::Config(_))));
        assert!(matches!(
            SeriesFeature::ChainCode { directions: 1, points: 8 }.validate(),
            Err(Error::Config(_))
        ));
        assert!(matches!(
            SeriesFeature::ChainCode { directions: 8, points: 0 }.validate(),
            Err(Error::Config(_))
        ));
        let three = Sequence::from_rows(&[vec![1.0, 2.0, 3.0]]).unwrap();
        assert!(SeriesFeature::Path { points: 8 }.apply(&three).is_err());
        assert!(SeriesFeature::Raw.apply(&Sequence::new(2)).is_err());
    }

    #[test]
    fn serde_defaults() {
        let f: SeriesFeature = serde_json::from_str(r#"{"kind":"path"}"#).unwrap();
        assert_eq!(f, SeriesFeature::Path { points: 32 });
        let c: SeriesFeature = serde_json::from_str(r#"{"kind":"chain_code"}"#).unwrap();
        assert_eq!(c, SeriesFeature::ChainCode { directions: 8, points: 32 });
        let back: SeriesFeature = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
    }
}
