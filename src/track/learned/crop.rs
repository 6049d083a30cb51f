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
    let (w, h) = (frame.width as isize, frame.height as isize);
    if w == 0 || h == 0 || size == 0 {
        return;
    }
    let origin = rect.to_image(0.0, 0.0);
    let step = 1.0 / size as f32;
    let right = rect.to_image(step, 0.0);
    let down = rect.to_image(0.0, step);
    let (du, dv) = ([right[0] - origin[0], right[1] - origin[1]], [down[0] - origin[0], down[1] - origin[1]]);
    let pixel = |x: isize, y: isize| -> Option<usize> {
        match border {
            Border::Zero if x < 0 || y < 0 || x >= w || y >= h => None,
            _ => Some(3 * (y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize),
        }
    };
    for i in 0..size {
        for j in 0..size {
            let x = origin[0] + j as f32 * du[0] + i as f32 * dv[0];
            let y = origin[1] + j as f32 * du[1] + i as f32 * dv[1];
            // `floor` and `round` by casts: without SSE4.1 in the baseline target they are
            // library calls, a third of the crop's time.
            let (x0, y0) = (floor(x), floor(y));
            let (fx, fy) = (x - x0 as f32, y - y0 as f32);
            let taps = [
                (pixel(x0, y0), (1.0 - fx) * (1.0 - fy)),
                (pixel(x0 + 1, y0), fx * (1.0 - fy)),
                (pixel(x0, y0 + 1), (1.0 - fx) * fy),
                (pixel(x0 + 1, y0 + 1), fx * fy),
            ];
            for c in 0..3 {
                let v: f32 =
                    taps.iter().map(|&(p, wt)| p.map_or(0.0, |p| frame.data[p + c] as f32 * wt)).sum();
                // The warp's result is 8-bit before it becomes a float.
                // The sum is of non-negative terms, so adding a half and truncating rounds it.
                out[c * plane + i * size + j] = ((v + 0.5) as i32).clamp(0, 255) as f32 / 255.0;
            }
        }
    }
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

    #[test]
    fn letterbox_is_the_longer_side_centred() {
        let r = letterbox(&RgbFrame::new(640, 480));
        assert_eq!(r.centre, [320.0, 240.0]);
        assert_eq!((r.width, r.height), (640.0, 640.0));
    }
}
