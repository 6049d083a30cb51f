//! Benchmarks of the distance classifiers, built like `peer_bench.py`'s.

use std::hint::black_box;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::classify::Labelled;
use crate::classify::bhattacharyya::BhattacharyyaConfig;
use crate::decision::{DEFAULT_REJECTION_K, DecisionConfig};
use crate::sequence::Sequence;

/// Frames, bins, sequences (1 test pool + 35 templates) as in the peer.
const FRAMES: usize = 30;
const BINS: usize = 18;
const SEQUENCES: usize = 36;

/// `bhattacharyya_us`: median microseconds to recognise one 30x18 gesture against 35 training
/// gestures (5 classes of 7) with the default [`BhattacharyyaConfig`]: fit of the test Gaussian,
/// 35 distances, per-class minimum and decision.
///
/// Inputs as in the peer: 36 sequences whose rows are drawn from a pool of 300 histogram-like
/// vectors (non-negative, summing to 1, some bins empty) plus uniform noise in [0, 1e-3); the first
/// 20 sequences are the test gestures, the other 35 the templates.
pub fn bhattacharyya_us() -> f64 {
    let seqs = histogram_sequences(11);
    let classes: Vec<String> = (0..5).map(|c| format!("g{c}")).collect();
    let labels: Vec<usize> = (0..SEQUENCES - 1).map(|i| i / 7).collect();
    let data = Labelled { classes: &classes, sequences: &seqs[1..], labels: &labels };
    let model = BhattacharyyaConfig::default().fit(&data).expect("the benchmark's training set is valid");
    let decision = DecisionConfig::learn(&model, &data, Some(DEFAULT_REJECTION_K), None)
        .expect("the benchmark's training set is valid");
    super::median_us(20, 50, |i| {
        black_box(decision.classify(&model, black_box(&seqs[i % 20]), None).expect("valid test gesture"));
    })
}

/// 36 sequences of 30 histogram-like rows, from `seed`.
fn histogram_sequences(seed: u64) -> Vec<Sequence> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pool: Vec<[f64; BINS]> = (0..300)
        .map(|_| {
            let mut h = [0.0; BINS];
            for v in h.iter_mut() {
                // About one bin in six never votes, as in orientation histograms of real frames.
                let u: f64 = rng.random();
                *v = if rng.random_range(0..6) == 0 { 0.0 } else { u * u };
            }
            let s: f64 = h.iter().sum::<f64>().max(f64::MIN_POSITIVE);
            h.iter_mut().for_each(|v| *v /= s);
            h
        })
        .collect();
    super::sequences_from_pool(&mut rng, &pool, SEQUENCES, FRAMES)
}
