//! Learned rejection thresholds: null rejection as GRT does it.
//!
//! At training, each classifier scores its own training samples against their own class
//! (leave-one-out where a sample would otherwise match itself,
//! [`Classifier::own_scores`](crate::classify::Classifier::own_scores)); the class threshold is
//! the mean of those scores plus `k` standard deviations (minus, for scores where higher is
//! better). A test gesture whose best class scores beyond that class's threshold is unknown.

use serde::{Deserialize, Serialize};

use super::Prediction;
use crate::classify::ScoreKind;

/// Default number of standard deviations a gesture may lie beyond its class's training mean.
pub const DEFAULT_REJECTION_K: f64 = 3.0;

/// Checks a `rejection_k` setting: absent (never reject) or a finite number >= 0.
pub fn check_rejection_k(k: Option<f64>) -> crate::Result<()> {
    match k {
        Some(k) if !(k.is_finite() && k >= 0.0) => Err(crate::Error::config(format!(
            "rejection_k must be a finite number >= 0 (e.g. 3), or absent to turn rejection off; got {k}"
        ))),
        _ => Ok(()),
    }
}

/// Per-class rejection thresholds, learned from training scores or fixed by a classifier's own
/// rule (System A's Viterbi agreement share).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rejection {
    /// The coefficient the thresholds were learned with; `None` for a classifier's fixed rule.
    pub k: Option<f64>,
    /// One threshold per class; `None` when the class had too few samples to learn a spread.
    pub thresholds: Vec<Option<f64>>,
}

impl Rejection {
    /// Learns thresholds from `own_scores[c]`, the training scores of class `c`'s samples against
    /// class `c`. A class with fewer than two finite scores gets no threshold (never rejected).
    pub fn learn(kind: ScoreKind, own_scores: &[Vec<f64>], k: f64) -> Self {
        let thresholds = own_scores
            .iter()
            .map(|s| {
                let s: Vec<f64> = s.iter().copied().filter(|v| v.is_finite()).collect();
                if s.len() < 2 {
                    return None;
                }
                let n = s.len() as f64;
                let mean = s.iter().sum::<f64>() / n;
                let var = s.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
                // A class whose samples all score alike would reject any new sample; keep a
                // small spread relative to the scale of the scores.
                let sd = var.sqrt().max(1e-6 * mean.abs().max(1e-12));
                Some(if kind.lower_is_better() { mean + k * sd } else { mean - k * sd })
            })
            .collect();
        Rejection { k: Some(k), thresholds }
    }

    /// The same threshold for each of `classes` classes (a classifier's fixed acceptance rule).
    pub fn fixed(threshold: f64, classes: usize) -> Self {
        Rejection { k: None, thresholds: vec![Some(threshold); classes] }
    }
}

/// Index of the best score (lowest or highest by `kind`); NaN never wins, and when no score is a
/// number class 0 is returned.
pub fn best_class(kind: ScoreKind, scores: &[f64]) -> usize {
    let mut best = 0;
    let mut best_val = f64::NAN;
    for (i, &s) in scores.iter().enumerate() {
        // NaN never wins; infinities lose to any finite score by plain comparison.
        if s.is_nan() {
            continue;
        }
        let better = best_val.is_nan() || if kind.lower_is_better() { s < best_val } else { s > best_val };
        if better {
            best = i;
            best_val = s;
        }
    }
    best
}

/// Picks the best class and applies `rejection` if given.
pub fn decide(kind: ScoreKind, scores: Vec<f64>, rejection: Option<&Rejection>) -> Prediction {
    let best = best_class(kind, &scores);
    let threshold = rejection.and_then(|r| r.thresholds.get(best).copied().flatten());
    let s = scores.get(best).copied().unwrap_or(f64::NAN);
    let accepted = s.is_finite()
        && match threshold {
            None => true,
            Some(t) => {
                if kind.lower_is_better() {
                    s <= t
                } else {
                    s >= t
                }
            }
        };
    Prediction { label: accepted.then_some(best), best, scores, kind, threshold }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_beyond_threshold_is_unknown() {
        let r = Rejection::learn(ScoreKind::Distance, &[vec![1.0, 2.0, 3.0], vec![1.0, 1.0]], 1.0);
        assert_eq!((r.k, r.thresholds[0]), (Some(1.0), Some(3.0)));
        let p = decide(ScoreKind::Distance, vec![2.5, 10.0], Some(&r));
        assert_eq!(p.label, Some(0));
        let p = decide(ScoreKind::Distance, vec![3.5, 10.0], Some(&r));
        assert_eq!((p.label, p.best), (None, 0));
    }

    #[test]
    fn loglik_higher_wins_and_rejects_below() {
        let r = Rejection::learn(ScoreKind::LogLikelihood, &[vec![-10.0, -12.0], vec![-5.0, -7.0]], 0.0);
        let p = decide(ScoreKind::LogLikelihood, vec![-11.5, -20.0], Some(&r));
        assert_eq!(p.label, None);
        assert_eq!(p.best, 0);
        let p = decide(ScoreKind::LogLikelihood, vec![-30.0, -2.0], Some(&r));
        assert_eq!(p.label, Some(1));
    }

    #[test]
    fn nan_never_wins() {
        assert_eq!(best_class(ScoreKind::Distance, &[f64::NAN, 2.0, 1.0]), 2);
        assert_eq!(best_class(ScoreKind::LogLikelihood, &[f64::NAN, f64::NEG_INFINITY, -3.0]), 2);
    }
}
