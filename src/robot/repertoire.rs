//! What the HOAP-2 can sign back: a model's taught motions ([`super::taught`]) first, then the
//! lexicon's gestures. Every place that turns a recognised label into a motion (`recognize
//! --mimic`, `live --mimic`, the browser) asks this one.

use std::collections::BTreeMap;
use std::path::Path;

use super::imitate::{ImitateOptions, Imitation, MimicOutput, check_file_name, imitate, write_to_dir};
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
            return Some(m.imitate(label, opts));
        }
        self.lexicon.get(label).map(|g| imitate(g, opts))
    }
}

/// What the robot did with a recognised gesture.
#[derive(Clone, Debug, PartialEq)]
pub enum Mimicked {
    /// It imitated the gesture (its taught motion, or the lexicon's): the files written.
    Moved(MimicOutput, MotionSource),
    /// The robot has no motion for the label (neither taught nor in the lexicon).
    NotInLexicon(String),
    /// The gesture was unknown: the robot does not move.
    Unknown,
}

/// The step from a recognised label (`None`: unknown gesture) through `repertoire` to the
/// HOAP-2: writes `DIR/<GESTURE>.csv` and `.gif` when the robot has a motion for the label (the
/// sign's taught motion, else the lexicon's).
pub fn mimic_recognised(
    label: Option<&str>,
    repertoire: &Repertoire,
    dir: &Path,
    opts: &ImitateOptions,
) -> Result<Mimicked> {
    let Some(label) = label else { return Ok(Mimicked::Unknown) };
    let Some((source, name)) = repertoire.source(label) else {
        return Ok(Mimicked::NotInLexicon(label.to_string()));
    };
    check_file_name(&name)?;
    let Some(im) = repertoire.imitate(label, opts) else {
        return Ok(Mimicked::NotInLexicon(label.to_string()));
    };
    Ok(Mimicked::Moved(write_to_dir(&im?, dir, opts)?, source))
}
