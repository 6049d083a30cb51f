//! Sign features from the body and both hands ([`BodyFrame`]s: a holistic tracker's, or the
//! keypoint files of [`super::sign_keypoints`]): one row a frame, resampled to a fixed number
//! of frames, that reads the same for any signer, at any distance, and for either handedness.
//!
//! Every frame is put in body coordinates first: the origin between the shoulders, the x axis
//! along the shoulder line (from the signer's right shoulder to the left one), the unit the
//! shoulder width, y down. Only the 2-D image landmarks are read, never the world landmarks,
//! so that a tracker's frames and a keypoint file's (which have only `x y`) give the same
//! values. A frame without a pose, or whose shoulders lie closer than half the clip's median
//! shoulder width (a pose that failed), is dropped; a clip with no usable frame is an error.
//!
//! A left-handed signer is brought to the right-handed form ([`SignFeature::mirror`]): the hand
//! that signs is the one raised higher and moved more over the clip; when it is the left, x is
//! mirrored and the hands swapped, so that one model serves both. Rows hold the signing
//! ("dominant") hand's values first, then the other hand's.
//!
//! Per hand, in this order, each group scaled by its weight ([`SignWeights`]; a weight of 0
//! leaves the group out):
//! - `presence` (1): 1 when the hand's landmarks were found in the frame, else 0;
//! - `position` (2): the wrist (the hand's own landmark, or the pose's wrist when the hand
//!   was not found; a pose wrist of visibility below 0.5 is not a measurement and reads as the
//!   neutral place, half a shoulder width out on the rest line; no wrist lies below the rest
//!   line of [`SignFeature::rest`]);
//! - `face` (2): the same wrist relative to the nose;
//! - `elbow` (2): the pose's elbow;
//! - `orientation` (3): the unit direction from the wrist to the middle finger's base, and
//!   the palm's side (the cross product of wrist-to-index-base and wrist-to-pinky-base over the
//!   hand size squared: its sign tells whether the palm or the back faces the camera);
//! - `shape` (40): the 20 landmarks beyond the wrist relative to the wrist, in the hand's own
//!   axes (the direction above and its perpendicular), over the hand size (the clip's median
//!   wrist-to-middle-base length of that hand);
//! - `motion` (2): the wrist's velocity on the resampled rows, shoulder widths per clip;
//! - `fingers` (24): the finger measures from the hand's 3-D world landmarks;
//! - `heading` (6): the hand's direction and the palm's normal in 3-D;
//! - `reach` (2): the fingertips' mean relative to the nose.
//!
//! An absent hand is said as absent: presence 0, orientation, shape, fingers, heading and reach
//! 0; never guessed.

use serde::{Deserialize, Serialize};

use crate::sequence::Sequence;
use crate::track::body::{BodyFrame, Side, pose};
use crate::track::hand_shape::HandShape;
use crate::{Error, Result};

/// Most frames a sign sequence may keep (a bound on what a model file can ask for).
pub const MAX_FRAMES: usize = 1024;

fn default_frames() -> usize {
    24
}

fn one() -> f64 {
    1.0
}

fn three() -> f64 {
    3.0
}

fn fifteen() -> f64 {
    15.0
}

fn yes() -> bool {
    true
}

fn default_rest() -> f64 {
    0.85
}

/// The weight of each part of a hand's values (>= 0; 0 leaves the part out). A missing field
/// reads as the default's value, but `heading` and `reach` read as 0: model files written
/// before them had neither, and keep their meaning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignWeights {
    #[serde(default = "one")]
    pub presence: f64,
    #[serde(default = "three")]
    pub position: f64,
    #[serde(default)]
    pub face: f64,
    #[serde(default)]
    pub elbow: f64,
    #[serde(default)]
    pub orientation: f64,
    #[serde(default = "one")]
    pub shape: f64,
    #[serde(default = "one")]
    pub motion: f64,
    /// The finger measures of [`HandShape`] (each finger's extension, its joints' bends, the
    /// spreads: 24 values) from the hand's 3-D world landmarks, which a holistic tracker gives
    /// and a keypoint file does not (zeros there); unchanged by mirroring.
    #[serde(default = "fifteen")]
    pub fingers: f64,
    /// The hand's heading in 3-D from its world landmarks (zeros without them): the unit
    /// direction from the wrist to the middle finger's base and the palm's unit normal, in the
    /// body's axes (6 values). It tells a finger pointed at the camera from one pointed up.
    #[serde(default)]
    pub heading: f64,
    /// Where the fingertips are (their mean) relative to the nose, shoulder widths (2 values):
    /// the place a sign touches (the mouth, the temple), which the wrist misses.
    #[serde(default)]
    pub reach: f64,
}

