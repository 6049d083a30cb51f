//! Evaluation: every feature stage x every classifier on a dataset's folds, with accuracy (with
//! and without rejection), per-class precision / recall / F1, the confusion matrix, rejection of
//! negatives, and recognition time per gesture split into decoding, features and classification.
//!
//! Each sample is decoded once and its features computed for every feature stage (in parallel
//! over samples); then every classifier is trained and tested on every fold (in parallel over
//! feature x classifier).

pub mod choose;
pub mod copy;
pub(crate) mod metrics;
pub mod spans;
pub mod spotting;
mod stream;
pub mod to_report;

use std::collections::BTreeSet;

use rayon::prelude::*;
use serde::Serialize;

use crate::classify::{Labelled, NamedClassifier};
use crate::dataset::{Dataset, SplitSpec};
use crate::decision::{Decision, Prediction};
use crate::model::{Model, TrainedOn};
use crate::pipeline::{Extracted, PipelineConfig, extract_all};
use crate::{Error, Result};

pub use metrics::{ClassMetrics, Confusion, quantile};

/// What to evaluate.
#[derive(Clone, Debug)]
pub struct EvaluateConfig {
    /// The feature pipelines to compare.
    pub pipelines: Vec<PipelineConfig>,
    /// The classifiers to compare, each with its name ([`crate::presets::classifiers`] makes
    /// them from the command line's names).
    pub classifiers: Vec<NamedClassifier>,
    pub split: SplitSpec,
    /// Classes whose samples are negatives: never trained, expected to be rejected.
    pub negatives: Vec<String>,
    /// Rejection coefficient k used for "accuracy with rejection".
    pub rejection_k: f64,
}

/// Medians and 95th percentiles of the per-gesture costs, in milliseconds.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Timing {
    pub decode_ms_median: f64,
    pub decode_ms_p95: f64,
    pub feature_ms_median: f64,
    pub feature_ms_p95: f64,
    pub classify_ms_median: f64,
    pub classify_ms_p95: f64,
    /// Features plus classification: the recognition time per gesture beyond decoding.
    pub recognition_ms_median: f64,
    pub recognition_ms_p95: f64,
    /// Training time per fold (all classes), median.
    pub train_ms_median: f64,
}

/// One feature stage x classifier.
#[derive(Clone, Debug, Serialize)]
pub struct EvalResult {
    pub features: String,
    pub classifier: String,
    /// Share of positive test gestures whose best class is right (no rejection).
    pub accuracy: f64,
    /// The same when rejected gestures count as wrong.
    pub accuracy_with_rejection: f64,
    /// Class labels of the confusion matrices (rows: truth, columns: prediction).
    pub labels: Vec<String>,
    /// Without rejection.
    pub confusion: Vec<Vec<usize>>,
    /// With rejection: one extra last column, "unknown".
    pub confusion_with_rejection: Vec<Vec<usize>>,
    /// Precision, recall, F1 and support per class, without rejection.
    pub per_class: Vec<ClassMetrics>,
    /// Share of true gestures wrongly rejected.
    pub false_rejection_rate: f64,
    /// Number of negative test samples, and the share of them rejected.
    pub negatives: usize,
    /// What the negatives were recognised as (one count per class, then "unknown").
    pub negatives_as: Vec<usize>,
    pub negatives_rejected: Option<f64>,
    pub timing: Timing,
    /// Recognition time (features + classification) of every test gesture, in test order, ms.
    pub test_times_ms: Vec<f64>,
    /// The first test gesture's prediction (every class's score), for the report's distance bars.
    pub example: Option<(String, Prediction)>,
    /// Every test sample's outcome, in test order: which videos failed, and why.
    pub samples: Vec<SampleOutcome>,
    /// Set when this classifier could not be trained or run on these features.
    pub error: Option<String>,
}

/// What one test sample was recognised as.
#[derive(Clone, Debug, Serialize)]
pub struct SampleOutcome {
    /// The sample's name (`class/file`).
    pub sample: String,
    /// Its folder's class (a negative class included).
    pub truth: String,
    /// The best-scoring trained class (`None` when the sample could not be read or tracked).
    pub best: Option<String>,
    /// The decision with rejection (`None`: unknown gesture).
    pub label: Option<String>,
    /// Why the pipeline's own evidence rejected it, when it did.
    pub rejected_because: Option<String>,
    /// Every trained class's score, in the order of [`EvalResult::labels`] (null when the
    /// sample could not be scored), so that another rejection rule can be tried offline.
    pub scores: Vec<f64>,
    /// The tracked hand's shape, for tracked videos.
    pub hand: Option<crate::track::ShapeCue>,
}

