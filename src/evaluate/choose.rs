//! Choosing a classifier for a training set the way `mudra evaluate` ranks them: every candidate
//! cross-validated on a seeded subsample of the training sequences, with the rejection the model
//! will have, and the best taken by [`EvalReport::best`] (by [`EvalReport::best_unrejected`] for a
//! model that never answers "unknown"). `mudra train` does this when no `--classifier` is given.

use std::path::PathBuf;

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::{EvalReport, EvaluateConfig, evaluate_extracted};
use crate::classify::{Labelled, NamedClassifier};
use crate::dataset::{Dataset, Sample, SampleData, SplitSpec};
use crate::model::{CandidateScore, Chosen};
use crate::pipeline::{Extracted, PipelineConfig};
use crate::{Error, Result};

/// The candidates `mudra train` compares when no `--classifier` is given: every classifier.
pub const CANDIDATES: &str = "all";

/// The classifier taken when the training set is too small to cross-validate (a class of one
/// sample): DTW 1-NN needs no more than one sample a class and keeps the order of a movement.
pub const FALLBACK: &str = "dtw";

/// How to choose.
#[derive(Clone, Debug)]
pub struct ChooseConfig {
    /// The classifiers compared, each with its name.
    pub candidates: Vec<NamedClassifier>,
    /// Cross-validation folds (fewer when the smallest class has fewer samples).
    pub folds: usize,
    /// At most this many samples of each class are cross-validated (drawn with `seed`), so that
    /// choosing stays quick on a large training set.
    pub per_class: usize,
    pub seed: u64,
}

impl ChooseConfig {
    /// Every classifier ([`CANDIDATES`]), 3 folds, at most 30 samples a class, seed 1.
    pub fn standard() -> Result<ChooseConfig> {
        Ok(ChooseConfig {
            candidates: crate::presets::classifiers(CANDIDATES)?,
            folds: 3,
            per_class: 30,
            seed: 1,
        })
    }
}

/// Chooses among `cfg.candidates` for `data` (sequences made by `pipeline`), with per-class
/// thresholds at `rejection_k` (`None`: no rejection, ranked by plain accuracy). Returns the
/// chosen candidate's index and the record of why; when some class has fewer than two samples
/// nothing can be cross-validated and [`FALLBACK`] is taken (it must be a candidate), saying so.
pub fn choose(
    pipeline: &PipelineConfig,
    data: &Labelled,
    rejection_k: Option<f64>,
    cfg: &ChooseConfig,
) -> Result<(usize, Chosen)> {
    if cfg.candidates.is_empty() {
        return Err(Error::config("no classifier to choose from"));
    }
    let mut by_class: Vec<Vec<usize>> = vec![Vec::new(); data.classes.len()];
    for (i, &l) in data.labels.iter().enumerate() {
        by_class[l].push(i);
    }
    let smallest = by_class.iter().enumerate().filter(|(_, v)| !v.is_empty()).min_by_key(|(_, v)| v.len());
    let present = by_class.iter().filter(|v| !v.is_empty()).count();
    if let Some((c, v)) = smallest.filter(|(_, v)| v.len() < 2 || present < 2) {
        let index = cfg.candidates.iter().position(|n| n.name == FALLBACK).ok_or_else(|| {
            Error::config(format!(
                "choosing a classifier: the fallback {FALLBACK} is not among the candidates"
            ))
        })?;
        let why = match present {
            1 => "one class only".to_string(),
            _ => format!("class `{}` has {} sample", data.classes[c], v.len()),
        };
        let by =
            format!("too few samples to cross-validate ({why}): {FALLBACK}, which needs one sample a class");
        return Ok((index, Chosen { classifier: FALLBACK.into(), by, candidates: Vec::new() }));
    }
    // A seeded subsample of each class, in the training set's order.
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut picked: Vec<usize> = Vec::new();
    for v in &mut by_class {
        v.shuffle(&mut rng);
        picked.extend(v.iter().take(cfg.per_class.max(2)));
    }
    picked.sort_unstable();
    let samples = picked
        .iter()
        .map(|&i| Sample {
            name: format!("{}/{}", data.classes[data.labels[i]], i + 1),
            class: data.labels[i],
            data: SampleData::Provided,
        })
        .collect();
    let ds = Dataset {
        root: PathBuf::from("the training set"),
        classes: data.classes.to_vec(),
        samples,
        given_test: None,
    };
    let extracted: Vec<Vec<Extracted>> =
        picked.iter().map(|&i| vec![Extracted::new(data.sequences[i].clone(), 0.0, 0.0)]).collect();
    let smallest = by_class.iter().filter(|v| !v.is_empty()).map(|v| v.len().min(cfg.per_class.max(2))).min();
    let k = cfg.folds.clamp(2, smallest.unwrap_or(2).max(2));
    let candidates: Vec<NamedClassifier> = cfg
        .candidates
        .iter()
        .map(|n| NamedClassifier { ratio_frr: n.ratio_frr.filter(|_| rejection_k.is_some()), ..n.clone() })
        .collect();
    let eval = EvaluateConfig {
        pipelines: vec![pipeline.clone()],
        classifiers: candidates,
        split: SplitSpec::KFold { k, seed: cfg.seed },
        negatives: Vec::new(),
        rejection_k: rejection_k.unwrap_or(crate::decision::DEFAULT_REJECTION_K),
    };
    let report = evaluate_extracted(&ds, &extracted, &eval)?;
    let best = match rejection_k {
        Some(_) => report.best(),
        None => report.best_unrejected(),
    };
    let Some(best) = best else {
        let first = report.results.iter().find_map(|r| r.error.clone()).unwrap_or_default();
        return Err(Error::data(format!(
            "no candidate classifier could be trained on these features: {first}"
        )));
    };
    let index = report.results.iter().position(|r| std::ptr::eq(r, best)).expect("best is a result");
    let rule = match rejection_k {
        Some(k) => format!("ranked by accuracy with rejection (k = {k}), then without"),
        None => "ranked by accuracy (no rejection)".to_string(),
    };
    let by = format!(
        "{} on {} of the {} training samples (at most {} a class, seed {}), {rule}; the first of equals",
        eval.split.describe(),
        picked.len(),
        data.sequences.len(),
        cfg.per_class,
        cfg.seed
    );
    Ok((index, Chosen { classifier: best.classifier.clone(), by, candidates: scores(&report) }))
}

