//! Training: a dataset becomes a [`Model`]. Negative classes and a given test split are left out,
//! the remaining classes indexed in dataset order, every sample's features extracted (in
//! parallel), the classifier fitted (or first chosen by cross-validation,
//! [`crate::evaluate::choose`]) and the decision learned. A sample that cannot be used (a file
//! that cannot be decoded, an empty series, a clip in which no hand is found) is left out and
//! named in [`Model::left_out`], unless [`TrainConfig::strict`] refuses it.
//!
//! ```no_run
//! use mudra::dataset::Dataset;
//! use mudra::train::{TrainConfig, train};
//!
//! let ds = Dataset::open("my-gestures".as_ref())?;
//! let cfg = TrainConfig {
//!     pipeline: mudra::presets::pipeline("orientation", ds.is_video())?,
//!     classifier: mudra::presets::classifier("bhattacharyya")?,
//!     rejection_k: Some(mudra::decision::DEFAULT_REJECTION_K),
//!     ratio_frr: None,
//!     negatives: vec!["unclassified".into()],
//!     null_class: false,
//!     choose: None,
//!     strict: false,
//! };
//! let trained = train(&ds, &cfg, &|| {})?;
//! trained.model.save("gestures.json".as_ref())?;
//! # Ok::<(), mudra::Error>(())
//! ```

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;

use crate::classify::{ClassifierSpec, Labelled};
use crate::dataset::{Dataset, check_left_classes, leave_out};
use crate::evaluate::choose::{ChooseConfig, choose};
use crate::model::{Model, TrainedOn};
use crate::pipeline::PipelineConfig;
use crate::robot::taught::{TakeArms, TaughtMotion, take_arms};
use crate::sequence::Sequence;
use crate::{Error, Result};

/// What to train.
#[derive(Clone, Debug)]
pub struct TrainConfig {
    /// How samples become sequences.
    pub pipeline: PipelineConfig,
    /// The classifier to fit.
    pub classifier: ClassifierSpec,
    /// Rejection: a gesture beyond its class's training mean + k standard deviations is unknown;
    /// `None` never answers "unknown".
    pub rejection_k: Option<f64>,
    /// Reject by the best/second-best ratio instead, calibrated by cross-validation on the
    /// training data to this false-rejection rate (`crate::decision::ratio`).
    pub ratio_frr: Option<f64>,
    /// Classes left out of training (movements that should be rejected, e.g. `unclassified`).
    pub negatives: Vec<String>,
    /// Train the negatives instead, as null classes: a gesture nearest to one of them is unknown
    /// ([`crate::decision::DecisionConfig::null_classes`]). They must then have samples.
    pub null_class: bool,
    /// Choose the classifier by cross-validation on the training samples instead of fitting
    /// `classifier` (then `classifier` and `ratio_frr` are not used): the choice and every
    /// candidate's figures go into [`Model::chosen`].
    pub choose: Option<ChooseConfig>,
    /// Refuse a sample that cannot be used (an error naming every such sample) instead of
    /// leaving it out.
    pub strict: bool,
}

/// A trained model and what training cost.
#[derive(Clone, Debug)]
pub struct Trained {
    pub model: Model,
    /// Fitting the classifier and learning the decision, ms (features not included).
    pub fit_ms: f64,
    /// What a user should know about the model before trusting it (one sentence each): a class
    /// with too few samples to learn its rejection threshold, so that no gesture is "unknown" for
    /// being too far from it.
    pub notes: Vec<String>,
    /// Choosing the classifier by cross-validation, ms (0 when it was given).
    pub choose_ms: f64,
}

impl TrainConfig {
    /// The samples of `ds` it trains on: all but a given test split and, without a null class,
    /// the negatives.
    pub fn training_samples(&self, ds: &Dataset) -> Vec<usize> {
        (0..ds.samples.len())
            .filter(|&i| self.null_class || !self.negatives.contains(&ds.classes[ds.samples[i].class]))
            .filter(|&i| ds.given_test.as_ref().is_none_or(|t| !t[i]))
            .collect()
    }
}

