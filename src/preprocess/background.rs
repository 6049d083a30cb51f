//! Static background subtraction, for the dark-background ISL recordings of System A.
//!
//! The performer's body stays still while the arms move, and the camera does not move: over the
//! sampled frames of one gesture, a pixel shows the background (or the still body) in most frames
//! and a moving arm in a few. The per-pixel median over the frames is therefore the static scene,
//! and `|frame - background|` keeps only what moved. A pixel covered by the moving part in more
//! than half of the frames is absorbed into the background: the method assumes motion.
//!
//! The median is [`crate::util::median`]'s, the tracker's too: for an even number of frames the
//! upper of the two middle values. RGB frames are treated channel by channel.

use crate::frame::Frame;
use crate::util::median::median_background as byte_median;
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
    let bytes: Vec<&[u8]> = frames.iter().map(|f| f.bytes()).collect();
    // A still camera: no frame is shifted. One byte a "channel" covers gray and RGB alike.
    let len = bg.bytes_mut().len();
    bg.bytes_mut().copy_from_slice(&byte_median(&bytes, &vec![(0, 0); frames.len()], len, 1, 1));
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
        // Even counts take the upper middle value (of 1, 4, 9, 200: 9), a value some frame showed.
        assert_eq!(median_background(&[f(9), f(1), f(4), f(200)]).unwrap().data, vec![9]);
        assert!(median_background::<GrayFrame>(&[]).is_err());
        assert!(median_background(&[f(1), GrayFrame::new(2, 1)]).is_err());
    }
}
