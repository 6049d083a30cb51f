//! An evaluation as the report's input: the figures of both papers from one [`EvalReport`].

use crate::classify::ScoreKind;
use crate::report::{AngleRange, DistanceEntry, PolarEntry, ReportInput, ResultEntry};

use super::EvalReport;

/// Builds the report's input from an evaluation; `configuration` is shown as JSON on the page.
pub fn report_input(title: &str, r: &EvalReport, configuration: serde_json::Value) -> ReportInput {
    let results = r
        .results
        .iter()
        .filter(|x| x.error.is_none())
        .map(|x| {
            let mut confusion = x.confusion_with_rejection.clone();
            if x.negatives > 0 {
                confusion.push(x.negatives_as.clone());
            }
            ResultEntry {
                features: x.features.clone(),
                classifier: x.classifier.clone(),
                accuracy: x.accuracy,
                accuracy_with_rejection: Some(x.accuracy_with_rejection),
                classes: x.labels.clone(),
                confusion,
                per_class: x.per_class.clone(),
                test_times_ms: x.test_times_ms.clone(),
                feature_ms_median: Some(x.timing.feature_ms_median),
                classify_ms_median: Some(x.timing.classify_ms_median),
            }
        })
        .collect();
    let polar = r
        .class_means
        .iter()
        .filter_map(|(features, means)| {
            let range = match features.as_str() {
                "orientation" | "orientation36" => AngleRange::Half,
                "fourier" | "fourier36" => AngleRange::Full,
                _ => return None,
            };
            Some(means.iter().map(move |(class, bins)| PolarEntry {
                gesture: class.clone(),
                features: features.clone(),
                bins: bins.clone(),
                range,
            }))
        })
        .flatten()
        .collect();
    let distances = r
        .results
        .iter()
        .filter(|x| x.error.is_none())
        .filter_map(|x| {
            let (name, p) = x.example.as_ref()?;
            Some(DistanceEntry {
                test_gesture: name.clone(),
                true_class: name.split('/').next().map(str::to_string),
                classifier: format!("{} + {}", x.features, x.classifier),
                class_scores: x.labels.iter().cloned().zip(p.scores.iter().copied()).collect(),
                score_label: match p.kind {
                    ScoreKind::Distance => "distance".into(),
                    ScoreKind::LogLikelihood => "log-likelihood per step".into(),
                    ScoreKind::Agreement => "Viterbi-path agreement".into(),
                },
                kind: p.kind,
            })
        })
        .collect();
    ReportInput {
        title: title.to_string(),
        dataset: format!("{}; split: {} ({} fold(s))", r.dataset, r.split, r.folds),
        configuration,
        results,
        polar,
        distances,
        notes: Vec::new(),
    }
}
