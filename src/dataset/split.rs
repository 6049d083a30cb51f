//! Train/test splits: by count per class with a seed, k-fold (stratified, seeded), or the
//! dataset's own split.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::Dataset;
use crate::{Error, Result};

/// How to split a dataset into training and test samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SplitSpec {
    /// Per class, `train` samples for training and `test` (or all the rest) for testing,
    /// drawn at random with `seed`. System A: 7 / 3; System B: 25 / 10.
    Count { train: usize, test: Option<usize>, seed: u64 },
    /// Stratified k-fold cross-validation, shuffled with `seed`.
    KFold { k: usize, seed: u64 },
    /// The dataset's own split (`train/` + `test/` folders, `.ts` TRAIN/TEST files).
    Given,
}

/// One round of evaluation: indices into the dataset's samples.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fold {
    pub train: Vec<usize>,
    pub test: Vec<usize>,
}

impl SplitSpec {
    /// A short description for reports.
    pub fn describe(&self) -> String {
        match self {
            SplitSpec::Count { train, test: Some(t), seed } => {
                format!("{train} train / {t} test per class (seed {seed})")
            }
            SplitSpec::Count { train, test: None, seed } => {
                format!("{train} train per class, the rest test (seed {seed})")
            }
            SplitSpec::KFold { k, seed } => format!("stratified {k}-fold cross-validation (seed {seed})"),
            SplitSpec::Given => "the dataset's own train/test split".to_string(),
        }
    }

    /// The folds of `ds` under this split. Samples of the classes in `exclude_from_training`
    /// (negatives, such as `unclassified`) never train: they are always test samples.
    pub fn folds(&self, ds: &Dataset, negatives: &[usize]) -> Result<Vec<Fold>> {
        let by_class = |rng: &mut ChaCha8Rng| -> Vec<Vec<usize>> {
            let mut v = vec![Vec::new(); ds.classes.len()];
            for (i, s) in ds.samples.iter().enumerate() {
                v[s.class].push(i);
            }
            for c in &mut v {
                c.shuffle(rng);
            }
            v
        };
        let folds = match self {
            SplitSpec::Given => {
                let given = ds.given_test.as_ref().ok_or_else(|| {
                    Error::data(format!(
                        "{} has no train/test split of its own: give --train-count/--test-count or --folds",
                        ds.root.display()
                    ))
                })?;
                let train = (0..ds.samples.len())
                    .filter(|&i| !given[i] && !negatives.contains(&ds.samples[i].class))
                    .collect();
                let test = (0..ds.samples.len())
                    .filter(|&i| given[i] || negatives.contains(&ds.samples[i].class))
                    .collect();
                vec![Fold { train, test }]
            }
            SplitSpec::Count { train, test, seed } => {
                if *train == 0 {
                    return Err(Error::config("the training count per class must be at least 1"));
                }
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                let mut fold = Fold { train: Vec::new(), test: Vec::new() };
                for (c, idx) in by_class(&mut rng).into_iter().enumerate() {
                    if negatives.contains(&c) {
                        fold.test.extend(idx.iter().take(test.unwrap_or(usize::MAX)));
                        continue;
                    }
                    let need = train + test.unwrap_or(1);
                    if idx.len() < need {
                        return Err(Error::data(format!(
                            "class '{}' has {} samples, fewer than the {} needed for {}",
                            ds.classes[c],
                            idx.len(),
                            need,
                            self.describe()
                        )));
                    }
                    fold.train.extend(&idx[..*train]);
                    let rest = &idx[*train..];
                    fold.test.extend(&rest[..test.unwrap_or(rest.len()).min(rest.len())]);
                }
                vec![fold]
            }
            SplitSpec::KFold { k, seed } => {
                if *k < 2 {
                    return Err(Error::config("k-fold cross-validation needs k >= 2"));
                }
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                let mut folds = vec![Fold { train: Vec::new(), test: Vec::new() }; *k];
                let mut offset = 0;
                for (c, idx) in by_class(&mut rng).into_iter().enumerate() {
                    if !negatives.contains(&c) && idx.len() < 2 {
                        return Err(Error::data(format!(
                            "class '{}' has {} sample(s): cross-validation needs at least 2 per class \
                             (add samples to it, or test on samples of your own with --train DIR --test DIR)",
                            ds.classes[c],
                            idx.len()
                        )));
                    }
                    for (j, &s) in idx.iter().enumerate() {
                        // A rotating offset spreads the remainders of small classes over the folds.
                        let f = (j + offset) % k;
                        for (g, fold) in folds.iter_mut().enumerate() {
                            if g == f {
                                fold.test.push(s);
                            } else if !negatives.contains(&c) {
                                fold.train.push(s);
                            }
                        }
                    }
                    offset += idx.len();
                }
                folds
            }
        };
        for f in &folds {
            if f.train.is_empty() || f.test.is_empty() {
                return Err(Error::data(format!(
                    "{} leaves a fold with no training or no test samples",
                    self.describe()
                )));
            }
        }
        Ok(folds)
    }
}
