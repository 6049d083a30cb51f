//! The three convolutions with x86-64 vector intrinsics, written once over [`Lanes`] (8 lanes
//! of AVX2, 16 of AVX-512) and compiled for each. A tile of output pixels by channel blocks is
//! summed in registers over the whole reduction and stored once, with enough independent sums
//! in flight to hide the multiply-add's latency. [`super::kernels::Conv::run`] checks the CPU
//! and the slice sizes before calling the entry points.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

use super::kernels::{Act, Conv};

/// A vector of `f32` lanes. Every method requires the CPU feature of its type.
trait Lanes: Copy {
    const N: usize;
    unsafe fn load(p: *const f32) -> Self;
    unsafe fn store(self, p: *mut f32);
    unsafe fn splat(v: f32) -> Self;
    /// `a * b + c`.
    unsafe fn fmadd(a: Self, b: Self, c: Self) -> Self;
    unsafe fn min(self, o: Self) -> Self;
    unsafe fn max(self, o: Self) -> Self;

    /// The activation of the lanes from channel `ch`.
    #[inline(always)]
    unsafe fn act(self, act: &Act, ch: usize) -> Self {
        // SAFETY (caller): the feature is present, and `ch + N` channels exist.
        unsafe {
            match act {
                Act::None => self,
                Act::Clip(lo, hi) => self.max(Self::splat(*lo)).min(Self::splat(*hi)),
                Act::PRelu(slope) => {
                    let zero = Self::splat(0.0);
                    Self::fmadd(self.min(zero), Self::load(slope.as_ptr().add(ch)), self.max(zero))
                }
            }
        }
    }
}

#[derive(Clone, Copy)]
struct V8(__m256);

#[derive(Clone, Copy)]
struct V16(__m512);

impl Lanes for V8 {
    const N: usize = 8;
    #[inline(always)]
    unsafe fn load(p: *const f32) -> Self {
        // SAFETY (caller): AVX2 present, 8 readable values at `p`.
        V8(unsafe { _mm256_loadu_ps(p) })
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f32) {
        // SAFETY (caller): AVX2 present, 8 writable values at `p`.
        unsafe { _mm256_storeu_ps(p, self.0) }
    }
    #[inline(always)]
    unsafe fn splat(v: f32) -> Self {
        // SAFETY (caller): AVX2 present.
        V8(unsafe { _mm256_set1_ps(v) })
    }
    #[inline(always)]
    unsafe fn fmadd(a: Self, b: Self, c: Self) -> Self {
        // SAFETY (caller): FMA present.
        V8(unsafe { _mm256_fmadd_ps(a.0, b.0, c.0) })
    }
    #[inline(always)]
    unsafe fn min(self, o: Self) -> Self {
        // SAFETY (caller): AVX2 present.
        V8(unsafe { _mm256_min_ps(self.0, o.0) })
    }
    #[inline(always)]
    unsafe fn max(self, o: Self) -> Self {
        // SAFETY (caller): AVX2 present.
        V8(unsafe { _mm256_max_ps(self.0, o.0) })
    }
}

impl Lanes for V16 {
    const N: usize = 16;
    #[inline(always)]
    unsafe fn load(p: *const f32) -> Self {
        // SAFETY (caller): AVX-512F present, 16 readable values at `p`.
        V16(unsafe { _mm512_loadu_ps(p) })
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f32) {
        // SAFETY (caller): AVX-512F present, 16 writable values at `p`.
        unsafe { _mm512_storeu_ps(p, self.0) }
    }
    #[inline(always)]
    unsafe fn splat(v: f32) -> Self {
        // SAFETY (caller): AVX-512F present.
        V16(unsafe { _mm512_set1_ps(v) })
    }
    #[inline(always)]
    unsafe fn fmadd(a: Self, b: Self, c: Self) -> Self {
        // SAFETY (caller): AVX-512F present.
        V16(unsafe { _mm512_fmadd_ps(a.0, b.0, c.0) })
    }
    #[inline(always)]
    unsafe fn min(self, o: Self) -> Self {
        // SAFETY (caller): AVX-512F present.
        V16(unsafe { _mm512_min_ps(self.0, o.0) })
    }
    #[inline(always)]
    unsafe fn max(self, o: Self) -> Self {
        // SAFETY (caller): AVX-512F present.
        V16(unsafe { _mm512_max_ps(self.0, o.0) })
    }
}

