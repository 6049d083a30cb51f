//! A per-clip hand/background colour model: two histograms over (Y, Cr, Cb) and their log ratio.
//!
//! Fixed skin-colour ranges fail in real rooms (a pink curtain has the hand's Cr/Cb), so the model
//! is learned afresh on every clip: the hand histogram from the pixels that background subtraction
//! found moving as one blob, the background histogram from the background image and the still
//! pixels. A pixel's evidence for "hand" is `ln P(colour | hand) - ln P(colour | background)`.

use crate::{Error, Result};

/// RGB to full-range BT.601 YCrCb (the JPEG convention), each in 0..=255.
#[inline]
pub fn ycrcb(r: u8, g: u8, b: u8) -> [u8; 3] {
    let (r, g, b) = (r as i32, g as i32, b as i32);
    // Fixed point at 2^16; the chroma offsets add 128 and round.
    let y = (19595 * r + 38470 * g + 7471 * b + 32768) >> 16;
    let cr = (32768 * r - 27440 * g - 5328 * b + (128 << 16) + 32768) >> 16;
    let cb = (-11059 * r - 21709 * g + 32768 * b + (128 << 16) + 32768) >> 16;
    [y.clamp(0, 255) as u8, cr.clamp(0, 255) as u8, cb.clamp(0, 255) as u8]
}

/// Histograms of hand and background colours and, once [`ColourModel::finish`]ed, the log
/// likelihood ratio of every bin.
#[derive(Clone, Debug)]
pub struct ColourModel {
    luma_bins: usize,
    chroma_bins: usize,
    hand: Vec<f64>,
    back: Vec<f64>,
    log_ratio: Vec<f32>,
    hand_total: f64,
}

impl ColourModel {
    /// An empty model with `luma_bins` (1..=64) x `chroma_bins`^2 (2..=128) bins.
    pub fn new(luma_bins: usize, chroma_bins: usize) -> Result<ColourModel> {
        if !(1..=64).contains(&luma_bins) || !(2..=128).contains(&chroma_bins) {
            return Err(Error::config(format!(
                "tracker colour model: {luma_bins} luma and {chroma_bins} chroma bins; use 1..=64 \
                 and 2..=128 (4 and 32 are usual)"
            )));
        }
        let n = luma_bins * chroma_bins * chroma_bins;
        Ok(ColourModel {
            luma_bins,
            chroma_bins,
            hand: vec![0.0; n],
            back: vec![0.0; n],
            log_ratio: vec![0.0; n],
            hand_total: 0.0,
        })
    }

    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.hand.len()
    }

    /// The bin of an RGB colour.
    #[inline]
    pub fn bin(&self, rgb: &[u8]) -> usize {
        let [y, cr, cb] = ycrcb(rgb[0], rgb[1], rgb[2]);
        let yb = (y as usize * self.luma_bins) >> 8;
        let rb = (cr as usize * self.chroma_bins) >> 8;
        let bb = (cb as usize * self.chroma_bins) >> 8;
        (yb * self.chroma_bins + rb) * self.chroma_bins + bb
    }

    /// Counts a hand sample in `bin`.
    #[inline]
    pub fn add_hand(&mut self, bin: usize) {
        self.hand[bin] += 1.0;
        self.hand_total += 1.0;
    }

    /// Counts a background sample in `bin`, with a weight (images sampled sparsely count more).
    #[inline]
    pub fn add_background(&mut self, bin: usize, weight: f64) {
        self.back[bin] += weight;
    }

    /// Hand samples counted so far.
    pub fn hand_samples(&self) -> f64 {
        self.hand_total
    }

    /// Turns the counts into log ratios. Both histograms are blurred over neighbouring chroma
    /// bins first (a clip shows only some of the hand's shades; its neighbours are likely too) and
    /// given a small uniform prior, so that an unseen colour has a ratio near 0, never infinite.
    pub fn finish(&mut self) {
        let hand = blur(&self.hand, self.luma_bins, self.chroma_bins);
        let back = blur(&self.back, self.luma_bins, self.chroma_bins);
        let n = hand.len() as f64;
        let (sh, sb) = (hand.iter().sum::<f64>(), back.iter().sum::<f64>());
        // Prior mass: one sample's worth spread over all bins, relative to each total.
        let (ph, pb) = (1.0 + 1e-3 * sh, 1.0 + 1e-3 * sb);
        for i in 0..hand.len() {
            let h = (hand[i] + ph / n) / (sh + ph);
            let b = (back[i] + pb / n) / (sb + pb);
            self.log_ratio[i] = (h / b).ln() as f32;
        }
    }

    /// The log likelihood ratio of `bin` (0 before [`ColourModel::finish`]).
    #[inline]
    pub fn log_ratio(&self, bin: usize) -> f32 {
        self.log_ratio[bin]
    }
}

/// 3x3 box blur of every luma plane over the (Cr, Cb) grid, edges renormalised.
fn blur(h: &[f64], luma: usize, chroma: usize) -> Vec<f64> {
    let mut out = vec![0.0; h.len()];
    for l in 0..luma {
        let plane = &h[l * chroma * chroma..(l + 1) * chroma * chroma];
        let dst = &mut out[l * chroma * chroma..(l + 1) * chroma * chroma];
        for r in 0..chroma {
            for b in 0..chroma {
                let (mut s, mut k) = (0.0, 0.0);
                for rr in r.saturating_sub(1)..(r + 2).min(chroma) {
                    for bb in b.saturating_sub(1)..(b + 2).min(chroma) {
                        s += plane[rr * chroma + bb];
                        k += 1.0;
                    }
                }
                dst[r * chroma + b] = s / k;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ycrcb_of_primaries() {
        assert_eq!(ycrcb(0, 0, 0), [0, 128, 128]);
        assert_eq!(ycrcb(255, 255, 255), [255, 128, 128]);
        // Closed form: Cr(red) = 128 + 0.5 * 255, Cb(blue) likewise.
        let red = ycrcb(255, 0, 0);
        assert_eq!((red[0], red[1]), (76, 255));
        assert_eq!(ycrcb(0, 0, 255)[2], 255);
    }

    #[test]
    fn learned_ratio_separates_colours() {
        let mut m = ColourModel::new(4, 32).unwrap();
        let skin = m.bin(&[200, 140, 110]);
        let wall = m.bin(&[60, 90, 160]);
        for _ in 0..500 {
            m.add_hand(skin);
            m.add_background(wall, 1.0);
        }
        m.finish();
        assert!(m.log_ratio(skin) > 2.0);
        assert!(m.log_ratio(wall) < -2.0);
        assert!(m.log_ratio(m.bin(&[0, 255, 0])).abs() < 1.0);
        assert!(ColourModel::new(0, 32).is_err());
    }
}
