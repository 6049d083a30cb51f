//! The model input: a rotated rectangle of the frame resampled to the model's square input, as
//! MediaPipe's `ImageToTensorCalculator` makes it on the CPU (a perspective warp with bilinear
//! interpolation, 8-bit results, scaled to 0..1, planar channels as the ONNX models take them).

use super::rect::Rect;
use crate::frame::RgbFrame;

/// What the crop sees outside the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Border {
    /// Black (the palm detector's letterbox).
    Zero,
    /// The nearest edge pixel (the landmark model).
    Replicate,
}

/// Fills `out` (3 planes of `size` x `size`, RGB) with `rect` of `frame`. Output pixel `(j, i)`
/// samples the rectangle at `(j / size, i / size)` of its extent: OpenCV's warp samples the
/// destination's integer pixel positions, and the corners of the rectangle map to `0` and `size`.
pub fn crop_into(frame: &RgbFrame, rect: &Rect, size: usize, border: Border, out: &mut Vec<f32>) {
    let plane = size * size;
    out.clear();
    out.resize(3 * plane, 0.0);
    if frame.width == 0 || frame.height == 0 || size == 0 {
        return;
    }
    let origin = rect.to_image(0.0, 0.0);
    let step = 1.0 / size as f32;
    let right = rect.to_image(step, 0.0);
    let down = rect.to_image(0.0, step);
    let sampler = Sampler {
        data: &frame.data,
        w: frame.width as isize,
        h: frame.height as isize,
        origin,
        du: [right[0] - origin[0], right[1] - origin[1]],
        dv: [down[0] - origin[0], down[1] - origin[1]],
        border,
    };
    let (red, rest) = out.split_at_mut(plane);
    let (green, blue) = rest.split_at_mut(plane);
    let rows = red.chunks_exact_mut(size).zip(green.chunks_exact_mut(size)).zip(blue.chunks_exact_mut(size));
    #[cfg(target_arch = "x86_64")]
    let vector = crate::util::cpu::has_avx2() && frame.data.len() < i32::MAX as usize;
    for (i, ((r, g), b)) in rows.enumerate() {
        #[cfg(target_arch = "x86_64")]
        if vector {
            // SAFETY: AVX2 is present (checked above) and every offset fits an i32.
            unsafe { super::crop_avx2::row(&sampler, i, [r, g, b]) };
            continue;
        }
        for j in 0..size {
            let v = sampler.pixel(i, j);
            (r[j], g[j], b[j]) = (to_unit(v[0]), to_unit(v[1]), to_unit(v[2]));
        }
    }
}

/// A frame and the affine map from output pixels to frame positions.
pub(super) struct Sampler<'a> {
    pub(super) data: &'a [u8],
    pub(super) w: isize,
    pub(super) h: isize,
    /// Frame position of output pixel (0, 0), and the steps of one output column and row.
    pub(super) origin: [f32; 2],
    pub(super) du: [f32; 2],
    pub(super) dv: [f32; 2],
    pub(super) border: Border,
}

impl Sampler<'_> {
    /// Output pixel `(j, i)` (column, row) before rounding: the bilinear sum of its four taps.
    #[inline(always)]
    pub(super) fn pixel(&self, i: usize, j: usize) -> [f32; 3] {
        let (origin, du, dv, w, h) = (self.origin, self.du, self.dv, self.w, self.h);
        let x = origin[0] + j as f32 * du[0] + i as f32 * dv[0];
        let y = origin[1] + j as f32 * du[1] + i as f32 * dv[1];
        let (x0, y0) = (floor(x), floor(y));
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let weights = [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy];
        if x0 >= 0 && y0 >= 0 && x0 + 1 < w && y0 + 1 < h {
            // All four taps inside the frame: two runs of six bytes, no border logic.
            let (p, row) = (3 * (y0 * w + x0) as usize, 3 * w as usize);
            let (top, bottom) = (&self.data[p..p + 6], &self.data[p + row..p + row + 6]);
            let tap = |c: usize| {
                top[c] as f32 * weights[0]
                    + top[c + 3] as f32 * weights[1]
                    + bottom[c] as f32 * weights[2]
                    + bottom[c + 3] as f32 * weights[3]
            };
            [tap(0), tap(1), tap(2)]
        } else {
            border_taps(self.data, (w, h), (x0, y0), weights, self.border)
        }
    }
}