impl Default for SignWeights {
    fn default() -> Self {
        // Chosen by leave-one-signer-out on signers 01/03/05 of the ArSL clips (dtw-path 1-NN):
        // the place three times the shape's weight, the palm's orientation left out (on
        // MediaPipe's keypoints); then, on the holistic tracker's tracks of the same folds
        // (trained on the other five signers), the 3-D finger measures and the fingertips'
        // reach on a grid (fingers 3-15 x reach 0-12): 91.0% at fingers 10 without the reach,
        // 92.7% at fingers 15 and reach 12 (docs/MEASUREMENTS.md). Keypoint files have no finger
        // measures or heading.
        SignWeights {
            presence: 1.0,
            position: 3.0,
            face: 0.0,
            elbow: 0.0,
            orientation: 0.0,
            shape: 1.0,
            motion: 1.0,
            fingers: 15.0,
            heading: 0.0,
            reach: 12.0,
        }
    }
}

impl SignWeights {
    /// Each part's weight with the number of values it gives, in row order.
    fn parts(&self) -> [(f64, usize); 10] {
        [
            (self.presence, 1),
            (self.position, 2),
            (self.face, 2),
            (self.elbow, 2),
            (self.orientation, 3),
            (self.shape, 40),
            (self.motion, 2),
            (self.fingers, 24),
            (self.heading, 6),
            (self.reach, 2),
        ]
    }
}

/// The sign feature stage: both hands and the arms in body coordinates, frame by frame.
/// Serialised into model files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignFeature {
    /// Rows kept, linearly interpolated over the usable frames (default 24).
    #[serde(default = "default_frames")]
    pub frames: usize,
    /// Brings a clip signed with the left hand to the right-handed form (default on).
    #[serde(default = "yes")]
    pub mirror: bool,
    /// The rest line, shoulder widths below the shoulders (default 0.85; > 0): a hand whose
    /// wrist is at or below it rests (in the lap, on the table, out of view) and takes no part
    /// in the sign, and reads as absent, its wrist on the line.
    #[serde(default = "default_rest")]
    pub rest: f64,
    /// Keeps only the sign itself (default on): the frames from the first to the last in which
    /// the signing hand is found and raised above the rest line, less those inside that span in
    /// which it was not found (a measurement missing, dropped rather than guessed). A clip in
    /// which it never is keeps every frame.
    #[serde(default = "yes")]
    pub trim: bool,
    /// The weight of each part of a hand's values.
    #[serde(default)]
    pub weights: SignWeights,
}

impl Default for SignFeature {
    fn default() -> Self {
        SignFeature {
            frames: default_frames(),
            mirror: true,
            rest: default_rest(),
            trim: true,
            weights: SignWeights::default(),
        }
    }
}

/// One frame in body coordinates, the signer's left hand at index 0, the right at 1.
#[derive(Clone, Debug)]
struct BodyPoints {
    nose: [f64; 2],
    wrist: [Option<[f64; 2]>; 2],
    elbow: [[f64; 2]; 2],
    hand: [Option<Vec<[f64; 2]>>; 2],
    /// Each hand's finger measures from its world landmarks, where it has them.
    fingers: [Option<Vec<f64>>; 2],
    /// Each hand's world landmarks turned into the body's axes (x along the shoulders, y down,
    /// z away from the camera), where it has them.
    world: [Option<Vec<[f64; 3]>>; 2],
}