/// One feature stage's mean feature vector per class: `(features, [(class, mean)])`.
pub type ClassMeans = (String, Vec<(String, Vec<f64>)>);

/// The whole evaluation.
#[derive(Clone, Debug, Serialize)]
pub struct EvalReport {
    pub dataset: String,
    pub split: String,
    pub folds: usize,
    /// Trained classes.
    pub classes: Vec<String>,
    /// Negative classes (rejected when recognised as anything).
    pub negative_classes: Vec<String>,
    pub results: Vec<EvalResult>,
    /// Per feature stage, the mean feature vector of every class (frame means averaged over the
    /// class's samples), for the report's polar plots.
    pub class_means: Vec<ClassMeans>,
    /// Test samples that were read but could not be tracked, with the reason; they count as
    /// "unknown".
    pub failed_samples: Vec<(String, String)>,
    /// Samples that could not be used and were left out, with the reason ([`evaluate_with`]).
    pub left_out: Vec<crate::dataset::LeftOut>,
}

impl EvalReport {
    /// The best result that ran: by accuracy with rejection, then without; the first of equals.
    pub fn best(&self) -> Option<&EvalResult> {
        self.best_by(|x| (x.accuracy_with_rejection, x.accuracy))
    }

    /// The best result that ran without rejection (for a model trained with `--no-reject`): by
    /// accuracy, then accuracy with rejection; the first of equals.
    pub fn best_unrejected(&self) -> Option<&EvalResult> {
        self.best_by(|x| (x.accuracy, x.accuracy_with_rejection))
    }

    fn best_by(&self, key: impl Fn(&EvalResult) -> (f64, f64)) -> Option<&EvalResult> {
        self.results.iter().filter(|x| x.error.is_none()).fold(None, |b, x| match b {
            Some(b) if key(b) >= key(x) => Some(b),
            _ => Some(x),
        })
    }
}

/// Runs the evaluation, leaving out (by name, in [`EvalReport::left_out`]) the samples that
/// cannot be used. `on_sample` is called once per sample extracted (for progress bars).
pub fn evaluate(ds: &Dataset, cfg: &EvaluateConfig, on_sample: &(dyn Fn() + Sync)) -> Result<EvalReport> {
    evaluate_with(ds, cfg, false, on_sample)
}

/// [`evaluate`]; with `strict`, a sample that cannot be used is an error naming it (every such
/// sample named at once) instead of being left out.
///
/// Without `strict`: a training sample that cannot be decoded, read or tracked is left out
/// (every classifier would depend on it); so is a test sample that cannot be decoded or read (a
/// defect of the dataset, not of the recogniser). A test sample that is read but in which the
/// pipeline follows no hand is answered "unknown", as the recogniser would answer it, and listed
/// in [`EvalReport::failed_samples`].
pub fn evaluate_with(
    ds: &Dataset,
    cfg: &EvaluateConfig,
    strict: bool,
    on_sample: &(dyn Fn() + Sync),
) -> Result<EvalReport> {
    if cfg.pipelines.is_empty() || cfg.classifiers.is_empty() {
        return Err(Error::config("nothing to evaluate: give at least one feature stage and one classifier"));
    }
    for p in &cfg.pipelines {
        p.validate()?;
    }
    let negatives = negative_indices(ds, cfg)?;
    check_classes(ds, &negatives)?;
    // The folds of the whole dataset say which samples train (all positives, under k-fold).
    let folds = cfg.split.folds(ds, &negatives)?;
    // Decode each sample once, all feature stages at a time.
    let results: Vec<Result<Vec<Extracted>>> = ds
        .samples
        .par_iter()
        .map(|s| {
            let r = extract_all(&cfg.pipelines, &s.data).map_err(|e| match e {
                e
                @ (Error::Input { .. } | Error::Io { .. } | Error::Ffmpeg(_) | Error::MissingProgram(_)) => e,
                other => Error::data(format!("{}: {other}", s.name)),
            });
            on_sample();
            r
        })
        .collect();
    let trained: BTreeSet<usize> = folds.iter().flat_map(|f| f.train.iter().copied()).collect();
    let mut unusable = Vec::new();
    let mut dropped = BTreeSet::new();
    let mut failed = Vec::new();
    let mut first_error = None;
    let mut extracted = Vec::with_capacity(results.len());
    for (i, r) in results.into_iter().enumerate() {
        match r {
            Ok(e) => extracted.push(e),
            Err(e @ Error::MissingProgram(_)) => return Err(e),
            Err(e) if strict || trained.contains(&i) || unreadable(&e) => {
                unusable.push((ds.samples[i].name.clone(), e));
                dropped.insert(i);
                extracted.push(Vec::new());
            }
            Err(e) => {
                failed.push((ds.samples[i].name.clone(), e.to_string()));
                first_error.get_or_insert(e);
                let empty = Extracted::new(crate::Sequence::new(1), 0.0, 0.0);
                extracted.push(vec![empty; cfg.pipelines.len()]);
            }
        }
    }
    let left_out = crate::dataset::leave_out(unusable, ds.samples.len(), "dataset", strict)?;
    // A test set none of which could be read stops the evaluation rather than report 0%.
    let tested: BTreeSet<usize> =
        folds.iter().flat_map(|f| f.test.iter().copied()).filter(|i| !dropped.contains(i)).collect();
    if let Some(e) = first_error
        && failed.len() >= tested.len()
    {
        return Err(Error::data(format!("no test sample could be read or tracked; the first: {e}")));
    }
    let (kept, kept_extracted) = without(ds, extracted, &dropped);
    if !left_out.is_empty() {
        check_left_classes(&kept, &cfg.split, &negatives, &left_out)?;
    }
    let mut report = evaluate_extracted(&kept, &kept_extracted, cfg)?;
    report.dataset = ds.describe();
    report.failed_samples = failed;
    report.left_out = left_out;
    Ok(report)
}

