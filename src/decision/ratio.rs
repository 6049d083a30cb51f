//! Rejection by how far the best class stands from the runner-up: a scale-free cue, calibrated
//! on data the classifier was not fitted on.
//!
//! The cue is the ratio of the best to the second-best class distance (for log-likelihoods, the
//! likelihood ratio `exp(second - best)`): 0 when one class alone fits, 1 when two fit equally.
//! Unlike a distance threshold it does not move when other users draw bigger, sloppier or more
//! detailed paths, which all classes' distances share. The accepted maximum is chosen by
//! cross-validation inside the training data, as the `1 - target_frr` quantile of the held-out
//! gestures' cues, so that about `target_frr` of true gestures are rejected.

use serde::{Deserialize, Serialize};

use crate::classify::{Classifier, ClassifierSpec, Labelled, ScoreKind};
use crate::{Error, Result};

/// Default false-rejection rate the ratio rule is calibrated to: 1% of true gestures.
pub const DEFAULT_FRR: f64 = 0.01;
/// Default number of calibration folds.
pub const DEFAULT_FOLDS: usize = 5;

/// The best/second-best ratio rule, as stored in a model's decision.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RatioRule {
    /// Largest accepted cue (in [0, 1]).
    pub max_cue: f64,
    /// The false-rejection rate it was calibrated to on held-out training folds.
    pub target_frr: f64,
    /// Number of calibration folds.
    pub folds: usize,
}

/// The cue of one gesture's `scores`: best over second-best distance, or `exp(second - best)`
/// for log-likelihoods; 0 when fewer than two classes have a finite score.
pub fn cue(kind: ScoreKind, scores: &[f64]) -> f64 {
    let mut s: Vec<f64> = scores.iter().copied().filter(|v| v.is_finite()).collect();
    if s.len() < 2 {
        return 0.0;
    }
    if kind.lower_is_better() {
        s.sort_by(f64::total_cmp);
        // Two distances of 0 are a tie; a distance below 0 is no distance, treat it as a tie.
        if s[1] <= 0.0 { 1.0 } else { (s[0] / s[1]).clamp(0.0, 1.0) }
    } else {
        s.sort_by(|a, b| b.total_cmp(a));
        (s[1] - s[0]).exp()
    }
}

impl RatioRule {
    /// Calibrates the rule for classifiers of `spec` on `data`: `folds`-fold cross-validation
    /// (each class's samples in data order, cut into contiguous blocks, so that neighbouring
    /// recordings, often one user's, are held out together), then the cue that all but
    /// `target_frr` of the held-out gestures stay within.
    pub fn calibrate(
        spec: &ClassifierSpec,
        data: &Labelled,
        target_frr: f64,
        folds: usize,
    ) -> Result<RatioRule> {
        if !(0.0..1.0).contains(&target_frr) {
            return Err(Error::config(format!(
                "the ratio rule's false-rejection rate must be in [0, 1) (got {target_frr}; 0.01 is usual)"
            )));
        }
        let classes = data.classes.len();
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); classes];
        for (i, &l) in data.labels.iter().enumerate() {
            members[l].push(i);
        }
        let (small, smallest) =
            members.iter().map(Vec::len).enumerate().min_by_key(|&(_, n)| n).unwrap_or((0, 0));
        let folds = folds.min(smallest);
        if folds < 2 {
            let name = data.classes.get(small).map_or("?", String::as_str);
            return Err(Error::data(format!(
                "the ratio rule is calibrated by cross-validation and needs at least 2 samples of every class \
                 (class `{name}` has {smallest}): add samples to it, or train without rejection (`--no-reject`)"
            )));
        }
        let mut fold_of = vec![0usize; data.labels.len()];
        for m in &members {
            for (j, &i) in m.iter().enumerate() {
                fold_of[i] = j * folds / m.len();
            }
        }
        let mut cues = Vec::with_capacity(data.labels.len());
        for f in 0..folds {
            let train: Vec<usize> = (0..fold_of.len()).filter(|&i| fold_of[i] != f).collect();
            let sequences: Vec<_> = train.iter().map(|&i| data.sequences[i].clone()).collect();
            let labels: Vec<usize> = train.iter().map(|&i| data.labels[i]).collect();
            let model =
                spec.fit(&Labelled { classes: data.classes, sequences: &sequences, labels: &labels })?;
            for i in (0..fold_of.len()).filter(|&i| fold_of[i] == f) {
                cues.push(cue(model.kind(), &model.score(&data.sequences[i])?));
            }
        }
        Ok(RatioRule { max_cue: quantile_keeping(&mut cues, target_frr), target_frr, folds })
    }

    /// Whether a gesture with these scores is accepted.
    pub fn accepts(&self, kind: ScoreKind, scores: &[f64]) -> bool {
        cue(kind, scores) <= self.max_cue
    }

    /// Checks the stored state.
    pub fn validate(&self) -> Result<()> {
        if !(self.max_cue.is_finite() && self.max_cue >= 0.0 && (0.0..1.0).contains(&self.target_frr)) {
            return Err(Error::data(format!(
                "the ratio rule needs a finite max_cue >= 0 and a target_frr in [0, 1) (got {} and {})",
                self.max_cue, self.target_frr
            )));
        }
        Ok(())
    }
}

