//! 3x3 Sobel gradients at interior pixels (the convention of OpenCV `Sobel` with `ksize = 3`).
//!
//! Image rows are y (down), columns x (right). At an interior pixel (x, y):
//!
//! ```text
//! gx = [p(x+1,y-1) + 2 p(x+1,y) + p(x+1,y+1)] - [p(x-1,y-1) + 2 p(x-1,y) + p(x-1,y+1)]
//! gy = [p(x-1,y+1) + 2 p(x,y+1) + p(x+1,y+1)] - [p(x-1,y-1) + 2 p(x,y-1) + p(x+1,y-1)]
//! ```
//!
//! The one-pixel border has no full neighbourhood and never votes, so only interior pixels are
//! computed: a `w x h` image gives `(w-2) x (h-2)` gradients. The per-pixel functions are inlined
//! into the hot loops (written so the compiler vectorises them); the row and whole-image
//! functions, generic over [`SobelPixel`], are for tests and reports.

#[cfg(test)]
use crate::{Error, Result};

/// Sobel gx, gy of the interior pixel at column `i + 1` of the row between `above` and `below`
/// (all three at least `i + 3` long). The hot loops inline this; the row functions below use it
/// too, so every path computes the same values.
/// In i16 (|gx|, |gy| <= 1020, so nothing overflows), which packs twice the lanes of i32.
#[inline(always)]
pub(crate) fn sobel_at_u8(a: &[u8], r: &[u8], b: &[u8], i: usize) -> (i16, i16) {
    let (a0, a1, a2) = (a[i] as i16, a[i + 1] as i16, a[i + 2] as i16);
    let (r0, r2) = (r[i] as i16, r[i + 2] as i16);
    let (b0, b1, b2) = (b[i] as i16, b[i + 1] as i16, b[i + 2] as i16);
    ((a2 - a0) + 2 * (r2 - r0) + (b2 - b0), (b0 + 2 * b1 + b2) - (a0 + 2 * a1 + a2))
}

/// Sobel gx, gy of the interior pixel at column `i + 1` of an `f32` image, in the same order of
/// operations everywhere (so that the same bits come out).
#[inline(always)]
pub(crate) fn sobel_at_f32(a: &[f32], r: &[f32], b: &[f32], i: usize) -> (f32, f32) {
    (
        (a[i + 2] - a[i]) + 2.0 * (r[i + 2] - r[i]) + (b[i + 2] - b[i]),
        (b[i] + 2.0 * b[i + 1] + b[i + 2]) - (a[i] + 2.0 * a[i + 1] + a[i + 2]),
    )
}

/// A pixel type of the Sobel kernels: 8-bit frames, with exact `i16` gradients, and the
/// Fourier-filtered `f32` images. One generic row and image function serve both, so that every
/// path computes the same values.
pub trait SobelPixel: Copy {
    /// The gradient type: `i16` for `u8` (values in [-1020, 1020]), `f32` for `f32`.
    type Grad: Copy + Default + Into<f32>;

    /// gx, gy of the interior pixel at column `i + 1`.
    fn sobel_at(a: &[Self], r: &[Self], b: &[Self], i: usize) -> (Self::Grad, Self::Grad);
}

impl SobelPixel for u8 {
    type Grad = i16;

    #[inline(always)]
    fn sobel_at(a: &[u8], r: &[u8], b: &[u8], i: usize) -> (i16, i16) {
        sobel_at_u8(a, r, b, i)
    }
}

impl SobelPixel for f32 {
    type Grad = f32;

    #[inline(always)]
    fn sobel_at(a: &[f32], r: &[f32], b: &[f32], i: usize) -> (f32, f32) {
        sobel_at_f32(a, r, b, i)
    }
}

#[cfg(test)]
/// Sobel gx, gy of one interior row.
///
/// `above`, `row` and `below` are three consecutive rows of equal width `w >= 3`; writes the
/// `w - 2` gradients of x = 1..w-1 into `gx[..w-2]` and `gy[..w-2]`. Shorter slices shorten the
/// output rather than panic.
#[inline]
pub fn sobel_row<T: SobelPixel>(above: &[T], row: &[T], below: &[T], gx: &mut [T::Grad], gy: &mut [T::Grad]) {
    let n = above.len().min(row.len()).min(below.len()).saturating_sub(2).min(gx.len()).min(gy.len());
    let (a, r, b) = (&above[..n + 2], &row[..n + 2], &below[..n + 2]);
    let (gx, gy) = (&mut gx[..n], &mut gy[..n]);
    for i in 0..n {
        (gx[i], gy[i]) = T::sobel_at(a, r, b, i);
    }
}

