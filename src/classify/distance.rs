//! Distances between feature vectors (System B's four metrics), and the checks of training and
//! test data that the distance classifiers share.

use serde::{Deserialize, Serialize};

use crate::classify::Labelled;
use crate::classify::gaussian::check_sequence;
use crate::sequence::Sequence;
use crate::{Error, Result};

/// A distance between two vectors of equal length.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Metric {
    /// sqrt(sum (a_i - b_i)^2). The default.
    #[default]
    Euclidean,
    /// sum |a_i - b_i| (Manhattan, L1).
    CityBlock,
    /// (sum |a_i - b_i|^p)^(1/p), p >= 1 and finite (p = 1 is city-block, p = 2 Euclidean).
    Minkowski {
        /// The order, >= 1 and finite.
        p: f64,
    },
    /// max |a_i - b_i| (the limit p -> infinity).
    Chebyshev,
}

impl Metric {
    /// Short name for reports (`euclidean`, `cityblock`, `minkowski`, `chebyshev`).
    pub fn name(&self) -> &'static str {
        match self {
            Metric::Euclidean => "euclidean",
            Metric::CityBlock => "cityblock",
            Metric::Minkowski { .. } => "minkowski",
            Metric::Chebyshev => "chebyshev",
        }
    }

    /// Checks the Minkowski order.
    pub fn validate(&self) -> Result<()> {
        if let Metric::Minkowski { p } = *self
            && !(p.is_finite() && p >= 1.0)
        {
            return Err(Error::config(format!(
                "the Minkowski order p must be finite and >= 1 (use chebyshev for p = infinity), got {p}"
            )));
        }
        Ok(())
    }

    /// The distance between `a` and `b`; errors when their lengths differ.
    pub fn distance(&self, a: &[f64], b: &[f64]) -> Result<f64> {
        if a.len() != b.len() {
            return Err(Error::data(format!(
                "cannot measure a distance between vectors of {} and {} values",
                a.len(),
                b.len()
            )));
        }
        Ok(self.eval(a, b))
    }

    /// The distance for equal-length slices (checked by the caller).
    pub(crate) fn eval(&self, a: &[f64], b: &[f64]) -> f64 {
        let diffs = a.iter().zip(b).map(|(x, y)| (x - y).abs());
        match *self {
            Metric::Euclidean => euclidean(a, b),
            Metric::CityBlock => diffs.sum(),
            // p = 1 and p = 2 take the exact code of their special cases, so that they agree bit
            // for bit rather than up to powf rounding.
            Metric::Minkowski { p: 1.0 } => diffs.sum(),
            Metric::Minkowski { p: 2.0 } => euclidean(a, b),
            Metric::Minkowski { p } => {
                // Scale by the largest difference so that |d|^p neither overflows nor underflows.
                let m = diffs.clone().fold(0.0, f64::max);
                if m == 0.0 || !m.is_finite() {
                    return m;
                }
                m * diffs.map(|d| (d / m).powf(p)).sum::<f64>().powf(1.0 / p)
            }
            Metric::Chebyshev => diffs.fold(0.0, f64::max),
        }
    }
}

fn euclidean(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// Checks labelled training data for a distance classifier and returns the feature dimension:
/// a non-empty set, one label per sequence, labels in range, every class with a sample, sequences
/// non-empty, finite and of one dimension.
pub(crate) fn check_training(data: &Labelled) -> Result<usize> {
    let c = data.classes.len();
    if c == 0 {
        return Err(Error::data("the training set names no classes"));
    }
    if data.sequences.is_empty() {
        return Err(Error::data("the training set is empty: give at least one sample per class"));
    }
    if data.sequences.len() != data.labels.len() {
        return Err(Error::data(format!(
            "the training set has {} sequences but {} labels",
            data.sequences.len(),
            data.labels.len()
        )));
    }
    let dim = data.sequences[0].dim();
    let mut count = vec![0usize; c];
    for (i, (s, &l)) in data.sequences.iter().zip(data.labels).enumerate() {
        if l >= c {
            return Err(Error::data(format!(
                "training sample {i} has label {l}, but there are only {c} classes"
            )));
        }
        count[l] += 1;
        if s.dim() != dim {
            return Err(Error::data(format!(
                "training sample {i} has vectors of {} values, sample 0 has {dim}: use one feature \
                 configuration for all samples",
                s.dim()
            )));
        }
        check_sequence(s, &format!("training sample {i} (class {})", data.classes[l]))?;
    }
    if let Some(k) = count.iter().position(|&n| n == 0) {
        return Err(Error::data(format!(
            "class {} has no training samples: add at least one, or drop the class",
            data.classes[k]
        )));
    }
    Ok(dim)
}

/// Checks a test sequence against a model of dimension `dim`.
pub(crate) fn check_test(seq: &Sequence, dim: usize) -> Result<()> {
    if seq.dim() != dim {
        return Err(Error::data(format!(
            "the gesture has vectors of {} values, but the model was trained on {dim}: use the \
             model's feature configuration",
            seq.dim()
        )));
    }
    check_sequence(seq, "the gesture to recognise")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_on_known_vectors() {
        let (a, b) = ([0.0, 0.0, 0.0], [3.0, -4.0, 0.0]);
        let d = |m: Metric| m.distance(&a, &b).unwrap();
        assert_eq!(d(Metric::Euclidean), 5.0);
        assert_eq!(d(Metric::CityBlock), 7.0);
        assert_eq!(d(Metric::Chebyshev), 4.0);
        let m3 = d(Metric::Minkowski { p: 3.0 });
        assert!((m3 - 91f64.powf(1.0 / 3.0)).abs() < 1e-12);
        assert!(Metric::Euclidean.distance(&a, &b[..2]).is_err());
    }
}