/// Trains `cfg` on `ds`; `on_sample` is called once per training sample extracted (for progress
/// bars: [`TrainConfig::training_samples`] says how many).
pub fn train(ds: &Dataset, cfg: &TrainConfig, on_sample: &(dyn Fn() + Sync)) -> Result<Trained> {
    cfg.pipeline.validate()?;
    cfg.classifier.for_symbols(cfg.pipeline.symbols()).validate()?;
    crate::decision::check_rejection_k(cfg.rejection_k)?;
    let keep = cfg.training_samples(ds);
    if keep.is_empty() {
        return Err(Error::input(
            &ds.root,
            "has no training sample once the negative classes are left out: add gesture folders",
        ));
    }
    // A sign model also keeps each take's arms, for the sign's own robot motion.
    let signs = matches!(cfg.pipeline, PipelineConfig::Sign { .. });
    let results: Vec<Result<(Sequence, Option<TakeArms>)>> = keep
        .par_iter()
        .map(|&i| {
            let r = cfg.pipeline.extract(&ds.samples[i].data).map(|e| {
                let arms = e.track.as_ref().filter(|_| signs).and_then(|t| take_arms(&t.body, t.fps));
                (e.sequence, arms)
            });
            on_sample();
            r
        })
        .collect();
    let mut sequences = Vec::with_capacity(results.len());
    let mut used = Vec::with_capacity(results.len());
    let mut arms: BTreeMap<usize, Vec<TakeArms>> = BTreeMap::new();
    let mut failed = Vec::new();
    for (&i, r) in keep.iter().zip(results) {
        match r {
            Ok((s, a)) => {
                sequences.push(s);
                used.push(i);
                if let Some(a) = a {
                    arms.entry(ds.samples[i].class).or_default().push(a);
                }
            }
            Err(e) => failed.push((ds.samples[i].name.clone(), e)),
        }
    }
    let left_out = leave_out(failed, keep.len(), "training", cfg.strict)?;
    if !left_out.is_empty() {
        let mut counts = vec![0; ds.classes.len()];
        used.iter().for_each(|&i| counts[ds.samples[i].class] += 1);
        check_left_classes(ds, &counts, &left_out, 1)?;
    }
    let keep = used;
    // The trained classes, in dataset order.
    let present: Vec<usize> =
        (0..ds.classes.len()).filter(|&c| keep.iter().any(|&i| ds.samples[i].class == c)).collect();
    let classes: Vec<String> = present.iter().map(|&c| ds.classes[c].clone()).collect();
    let labels: Vec<usize> = keep
        .iter()
        .map(|&i| present.iter().position(|&c| c == ds.samples[i].class).expect("kept class is present"))
        .collect();
    let null_classes: Vec<usize> = match cfg.null_class {
        true => (0..classes.len()).filter(|&c| cfg.negatives.contains(&classes[c])).collect(),
        false => Vec::new(),
    };
    if cfg.null_class && null_classes.is_empty() {
        return Err(Error::input(
            &ds.root,
            format!(
                "has no sample of the negative classes ({}) to train as movements that are no gesture; \
                 add a folder of them (`mudra synth --non-signs N` renders some) or leave out the null class",
                cfg.negatives.join(", ")
            ),
        ));
    }
    if null_classes.len() == classes.len() {
        return Err(Error::input(&ds.root, "has only negative classes: add gesture folders"));
    }
    let data = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
    let t = Instant::now();
    let (spec, ratio_frr, chosen) = match &cfg.choose {
        Some(choose_cfg) => {
            let (i, chosen) = choose(&cfg.pipeline, &data, cfg.rejection_k, choose_cfg)?;
            let c = &choose_cfg.candidates[i];
            (c.spec.clone(), c.ratio_frr.filter(|_| cfg.rejection_k.is_some()), Some(chosen))
        }
        None => (cfg.classifier.clone(), cfg.ratio_frr, None),
    };
    let choose_ms = t.elapsed().as_secs_f64() * 1e3;
    let t = Instant::now();
    let trained_on = TrainedOn { dataset: ds.describe(), samples: sequences.len() };
    let mut model =
        Model::fit_with(cfg.pipeline.clone(), &spec, cfg.rejection_k, ratio_frr, &data, trained_on)?;
    model.decision.null_classes = null_classes;
    model.chosen = chosen;
    model.left_out = left_out;
    model.motions = arms
        .into_iter()
        .filter_map(|(c, takes)| Some((ds.classes[c].clone(), TaughtMotion::from_takes(&takes)?)))
        .filter(|(name, _)| model.classes.contains(name))
        .collect();
    let fit_ms = t.elapsed().as_secs_f64() * 1e3;
    let notes = unthresholded_classes(&model, &labels);
    Ok(Trained { model, fit_ms, notes, choose_ms })
}

/// A note for each gesture class whose rejection threshold could not be learned (fewer than two
/// of its samples scored, as with a class of one sample): the best class is the answer there.
fn unthresholded_classes(model: &Model, labels: &[usize]) -> Vec<String> {
    let Some(r) = model.decision.thresholds.as_ref().filter(|r| r.k.is_some()) else {
        return Vec::new();
    };
    (0..model.classes.len())
        .filter(|&c| r.thresholds.get(c).is_some_and(Option::is_none) && !model.decision.null_classes.contains(&c))
        .map(|c| {
            let n = labels.iter().filter(|&&l| l == c).count();
            let class = &model.classes[c];
            let why = match n {
                1 => format!("class `{class}` has 1 training sample, too few to learn its rejection threshold"),
                n => format!("class `{class}`'s {n} training samples give fewer than 2 scores to learn its rejection threshold from"),
            };
            format!("{why}, so a gesture nearest to it is never called unknown for being too far from it: add samples to it")
        })
        .collect()
}
