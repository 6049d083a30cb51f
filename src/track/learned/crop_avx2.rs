//! The crop's inner loop eight output pixels at a time with AVX2: the same bilinear sums, in the
//! same order and without fused multiply-adds, as [`Sampler::pixel`], so the results are
//! identical to the scalar loop's. A group of eight with a tap outside the frame (or too near
//! its last column for a four-byte load) goes through the scalar pixel instead.

use std::arch::x86_64::*;

use super::crop::{Sampler, to_unit};

/// Fills output row `i` (`out`: its red, green and blue planes' rows).
///
/// # Safety
/// The CPU must have AVX2, and `3 * width * height` of the frame must fit an `i32`.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn row(s: &Sampler, i: usize, out: [&mut [f32]; 3]) {
    let size = out[0].len();
    let [red, green, blue] = out;
    let lanes = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
    let row_x = _mm256_set1_ps(i as f32 * s.dv[0]);
    let row_y = _mm256_set1_ps(i as f32 * s.dv[1]);
    let (w, h) = (s.w as i32, s.h as i32);
    let one = _mm256_set1_ps(1.0);
    let mut j = 0;
    while j + 8 <= size {
        let jv = _mm256_add_ps(_mm256_set1_ps(j as f32), lanes);
        let x = _mm256_add_ps(
            _mm256_add_ps(_mm256_set1_ps(s.origin[0]), _mm256_mul_ps(jv, _mm256_set1_ps(s.du[0]))),
            row_x,
        );
        let y = _mm256_add_ps(
            _mm256_add_ps(_mm256_set1_ps(s.origin[1]), _mm256_mul_ps(jv, _mm256_set1_ps(s.du[1]))),
            row_y,
        );
        let (xf, yf) = (_mm256_floor_ps(x), _mm256_floor_ps(y));
        let (x0, y0) = (_mm256_cvttps_epi32(xf), _mm256_cvttps_epi32(yf));
        // Inside: x0 >= 0, y0 >= 0, x0 + 2 < w (the load at x0 + 1 reads four bytes), y0 + 1 < h.
        // Out-of-range floats convert to i32::MIN and fail the first two tests.
        let inside = _mm256_and_si256(
            _mm256_and_si256(
                _mm256_cmpgt_epi32(x0, _mm256_set1_epi32(-1)),
                _mm256_cmpgt_epi32(y0, _mm256_set1_epi32(-1)),
            ),
            _mm256_and_si256(
                _mm256_cmpgt_epi32(_mm256_set1_epi32(w - 2), x0),
                _mm256_cmpgt_epi32(_mm256_set1_epi32(h - 1), y0),
            ),
        );
        if _mm256_movemask_epi8(inside) != -1 {
            for k in j..j + 8 {
                let v = s.pixel(i, k);
                (red[k], green[k], blue[k]) = (to_unit(v[0]), to_unit(v[1]), to_unit(v[2]));
            }
            j += 8;
            continue;
        }
        let (fx, fy) = (_mm256_sub_ps(x, xf), _mm256_sub_ps(y, yf));
        let (gx, gy) = (_mm256_sub_ps(one, fx), _mm256_sub_ps(one, fy));
        let weights =
            [_mm256_mul_ps(gx, gy), _mm256_mul_ps(fx, gy), _mm256_mul_ps(gx, fy), _mm256_mul_ps(fx, fy)];
        let p = _mm256_mullo_epi32(
            _mm256_add_epi32(_mm256_mullo_epi32(y0, _mm256_set1_epi32(w)), x0),
            _mm256_set1_epi32(3),
        );
        let below = _mm256_add_epi32(p, _mm256_set1_epi32(3 * w));
        let three = _mm256_set1_epi32(3);
        let base = s.data.as_ptr() as *const i32;
        // SAFETY: every lane is inside, so each four-byte load lies within the frame's bytes.
        let taps = unsafe {
            [
                _mm256_i32gather_epi32::<1>(base, p),
                _mm256_i32gather_epi32::<1>(base, _mm256_add_epi32(p, three)),
                _mm256_i32gather_epi32::<1>(base, below),
                _mm256_i32gather_epi32::<1>(base, _mm256_add_epi32(below, three)),
            ]
        };
        for (c, plane) in [&mut *red, &mut *green, &mut *blue].into_iter().enumerate() {
            let shift = _mm256_set1_epi32(8 * c as i32);
            let byte = |t: __m256i| {
                _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srlv_epi32(t, shift), _mm256_set1_epi32(0xff)))
            };
            let mut v = _mm256_mul_ps(byte(taps[0]), weights[0]);
            for t in 1..4 {
                v = _mm256_add_ps(v, _mm256_mul_ps(byte(taps[t]), weights[t]));
            }
            let k = _mm256_cvttps_epi32(_mm256_add_ps(v, _mm256_set1_ps(0.5)));
            let k = _mm256_max_epi32(_mm256_min_epi32(k, _mm256_set1_epi32(255)), _mm256_setzero_si256());
            let unit = _mm256_div_ps(_mm256_cvtepi32_ps(k), _mm256_set1_ps(255.0));
            // SAFETY: j + 8 <= size = plane.len().
            unsafe { _mm256_storeu_ps(plane.as_mut_ptr().add(j), unit) };
        }
        j += 8;
    }
    for k in j..size {
        let v = s.pixel(i, k);
        (red[k], green[k], blue[k]) = (to_unit(v[0]), to_unit(v[1]), to_unit(v[2]));
    }
}
