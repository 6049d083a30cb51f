//! The gesture lexicon: every sign as timed keyframes of both arms' joint angles and hand shapes.
//!
//! One lexicon feeds both the synthetic-video renderer (a performer's arms follow the keyframes)
//! and the robot (the same keyframes retargeted to HOAP-2 joints), so it is kept in joint angles,
//! not pixels.
//!
//! Angle conventions (degrees), the same for both arms (mirror-symmetric, so that a symmetric sign
//! has equal numbers on both sides); they follow the HOAP-2 arm so that retargeting is a matter of
//! per-side signs and limits:
//! - `shoulder_pitch`: 0 = arm straight forward, +90 = hanging at the side, -90 = straight up.
//! - `shoulder_roll`: abduction, 0 = in the sagittal plane, positive = away from the body (sideways).
//! - `shoulder_yaw`: rotation of the upper arm about its own axis, positive = inward.
//! - `elbow`: flexion, 0 = straight, positive bends the forearm (up to about 115).
//! - `wrist`: flexion of the hand, positive = palm-ward.

use std::path::Path;

use serde::{Deserialize, Serialize};

/// The shape of a hand at a keyframe.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HandShape {
    /// Flat open hand, fingers together.
    #[default]
    Open,
    /// Closed fist.
    Fist,
    /// Index finger extended.
    Point,
}

/// One arm's joint angles (degrees) and hand shape at a keyframe.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmPose {
    pub shoulder_pitch: f64,
    pub shoulder_roll: f64,
    pub shoulder_yaw: f64,
    pub elbow: f64,
    #[serde(default)]
    pub wrist: f64,
    #[serde(default)]
    pub hand: HandShape,
}

impl ArmPose {
    /// Arm hanging relaxed at the side: the neutral pose every gesture starts and ends in.
    pub const REST: ArmPose = ArmPose {
        shoulder_pitch: 90.0,
        shoulder_roll: 8.0,
        shoulder_yaw: 0.0,
        elbow: 10.0,
        wrist: 0.0,
        hand: HandShape::Open,
    };
}

/// Both arms at one instant. `t` is the fraction of the gesture's duration, in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Keyframe {
    pub t: f64,
    pub left: ArmPose,
    pub right: ArmPose,
}

/// One sign: a name, a nominal duration and keyframes in increasing `t`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gesture {
    /// Upper-case gloss, e.g. `ABOVE`.
    pub name: String,
    /// A sentence describing the sign, as a dictionary would.
    #[serde(default)]
    pub description: String,
    /// Nominal duration in seconds.
    pub duration_s: f64,
    pub keyframes: Vec<Keyframe>,
}

/// A named set of gestures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lexicon {
    pub gestures: Vec<Gesture>,
}

impl Lexicon {
    /// The gesture called `name` (case-insensitive).
    pub fn get(&self, name: &str) -> Option<&Gesture> {
        self.gestures.iter().find(|g| g.name.eq_ignore_ascii_case(name))
    }
}

/// System A's five gestures, in the paper's order.
pub const SYSTEM_A: [&str; 5] = ["ABOVE", "BELOW", "ARISE", "AFRAID", "ACROSS"];

/// System B's gestures: the eleven its paper names, rounded out with five more ISL signs of the
/// same kind (two-arm movements in front of the body).
pub const SYSTEM_B: [&str; 16] = [
    "ALONE", "ARISE", "PRISONER", "BESIDE", "FLAG", "ASCEND", "MIDDLE", "MARRY", "ADVANCE", "ALL_GONE",
    "ALL", "AFTER", "AGAINST", "BEFORE", "BRIDGE", "CLOSE",
];

/// Allowed shoulder pitch (degrees): a range that both a human arm and the HOAP-2 reach.
pub const SHOULDER_PITCH_RANGE: (f64, f64) = (-90.0, 150.0);
/// Allowed shoulder roll (abduction, degrees).
pub const SHOULDER_ROLL_RANGE: (f64, f64) = (0.0, 95.0);
/// Allowed shoulder yaw (degrees, positive inward).
pub const SHOULDER_YAW_RANGE: (f64, f64) = (-90.0, 90.0);
/// Allowed elbow flexion (degrees).
pub const ELBOW_RANGE: (f64, f64) = (0.0, 115.0);
/// Allowed wrist flexion (degrees).
pub const WRIST_RANGE: (f64, f64) = (-60.0, 60.0);

/// How far (degrees, every angle) a gesture's first and last keyframes may be from
/// [`ArmPose::REST`]: every sign starts and ends with the arms hanging.
pub const REST_TOLERANCE_DEG: f64 = 10.0;

/// The lexicon shipped with mudra, embedded at build time.
const BUILTIN_JSON: &str = include_str!("../assets/lexicon.json");

