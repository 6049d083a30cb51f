//! What the HOAP-2 can sign back: a model's taught motions ([`super::taught`]) first, then the
//! lexicon's gestures. Every place that turns a recognised label into a motion (`recognize
//! --mimic`, `live --mimic`, the browser) asks this one.

use std::collections::BTreeMap;

use super::imitate::{ImitateOptions, Imitation, imitate, imitate_copied};
use super::taught::TaughtMotion;
use crate::Result;
use crate::lexicon::Lexicon;
use crate::model::Model;

/// Where a label's motion comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionSource {
    /// The takes that taught the sign.
    Taught,
    /// The built-in lexicon.
    Lexicon,
}

/// The motions the robot knows.
#[derive(Clone, Debug)]
pub struct Repertoire {
    lexicon: Lexicon,
    taught: BTreeMap<String, TaughtMotion>,
}

impl Repertoire {
    /// The lexicon's gestures and `taught`'s signs (which win where both name a label).
    pub fn new(lexicon: Lexicon, taught: BTreeMap<String, TaughtMotion>) -> Repertoire {
        Repertoire { lexicon, taught }
    }

    /// The built-in lexicon alone.
    pub fn builtin() -> Repertoire {
        Repertoire::new(Lexicon::builtin(), BTreeMap::new())
    }

    /// The built-in lexicon with `model`'s taught motions.
    pub fn for_model(model: &Model) -> Repertoire {
        Repertoire::new(Lexicon::builtin(), model.motions.clone())
    }

    /// The lexicon.
    pub fn lexicon(&self) -> &Lexicon {
        &self.lexicon
    }

    /// Where `label`'s motion comes from, if the robot has one; the name it goes by (the
    /// lexicon's spelling for a lexicon gesture).
    pub fn source(&self, label: &str) -> Option<(MotionSource, String)> {
        if self.taught.contains_key(label) {
            return Some((MotionSource::Taught, label.to_string()));
        }
        self.lexicon.get(label).map(|g| (MotionSource::Lexicon, g.name.clone()))
    }

    /// `label`'s motion, sampled, checked and encoded; `None` when the robot has none.
    pub fn imitate(&self, label: &str, opts: &ImitateOptions) -> Option<Result<Imitation>> {
        if let Some(m) = self.taught.get(label) {
            return Some(m.retarget(label, &opts.retarget).and_then(|rt| imitate_copied(label, rt, opts)));
        }
        self.lexicon.get(label).map(|g| imitate(g, opts))
    }
}
