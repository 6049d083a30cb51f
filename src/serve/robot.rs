//! The HOAP-2's answer to a recognised label, as points a page can draw: the motion played as the
//! GIF playback plays it (the sample controller's 50 ms steps on the kinematic model), each step's
//! body landmarks in metres, the lower sole on the floor. A label the lexicon lacks (a taught or
//! pointing gesture) whose fingertip path was tracked is answered by the right hand tracing that
//! path ([`crate::robot::ik`]).

use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use crate::lexicon::Lexicon;
use crate::live::event::SeenPath;
use crate::robot::kinematics::Landmark;
use crate::robot::playback::{PlaybackOptions, simulate, standing_fk};
use crate::robot::taught::TaughtMotion;
use crate::robot::{ImitateOptions, Imitation, imitate, imitate_traced};

/// Landmarks sent per step, in this order.
pub const LANDMARKS: [Landmark; 16] = Landmark::ALL;

/// What the page says when the robot signs a sign as its takes taught it.
pub const TAUGHT_NOTE: &str = "signs it as the takes taught it";

/// What the page says when the robot traces a path.
pub const TRACES_NOTE: &str = "traces the seen fingertip path";

/// The robot's motion for one gesture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotMotion {
    /// The gesture.
    pub gesture: String,
    /// Seconds between steps.
    pub dt: f64,
    /// Per step, [`LANDMARKS`]' world positions `[x, y, z]` (x forward, y left, z up), metres,
    /// rounded to 0.1 mm.
    pub frames: Vec<Vec<[f32; 3]>>,
    /// What the motion is, when it is not the lexicon's sign.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// What the robot does with a recognised label.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RobotAnswer {
    /// It plays the gesture's lexicon motion.
    Moves(Arc<RobotMotion>),
    /// The label is no lexicon sign but its fingertip path was seen: the right hand traces it.
    Traces(Arc<RobotMotion>),
    /// The label is no lexicon gesture and no path was seen (a whole-frame model's taught
    /// gesture): the robot stays still.
    NotInLexicon {
        /// Why, for the page.
        note: String,
    },
    /// Unknown gesture: nothing to imitate.
    Still,
}

/// Motions computed once per lexicon gesture and shared by every connection; traced paths are
/// computed for each take (no two are alike) and not kept.
#[derive(Clone)]
pub struct Motions {
    lexicon: Arc<Lexicon>,
    cache: Arc<Mutex<HashMap<String, Arc<RobotMotion>>>>,
}

impl Default for Motions {
    fn default() -> Self {
        Motions { lexicon: Arc::new(Lexicon::builtin()), cache: Arc::default() }
    }
}

/// The imitation played on the kinematic model, as landmarks per control step.
fn played(im: crate::Result<Imitation>, label: &str, note: Option<&str>) -> crate::Result<RobotMotion> {
    let step = PlaybackOptions::default().control_step_s;
    let sim = im.and_then(|im| simulate(&im.trajectory, step))?;
    let frames = sim.iter().map(|f| pose_points(&f.angles)).collect();
    Ok(RobotMotion { gesture: label.to_string(), dt: step, frames, note: note.map(str::to_string) })
}

/// The robot in pose `q` as [`LANDMARKS`]' positions (metres, the lower sole on the floor),
/// rounded to 0.1 mm: what a page draws.
pub fn pose_points(q: &crate::robot::Angles) -> Vec<[f32; 3]> {
    let fk = standing_fk(q);
    LANDMARKS.iter().map(|&l| fk.point(l).map(|v| ((v * 1e4).round() / 1e4) as f32)).collect()
}

impl Motions {
    /// The robot's answer to `label` (`None`: unknown gesture): the motion `taught` holds for
    /// it (the model's own, made from the takes that taught the sign), else the lexicon's motion
    /// for a sign, else the right hand tracing `path` when one was seen, else no motion.
    pub fn answer(
        &self,
        label: Option<&str>,
        path: Option<&SeenPath>,
        taught: &BTreeMap<String, TaughtMotion>,
    ) -> RobotAnswer {
        let Some(label) = label else { return RobotAnswer::Still };
        if let Some(m) = taught.get(label) {
            return match played(m.imitate(label, &ImitateOptions::default()), label, Some(TAUGHT_NOTE)) {
                Ok(m) => RobotAnswer::Moves(Arc::new(m)),
                Err(e) => RobotAnswer::NotInLexicon {
                    note: format!("the HOAP-2 cannot play {label}'s taught motion: {e}"),
                },
            };
        }
        if let Some(m) = self.cache.lock().unwrap_or_else(|e| e.into_inner()).get(label) {
            return RobotAnswer::Moves(m.clone());
        }
        let Some(g) = self.lexicon.get(label) else {
            let Some(path) = path else {
                return RobotAnswer::NotInLexicon {
                    note: format!("{label} is not a lexicon sign, so the HOAP-2 has no motion for it"),
                };
            };
            let im = imitate_traced(label, &path.points, path.fps, &Default::default());
            return match played(im, label, Some(TRACES_NOTE)) {
                Ok(m) => RobotAnswer::Traces(Arc::new(m)),
                Err(e) => RobotAnswer::NotInLexicon {
                    note: format!("{label} is not a lexicon sign and the HOAP-2 cannot trace its path: {e}"),
                },
            };
        };
        match played(imitate(g, &Default::default()), label, None) {
            Ok(m) => {
                let m = Arc::new(m);
                self.cache.lock().unwrap_or_else(|e| e.into_inner()).insert(label.to_string(), m.clone());
                RobotAnswer::Moves(m)
            }
            Err(e) => RobotAnswer::NotInLexicon { note: format!("the HOAP-2 cannot play {label}: {e}") },
        }
    }

