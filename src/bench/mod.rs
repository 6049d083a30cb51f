//! Micro-benchmarks of every stage, under the key names of `../shared/tools/peer_bench.py`, so that
//! `mudra bench --json` and the peer can be run one after the other and compared.
//!
//! Each stage's benchmark lives beside the others in this folder and builds its own inputs from a
//! fixed seed, the way the peer does.

pub mod classify;
pub mod dtw;
pub mod features;
pub mod hmm;
pub mod synth;
pub mod track;
pub mod video;

use std::time::Instant;

use crate::util::stats::median;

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