#[cfg(test)]
/// The gx and gy of every interior pixel of an image, row-major.
pub type Gradients<T> = (Vec<<T as SobelPixel>::Grad>, Vec<<T as SobelPixel>::Grad>);

#[cfg(test)]
/// Interior gradients of a whole image, row-major `(width-2) x (height-2)`.
///
/// Returns empty vectors for images smaller than 3x3 (no interior pixel), and an error when
/// `data.len() != width * height`.
pub fn sobel<T: SobelPixel>(data: &[T], width: usize, height: usize) -> Result<Gradients<T>> {
    check_len(data.len(), width, height)?;
    if width < 3 || height < 3 {
        return Ok((Vec::new(), Vec::new()));
    }
    let n = width - 2;
    let len = n * (height - 2);
    let (mut gx, mut gy) = (vec![T::Grad::default(); len], vec![T::Grad::default(); len]);
    for y in 1..height - 1 {
        let row = |k: usize| &data[k * width..(k + 1) * width];
        let o = (y - 1) * n;
        sobel_row(row(y - 1), row(y), row(y + 1), &mut gx[o..o + n], &mut gy[o..o + n]);
    }
    Ok((gx, gy))
}

#[cfg(test)]
fn check_len(len: usize, width: usize, height: usize) -> Result<()> {
    if width.checked_mul(height) != Some(len) {
        return Err(Error::data(format!(
            "sobel: image buffer has {len} values but its size is {width} x {height}"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Straight from the definition, one pixel at a time.
    fn naive(p: &[f64], w: usize, x: usize, y: usize) -> (f64, f64) {
        let at = |dx: isize, dy: isize| p[(y as isize + dy) as usize * w + (x as isize + dx) as usize];
        let gx = at(1, -1) + 2.0 * at(1, 0) + at(1, 1) - at(-1, -1) - 2.0 * at(-1, 0) - at(-1, 1);
        let gy = at(-1, 1) + 2.0 * at(0, 1) + at(1, 1) - at(-1, -1) - 2.0 * at(0, -1) - at(1, -1);
        (gx, gy)
    }

    #[test]
    fn matches_definition_u8_and_f32() {
        let (w, h) = (7, 5);
        let data: Vec<u8> = (0..w * h).map(|i| ((i * 97 + 13) % 256) as u8).collect();
        let pf: Vec<f64> = data.iter().map(|&v| v as f64).collect();
        let df: Vec<f32> = data.iter().map(|&v| v as f32).collect();
        let (gx, gy) = sobel(&data, w, h).unwrap();
        let (fx, fy) = sobel(&df, w, h).unwrap();
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let (ex, ey) = naive(&pf, w, x, y);
                let i = (y - 1) * (w - 2) + x - 1;
                assert_eq!((gx[i] as f64, gy[i] as f64), (ex, ey));
                assert_eq!((fx[i] as f64, fy[i] as f64), (ex, ey));
            }
        }
    }

    #[test]
    fn signs_follow_opencv() {
        // Brighter to the right: gx > 0; brighter downwards: gy > 0.
        let right: Vec<u8> = (0..9).map(|i| if i % 3 == 2 { 100 } else { 0 }).collect();
        assert_eq!(sobel(&right, 3, 3).unwrap(), (vec![400], vec![0]));
        let down: Vec<u8> = (0..9).map(|i| if i / 3 == 2 { 100 } else { 0 }).collect();
        assert_eq!(sobel(&down, 3, 3).unwrap(), (vec![0], vec![400]));
    }

    #[test]
    fn extremes_fit_i16_and_small_images_are_empty() {
        let data: Vec<u8> = (0..9).map(|i| if i % 3 == 2 || i / 3 == 2 { 255 } else { 0 }).collect();
        let (gx, gy) = sobel(&data, 3, 3).unwrap();
        assert_eq!((gx[0], gy[0]), (765, 765));
        assert_eq!(sobel::<u8>(&[1, 2, 3, 4], 2, 2).unwrap(), (vec![], vec![]));
        assert!(sobel::<u8>(&[1, 2, 3], 2, 2).is_err());
    }
}
