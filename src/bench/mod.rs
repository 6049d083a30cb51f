//! Micro-benchmarks of every stage, under the key names of `../shared/tools/peer_bench.py`, so that
//! `mudra bench --json` and the peer can be run one after the other and compared.
//!
//! Each stage's benchmark lives beside the others in this folder and builds its own inputs from a
//! fixed seed, the way the peer does.

pub mod classify;
pub mod copy;
pub mod dtw;
pub mod features;
pub mod hmm;
pub mod holistic;
pub mod learned;
pub mod live;
pub mod peer;
pub mod track;
pub mod video;

use std::time::Instant;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::sequence::Sequence;

use crate::util::stats::median;

/// The shared EgoGestAR clip every tracker's benchmark (and MediaPipe's, [`peer`]) runs on: a
/// fast circle that never stops, the hybrid's worst case.
pub const CLIP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/egogestar/videos/circlecc/2.mp4");

/// Median wall time of `f` in microseconds over `repeat` passes of `calls` calls each, after one
/// untimed warm-up call. `f` receives the call index.
pub fn median_us(calls: usize, repeat: usize, mut f: impl FnMut(usize)) -> f64 {
    f(0);
    let mut times = Vec::with_capacity(calls * repeat);
    for _ in 0..repeat {
        for i in 0..calls {
            let t = Instant::now();
            f(i);
            times.push(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    median(&mut times)
}

/// `count` sequences of `rows` rows, each row drawn from `pool` plus uniform noise in
/// [0, 1e-3): the peer's way of making gestures from a pool of histograms.
fn sequences_from_pool<R: AsRef<[f64]>>(
    rng: &mut ChaCha8Rng,
    pool: &[R],
    count: usize,
    rows: usize,
) -> Vec<Sequence> {
    let dim = pool.first().map_or(0, |r| r.as_ref().len());
    (0..count)
        .map(|_| {
            let mut data = Vec::with_capacity(rows * dim);
            for _ in 0..rows {
                let row = pool[rng.random_range(0..pool.len())].as_ref();
                data.extend(row.iter().map(|v| v + rng.random::<f64>() * 1e-3));
            }
            Sequence::from_vec(dim, data).expect("rows of the pool's length")
        })
        .collect()
}
