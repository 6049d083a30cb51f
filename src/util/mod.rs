//! Helpers shared by more than one stage, one file per idea, below every stage so that any of
//! them may use one without importing another stage (or `bench`) for it:
//!
//! - `raster`: the one rasteriser (tiny-skia): anti-aliased shapes on a canvas, hard-edged
//!   ones stamped into any byte image;
//! - `animation`: the one animated-GIF writer (palette frames, changed rectangles only);
//! - [`atomic`]: the one atomic file write (temporary file, fsync, rename, fsync of the folder);
//! - `median`: the per-pixel median of byte frames (backgrounds), its even-count rule stated;
//! - [`stats`]: median, quantile, median and 95th percentile of timings and measurements;
//! - `fft2d`: the plan set of a 2-D FFT made of real row and complex column transforms;
//! - `geometry`: the convex hull of a point set;
//! - `cpu`: the run-time CPU-feature checks that guard the SIMD kernels;
//! - `text`: the bundled DejaVu Sans (embedded once) and its glyph layout, for the report's
//!   figures and the robot's playback frames;
//! - `vec3`: 3-vectors as arrays, their sums, products, lengths and angles;
//! - natural ordering of file names ([`natural_cmp`]), here.

pub(crate) mod animation;
pub mod atomic;
pub(crate) mod cpu;
pub(crate) mod fft2d;
pub(crate) mod geometry;
pub(crate) mod median;
pub(crate) mod raster;
pub mod stats;
pub(crate) mod text;
pub(crate) mod vec3;

use std::cmp::Ordering;

pub use atomic::atomic_write;

/// Milliseconds since `t`: how every stage reports its cost.
pub(crate) fn ms(t: std::time::Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Compares names the way a person counts: runs of digits compare by value, so `2` comes before
/// `10` and `frame9.png` before `frame10.png`; other characters compare as text.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut a, mut b) = (a.as_bytes(), b.as_bytes());
    loop {
        match (a.first(), b.first()) {
            (None, None) => return Ordering::Equal,
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(x), Some(y)) if x.is_ascii_digit() && y.is_ascii_digit() => {
                let da = a.iter().take_while(|c| c.is_ascii_digit()).count();
                let db = b.iter().take_while(|c| c.is_ascii_digit()).count();
                let (na, nb) = (trim_zeros(&a[..da]), trim_zeros(&b[..db]));
                let ord = na.len().cmp(&nb.len()).then_with(|| na.cmp(nb)).then_with(|| da.cmp(&db));
                if ord != Ordering::Equal {
                    return ord;
                }
                a = &a[da..];
                b = &b[db..];
            }
            (Some(x), Some(y)) => {
                if x != y {
                    return x.cmp(y);
                }
                a = &a[1..];
                b = &b[1..];
            }
        }
    }
}

fn trim_zeros(d: &[u8]) -> &[u8] {
    let z = d.iter().take_while(|c| **c == b'0').count();
    &d[z.min(d.len().saturating_sub(1))..]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut v = vec!["10.png", "2.png", "1.png", "frame10", "frame9", "a", "002.png"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, ["1.png", "2.png", "002.png", "10.png", "a", "frame9", "frame10"]);
    }
}
