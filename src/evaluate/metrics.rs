//! Accuracy, the confusion matrix, per-class precision / recall / F1 and timing percentiles.

use serde::{Deserialize, Serialize};

/// Confusion counts: `counts[true][predicted]`, with one extra last column for "unknown"
/// (rejected) predictions. Negatives (samples of no trained class) are counted apart.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Confusion {
    pub classes: Vec<String>,
    /// `classes.len()` rows of `classes.len() + 1` columns (the last is "unknown").
    pub counts: Vec<Vec<usize>>,
}

impl Confusion {
    /// An all-zero matrix for these classes.
    pub fn new(classes: &[String]) -> Self {
        let n = classes.len();
        Confusion { classes: classes.to_vec(), counts: vec![vec![0; n + 1]; n] }
    }

    /// Counts one test gesture; `predicted = None` is "unknown".
    pub fn add(&mut self, truth: usize, predicted: Option<usize>) {
        let n = self.classes.len();
        self.counts[truth][predicted.unwrap_or(n)] += 1;
    }

    /// Share of test gestures whose prediction is their class (unknown counts as wrong).
    pub fn accuracy(&self) -> f64 {
        let total: usize = self.counts.iter().flatten().sum();
        let right: usize = (0..self.classes.len()).map(|i| self.counts[i][i]).sum();
        if total == 0 { 0.0 } else { right as f64 / total as f64 }
    }

    /// Precision, recall, F1 and support per class (zero where undefined, never NaN).
    pub fn per_class(&self) -> Vec<ClassMetrics> {
        let n = self.classes.len();
        (0..n)
            .map(|c| {
                let tp = self.counts[c][c] as f64;
                let support: usize = self.counts[c].iter().sum();
                let predicted: usize = (0..n).map(|r| self.counts[r][c]).sum();
                let precision = if predicted == 0 { 0.0 } else { tp / predicted as f64 };
                let recall = if support == 0 { 0.0 } else { tp / support as f64 };
                let f1 = if precision + recall == 0.0 {
                    0.0
                } else {
                    2.0 * precision * recall / (precision + recall)
                };
                ClassMetrics { class: self.classes[c].clone(), precision, recall, f1, support }
            })
            .collect()
    }

    /// Number of gestures of trained classes that were rejected as unknown.
    pub fn rejected(&self) -> usize {
        let n = self.classes.len();
        self.counts.iter().map(|r| r[n]).sum()
    }

    /// Number of test gestures counted.
    pub fn total(&self) -> usize {
        self.counts.iter().flatten().sum()
    }
}

/// One class's scores: the report's type, which evaluation fills.
pub use crate::report::ClassMetrics;

/// The timing percentiles of the evaluation: the crate's one quantile (NumPy's interpolation).
pub use crate::util::stats::quantile;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confusion_and_metrics() {
        let classes = vec!["a".to_string(), "b".to_string()];
        let mut c = Confusion::new(&classes);
        c.add(0, Some(0));
        c.add(0, Some(1));
        c.add(1, Some(1));
        c.add(1, None);
        assert_eq!(c.accuracy(), 0.5);
        assert_eq!(c.rejected(), 1);
        let m = c.per_class();
        assert_eq!((m[0].precision, m[0].recall), (1.0, 0.5));
        assert_eq!((m[1].precision, m[1].recall), (0.5, 0.5));
        assert!((m[0].f1 - 2.0 / 3.0).abs() < 1e-12);
    }
}