/// Calls `$tile::<M, R, Q> $args` for every block of `R` vectors of `M` lanes that fits in the
/// `$c` channels left from `$ch` (largest blocks first), over the `$p` pixels in groups of `Q`
/// (`$g` the group's first pixel; `$args` may use `$g` and `$ch`).
macro_rules! channel_blocks {
    ($p:expr, $c:expr, $ch:ident, $g:ident, $tile:ident $args:tt, $( ($m:ty, $r:literal, $q:literal) ),+) => {{
        $(
            while $ch + $r * <$m>::N <= $c {
                let mut $g = 0;
                while $g < $p {
                    $tile::<$m, $r, $q> $args;
                    $g += $q;
                }
                $ch += $r * <$m>::N;
            }
        )+
    }};
}

/// [`channel_blocks`] with the block shapes for `$P` pixels of lanes `L`, `(lanes, vectors,
/// pixels)`. They keep about 16 independent sums in flight with AVX-512's 32 registers and 8
/// with AVX2's 16: a multiply-add takes four cycles and two can start each cycle, so fewer
/// sums leave the units idle (a depthwise row tile of 4 pixels by one vector ran at half the
/// speed of 8 by one).
macro_rules! blocks_for {
    ($P:expr, $c:expr, $ch:ident, $g:ident, $tile:ident $args:tt) => {
        match ($P, L::N == 16) {
            (1, _) => channel_blocks!(1, $c, $ch, $g, $tile $args, (L, 8, 1), (L, 4, 1), (L, 2, 1), (L, 1, 1), (V8, 1, 1)),
            (4, true) => channel_blocks!(4, $c, $ch, $g, $tile $args, (L, 4, 4), (L, 2, 4), (L, 1, 4), (V8, 1, 4)),
            (4, false) => channel_blocks!(4, $c, $ch, $g, $tile $args, (L, 2, 4), (L, 1, 4)),
            (6, true) => channel_blocks!(6, $c, $ch, $g, $tile $args, (L, 4, 6), (L, 2, 6), (L, 1, 6), (V8, 1, 6)),
            (6, false) => channel_blocks!(6, $c, $ch, $g, $tile $args, (L, 2, 6), (L, 1, 6)),
            (8, true) => channel_blocks!(8, $c, $ch, $g, $tile $args, (L, 4, 4), (L, 2, 8), (L, 1, 8), (V8, 1, 8)),
            (8, false) => channel_blocks!(8, $c, $ch, $g, $tile $args, (L, 2, 4), (L, 1, 8)),
            (12, true) => channel_blocks!(12, $c, $ch, $g, $tile $args, (L, 4, 6), (L, 2, 12), (L, 1, 12), (V8, 1, 12)),
            (12, false) => channel_blocks!(12, $c, $ch, $g, $tile $args, (L, 2, 6), (L, 1, 12)),
            _ => unreachable!("no block shapes for {} pixels", $P),
        }
    };
}

/// Walks a windowed convolution's output (`$c` channels a pixel) row by row: columns whose
/// taps all lie in the input go eight or four at a time through `$pixels::<L, 8>` or
/// `$pixels::<L, 4>`, the others one at a time; `taps_y` and `taps_x` keep every tap inside the
/// input. Unsafe to expand: the caller vouches for the CPU feature and the buffers' sizes.
macro_rules! by_column_groups {
    ($conv:expr, $x:expr, $out:expr, $c:expr, $pixels:ident) => {{
        let (conv, c): (&Conv, usize) = ($conv, $c);
        let (oh, ow) = conv.out_hw;
        let (x, out) = ($x.as_ptr(), $out.as_mut_ptr());
        let full = 0..conv.kernel.1;
        for oy in 0..oh {
            let o = out.add(oy * ow * c);
            let (kys, _) = taps_y(conv, oy);
            let mut ox = 0;
            while ox < ow {
                let kxs = taps_x(conv, ox);
                let inside = |n: usize| kxs == full && ox + n <= ow && taps_x(conv, ox + n - 1) == full;
                if inside(8) {
                    $pixels::<L, 8>(conv, x, o, (oy, ox), kys.clone(), kxs);
                    ox += 8;
                } else if inside(4) {
                    $pixels::<L, 4>(conv, x, o, (oy, ox), kys.clone(), kxs);
                    ox += 4;
                } else {
                    $pixels::<L, 1>(conv, x, o, (oy, ox), kys.clone(), kxs);
                    ox += 1;
                }
            }
        }
    }};
}

