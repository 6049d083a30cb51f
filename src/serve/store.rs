//! The models a server offers: loaded at start, the demo's when none is given, taught ones saved
//! under the models folder by names that cannot leave it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, RwLock};

use crate::classify::Labelled;
use crate::dataset::UNCLASSIFIED;
use crate::decision::DEFAULT_REJECTION_K;
use crate::demo::render_dataset;
use crate::lexicon::Lexicon;
use crate::model::{Model, TrainedOn};
use crate::pipeline::PipelineConfig;
use crate::synth::{DatasetSpec, Protocol, RenderConfig};
use crate::{Error, Result};

/// Longest model name accepted.
pub const MAX_NAME: usize = 64;

/// Checks that `name` can name a model file inside the models folder: 1-64 letters, digits, `-`
/// and `_`, not starting with `-` (so no `..`, no separator, no hidden file).
pub fn check_name(name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.len() <= MAX_NAME
        && !name.starts_with('-')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(Error::data(format!(
            "model name {name:?} is not allowed: use 1-{MAX_NAME} letters, digits, '-' or '_' \
             (no '/', '.' or '..': a model is saved inside the models folder)"
        )))
    }
}

/// A file of the models folder that could not be loaded, and why.
pub type Skipped = (PathBuf, Error);

/// The models by name, shared by every connection.
#[derive(Clone)]
pub struct ModelStore {
    dir: PathBuf,
    models: Arc<RwLock<BTreeMap<String, Arc<Model>>>>,
}

impl ModelStore {
    /// An empty store saving into `dir` (created when the first model is saved).
    pub fn new(dir: &Path) -> ModelStore {
        ModelStore { dir: dir.to_path_buf(), models: Arc::default() }
    }

    /// The models folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Adds (or replaces) `model` under `name`.
    pub fn insert(&self, name: &str, model: Model) -> Result<()> {
        check_name(name)?;
        self.write().insert(name.to_string(), Arc::new(model));
        Ok(())
    }

    /// Loads the model file `path` under its file stem (made a valid name).
    pub fn load_file(&self, path: &Path) -> Result<String> {
        let model = Model::load(path)?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let mut name: String =
            stem.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
        name.truncate(MAX_NAME);
        if name.is_empty() || name.starts_with('-') {
            name = format!("model{}", self.len() + 1);
        }
        self.insert(&name, model)?;
        Ok(name)
    }

    /// Loads every `*.json` model in the models folder; files that are not models are skipped
    /// and returned with the reason.
    pub fn load_dir(&self) -> Result<(Vec<String>, Vec<Skipped>)> {
        let mut loaded = Vec::new();
        let mut skipped = Vec::new();
        let Ok(entries) = std::fs::read_dir(&self.dir) else { return Ok((loaded, skipped)) };
        let mut paths: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect();
        paths.sort();
        for p in paths {
            match self.load_file(&p) {
                Ok(n) => loaded.push(n),
                Err(e) => skipped.push((p, e)),
            }
        }
        Ok((loaded, skipped))
    }

    /// The model called `name`.
    pub fn get(&self, name: &str) -> Option<Arc<Model>> {
        self.read().get(name).cloned()
    }

    /// Model names, sorted.
    pub fn names(&self) -> Vec<String> {
        self.read().keys().cloned().collect()
    }

    /// Number of models.
    pub fn len(&self) -> usize {
        self.read().len()
    }

    /// True when there is no model.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Saves `model` as `DIR/<name>.json` (atomically) and offers it under `name`.
    pub fn save(&self, name: &str, model: Model) -> Result<PathBuf> {
        check_name(name)?;
        std::fs::create_dir_all(&self.dir).map_err(|e| Error::io(&self.dir, e))?;
        let path = self.dir.join(format!("{name}.json"));
        model.save(&path)?;
        self.insert(name, model)?;
        Ok(path)
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, BTreeMap<String, Arc<Model>>> {
        // A panic while holding the lock leaves the map itself intact.
        self.models.read().unwrap_or_else(|e| e.into_inner())
    }

    fn write(&self) -> std::sync::RwLockWriteGuard<'_, BTreeMap<String, Arc<Model>>> {
        self.models.write().unwrap_or_else(|e| e.into_inner())
    }
}

/// The size the demo models' signs are drawn at: the pages' working size (the camera's picture
/// scaled to 320x240 before it is sent).
const CAMERA: (usize, usize) = (320, 240);

/// Synthetic performers the page's demo models learn from.
pub const PERFORMERS: usize = 8;
/// Signs a gesture the page's demo models learn from (three a performer).
pub const SAMPLES: usize = 24;
/// Movements that are no sign in System B's null class: 3 for every 16 signs, as the README's
/// model of unseen performers has (120 to 640).
pub const NON_SIGNS: usize = 72;

/// Trains the page's model of `protocol` on synthetic signs: `system-a` (System A's 5 signs,
/// orientation histograms, Bhattacharyya) or `system-b` (System B's 16 signs: DTW on the
/// orientation histograms' sequence, with a null class of movements that are no sign, which is
/// what carried to unseen performers in a stream; README, "Scoring spotting").
///
/// Unlike `mudra demo`, which keeps to the papers' protocols (3 or 5 performers), these models
/// learn from [`PERFORMERS`] synthetic performers, [`SAMPLES`] signs a gesture, drawn at the
/// pages' 320x240 and shrunk as the camera's frames are: a model of three performers does not
/// carry to others (README, spotting), and the page is for new people.
pub fn demo_models(seed: u64, protocol: Protocol) -> Result<Vec<(String, Model)>> {
    let lexicon = Lexicon::builtin();
    let plan = match protocol {
        Protocol::A => [(Protocol::A, "orientation", "bhattacharyya", "system-a", 0)],
        Protocol::B => [(Protocol::B, "orientation", "dtw", "system-b", NON_SIGNS)],
    };
    let mut out = Vec::new();
    for (protocol, features, classifier, name, non_signs) in plan {
        let pipeline = PipelineConfig::Video {
            preprocess: Default::default(),
            features: crate::presets::video_feature(features)?,
        };
        let pipelines = [pipeline.clone()];
        let spec = DatasetSpec {
            seed,
            performers: PERFORMERS,
            samples: SAMPLES,
            render: RenderConfig::new(CAMERA.0, CAMERA.1, 15.0),
            non_signs,
            ..DatasetSpec::protocol(protocol)
        };
        let r = render_dataset(&lexicon, protocol, &spec, true, &pipelines, &|| {})?;
        let sequences: Vec<_> = r.extracted.iter().map(|e| e[0].sequence.clone()).collect();
        let labels: Vec<usize> = r.dataset.samples.iter().map(|s| s.class).collect();
        let data = Labelled { classes: &r.dataset.classes, sequences: &sequences, labels: &labels };
        let spec = crate::presets::classifier(classifier)?;
        let trained_on = TrainedOn { dataset: r.dataset.describe(), samples: sequences.len() };
        let mut model = Model::fit(pipeline, &spec, Some(DEFAULT_REJECTION_K), &data, trained_on)?;
        model.decision.null_classes =
            r.dataset.classes.iter().position(|c| c == UNCLASSIFIED).into_iter().collect();
        out.push((name.to_string(), model));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::check_name;

    #[test]
    fn names_cannot_escape_the_folder() {
        for bad in ["", "..", "../x", "a/b", "a\\b", ".hidden", "-rf", "a.json", "é", &"x".repeat(65)] {
            assert!(check_name(bad).is_err(), "{bad:?} was accepted");
        }
        for good in ["HELLO", "my_model-2", "a"] {
            check_name(good).unwrap();
        }
    }
}