fn scores(report: &EvalReport) -> Vec<CandidateScore> {
    report
        .results
        .iter()
        .map(|r| CandidateScore {
            classifier: r.classifier.clone(),
            accuracy_with_rejection: r.accuracy_with_rejection,
            accuracy: r.accuracy,
            error: r.error.clone(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Sequence;

    /// `n` strokes a class, upward and downward: the same points, in opposite orders (the sideways
    /// wobble is symmetric in time, so each downward stroke is its upward one reversed).
    fn strokes(n: usize) -> (Vec<String>, Vec<Sequence>, Vec<usize>) {
        let mut sequences = Vec::new();
        let mut labels = Vec::new();
        for (label, sign) in [(0, 1.0), (1, -1.0)] {
            for i in 0..n {
                let wobble = |t: usize| 0.01 * ((t.min(15 - t) + i) % 3) as f64;
                let pts: Vec<f64> = (0..16).flat_map(|t| [wobble(t), sign * (t as f64 - 7.5)]).collect();
                sequences.push(Sequence::from_vec(2, pts).unwrap());
                labels.push(label);
            }
        }
        (vec!["up".into(), "down".into()], sequences, labels)
    }

    #[test]
    fn the_choice_is_the_candidate_that_tells_the_classes_apart() {
        let (classes, sequences, labels) = strokes(6);
        let data = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
        let pipeline = PipelineConfig::Series { features: Default::default() };
        let cfg = ChooseConfig {
            candidates: crate::presets::classifiers("bhattacharyya,dtw").unwrap(),
            ..ChooseConfig::standard().unwrap()
        };
        let (i, chosen) = choose(&pipeline, &data, Some(3.0), &cfg).unwrap();
        assert_eq!((i, chosen.classifier.as_str()), (1, "dtw"), "{chosen:?}");
        assert_eq!(chosen.candidates.len(), 2);
        // The Gaussian of the points is the same both ways: no better than chance.
        assert!(chosen.candidates[0].accuracy <= 0.6, "{chosen:?}");
        assert_eq!(chosen.candidates[1].accuracy, 1.0, "{chosen:?}");
        assert!(chosen.by.contains("3-fold") && chosen.by.contains("12 of the 12"), "{}", chosen.by);
        // Without rejection the ranking is by plain accuracy, and the choice the same.
        assert_eq!(choose(&pipeline, &data, None, &cfg).unwrap().0, 1);
    }

    #[test]
    fn a_class_too_small_to_cross_validate_takes_the_fallback_and_says_why() {
        let (classes, mut sequences, mut labels) = strokes(3);
        sequences.truncate(4);
        labels.truncate(4);
        let data = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
        let pipeline = PipelineConfig::Series { features: Default::default() };
        let cfg = ChooseConfig::standard().unwrap();
        let (i, chosen) = choose(&pipeline, &data, Some(3.0), &cfg).unwrap();
        assert_eq!(cfg.candidates[i].name, FALLBACK);
        assert!(chosen.by.contains("class `down` has 1 sample"), "{}", chosen.by);
        // A subsample is drawn when a class has more than `per_class`.
        let (classes, sequences, labels) = strokes(8);
        let data = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
        let cfg =
            ChooseConfig { per_class: 5, candidates: crate::presets::classifiers("dtw").unwrap(), ..cfg };
        let (_, chosen) = choose(&pipeline, &data, Some(3.0), &cfg).unwrap();
        assert!(chosen.by.contains("10 of the 16 training samples (at most 5 a class"), "{}", chosen.by);
    }
}
