//! Static background subtraction, for the dark-background ISL recordings of System A.
//!
//! The performer's body stays still while the arms move, and the camera does not move: over the
//! sampled frames of one gesture, a pixel shows the background (or the still body) in most frames
//! and a moving arm in a few. The per-pixel median over the frames is therefore the static scene,
//! and `|frame - background|` keeps only what moved. A pixel covered by the moving part in more
//! than half of the frames is absorbed into the background: the method assumes motion.
//!
//! For an even number of frames the median is the mean of the two middle values, rounded up. RGB
//! frames are treated channel by channel.

use crate::frame::Frame;
use crate::{Error, Result};

/// The per-pixel (per-byte) median of `frames`, all of one size. Errors on an empty list or
/// frames of different sizes.
pub fn median_background<F: Frame>(frames: &[F]) -> Result<F> {
    let Some(first) = frames.first() else {
        return Err(Error::data("background subtraction needs at least one frame"));
    };
    let (w, h) = first.size();
    if frames.iter().any(|f| f.size() != (w, h) || !f.is_consistent()) {
        return Err(Error::data("background subtraction needs frames of one size"));
    }
    let mut bg = F::blank(w, h);
    let n = frames.len();
    let mut column = vec![0u8; n];
    for (p, out) in bg.bytes_mut().iter_mut().enumerate() {
        for (c, f) in column.iter_mut().zip(frames) {
            *c = f.bytes()[p];
        }
        let (lower, &mut hi, _) = column.select_nth_unstable(n / 2);
        *out = if n % 2 == 1 {
            hi
        } else {
            let lo = lower.iter().copied().max().unwrap_or(hi);
            (lo as u16 + hi as u16).div_ceil(2) as u8
        };
    }
    Ok(bg)
}

/// Replaces every frame by `|frame - background|`, with the median background of the frames
/// themselves.
pub fn subtract_median<F: Frame>(frames: &mut [F]) -> Result<()> {
    let bg = median_background(frames)?;
    for f in frames.iter_mut() {
        for (v, &b) in f.bytes_mut().iter_mut().zip(bg.bytes()) {
            *v = v.abs_diff(b);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::GrayFrame;

    #[test]
    fn median_of_odd_and_even_counts() {
        let f = |v: u8| GrayFrame::from_vec(1, 1, vec![v]);
        assert_eq!(median_background(&[f(9), f(1), f(5)]).unwrap().data, vec![5]);
        assert_eq!(median_background(&[f(9), f(1), f(4), f(200)]).unwrap().data, vec![7]);
        assert!(median_background::<GrayFrame>(&[]).is_err());
        assert!(median_background(&[f(1), GrayFrame::new(2, 1)]).is_err());
    }
}