impl ArmPose {
    /// The four joint angles and the wrist, in the order pitch, roll, yaw, elbow, wrist.
    pub fn angles(&self) -> [f64; 5] {
        [self.shoulder_pitch, self.shoulder_roll, self.shoulder_yaw, self.elbow, self.wrist]
    }

    /// A pose with the given angles (same order as [`ArmPose::angles`]) and hand shape.
    pub fn from_angles(a: [f64; 5], hand: HandShape) -> ArmPose {
        ArmPose {
            shoulder_pitch: a[0],
            shoulder_roll: a[1],
            shoulder_yaw: a[2],
            elbow: a[3],
            wrist: a[4],
            hand,
        }
    }

    /// This pose with every angle clamped into its allowed range (NaN becomes the rest value).
    pub fn clamped(&self) -> ArmPose {
        let rest = ArmPose::REST.angles();
        let mut a = self.angles();
        for (k, v) in a.iter_mut().enumerate() {
            let (lo, hi) = ANGLE_RANGES[k];
            *v = if v.is_finite() { v.clamp(lo, hi) } else { rest[k] };
        }
        ArmPose::from_angles(a, self.hand)
    }

    /// The first angle out of range, as a message, or `None` when the pose is valid.
    fn range_error(&self) -> Option<String> {
        for (k, v) in self.angles().iter().enumerate() {
            let (lo, hi) = ANGLE_RANGES[k];
            if !v.is_finite() || *v < lo || *v > hi {
                return Some(format!("{} = {v} is outside [{lo}, {hi}]", ANGLE_NAMES[k]));
            }
        }
        None
    }
}

const ANGLE_RANGES: [(f64, f64); 5] =
    [SHOULDER_PITCH_RANGE, SHOULDER_ROLL_RANGE, SHOULDER_YAW_RANGE, ELBOW_RANGE, WRIST_RANGE];
const ANGLE_NAMES: [&str; 5] = ["shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist"];

impl Gesture {
    /// Checks the gesture: an upper-case name, a positive duration, at least two keyframes with
    /// `t` strictly increasing from 0 to 1, every angle in range, first and last poses at rest.
    pub fn validate(&self) -> crate::Result<()> {
        let bad = |msg: String| crate::Error::data(format!("gesture {:?}: {msg}", self.name));
        if self.name.is_empty()
            || !self.name.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
        {
            return Err(bad("the name must be upper-case letters, digits and '_'".into()));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 60.0) {
            return Err(bad(format!("duration_s = {} must be in (0, 60]", self.duration_s)));
        }
        let kf = &self.keyframes;
        if kf.len() < 2 {
            return Err(bad("needs at least two keyframes".into()));
        }
        if kf[0].t != 0.0 || kf[kf.len() - 1].t != 1.0 {
            return Err(bad("the first keyframe must have t = 0 and the last t = 1".into()));
        }
        for (i, k) in kf.iter().enumerate() {
            if !k.t.is_finite() || (i > 0 && k.t <= kf[i - 1].t) {
                return Err(bad(format!("keyframe {i}: t = {} does not increase", k.t)));
            }
            for (side, pose) in [("left", &k.left), ("right", &k.right)] {
                if let Some(e) = pose.range_error() {
                    return Err(bad(format!("keyframe {i}, {side} arm: {e}")));
                }
            }
        }
        let rest = ArmPose::REST.angles();
        for (i, k) in [(0, &kf[0]), (kf.len() - 1, &kf[kf.len() - 1])] {
            for (side, pose) in [("left", &k.left), ("right", &k.right)] {
                let far = pose.angles().iter().zip(rest).any(|(a, r)| (a - r).abs() > REST_TOLERANCE_DEG);
                if far {
                    return Err(bad(format!(
                        "keyframe {i}, {side} arm must be within {REST_TOLERANCE_DEG} degrees of the rest pose"
                    )));
                }
            }
        }
        Ok(())
    }