/// The bilinear sum of the taps at `(x0, y0)` to `(x0 + 1, y0 + 1)` where some lie outside the
/// frame, which gives them `border`.
fn border_taps(
    data: &[u8],
    (w, h): (isize, isize),
    (x0, y0): (isize, isize),
    weights: [f32; 4],
    border: Border,
) -> [f32; 3] {
    let pixel = |x: isize, y: isize| -> Option<usize> {
        match border {
            Border::Zero if x < 0 || y < 0 || x >= w || y >= h => None,
            _ => Some(3 * (y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize),
        }
    };
    let taps = [pixel(x0, y0), pixel(x0 + 1, y0), pixel(x0, y0 + 1), pixel(x0 + 1, y0 + 1)];
    let mut v = [0.0f32; 3];
    for (c, v) in v.iter_mut().enumerate() {
        for (p, wt) in taps.iter().zip(weights) {
            *v += p.map_or(0.0, |p| data[p + c] as f32 * wt);
        }
    }
    v
}

/// `k / 255` for every 8-bit value: the division, done once.
const UNIT: [f32; 256] = {
    let mut t = [0.0f32; 256];
    let mut k = 0;
    while k < 256 {
        t[k] = k as f32 / 255.0;
        k += 1;
    }
    t
};

/// A bilinear sum as the warp's 8-bit result (`crop_avx2` does the same eight at a time) (rounded: the sum is of non-negative terms, so
/// adding a half and truncating rounds it), then scaled to 0..1.
#[inline(always)]
pub(super) fn to_unit(v: f32) -> f32 {
    UNIT[((v + 0.5) as i32).clamp(0, 255) as usize]
}

/// The largest integer at most `v` (`v` well inside `isize`'s range: a pixel coordinate).
#[inline(always)]
fn floor(v: f32) -> isize {
    let t = v as isize;
    if (t as f32) > v { t - 1 } else { t }
}

/// The whole frame, letterboxed into a square (MediaPipe's `keep_aspect_ratio` for the palm
/// detector): a rectangle of the longer side, centred, upright.
pub fn letterbox(frame: &RgbFrame) -> Rect {
    let side = frame.width.max(frame.height) as f32;
    Rect {
        centre: [frame.width as f32 / 2.0, frame.height as f32 / 2.0],
        width: side,
        height: side,
        rotation: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: usize, h: usize) -> RgbFrame {
        let mut f = RgbFrame::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let p = 3 * (y * w + x);
                f.data[p] = (x * 10) as u8;
                f.data[p + 1] = (y * 10) as u8;
                f.data[p + 2] = 200;
            }
        }
        f
    }

    #[test]
    fn an_upright_crop_of_the_frame_size_copies_the_pixels() {
        let f = ramp(8, 6);
        let r = Rect { centre: [4.0, 3.0], width: 8.0, height: 8.0, rotation: 0.0 };
        let mut out = Vec::new();
        crop_into(&f, &r, 8, Border::Zero, &mut out);
        // Row 1 of the square is frame row 0 (one row of letterbox above), pixel for pixel.
        for j in 0..8 {
            assert_eq!(out[8 + j], (j * 10) as f32 / 255.0);
            assert_eq!(out[64 + 8 + j], 0.0);
            assert_eq!(out[128 + 8 + j], 200.0 / 255.0);
        }
        // Row 0 and row 7 are letterbox: black.
        assert!(out[..8].iter().all(|&v| v == 0.0));
        assert!(out[7 * 8..8 * 8].iter().all(|&v| v == 0.0));
        // Replicating instead repeats the edge row.
        crop_into(&f, &r, 8, Border::Replicate, &mut out);
        assert_eq!(out[128], 200.0 / 255.0);
    }

    #[test]
    fn a_half_turn_flips_the_crop() {
        let f = ramp(8, 8);
        let r = Rect { centre: [4.0, 4.0], width: 8.0, height: 8.0, rotation: std::f32::consts::PI };
        let mut out = Vec::new();
        crop_into(&f, &r, 8, Border::Replicate, &mut out);
        // Output (0, 0) samples the rectangle's top-left, which the half turn puts at (8, 8).
        assert!((out[0] - 70.0 / 255.0).abs() < 1e-6, "{}", out[0] * 255.0);
        assert!((out[7] - 10.0 / 255.0).abs() < 1e-6, "{}", out[7] * 255.0);
    }

    /// The crop by its definition, every tap through the border rule.
    fn crop_by_definition(frame: &RgbFrame, rect: &Rect, size: usize, border: Border) -> Vec<f32> {
        let (w, h) = (frame.width as isize, frame.height as isize);
        let origin = rect.to_image(0.0, 0.0);
        let right = rect.to_image(1.0 / size as f32, 0.0);
        let down = rect.to_image(0.0, 1.0 / size as f32);
        let mut out = vec![0.0; 3 * size * size];
        for i in 0..size {
            for j in 0..size {
                let x = origin[0] + j as f32 * (right[0] - origin[0]) + i as f32 * (down[0] - origin[0]);
                let y = origin[1] + j as f32 * (right[1] - origin[1]) + i as f32 * (down[1] - origin[1]);
                let (x0, y0) = (x.floor() as isize, y.floor() as isize);
                let (fx, fy) = (x - x0 as f32, y - y0 as f32);
                let weights = [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy];
                let v = border_taps(&frame.data, (w, h), (x0, y0), weights, border);
                for c in 0..3 {
                    out[c * size * size + i * size + j] = ((v[c] + 0.5).floor()).clamp(0.0, 255.0) / 255.0;
                }
            }
        }
        out
    }

    #[test]
    fn the_inside_fast_path_gives_the_definition_exactly() {
        let mut f = RgbFrame::new(64, 48);
        for (k, v) in f.data.iter_mut().enumerate() {
            *v = ((k * 37) % 251) as u8;
        }
        let mut out = Vec::new();
        for (k, &(cx, cy, side, rot)) in [
            (32.0, 24.0, 30.0, 0.3),
            (5.0, 40.0, 50.0, -2.0),
            (60.0, 2.0, 20.0, 1.0),
            (32.0, 24.0, 90.0, 0.0),
        ]
        .iter()
        .enumerate()
        {
            let r = Rect { centre: [cx, cy], width: side, height: side, rotation: rot };
            // 24 is three groups of eight pixels a row; 21 leaves a tail of five.
            for (border, size) in [(Border::Zero, 24), (Border::Replicate, 24), (Border::Replicate, 21)] {
                crop_into(&f, &r, size, border, &mut out);
                assert_eq!(out, crop_by_definition(&f, &r, size, border), "case {k}, {border:?}, {size}");
            }
        }
    }

    #[test]
    fn letterbox_is_the_longer_side_centred() {
        let r = letterbox(&RgbFrame::new(640, 480));
        assert_eq!(r.centre, [320.0, 240.0]);
        assert_eq!((r.width, r.height), (640.0, 640.0));
    }
}