/// True for an error that says the sample's data cannot be read at all (a file that is not a
/// video, an empty or malformed series), rather than that a stage found nothing in it.
fn unreadable(e: &Error) -> bool {
    matches!(e, Error::Input { .. } | Error::Io { .. } | Error::Ffmpeg(_))
}

/// `ds` and its extracted sequences without the samples `dropped`.
fn without(
    ds: &Dataset,
    extracted: Vec<Vec<Extracted>>,
    dropped: &BTreeSet<usize>,
) -> (Dataset, Vec<Vec<Extracted>>) {
    if dropped.is_empty() {
        return (ds.clone(), extracted);
    }
    let keep = |i: &usize| !dropped.contains(i);
    let samples = (0..ds.samples.len()).filter(keep).map(|i| ds.samples[i].clone()).collect();
    let given_test = ds.given_test.as_ref().map(|g| (0..g.len()).filter(keep).map(|i| g[i]).collect());
    let extracted = extracted.into_iter().enumerate().filter(|(i, _)| keep(i)).map(|(_, e)| e).collect();
    (Dataset { root: ds.root.clone(), classes: ds.classes.clone(), samples, given_test }, extracted)
}

/// The split's needs per trained class, checked on the samples that remain once the unusable
/// ones are left out, so that a class they empty is named with what to do.
fn check_left_classes(
    kept: &Dataset,
    split: &SplitSpec,
    negatives: &[usize],
    left_out: &[crate::dataset::LeftOut],
) -> Result<()> {
    let min = match split {
        SplitSpec::KFold { .. } => 2,
        SplitSpec::Count { train, test, .. } => train + test.unwrap_or(1),
        SplitSpec::Given | SplitSpec::ByGroup { .. } => 1,
    };
    let mut counts = vec![0usize; kept.classes.len()];
    for (i, s) in kept.samples.iter().enumerate() {
        // Under the dataset's own split only its training part trains.
        let trains = !matches!(split, SplitSpec::Given) || kept.given_test.as_ref().is_none_or(|g| !g[i]);
        counts[s.class] += usize::from(trains);
    }
    for &c in negatives {
        counts[c] = usize::MAX;
    }
    crate::dataset::check_left_classes(kept, &counts, left_out, min)
}