    /// Both arms' pose at phase `t` in [0, 1] (clamped; NaN reads as 0).
    ///
    /// Each angle follows a monotone cubic Hermite curve through the keyframes (Fritsch-Carlson
    /// tangents, zero velocity at the ends): smooth like a cubic spline, but it never overshoots
    /// a keyframe, so interpolated angles stay inside the allowed ranges. The hand shape switches
    /// half-way between two keyframes.
    pub fn pose_at(&self, t: f64) -> Keyframe {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let kf = &self.keyframes;
        match kf.len() {
            0 => {
                return Keyframe { t, left: ArmPose::REST, right: ArmPose::REST };
            }
            1 => return Keyframe { t, ..kf[0] },
            _ => {}
        }
        // The segment [i, i+1] holding t (times are increasing; t before the first key clamps).
        let i = kf.partition_point(|k| k.t <= t).saturating_sub(1).min(kf.len() - 2);
        let (t0, t1) = (kf[i].t, kf[i + 1].t);
        let h = t1 - t0;
        if h.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Keyframe { t, ..kf[i + 1] };
        }
        let s = ((t - t0) / h).clamp(0.0, 1.0);
        let arm = |get: fn(&Keyframe) -> &ArmPose| {
            let mut out = [0.0; 5];
            for (j, o) in out.iter_mut().enumerate() {
                let y = |k: usize| get(&kf[k]).angles()[j];
                let m0 = tangent(kf, i, j, get);
                let m1 = tangent(kf, i + 1, j, get);
                let (y0, y1) = (y(i), y(i + 1));
                // The curve is monotone on the segment; the clamp only removes rounding, so
                // that a keyframe at a joint limit is never exceeded by 1e-14.
                *o = hermite(y0, y1, m0 * h, m1 * h, s).clamp(y0.min(y1), y0.max(y1));
            }
            let hand = if s < 0.5 { get(&kf[i]).hand } else { get(&kf[i + 1]).hand };
            ArmPose::from_angles(out, hand)
        };
        Keyframe { t, left: arm(|k| &k.left), right: arm(|k| &k.right) }
    }
}

/// Cubic Hermite basis on [0, 1] with end values `y0`, `y1` and end slopes (already scaled by the
/// segment length) `m0`, `m1`.
fn hermite(y0: f64, y1: f64, m0: f64, m1: f64, s: f64) -> f64 {
    let s2 = s * s;
    let s3 = s2 * s;
    (2.0 * s3 - 3.0 * s2 + 1.0) * y0 + (s3 - 2.0 * s2 + s) * m0 + (-2.0 * s3 + 3.0 * s2) * y1 + (s3 - s2) * m1
}

/// Fritsch-Butland tangent of angle `j` at keyframe `k` (per unit of t): zero at the ends and at
/// local extrema, else the weighted harmonic mean of the neighbouring secants, which keeps every
/// segment monotone.
fn tangent(kf: &[Keyframe], k: usize, j: usize, get: fn(&Keyframe) -> &ArmPose) -> f64 {
    if k == 0 || k + 1 >= kf.len() {
        return 0.0;
    }
    let (h0, h1) = (kf[k].t - kf[k - 1].t, kf[k + 1].t - kf[k].t);
    if !(h0 > 0.0 && h1 > 0.0) {
        return 0.0;
    }
    let y = |i: usize| get(&kf[i]).angles()[j];
    let d0 = (y(k) - y(k - 1)) / h0;
    let d1 = (y(k + 1) - y(k)) / h1;
    if d0 * d1 <= 0.0 {
        return 0.0;
    }
    3.0 * (h0 + h1) / ((2.0 * h1 + h0) / d0 + (h1 + 2.0 * h0) / d1)
}

impl Lexicon {
    /// The lexicon shipped with mudra (`assets/lexicon.json`): System A's five gestures and
    /// System B's sixteen (ARISE is in both), twenty in all. It is validated by the test suite, so
    /// parsing it cannot fail at run time.
    pub fn builtin() -> Lexicon {
        // The embedded file is checked by `builtin_lexicon_is_valid`; a failure here is a build
        // defect, not bad user input.
        Lexicon::from_json(BUILTIN_JSON).expect("assets/lexicon.json is valid (checked by the tests)")
    }

    /// Parses a lexicon from JSON (the format of `assets/lexicon.json`) and validates it.
    pub fn from_json(json: &str) -> crate::Result<Lexicon> {
        let lex: Lexicon = serde_json::from_str(json)
            .map_err(|e| crate::Error::data(format!("the lexicon JSON is malformed: {e}")))?;
        lex.validate()?;
        Ok(lex)
    }

    /// Reads a lexicon file (the format of `assets/lexicon.json`) and validates it. Every error
    /// names the file; a malformed document also its line and column.
    pub fn load(path: &Path) -> crate::Result<Lexicon> {
        let text = std::fs::read_to_string(path).map_err(|e| crate::Error::io(path, e))?;
        Lexicon::parse(&text, path)
    }

    /// Parses and validates the text of a lexicon file; `path` names it in errors.
    pub fn parse(json: &str, path: &Path) -> crate::Result<Lexicon> {
        let lex: Lexicon = serde_json::from_str(json).map_err(|e| {
            crate::Error::input(
                path,
                format!("is not a valid lexicon: {e}; see assets/lexicon.json for the format"),
            )
        })?;
        lex.validate().map_err(|e| crate::Error::input(path, format!("is not a valid lexicon: {e}")))?;
        Ok(lex)
    }