/// The smallest value that all but `floor(share * n)` of `values` are at most.
fn quantile_keeping(values: &mut [f64], share: f64) -> f64 {
    if values.is_empty() {
        return 1.0;
    }
    values.sort_by(f64::total_cmp);
    let dropped = ((share * values.len() as f64).floor() as usize).min(values.len() - 1);
    values[values.len() - 1 - dropped]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cue_is_scale_free() {
        assert_eq!(cue(ScoreKind::Distance, &[2.0, 8.0, 4.0]), 0.5);
        assert_eq!(cue(ScoreKind::Distance, &[20.0, 80.0, 40.0]), 0.5);
        assert_eq!(cue(ScoreKind::Distance, &[0.0, 0.0]), 1.0);
        assert_eq!(cue(ScoreKind::Distance, &[3.0, f64::NAN]), 0.0);
        let l = cue(ScoreKind::LogLikelihood, &[-10.0, -12.0, -30.0]);
        assert!((l - (-2.0f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn quantile_drops_the_stated_share() {
        let mut v: Vec<f64> = (1..=100).map(|i| i as f64 / 100.0).collect();
        assert_eq!(quantile_keeping(&mut v, 0.01), 0.99);
        assert_eq!(quantile_keeping(&mut v, 0.0), 1.0);
        assert_eq!(quantile_keeping(&mut v, 0.1), 0.9);
    }

    #[test]
    fn calibration_holds_out_and_rejects_ties() {
        use crate::Sequence;
        use crate::classify::nearest::NearestConfig;
        // Two classes of constant 1-D sequences at levels 0..1 and 10..11: every held-out cue is
        // at most 1 / 9 (distance at most 1 to its own class, at least 9 to the other).
        let classes = ["a".to_string(), "b".to_string()];
        let mut sequences = Vec::new();
        let mut labels = Vec::new();
        for i in 0..10 {
            for (c, base) in [(0, 0.0), (1, 10.0)] {
                sequences.push(Sequence::from_vec(1, vec![base + i as f64 / 10.0; 3]).unwrap());
                labels.push(c);
            }
        }
        let data = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
        let spec = ClassifierSpec::Nearest(NearestConfig::default());
        let r = RatioRule::calibrate(&spec, &data, 0.0, 5).unwrap();
        assert_eq!(r.folds, 5);
        assert!(r.max_cue > 0.0 && r.max_cue <= 1.0 / 9.0 + 1e-12, "{r:?}");
        // A gesture half way between the classes is a tie: rejected.
        assert!(!r.accepts(ScoreKind::Distance, &[5.0, 5.0]));
        assert!(RatioRule::calibrate(&spec, &data, 1.0, 5).is_err());
        // One sample of a class is too few to hold out.
        let one = Labelled { classes: &classes, sequences: &sequences[..3], labels: &labels[..3] };
        assert!(RatioRule::calibrate(&spec, &one, 0.01, 5).is_err());
    }

    #[test]
    fn accepts_up_to_max_cue() {
        let r = RatioRule { max_cue: 0.5, target_frr: 0.01, folds: 5 };
        assert!(r.accepts(ScoreKind::Distance, &[1.0, 2.0]));
        assert!(!r.accepts(ScoreKind::Distance, &[1.5, 2.0]));
        assert!(r.validate().is_ok());
        assert!(RatioRule { max_cue: f64::NAN, ..r }.validate().is_err());
    }
}