/// The kernel rows of output row `oy` that land in the input, and the input row of kernel row 0
/// plus the top padding.
#[inline(always)]
fn taps_y(conv: &Conv, oy: usize) -> (std::ops::Range<usize>, usize) {
    let y0 = oy * conv.stride.0;
    let top = conv.pad[0];
    (top.saturating_sub(y0)..conv.kernel.0.min((conv.in_hw.0 + top).saturating_sub(y0)), y0)
}

/// A tile's sums, each started at the bias of channels `co..co + R * N`.
#[inline(always)]
unsafe fn bias_tile<L: Lanes, const R: usize, const P: usize>(conv: &Conv, co: usize) -> [[L; R]; P] {
    // SAFETY (caller): the feature is present and channels `co..co + R * N` exist.
    let bias: [L; R] = std::array::from_fn(|r| unsafe { L::load(conv.bias.as_ptr().add(co + r * L::N)) });
    [bias; P]
}

/// `acc[p] += x[p * stride + ci] * w[ci * cout ..]` for the input channels `ci` in `0..n`, in
/// that order; each row of weights is loaded once for the `P` pixels.
#[inline(always)]
unsafe fn sum_channels<L: Lanes, const R: usize, const P: usize>(
    acc: &mut [[L; R]; P],
    x: *const f32,
    stride: usize,
    w: *const f32,
    cout: usize,
    n: usize,
) {
    // SAFETY (caller): the feature is present; `P` pixels of `n` values `stride` apart from `x`
    // and `n` rows of `R * N` weights `cout` apart from `w` exist.
    unsafe {
        for ci in 0..n {
            let wt: [L; R] = std::array::from_fn(|r| L::load(w.add(ci * cout + r * L::N)));
            for (q, a) in acc.iter_mut().enumerate() {
                let v = L::splat(*x.add(q * stride + ci));
                for r in 0..R {
                    a[r] = L::fmadd(v, wt[r], a[r]);
                }
            }
        }
    }
}

/// Stores a tile's sums, activated, in the `P` pixels from `o` (`c` channels a pixel), channels
/// from `co`.
#[inline(always)]
unsafe fn store_tile<L: Lanes, const R: usize, const P: usize>(
    conv: &Conv,
    acc: &[[L; R]; P],
    o: *mut f32,
    c: usize,
    co: usize,
) {
    // SAFETY (caller): the feature is present and those pixels' channels exist.
    unsafe {
        for (p, a) in acc.iter().enumerate() {
            let op = o.add(p * c + co);
            for (r, v) in a.iter().enumerate() {
                v.act(&conv.act, co + r * L::N).store(op.add(r * L::N));
            }
        }
    }
}

