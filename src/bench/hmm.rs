//! HMM benchmarks, the same work as `hmm_score_us` and `hmm_fit_ms` of
//! `../shared/tools/peer_bench.py`: left-right models of 5 states over 16 symbols (stay 0.6, move
//! 0.4, random emissions + 0.05 renormalised), random 30-symbol sequences.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::median_us;
use crate::classify::hmm::discrete::{DiscreteHmm, random_rows};

/// The peer's `left_right`: 5 states, 16 symbols, stay 0.6 / move 0.4, random emissions.
fn left_right(rng: &mut ChaCha8Rng) -> DiscreteHmm {
    DiscreteHmm::left_right(0.6, 0.4, random_rows(5, 16, 0.05, rng)).expect("the benchmark model is valid")
}

fn random_symbols(rng: &mut ChaCha8Rng, len: usize) -> Vec<usize> {
    (0..len).map(|_| rng.random_range(0..16)).collect()
}

/// Median microseconds to score one 30-symbol sequence under 5 models (forward log-likelihood)
/// and take the argmax.
pub fn hmm_score_us() -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let models: Vec<DiscreteHmm> = (0..5).map(|_| left_right(&mut rng)).collect();
    let obs: Vec<Vec<usize>> = (0..50).map(|_| random_symbols(&mut rng, 30)).collect();
    let mut sink = 0usize;
    let t = median_us(obs.len(), 20, |i| {
        let o = &obs[i];
        let mut best = (0, f64::NEG_INFINITY);
        for (k, h) in models.iter().enumerate() {
            let s = h.score(o).unwrap_or(f64::NEG_INFINITY);
            if s > best.1 {
                best = (k, s);
            }
        }
        sink = sink.wrapping_add(best.0);
    });
    std::hint::black_box(sink);
    t
}

/// Median milliseconds of Baum-Welch for one such model on 7 sequences of 30 symbols, 20
/// iterations, tolerance 0.
pub fn hmm_fit_ms() -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let data: Vec<Vec<usize>> = (0..7).map(|_| random_symbols(&mut rng, 30)).collect();
    let init = left_right(&mut ChaCha8Rng::seed_from_u64(3));
    median_us(5, 3, |_| {
        let fitted = init.fit(&data, 20, 0.0);
        std::hint::black_box(fitted.ok());
    }) / 1000.0
}

#[cfg(test)]
mod tests {
    /// Timing, not a check: `cargo test --release --lib bench::hmm -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn print_hmm_timings() {
        for _ in 0..3 {
            println!("hmm_score_us {:.3}  hmm_fit_ms {:.4}", super::hmm_score_us(), super::hmm_fit_ms());
        }
    }
}