impl SignFeature {
    /// `sign`.
    pub fn name(&self) -> &'static str {
        "sign"
    }

    /// Checks the number of frames and the weights.
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_FRAMES).contains(&self.frames) {
            return Err(Error::config(format!(
                "sign: frames must be 1 to {MAX_FRAMES} (got {}; 24 is usual)",
                self.frames
            )));
        }
        if self.weights.parts().iter().any(|(w, _)| !(w.is_finite() && *w >= 0.0)) {
            return Err(Error::config(format!(
                "sign: every weight must be a finite number >= 0 (got {:?})",
                self.weights
            )));
        }
        if !(self.rest.is_finite() && self.rest > 0.0) {
            return Err(Error::config(format!(
                "sign: rest must be a number above 0 shoulder widths (got {}; 0.85 is usual)",
                self.rest
            )));
        }
        if self.dim() == 0 {
            return Err(Error::config("sign: every weight is 0, so there is nothing to compare"));
        }
        Ok(())
    }

    /// Values per row (both hands).
    pub fn dim(&self) -> usize {
        2 * self.weights.parts().iter().filter(|(w, _)| *w > 0.0).map(|(_, n)| n).sum::<usize>()
    }

    /// The feature sequence of a clip's body frames: `frames` rows of [`SignFeature::dim`]
    /// values. Errors (to be prefixed with the clip's name by the caller) when no frame has a
    /// pose with its shoulders apart.
    pub fn apply(&self, body: &[BodyFrame]) -> Result<Sequence> {
        self.validate()?;
        let mut kept = to_body_points(body)?;
        for k in &mut kept {
            self.rest_hands(k);
        }
        if self.mirror && signing_side(&kept) == Side::Left {
            kept.iter_mut().for_each(mirror);
        }
        if self.trim {
            let signing: Vec<bool> = kept.iter().map(|k| k.hand[1].is_some()).collect();
            if let (Some(a), Some(b)) = (signing.iter().position(|&s| s), signing.iter().rposition(|&s| s)) {
                kept = kept.drain(a..=b).filter(|k| k.hand[1].is_some()).collect();
            }
        }
        let rows: Vec<Vec<f64>> = self.rows(&kept);
        let mut out = resample(&rows, self.frames);
        self.add_motion(&mut out);
        let data: Vec<f64> = out.concat();
        if data.iter().any(|v| !v.is_finite()) {
            return Err(Error::data("sign: a feature value is not finite (corrupt landmarks?)"));
        }
        Sequence::from_vec(self.dim(), data)
    }

    /// A hand at or below the rest line reads as absent, and every wrist below the line is put
    /// on it.
    fn rest_hands(&self, k: &mut BodyPoints) {
        for s in 0..2 {
            if k.hand[s].as_ref().is_some_and(|h| h[0][1] >= self.rest) {
                k.hand[s] = None;
            }
            if k.hand[s].is_none() {
                k.fingers[s] = None;
                k.world[s] = None;
            }
            // A pose wrist too faint to be a measurement is the neutral place on the line.
            let w = k.wrist[s].get_or_insert([if s == 0 { 0.5 } else { -0.5 }, self.rest]);
            w[1] = w[1].min(self.rest);
        }
    }

    /// The rows before resampling, the motion values left 0 (they are computed after).
    fn rows(&self, kept: &[BodyPoints]) -> Vec<Vec<f64>> {
        // The hand size of each hand over the clip: the median wrist-to-middle-base length.
        let size = [0, 1].map(|s| {
            let mut v: Vec<f64> =
                kept.iter().filter_map(|k| k.hand[s].as_ref()).map(|h| dist(h[0], h[9])).collect();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().filter(|&m| m > 1e-6)
        });
        kept.iter()
            .map(|k| {
                let mut row = Vec::with_capacity(self.dim());
                // The signing hand first: the right one in the right-handed form.
                for s in [1, 0] {
                    let hand = k.hand[s].as_deref().zip(size[s]);
                    let wrist = position(k, s);
                    let world = k.world[s].as_deref().filter(|_| hand.is_some());
                    let values: [Vec<f64>; 10] = [
                        vec![if hand.is_some() { 1.0 } else { 0.0 }],
                        wrist.to_vec(),
                        vec![wrist[0] - k.nose[0], wrist[1] - k.nose[1]],
                        k.elbow[s].to_vec(),
                        hand.map_or(vec![0.0; 3], |(h, sz)| orientation(h, sz)),
                        hand.map_or(vec![0.0; 40], |(h, sz)| shape(h, sz)),
                        vec![0.0; 2],
                        k.fingers[s].clone().unwrap_or_else(|| vec![0.0; 24]),
                        world.map_or(vec![0.0; 6], heading),
                        hand.map_or(vec![0.0; 2], |(h, _)| reach(h, k.nose)),
                    ];
                    for ((w, _), v) in self.weights.parts().iter().zip(values) {
                        if *w > 0.0 {
                            row.extend(v.iter().map(|x| x * w));
                        }
                    }
                }
                row
            })
            .collect()
    }

    /// Fills the motion columns from the resampled wrist positions (central differences).
    fn add_motion(&self, rows: &mut [Vec<f64>]) {
        let parts = self.weights.parts();
        let (wm, wp) = (self.weights.motion, self.weights.position);
        if wm <= 0.0 || wp <= 0.0 {
            return;
        }
        let offset =
            |upto: usize| parts[..upto].iter().filter(|(w, _)| *w > 0.0).map(|(_, n)| n).sum::<usize>();
        let half = self.dim() / 2;
        let n = rows.len();
        for hand in 0..2 {
            let (pos, mot) = (hand * half + offset(1), hand * half + offset(6));
            for i in 0..n {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                for c in 0..2 {
                    let step =
                        if b > a { (rows[b][pos + c] - rows[a][pos + c]) / (b - a) as f64 } else { 0.0 };
                    rows[i][mot + c] = step / wp * (n - 1) as f64 * wm;
                }
            }
        }
    }
}

