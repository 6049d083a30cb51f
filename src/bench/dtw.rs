//! DTW 1-NN benchmark, mirroring `dtw_us` of `../shared/tools/peer_bench.py`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::classify::Labelled;
use crate::classify::dtw::{DtwConfig, DtwModel};
use crate::decision::DecisionConfig;
use crate::sequence::Sequence;

/// Rows, feature size and template count of the peer's workload.
const ROWS: usize = 30;
const BINS: usize = 18;
const TEMPLATES: usize = 35;
/// Classes the 35 templates fall into (System A's 5 gestures x 7 training samples).
const CLASSES: usize = 5;

/// The peer's inputs in kind: 300 normalised 18-bin histograms (nonnegative, summing to 1), and
/// 36 sequences of 30 histograms drawn from them plus uniform noise in [0, 1e-3), from a seed.
/// Returns (queries, model over 35 templates in 5 classes of 7).
pub fn dtw_workload() -> (Vec<Sequence>, DtwModel) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let hists: Vec<Vec<f64>> = (0..300)
        .map(|_| {
            let h: Vec<f64> = (0..BINS).map(|_| rng.random::<f64>()).collect();
            let s: f64 = h.iter().sum();
            h.iter().map(|v| v / s).collect()
        })
        .collect();
    let seqs = super::sequences_from_pool(&mut rng, &hists, TEMPLATES + 1, ROWS);
    let classes: Vec<String> = (0..CLASSES).map(|c| format!("g{c}")).collect();
    let labels: Vec<usize> = (0..TEMPLATES).map(|i| i % CLASSES).collect();
    let data = Labelled { classes: &classes, sequences: &seqs[1..], labels: &labels };
    let model = DtwConfig::default().fit(&data).expect("valid benchmark data");
    (seqs[..20].to_vec(), model)
}

/// Median microseconds of one 1-NN DTW classification (every class's minimum distance, then the
/// decision) of a 30x18 sequence against 35 templates of 30x18, unconstrained, squared-Euclidean
/// local cost: the peer's `dtw_us`.
pub fn dtw_us() -> f64 {
    let (queries, model) = dtw_workload();
    let decision = DecisionConfig::default();
    super::median_us(queries.len(), 10, |i| {
        let p = decision.classify(&model, &queries[i % queries.len()], None);
        std::hint::black_box(p.ok());
    })
}