/// Depthwise: `P` pixels from `(oy, ox)` by `R` vectors of channels from `ch`, summed over the
/// taps `kys` x `kxs` in registers (all `P` pixels must have those taps inside the input).
#[inline(always)]
unsafe fn depthwise_tile<L: Lanes, const R: usize, const P: usize>(
    conv: &Conv,
    x: *const f32,
    o: *mut f32,
    (oy, ox, ch): (usize, usize, usize),
    kys: std::ops::Range<usize>,
    kxs: std::ops::Range<usize>,
) {
    let c = conv.cin;
    let (w, kw, sx) = (conv.in_hw.1, conv.kernel.1, conv.stride.1);
    let (y0, x0) = (oy * conv.stride.0, ox * sx);
    // SAFETY (caller): the feature is present; pixels `ox..ox + P`, channels `ch..ch + R * N`
    // and every tap of `kys` x `kxs` exist.
    unsafe {
        let mut acc = bias_tile::<L, R, P>(conv, ch);
        for ky in kys {
            let row = x.add((y0 + ky - conv.pad[0]) * w * c + ch);
            let wrow = conv.weights.as_ptr().add(ky * kw * c + ch);
            for kx in kxs.clone() {
                let wt: [L; R] = std::array::from_fn(|r| L::load(wrow.add(kx * c + r * L::N)));
                let s = row.add((x0 + kx - conv.pad[1]) * c);
                for (p, a) in acc.iter_mut().enumerate() {
                    let sp = s.add(p * sx * c);
                    for r in 0..R {
                        a[r] = L::fmadd(L::load(sp.add(r * L::N)), wt[r], a[r]);
                    }
                }
            }
        }
        store_tile(conv, &acc, o.add(ox * c), c, ch);
    }
}

/// Depthwise, pixels `ox..ox + P` of row `oy`, every channel, in the blocks of
/// [`blocks_for`].
#[inline(always)]
unsafe fn depthwise_pixels<L: Lanes, const P: usize>(
    conv: &Conv,
    x: *const f32,
    o: *mut f32,
    (oy, ox): (usize, usize),
    kys: std::ops::Range<usize>,
    kxs: std::ops::Range<usize>,
) {
    let c = conv.cin;
    let mut ch = 0;
    // SAFETY (caller): as `depthwise_tile`; the blocks stay within `c` and the `P` pixels.
    unsafe {
        blocks_for!(P, c, ch, g, depthwise_tile(conv, x, o, (oy, ox + g, ch), kys.clone(), kxs.clone()));
        let (w, kw, sx) = (conv.in_hw.1, conv.kernel.1, conv.stride.1);
        let y0 = oy * conv.stride.0;
        for ch in ch..c {
            for p in 0..P {
                let mut a = conv.bias[ch];
                for ky in kys.clone() {
                    for kx in kxs.clone() {
                        let ix = (ox + p) * sx + kx - conv.pad[1];
                        let v = *x.add(((y0 + ky - conv.pad[0]) * w + ix) * c + ch);
                        a = v.mul_add(conv.weights[(ky * kw + kx) * c + ch], a);
                    }
                }
                *o.add((ox + p) * c + ch) = conv.act.at(a, ch);
            }
        }
    }
}

/// The kernel columns of output column `ox` that land in the input.
#[inline(always)]
fn taps_x(conv: &Conv, ox: usize) -> std::ops::Range<usize> {
    let x0 = ox * conv.stride.1;
    let left = conv.pad[1];
    left.saturating_sub(x0)..conv.kernel.1.min((conv.in_hw.1 + left).saturating_sub(x0))
}

/// Depthwise, channels-last: each output pixel's channel blocks are summed over the taps in
/// registers, columns in the groups of [`by_column_groups`].
#[inline(always)]
unsafe fn depthwise<L: Lanes>(conv: &Conv, x: &[f32], out: &mut [f32]) {
    // SAFETY (caller): the feature is present and the buffers hold the conv's sizes.
    unsafe { by_column_groups!(conv, x, out, conv.cin, depthwise_pixels) }
}