/// The usable frames in body coordinates.
fn to_body_points(body: &[BodyFrame]) -> Result<Vec<BodyPoints>> {
    let pt = |p: [f32; 2]| [p[0] as f64, p[1] as f64];
    let widths: Vec<f64> = body
        .iter()
        .filter(|f| f.has_pose())
        .map(|f| dist(pt(f.pose[pose::LEFT_SHOULDER]), pt(f.pose[pose::RIGHT_SHOULDER])))
        .filter(|w| w.is_finite() && *w > 0.0)
        .collect();
    let mut sorted = widths.clone();
    sorted.sort_by(f64::total_cmp);
    let Some(&median) = sorted.get(sorted.len() / 2) else {
        return Err(Error::data(
            "sign: no frame has the body's pose with its shoulders apart (no signer in view?)",
        ));
    };
    let mut kept = Vec::new();
    for f in body.iter().filter(|f| f.has_pose()) {
        let (l, r) = (pt(f.pose[pose::LEFT_SHOULDER]), pt(f.pose[pose::RIGHT_SHOULDER]));
        let width = dist(l, r);
        if !(width.is_finite() && width >= 0.5 * median) {
            continue;
        }
        // x from the right shoulder to the left (image right for a signer facing the camera).
        let ux = [(l[0] - r[0]) / width, (l[1] - r[1]) / width];
        let mid = [(l[0] + r[0]) / 2.0, (l[1] + r[1]) / 2.0];
        // Turned into the body's axes (the shoulder line as x).
        let turn = |x: f64, y: f64| [x * ux[0] + y * ux[1], -x * ux[1] + y * ux[0]];
        let to_body = |p: [f32; 2]| {
            let t = turn(p[0] as f64 - mid[0], p[1] as f64 - mid[1]);
            [t[0] / width, t[1] / width]
        };
        let visible = |i: usize| f.visibility.get(i).is_none_or(|&v| v >= 0.5);
        let sides = [Side::Left, Side::Right];
        let wrists = [pose::LEFT_WRIST, pose::RIGHT_WRIST];
        let elbows = [pose::LEFT_ELBOW, pose::RIGHT_ELBOW];
        kept.push(BodyPoints {
            nose: to_body(f.pose[pose::NOSE]),
            wrist: wrists.map(|i| visible(i).then(|| to_body(f.pose[i]))),
            elbow: elbows.map(|i| to_body(f.pose[i])),
            hand: sides.map(|s| {
                f.hand(s)
                    .filter(|h| h.landmarks.len() == 21)
                    .map(|h| h.landmarks.iter().map(|&p| to_body(p)).collect::<Vec<_>>())
                    .filter(|h| h.iter().flatten().all(|v| v.is_finite()))
            }),
            fingers: sides
                .map(|s| f.hand(s).and_then(|h| HandShape::of(&h.world)).map(|h| h.values().collect())),
            world: sides.map(|s| {
                f.hand(s).filter(|h| h.world.len() == 21).map(|h| {
                    h.world
                        .iter()
                        .map(|p| {
                            let t = turn(p[0] as f64, p[1] as f64);
                            [t[0], t[1], p[2] as f64]
                        })
                        .collect()
                })
            }),
        });
    }
    if kept.is_empty() {
        return Err(Error::data("sign: no frame has the body's pose with its shoulders apart"));
    }
    Ok(kept)
}

/// The wrist of hand `s` (0 left, 1 right): the hand's own landmark, the pose's visible wrist,
/// or the neutral place below that shoulder.
fn position(k: &BodyPoints, s: usize) -> [f64; 2] {
    match (&k.hand[s], k.wrist[s]) {
        (Some(h), _) => h[0],
        (None, Some(w)) => w,
        (None, None) => [if s == 0 { 0.5 } else { -0.5 }, 1.5],
    }
}