    /// Checks every gesture ([`Gesture::validate`]) and that names are unique (case-insensitive).
    pub fn validate(&self) -> crate::Result<()> {
        if self.gestures.is_empty() {
            return Err(crate::Error::data("the lexicon has no gestures"));
        }
        for (i, g) in self.gestures.iter().enumerate() {
            g.validate()?;
            if self.gestures[..i].iter().any(|o| o.name.eq_ignore_ascii_case(&g.name)) {
                return Err(crate::Error::data(format!("gesture {:?} appears twice in the lexicon", g.name)));
            }
        }
        Ok(())
    }

    /// The gestures called `names`, in that order; an unknown name is an error that lists the
    /// known ones.
    pub fn select<S: AsRef<str>>(&self, names: &[S]) -> crate::Result<Vec<&Gesture>> {
        names
            .iter()
            .map(|n| {
                self.get(n.as_ref()).ok_or_else(|| {
                    let known: Vec<&str> = self.gestures.iter().map(|g| g.name.as_str()).collect();
                    crate::Error::config(format!(
                        "unknown gesture {:?}; the lexicon has {}",
                        n.as_ref(),
                        known.join(", ")
                    ))
                })
            })
            .collect()
    }

    /// The names of all gestures, in lexicon order.
    pub fn names(&self) -> Vec<&str> {
        self.gestures.iter().map(|g| g.name.as_str()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_lexicon_is_valid() {
        let lex = Lexicon::from_json(BUILTIN_JSON).unwrap();
        assert!(lex.gestures.len() >= 20);
        for name in SYSTEM_A.iter().chain(SYSTEM_B.iter()) {
            let g = lex.get(name).unwrap_or_else(|| panic!("{name} missing"));
            assert!(!g.description.is_empty(), "{name} has no description");
        }
        assert!(SYSTEM_B.len() >= 15);
    }

    #[test]
    fn pose_at_hits_keyframes_and_stays_in_range() {
        let lex = Lexicon::builtin();
        for g in &lex.gestures {
            for k in &g.keyframes {
                let p = g.pose_at(k.t);
                for (a, b) in p.left.angles().iter().zip(k.left.angles()) {
                    assert!((a - b).abs() < 1e-9, "{} at t={}", g.name, k.t);
                }
                for (a, b) in p.right.angles().iter().zip(k.right.angles()) {
                    assert!((a - b).abs() < 1e-9, "{} at t={}", g.name, k.t);
                }
            }
            for i in 0..=200 {
                let p = g.pose_at(i as f64 / 200.0);
                assert!(p.left.range_error().is_none() && p.right.range_error().is_none(), "{}", g.name);
            }
        }
    }

    #[test]
    fn pose_at_is_monotone_between_keys_and_smooth() {
        let g = Gesture {
            name: "T".into(),
            description: String::new(),
            duration_s: 1.0,
            keyframes: vec![
                Keyframe { t: 0.0, left: ArmPose::REST, right: ArmPose::REST },
                Keyframe {
                    t: 0.5,
                    left: ArmPose { shoulder_pitch: 0.0, ..ArmPose::REST },
                    right: ArmPose::REST,
                },
                Keyframe { t: 1.0, left: ArmPose::REST, right: ArmPose::REST },
            ],
        };
        let mut prev = g.pose_at(0.0).left.shoulder_pitch;
        for i in 1..=50 {
            let v = g.pose_at(i as f64 / 100.0).left.shoulder_pitch;
            assert!(v <= prev + 1e-12);
            prev = v;
        }
        // Zero velocity at the ends and at the extremum.
        assert!((g.pose_at(1e-4).left.shoulder_pitch - 90.0).abs() < 0.01);
        assert!((g.pose_at(0.5 + 1e-4).left.shoulder_pitch).abs() < 0.01);
        assert_eq!(g.pose_at(f64::NAN).left, ArmPose::REST);
    }

    #[test]
    fn validation_names_the_problem() {
        let mut lex = Lexicon::builtin();
        lex.gestures[0].keyframes[1].left.elbow = 170.0;
        let e = lex.validate().unwrap_err().to_string();
        assert!(e.contains("elbow") && e.contains(&lex.gestures[0].name), "{e}");
        let mut lex = Lexicon::builtin();
        let dup = lex.gestures[0].clone();
        lex.gestures.push(dup);
        assert!(lex.validate().unwrap_err().to_string().contains("twice"));
        let mut lex = Lexicon::builtin();
        lex.gestures[1].keyframes[2].t = 0.0;
        assert!(lex.validate().is_err());
        assert!(Lexicon::from_json("{").is_err());
        assert!(lex.select(&["NOPE"]).unwrap_err().to_string().contains("ABOVE"));
    }
}