/// Dense: `P` pixels from `(oy, ox)` by `R` vectors of output channels from `co`, summed over
/// the taps `kys` x `kxs` and every input channel in registers (all `P` pixels must have those
/// taps inside the input). The sum runs in the order of the naive loop: bias, then row, column
/// and input channel.
#[inline(always)]
unsafe fn dense_tile<L: Lanes, const R: usize, const P: usize>(
    conv: &Conv,
    x: *const f32,
    o: *mut f32,
    (oy, ox, co): (usize, usize, usize),
    kys: std::ops::Range<usize>,
    kxs: std::ops::Range<usize>,
) {
    let (cin, cout) = (conv.cin, conv.cout);
    let (w, kw, sx) = (conv.in_hw.1, conv.kernel.1, conv.stride.1);
    let (y0, x0) = (oy * conv.stride.0, ox * sx);
    // SAFETY (caller): the feature is present; pixels `ox..ox + P`, channels `co..co + R * N`
    // and every tap of `kys` x `kxs` exist.
    unsafe {
        let mut acc = bias_tile::<L, R, P>(conv, co);
        for ky in kys {
            let row = x.add((y0 + ky - conv.pad[0]) * w * cin);
            for kx in kxs.clone() {
                let s = row.add((x0 + kx - conv.pad[1]) * cin);
                let wt = conv.weights.as_ptr().add((ky * kw + kx) * cin * cout + co);
                sum_channels(&mut acc, s, sx * cin, wt, cout, cin);
            }
        }
        store_tile(conv, &acc, o.add(ox * cout), cout, co);
    }
}

/// Dense, pixels `ox..ox + P` of row `oy`, every output channel.
#[inline(always)]
unsafe fn dense_pixels<L: Lanes, const P: usize>(
    conv: &Conv,
    x: *const f32,
    o: *mut f32,
    (oy, ox): (usize, usize),
    kys: std::ops::Range<usize>,
    kxs: std::ops::Range<usize>,
) {
    let (cin, cout) = (conv.cin, conv.cout);
    let mut co = 0;
    // SAFETY (caller): as `dense_tile`; the blocks stay within `cout` and the `P` pixels.
    unsafe {
        blocks_for!(P, cout, co, g, dense_tile(conv, x, o, (oy, ox + g, co), kys.clone(), kxs.clone()));
        let (w, kw, sx) = (conv.in_hw.1, conv.kernel.1, conv.stride.1);
        let y0 = oy * conv.stride.0;
        for co in co..cout {
            for p in 0..P {
                let mut a = conv.bias[co];
                for ky in kys.clone() {
                    for kx in kxs.clone() {
                        let ix = (ox + p) * sx + kx - conv.pad[1];
                        let s = x.add(((y0 + ky - conv.pad[0]) * w + ix) * cin);
                        for ci in 0..cin {
                            a = (*s.add(ci))
                                .mul_add(conv.weights[((ky * kw + kx) * cin + ci) * cout + co], a);
                        }
                    }
                }
                *o.add((ox + p) * cout + co) = conv.act.at(a, co);
            }
        }
    }
}

/// Dense (every input channel into every output channel): each output pixel's channel blocks
/// are summed over the taps and input channels in registers, as in [`depthwise`].
#[inline(always)]
unsafe fn dense<L: Lanes>(conv: &Conv, x: &[f32], out: &mut [f32]) {
    // SAFETY (caller): the feature is present and the buffers hold the conv's sizes.
    unsafe { by_column_groups!(conv, x, out, conv.cout, dense_pixels) }
}

/// Pointwise: pixels `p..p + P` by `R` vectors of output channels from `co`; each weight
/// vector is loaded once for the `P` pixels.
#[inline(always)]
unsafe fn pointwise_tile<L: Lanes, const R: usize, const P: usize>(
    conv: &Conv,
    x: *const f32,
    out: *mut f32,
    p: usize,
    co: usize,
) {
    let (cin, cout) = (conv.cin, conv.cout);
    // SAFETY (caller): the feature is present, pixels `p..p + P` and channels `co..co + R * N`
    // exist.
    unsafe {
        let mut acc = bias_tile::<L, R, P>(conv, co);
        sum_channels(&mut acc, x.add(p * cin), cin, conv.weights.as_ptr().add(co), cout, cin);
        store_tile(conv, &acc, out.add(p * cout), cout, co);
    }
}