/// Runs the evaluation on sequences already extracted: `extracted[sample][pipeline]`, one entry
/// per dataset sample and per `cfg.pipelines` (the demo renders its videos in memory and comes
/// here directly).
pub fn evaluate_extracted(
    ds: &Dataset,
    extracted: &[Vec<Extracted>],
    cfg: &EvaluateConfig,
) -> Result<EvalReport> {
    if extracted.len() != ds.samples.len() || extracted.iter().any(|e| e.len() != cfg.pipelines.len()) {
        return Err(Error::data("evaluate: one extracted sequence per sample and feature stage is needed"));
    }
    let negatives = negative_indices(ds, cfg)?;
    check_classes(ds, &negatives)?;
    let folds = cfg.split.folds(ds, &negatives)?;
    // Positive classes keep their order; `to_pos` maps a dataset class to its trained index.
    let to_pos: Vec<Option<usize>> = {
        let mut next = 0;
        (0..ds.classes.len())
            .map(|c| {
                (!negatives.contains(&c)).then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect()
    };
    let classes: Vec<String> =
        ds.classes.iter().enumerate().filter(|(c, _)| to_pos[*c].is_some()).map(|(_, n)| n.clone()).collect();

    let jobs: Vec<(usize, &NamedClassifier)> =
        (0..cfg.pipelines.len()).flat_map(|p| cfg.classifiers.iter().map(move |c| (p, c))).collect();
    let results = jobs
        .par_iter()
        .map(|&(p, classifier)| {
            classifier.spec.for_symbols(cfg.pipelines[p].symbols()).validate()?;
            let fold_data = FoldData { ds, folds: &folds, extracted, classes: &classes, to_pos: &to_pos };
            Ok(run_one(&fold_data, p, &cfg.pipelines[p], classifier, cfg.rejection_k))
        })
        .collect::<Result<Vec<_>>>()?;

    let class_means = cfg
        .pipelines
        .iter()
        .enumerate()
        .map(|(p, pipe)| {
            let means = classes
                .iter()
                .enumerate()
                .map(|(ci, name)| {
                    let rows: Vec<Vec<f64>> = ds
                        .samples
                        .iter()
                        .zip(extracted)
                        .filter(|(s, _)| to_pos[s.class] == Some(ci))
                        .map(|(_, e)| e[p].sequence.mean())
                        .collect();
                    let dim = rows.first().map_or(0, Vec::len);
                    let mut m = vec![0.0; dim];
                    for r in &rows {
                        m.iter_mut().zip(r).for_each(|(a, b)| *a += b / rows.len() as f64);
                    }
                    (name.clone(), m)
                })
                .collect();
            (pipe.name(), means)
        })
        .collect();

    Ok(EvalReport {
        dataset: ds.describe(),
        split: cfg.split.describe(),
        folds: folds.len(),
        classes,
        negative_classes: negatives.iter().map(|&c| ds.classes[c].clone()).collect(),
        results,
        class_means,
        failed_samples: Vec::new(),
        left_out: Vec::new(),
    })
}

/// With one trained class every answer is that class and every classifier scores 100%: there is
/// nothing to tell apart. Negatives to reject make it a meaningful test (of rejection).
fn check_classes(ds: &Dataset, negatives: &[usize]) -> Result<()> {
    let counts = ds.counts();
    let present = |c: usize| counts.get(c).is_some_and(|&n| n > 0);
    let positives: Vec<&str> = (0..ds.classes.len())
        .filter(|&c| present(c) && !negatives.contains(&c))
        .map(|c| ds.classes[c].as_str())
        .collect();
    match positives[..] {
        [only] if !negatives.iter().any(|&c| present(c)) => Err(Error::data(format!(
            "{}: only one class ({only}): a recogniser needs at least two classes to tell apart; \
             add a folder of another gesture, or negatives that should be rejected (an \
             `unclassified` folder, or --negative CLASS) to measure rejection",
            ds.root.display()
        ))),
        _ => Ok(()),
    }
}

/// Dataset class indices of the configured negative classes.
fn negative_indices(ds: &Dataset, cfg: &EvaluateConfig) -> Result<Vec<usize>> {
    let mut negatives = Vec::new();
    for n in &cfg.negatives {
        match ds.class_index(n) {
            Some(i) => negatives.push(i),
            None if n == crate::dataset::UNCLASSIFIED => {}
            None => {
                return Err(Error::data(format!("--negative '{n}' is not a class of {}", ds.root.display())));
            }
        }
    }
    Ok(negatives)
}

/// What every feature x classifier job reads: the dataset, its folds, every sample's extracted
/// sequences, the trained classes and the map from dataset classes to them.
struct FoldData<'a> {
    ds: &'a Dataset,
    folds: &'a [crate::dataset::Fold],
    extracted: &'a [Vec<Extracted>],
    classes: &'a [String],
    to_pos: &'a [Option<usize>],
}

fn run_one(
    d: &FoldData,
    p: usize,
    pipeline: &PipelineConfig,
    classifier: &NamedClassifier,
    rejection_k: f64,
) -> EvalResult {
    let FoldData { ds, folds, extracted, classes, to_pos } = *d;
    let mut plain = Confusion::new(classes);
    let mut with_rej = Confusion::new(classes);
    let (mut negatives, mut negatives_rejected) = (0usize, 0usize);
    let mut negatives_as = vec![0usize; classes.len() + 1];
    let (mut decode, mut feature, mut classify, mut recog, mut train) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut example = None;
    let mut samples = Vec::new();
    let mut error = None;
    'folds: for fold in folds {
        let sequences: Vec<_> = fold.train.iter().map(|&i| extracted[i][p].sequence.clone()).collect();
        let labels: Vec<usize> =
            fold.train.iter().map(|&i| to_pos[ds.samples[i].class].expect("positive")).collect();
        let data = Labelled { classes, sequences: &sequences, labels: &labels };
        let trained_on = TrainedOn { dataset: String::new(), samples: sequences.len() };
        let t = std::time::Instant::now();
        let fitted = Model::fit_with(
            pipeline.clone(),
            &classifier.spec,
            Some(rejection_k),
            classifier.ratio_frr,
            &data,
            trained_on,
        );
        let model = match fitted {
            Ok(m) => m,
            Err(e) => {
                error = Some(e.to_string());
                break 'folds;
            }
        };
        train.push(t.elapsed().as_secs_f64() * 1e3);
        for &i in &fold.test {
            let e = &extracted[i][p];
            let t = std::time::Instant::now();
            // A sample that could not be extracted (an empty sequence) is answered "unknown".
            let mut reason = None;
            let pred = if e.sequence.is_empty() {
                Prediction::unscored(classes.len())
            } else {
                match model.decide_sequence(&e.sequence, e.hand.as_ref()) {
                    Ok(Decision { prediction, rejected_because }) => {
                        reason = rejected_because;
                        prediction
                    }
                    Err(err) => {
                        error = Some(format!("{}: {err}", ds.samples[i].name));
                        break 'folds;
                    }
                }
            };
            let c_ms = t.elapsed().as_secs_f64() * 1e3;
            decode.push(e.decode_ms);
            feature.push(e.feature_ms);
            classify.push(c_ms);
            recog.push(e.feature_ms + c_ms);
            if example.is_none() {
                example = Some((ds.samples[i].name.clone(), pred.clone()));
            }
            samples.push(SampleOutcome {
                sample: ds.samples[i].name.clone(),
                truth: ds.classes[ds.samples[i].class].clone(),
                best: (!e.sequence.is_empty()).then(|| classes[pred.best].clone()),
                label: pred.label.map(|l| classes[l].clone()),
                rejected_because: reason,
                scores: pred.scores.clone(),
                hand: e.hand.clone(),
            });
            match to_pos[ds.samples[i].class] {
                Some(truth) => {
                    plain.add(truth, (!e.sequence.is_empty()).then_some(pred.best));
                    with_rej.add(truth, pred.label);
                }
                None => {
                    negatives += 1;
                    negatives_rejected += usize::from(pred.label.is_none());
                    negatives_as[pred.label.unwrap_or(classes.len())] += 1;
                }
            }
        }
    }
    let positives = plain.total().max(1) as f64;
    let n = classes.len();
    EvalResult {
        features: pipeline.name(),
        classifier: classifier.name.clone(),
        accuracy: plain.accuracy(),
        accuracy_with_rejection: with_rej.accuracy(),
        labels: classes.to_vec(),
        confusion: plain.counts.iter().map(|r| r[..n].to_vec()).collect(),
        confusion_with_rejection: with_rej.counts.clone(),
        per_class: plain.per_class(),
        false_rejection_rate: with_rej.rejected() as f64 / positives,
        negatives,
        negatives_as,
        negatives_rejected: (negatives > 0).then(|| negatives_rejected as f64 / negatives as f64),
        timing: Timing {
            decode_ms_median: quantile(&decode, 0.5),
            decode_ms_p95: quantile(&decode, 0.95),
            feature_ms_median: quantile(&feature, 0.5),
            feature_ms_p95: quantile(&feature, 0.95),
            classify_ms_median: quantile(&classify, 0.5),
            classify_ms_p95: quantile(&classify, 0.95),
            recognition_ms_median: quantile(&recog, 0.5),
            recognition_ms_p95: quantile(&recog, 0.95),
            train_ms_median: quantile(&train, 0.5),
        },
        test_times_ms: recog,
        example,
        samples,
        error,
    }
}
