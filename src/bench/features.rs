//! Feature-stage benchmarks, under the keys of `peer_bench.py`: `orientation_hist_us` and
//! `fourier_hist_us`, on 300 random 150x140 frames from a fixed seed, as the peer does.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::GrayFrame;
use crate::features::{
    FourierConfig, FourierHistogram, FrameFeature, OrientationConfig, OrientationHistogram,
};

use super::median_us;

/// Frame width and height of the benchmarks (System B's size).
const W: usize = 150;
const H: usize = 140;
const FRAMES: usize = 300;

/// 300 random 150x140 frames from a fixed seed.
fn frames() -> Vec<GrayFrame> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    (0..FRAMES).map(|_| GrayFrame::from_vec(W, H, (0..W * H).map(|_| rng.random::<u8>()).collect())).collect()
}

fn time(feature: &mut dyn FrameFeature) -> f64 {
    let frames = frames();
    let mut out = vec![0.0; feature.dim()];
    median_us(FRAMES, 3, |i| {
        // A frame of the planned size cannot fail; a failure would show as a broken benchmark.
        let _ = feature.extract(&frames[i % FRAMES], &mut out);
        std::hint::black_box(&out);
    })
}

/// Median microseconds of one 18-bin orientation histogram (threshold 10) of a 150x140 frame.
pub fn orientation_hist_us() -> f64 {
    match OrientationHistogram::new(OrientationConfig::default(), W, H) {
        Ok(mut f) => time(&mut f),
        Err(_) => f64::INFINITY,
    }
}

/// Median microseconds of one Fourier angle histogram (Gaussian low-pass D0 = 35, 18 bins,
/// threshold 10) of a 150x140 frame.
pub fn fourier_hist_us() -> f64 {
    match FourierHistogram::new(FourierConfig::default(), W, H) {
        Ok(mut f) => time(&mut f),
        Err(_) => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    /// `cargo test --release --lib bench::features -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn print_feature_timings() {
        println!("orientation_hist_us {:.1}", super::orientation_hist_us());
        println!("fourier_hist_us {:.1}", super::fourier_hist_us());
        let cfg = super::OrientationConfig { bins: 36, ..Default::default() };
        if let Ok(mut f) = super::OrientationHistogram::new(cfg, super::W, super::H) {
            println!("orientation_hist_36_us {:.1}", super::time(&mut f));
        }
    }
}
