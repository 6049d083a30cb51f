//! The HOAP-2's answer to a recognised label, as points a page can draw: the motion played as the
//! GIF playback plays it (the sample controller's 50 ms steps on the kinematic model), each step's
//! body landmarks in metres, the lower sole on the floor.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use serde::Serialize;

use crate::lexicon::Lexicon;
use crate::robot::imitate;
use crate::robot::kinematics::Landmark;
use crate::robot::playback::{PlaybackOptions, simulate, standing_fk};

/// Landmarks sent per step, in this order.
pub const LANDMARKS: [Landmark; 16] = Landmark::ALL;

/// The robot's motion for one gesture.
#[derive(Clone, Debug, Serialize)]
pub struct RobotMotion {
    /// The gesture.
    pub gesture: String,
    /// Seconds between steps.
    pub dt: f64,
    /// Per step, [`LANDMARKS`]' world positions `[x, y, z]` (x forward, y left, z up), metres,
    /// rounded to 0.1 mm.
    pub frames: Vec<Vec<[f32; 3]>>,
}

/// What the robot does with a recognised label.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RobotAnswer {
    /// It plays the gesture.
    Moves(Arc<RobotMotion>),
    /// The label is no lexicon gesture (a taught one): the robot stays still.
    NotInLexicon {
        /// Why, for the page.
        note: String,
    },
    /// Unknown gesture: nothing to imitate.
    Still,
}

/// Motions computed once per gesture and shared by every connection.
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

impl Motions {
    /// The robot's answer to `label` (`None`: unknown gesture).
    pub fn answer(&self, label: Option<&str>) -> RobotAnswer {
        let Some(label) = label else { return RobotAnswer::Still };
        if let Some(m) = self.cache.lock().unwrap_or_else(|e| e.into_inner()).get(label) {
            return RobotAnswer::Moves(m.clone());
        }
        let Some(g) = self.lexicon.get(label) else {
            return RobotAnswer::NotInLexicon {
                note: format!("{label} is not a lexicon sign, so the HOAP-2 has no motion for it"),
            };
        };
        let step = PlaybackOptions::default().control_step_s;
        let motion = imitate(g, &Default::default()).and_then(|im| simulate(&im.trajectory, step));
        match motion {
            Ok(sim) => {
                let frames = sim
                    .iter()
                    .map(|f| {
                        let fk = standing_fk(&f.angles);
                        LANDMARKS
                            .iter()
                            .map(|&l| fk.point(l).map(|v| ((v * 1e4).round() / 1e4) as f32))
                            .collect()
                    })
                    .collect();
                let m = Arc::new(RobotMotion { gesture: label.to_string(), dt: step, frames });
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
    fn a_lexicon_sign_moves_and_a_taught_one_does_not() {
        let m = Motions::default();
        let name = m.lexicon.gestures.first().map(|g| g.name.clone()).unwrap();
        match m.answer(Some(&name)) {
            RobotAnswer::Moves(r) => {
                assert!(r.frames.len() > 5);
                assert_eq!(r.frames[0].len(), LANDMARKS.len());
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(m.answer(Some("NOT-A-SIGN")), RobotAnswer::NotInLexicon { .. }));
        assert!(matches!(m.answer(None), RobotAnswer::Still));
    }
}
