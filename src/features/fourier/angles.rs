//! The atan2 angle histogram of a filtered image.

use crate::features::bins::{
    AngleBins, AngleRange, STRIP, Votes, check_bins, check_threshold, full_circle_pseudo, mask_seams,
    row_cells, strips,
};
use crate::features::sobel::sobel_at_f32;
use crate::util::cpu::has_avx2;
use crate::{Error, Result};

/// Counts gradient directions of `f32` images over [-pi, pi) (the second half of System B's
/// feature), with buffers for one image width.
///
/// As in the orientation histogram, one pass over the rows: Sobel, magnitude test, pseudo-angle
/// and table cell in a vectorised loop (AVX2 when available; the same IEEE operations in the same
/// order, so the same bits), then the table lookup and count.
pub struct AngleHistogram {
    angles: AngleBins,
    /// threshold^2: votes when gx^2 + gy^2 > limit (in f32, so equal to the sqrt test up to
    /// rounding).
    limit: f32,
    width: usize,
    pseudo: Vec<f32>,
    cell: Vec<u32>,
    votes: Votes,
    pub(super) counts: Vec<u64>,
    avx2: bool,
}

impl AngleHistogram {
    /// Plans for `bins` bins and images `width` wide; `threshold` as in [`FourierConfig`](super::FourierConfig).
    pub fn new(bins: usize, threshold: f64, width: usize) -> Result<Self> {
        check_bins("angle histogram", bins)?;
        check_threshold("angle histogram", threshold)?;
        let n = STRIP * width;
        Ok(AngleHistogram {
            angles: AngleBins::new(bins, AngleRange::Full)?,
            limit: (threshold * threshold) as f32,
            width,
            pseudo: vec![0.0; n],
            cell: vec![0; n],
            votes: Votes::new(),
            counts: vec![0; bins],
            avx2: has_avx2(),
        })
    }

    /// Vote counts per bin of the interior Sobel gradients of `img` (row-major, `width` as
    /// planned, any height); zeros for images smaller than 3x3.
    pub fn counts(&mut self, img: &[f32], width: usize, height: usize) -> Result<&[u64]> {
        if width != self.width || width.checked_mul(height) != Some(img.len()) {
            return Err(Error::data(format!(
                "angle histogram: image of {} values as {width} x {height} does not fit the planned width {}",
                img.len(),
                self.width
            )));
        }
        self.votes.clear();
        if width >= 3 && height >= 3 {
            self.count_image(img, height);
        }
        self.votes.total(&mut self.counts);
        Ok(&self.counts)
    }

    fn count_image(&mut self, img: &[f32], height: usize) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only when the CPU was detected to have AVX2.
            unsafe { self.count_image_avx2(img, height) };
            return;
        }
        self.count_image_generic(img, height);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn count_image_avx2(&mut self, img: &[f32], height: usize) {
        self.count_image_generic(img, height);
    }

    #[inline(always)]
    fn count_image_generic(&mut self, img: &[f32], height: usize) {
        let (w, limit, map) = (self.width, self.limit, self.angles.cell_map());
        let (angles, votes) = (&self.angles, &mut self.votes);
        let (pseudo, cell) = (&mut self.pseudo, &mut self.cell);
        for (a, r, b, rows) in strips(img, w, height) {
            let n = rows * w - 2;
            let (pseudo, cell) = (&mut pseudo[..n], &mut cell[..n]);
            row_cells(map, (a, r, b), limit, full_circle_pseudo, pseudo, cell);
            mask_seams(cell, w, rows, map.no_vote);
            votes.add_row(angles, cell, pseudo, |i| sobel_at_f32(a, r, b, i));
        }
    }
}