    /// The standing pose, for the page to draw before any gesture.
    pub fn rest_pose(&self) -> Vec<[f32; 3]> {
        let fk = standing_fk(&[0.0; crate::robot::JOINT_COUNT]);
        LANDMARKS.iter().map(|&l| fk.point(l).map(|v| v as f32)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lexicon_sign_moves_a_seen_path_is_traced_and_else_still() {
        let m = Motions::default();
        let none = BTreeMap::new();
        let name = m.lexicon.gestures.first().map(|g| g.name.clone()).unwrap();
        match m.answer(Some(&name), None, &none) {
            RobotAnswer::Moves(r) => {
                assert!(r.frames.len() > 5);
                assert_eq!(r.frames[0].len(), LANDMARKS.len());
                assert!(r.note.is_none());
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(m.answer(Some("NOT-A-SIGN"), None, &none), RobotAnswer::NotInLexicon { .. }));
        assert!(matches!(m.answer(None, None, &none), RobotAnswer::Still));

        // A circle drawn with the fingertip: the right hand goes round, then back down.
        let points = (0..=40)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 40.0;
                [0.5 + 0.2 * a.cos(), 0.5 - 0.2 * a.sin()]
            })
            .collect();
        let path = SeenPath { fps: 30.0, points };
        let RobotAnswer::Traces(r) = m.answer(Some("circlecc"), Some(&path), &none) else {
            panic!("no trace")
        };
        assert_eq!(r.note.as_deref(), Some(TRACES_NOTE));
        let hand = LANDMARKS.iter().position(|&l| l == Landmark::RightHand).unwrap();
        let zs: Vec<f32> = r.frames.iter().map(|f| f[hand][2]).collect();
        let (lo, hi) = zs.iter().fold((f32::MAX, f32::MIN), |(a, b), &z| (a.min(z), b.max(z)));
        assert!(hi - lo > 0.1, "{lo} {hi}");
        let v = serde_json::to_value(RobotAnswer::Traces(r)).unwrap();
        assert_eq!((v["kind"].as_str(), v["note"].as_str()), (Some("traces"), Some(TRACES_NOTE)));
        // Not kept: a label is traced afresh for every take.
        assert!(m.cache.lock().unwrap().get("circlecc").is_none());
        // A path too short to trace says so.
        let one = SeenPath { fps: 30.0, points: vec![[0.5, 0.5]] };
        let RobotAnswer::NotInLexicon { note } = m.answer(Some("circlecc"), Some(&one), &none) else {
            panic!()
        };
        assert!(note.contains("cannot trace"), "{note}");
        // A lexicon sign keeps its own motion even when a path was seen.
        assert!(matches!(m.answer(Some(&name), Some(&path), &none), RobotAnswer::Moves(_)));
    }

    #[test]
    fn a_taught_motion_comes_before_the_lexicon_s() {
        let m = Motions::default();
        let name = m.lexicon.gestures.first().map(|g| g.name.clone()).unwrap();
        let pose = |e: f64| [1.5, 0.1, 0.0, -e, 1.5, -0.1, 0.0, -e];
        let take = crate::robot::taught::TakeArms {
            fps: 30.0,
            frames: (0..30).map(|k| pose(k as f64 / 20.0)).collect(),
        };
        let taught: BTreeMap<String, TaughtMotion> =
            [(name.clone(), TaughtMotion::from_takes(&[take]).unwrap())].into_iter().collect();
        let RobotAnswer::Moves(r) = m.answer(Some(&name), None, &taught) else { panic!("no motion") };
        assert_eq!(r.note.as_deref(), Some(TAUGHT_NOTE));
        // Not kept over the lexicon's: another model's answer is the lexicon's again.
        let RobotAnswer::Moves(r) = m.answer(Some(&name), None, &BTreeMap::new()) else { panic!() };
        assert!(r.note.is_none());
    }
}