/// Pointwise, pixels `p..p + P` by the last `cout - co` (1 to 7) output channels: one vector of
/// 8 lanes, loaded and stored under a mask so that nothing past the channels is touched (the
/// palm detector's heads have 6, 36 and 108 channels, whose rest took a tenth of its time one
/// value at a time). The sums run in the same order as the full tiles'.
#[inline(always)]
unsafe fn pointwise_tail<const P: usize>(conv: &Conv, x: *const f32, out: *mut f32, p: usize, co: usize) {
    let (cin, cout) = (conv.cin, conv.cout);
    debug_assert!(co < cout && cout - co < 8);
    // SAFETY (caller): AVX2 and FMA present; pixels `p..p + P` exist; every masked access stays
    // within channels `co..cout` of a row.
    unsafe {
        let mask = _mm256_cmpgt_epi32(
            _mm256_set1_epi32((cout - co) as i32),
            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        );
        let masked = |ptr: *const f32| V8(_mm256_maskload_ps(ptr, mask));
        let mut acc = [masked(conv.bias.as_ptr().add(co)); P];
        let wp = conv.weights.as_ptr().add(co);
        let xp = x.add(p * cin);
        for ci in 0..cin {
            let wt = masked(wp.add(ci * cout));
            for (q, a) in acc.iter_mut().enumerate() {
                *a = V8::fmadd(V8::splat(*xp.add(q * cin + ci)), wt, *a);
            }
        }
        for (q, a) in acc.iter().enumerate() {
            let v = match &conv.act {
                Act::PRelu(slope) => {
                    let zero = V8::splat(0.0);
                    V8::fmadd(a.min(zero), masked(slope.as_ptr().add(co)), a.max(zero))
                }
                act => a.act(act, co),
            };
            _mm256_maskstore_ps(out.add((p + q) * cout + co), mask, v.0);
        }
    }
}

/// Pointwise, pixels `p..p + P`, every output channel.
#[inline(always)]
unsafe fn pointwise_pixels<L: Lanes, const P: usize>(conv: &Conv, x: *const f32, out: *mut f32, p: usize) {
    let cout = conv.cout;
    let mut co = 0;
    // SAFETY (caller): as `pointwise_tile`; the blocks stay within `cout` and the `P` pixels.
    unsafe {
        blocks_for!(P, cout, co, g, pointwise_tile(conv, x, out, p + g, co));
        if co < cout {
            pointwise_tail::<P>(conv, x, out, p, co);
        }
    }
}

/// Pointwise, output channels `co..co + R * N` of every pixel, six pixels at a time.
#[inline(always)]
unsafe fn pointwise_column<L: Lanes, const R: usize>(conv: &Conv, x: *const f32, out: *mut f32, co: usize) {
    let m = conv.in_hw.0 * conv.in_hw.1;
    let mut p = 0;
    // SAFETY (caller): as `pointwise_tile`; the tiles stay within `m` pixels.
    unsafe {
        while p + 6 <= m {
            pointwise_tile::<L, R, 6>(conv, x, out, p, co);
            p += 6;
        }
        while p < m {
            pointwise_tile::<L, R, 1>(conv, x, out, p, co);
            p += 1;
        }
    }
}

/// Pointwise: a product of the `pixels x cin` input and the `cin x cout` weights. The larger of
/// the two operands is read once: pixel groups of 12 (then 6, then 1) outer, in the tiles of
/// [`blocks_for`], when the input is larger; channel blocks of up to 64 outer, 6 pixels a tile,
/// when the weights are (the 7 x 7 layers, whose weights exceed the second-level cache).
#[inline(always)]
unsafe fn pointwise<L: Lanes>(conv: &Conv, x: &[f32], out: &mut [f32]) {
    let m = conv.in_hw.0 * conv.in_hw.1;
    let cout = conv.cout;
    let (x, out) = (x.as_ptr(), out.as_mut_ptr());
    // SAFETY (caller): the feature is present and the buffers hold the conv's sizes.
    unsafe {
        if cout <= m {
            let mut p = 0;
            while p + 12 <= m {
                pointwise_pixels::<L, 12>(conv, x, out, p);
                p += 12;
            }
            while p + 6 <= m {
                pointwise_pixels::<L, 6>(conv, x, out, p);
                p += 6;
            }
            while p < m {
                pointwise_pixels::<L, 1>(conv, x, out, p);
                p += 1;
            }
            return;
        }
        let mut co = 0;
        while L::N == 16 && co + 4 * L::N <= cout {
            pointwise_column::<L, 4>(conv, x, out, co);
            co += 4 * L::N;
        }
        while co + 2 * L::N <= cout {
            pointwise_column::<L, 2>(conv, x, out, co);
            co += 2 * L::N;
        }
        while co + L::N <= cout {
            pointwise_column::<L, 1>(conv, x, out, co);
            co += L::N;
        }
        while co + 8 <= cout {
            pointwise_column::<V8, 1>(conv, x, out, co);
            co += 8;
        }
        // The last few channels, with masked vectors.
        if co < cout {
            let mut p = 0;
            while p + 6 <= m {
                pointwise_tail::<6>(conv, x, out, p, co);
                p += 6;
            }
            while p < m {
                pointwise_tail::<1>(conv, x, out, p, co);
                p += 1;
            }
        }
    }
}