/// The hand that signs: the one raised higher on average (shoulder widths, wrists below the
/// rest line on it) plus the share of frames in which it is found above the line; the right on
/// a tie. (How far a wrist travels is no guide: a pose wrist out of view jitters.)
fn signing_side(kept: &[BodyPoints]) -> Side {
    let n = kept.len().max(1) as f64;
    let score = |s: usize| {
        let raised = -kept.iter().map(|k| position(k, s)[1]).sum::<f64>() / n;
        let found = kept.iter().filter(|k| k.hand[s].is_some()).count() as f64 / n;
        raised + found
    };
    if score(0) > score(1) { Side::Left } else { Side::Right }
}

/// Mirrors x and swaps the hands: a left-handed frame in the right-handed form.
fn mirror(k: &mut BodyPoints) {
    let flip = |p: &mut [f64; 2]| p[0] = -p[0];
    flip(&mut k.nose);
    k.wrist.iter_mut().flatten().for_each(flip);
    k.elbow.iter_mut().for_each(flip);
    k.hand.iter_mut().flatten().flat_map(|h| h.iter_mut()).for_each(flip);
    k.world.iter_mut().flatten().flat_map(|h| h.iter_mut()).for_each(|p| p[0] = -p[0]);
    k.wrist.swap(0, 1);
    k.elbow.swap(0, 1);
    k.hand.swap(0, 1);
    k.fingers.swap(0, 1);
    k.world.swap(0, 1);
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The hand's axes: the unit direction from the wrist to the middle finger's base and its
/// perpendicular (90 degrees clockwise on the screen, y down).
fn axes(h: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let (dx, dy) = (h[9][0] - h[0][0], h[9][1] - h[0][1]);
    let len = dx.hypot(dy);
    let u = if len > 1e-9 { [dx / len, dy / len] } else { [0.0, -1.0] };
    (u, [-u[1], u[0]])
}

fn orientation(h: &[[f64; 2]], size: f64) -> Vec<f64> {
    let (u, _) = axes(h);
    let (a, b) = ([h[5][0] - h[0][0], h[5][1] - h[0][1]], [h[17][0] - h[0][0], h[17][1] - h[0][1]]);
    let side = (a[0] * b[1] - a[1] * b[0]) / (size * size);
    vec![u[0], u[1], side]
}

fn shape(h: &[[f64; 2]], size: f64) -> Vec<f64> {
    let (u, v) = axes(h);
    h[1..]
        .iter()
        .flat_map(|p| {
            let d = [p[0] - h[0][0], p[1] - h[0][1]];
            [(d[0] * v[0] + d[1] * v[1]) / size, (d[0] * u[0] + d[1] * u[1]) / size]
        })
        .collect()
}

/// The unit direction from the wrist to the middle finger's base and the palm's unit normal
/// (wrist-to-index-base cross wrist-to-pinky-base), from world landmarks in the body's axes.
fn heading(w: &[[f64; 3]]) -> Vec<f64> {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let unit = |v: [f64; 3]| {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if n > 1e-9 { v.map(|x| x / n) } else { [0.0; 3] }
    };
    let (a, b) = (sub(w[5], w[0]), sub(w[17], w[0]));
    let normal = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    [unit(sub(w[9], w[0])), unit(normal)].concat()
}

/// The mean of the five fingertips relative to the nose.
fn reach(h: &[[f64; 2]], nose: [f64; 2]) -> Vec<f64> {
    let tips = [4, 8, 12, 16, 20];
    let n = tips.len() as f64;
    (0..2).map(|c| tips.iter().map(|&t| h[t][c]).sum::<f64>() / n - nose[c]).collect()
}

/// `count` rows linearly interpolated over `rows` (at least one), the first and last kept.
fn resample(rows: &[Vec<f64>], count: usize) -> Vec<Vec<f64>> {
    let n = rows.len();
    (0..count)
        .map(|i| {
            let t = if count == 1 { 0.0 } else { i as f64 * (n - 1) as f64 / (count - 1) as f64 };
            let (a, frac) = (t.floor() as usize, t - t.floor());
            let b = (a + 1).min(n - 1);
            rows[a].iter().zip(&rows[b]).map(|(x, y)| x + frac * (y - x)).collect()
        })
        .collect()
}

#[cfg(test)]
#[path = "sign_tests.rs"]
mod tests;