/// Runs `conv` with AVX-512F vectors (and AVX2 ones for 8-channel remainders).
///
/// # Safety
/// The CPU has AVX-512F, AVX2 and FMA; `x` and `out` hold the conv's input and output sizes.
#[target_feature(enable = "avx512f,avx2,fma")]
pub unsafe fn run_avx512(conv: &Conv, x: &[f32], out: &mut [f32]) {
    use super::kernels::ConvKind::*;
    // SAFETY: as this function's contract.
    unsafe {
        match conv.kind {
            Pointwise => pointwise::<V16>(conv, x, out),
            Depthwise => depthwise::<V16>(conv, x, out),
            Dense => dense::<V16>(conv, x, out),
        }
    }
}

/// Runs `conv` with AVX2 vectors.
///
/// # Safety
/// The CPU has AVX2 and FMA; `x` and `out` hold the conv's input and output sizes.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn run_avx2(conv: &Conv, x: &[f32], out: &mut [f32]) {
    use super::kernels::ConvKind::*;
    // SAFETY: as this function's contract.
    unsafe {
        match conv.kind {
            Pointwise => pointwise::<V8>(conv, x, out),
            Depthwise => depthwise::<V8>(conv, x, out),
            Dense => dense::<V8>(conv, x, out),
        }
    }
}

/// `out = act(a + b)` over pixels of `c` channels.
#[inline(always)]
unsafe fn add<L: Lanes>(a: &[f32], b: &[f32], out: &mut [f32], act: &Act, c: usize) {
    // SAFETY (caller): the feature is present; the three slices hold whole pixels of `c`.
    unsafe {
        for ((pa, pb), po) in a.chunks_exact(c).zip(b.chunks_exact(c)).zip(out.chunks_exact_mut(c)) {
            let (pa, pb, po) = (pa.as_ptr(), pb.as_ptr(), po.as_mut_ptr());
            let mut ch = 0;
            while ch + L::N <= c {
                let v = L::fmadd(L::load(pa.add(ch)), L::splat(1.0), L::load(pb.add(ch)));
                v.act(act, ch).store(po.add(ch));
                ch += L::N;
            }
            for ch in ch..c {
                *po.add(ch) = act.at(*pa.add(ch) + *pb.add(ch), ch);
            }
        }
    }
}

/// [`add`] with AVX-512F.
///
/// # Safety
/// The CPU has AVX-512F, AVX2 and FMA; the slices hold whole pixels of `c` channels and `act`
/// has one slope per channel if any.
#[target_feature(enable = "avx512f,avx2,fma")]
pub unsafe fn add_avx512(a: &[f32], b: &[f32], out: &mut [f32], act: &Act, c: usize) {
    // SAFETY: as this function's contract.
    unsafe { add::<V16>(a, b, out, act, c) }
}

/// [`add`] with AVX2.
///
/// # Safety
/// As [`add_avx512`], with AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn add_avx2(a: &[f32], b: &[f32], out: &mut [f32], act: &Act, c: usize) {
    // SAFETY: as this function's contract.
    unsafe { add::<V8>(a, b, out, act, c) }
}
