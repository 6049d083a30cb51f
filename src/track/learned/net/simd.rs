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

/// The kernel rows of output row `oy` that land in the input, and the input row of kernel row 0
/// plus the top padding.
#[inline(always)]
fn rows(conv: &Conv, oy: usize) -> (std::ops::Range<usize>, usize) {
    let y0 = oy * conv.stride.0;
    let top = conv.pad[0];
    (top.saturating_sub(y0)..conv.kernel.0.min((conv.in_hw.0 + top).saturating_sub(y0)), y0)
}

/// The output columns whose tap `kx` lands in the input.
#[inline(always)]
fn columns(conv: &Conv, kx: usize) -> std::ops::Range<usize> {
    let (w, sx, left, ow) = (conv.in_hw.1, conv.stride.1, conv.pad[1], conv.out_hw.1);
    // Input column ox * sx + kx - left must lie in 0..w.
    let lo = left.saturating_sub(kx).div_ceil(sx);
    let hi = if w + left > kx { (w + left - kx).div_ceil(sx).min(ow) } else { 0 };
    lo..hi.max(lo)
}

/// One output row of `c` channels: the bias in every pixel, then, after the sums, the
/// activation.
#[inline(always)]
unsafe fn start_row(conv: &Conv, o: *mut f32, c: usize) {
    // SAFETY (caller): the row of `out_hw.1 * c` values exists.
    unsafe {
        for ox in 0..conv.out_hw.1 {
            std::ptr::copy_nonoverlapping(conv.bias.as_ptr(), o.add(ox * c), c);
        }
    }
}

#[inline(always)]
unsafe fn finish_row<L: Lanes>(conv: &Conv, o: *mut f32, c: usize) {
    if conv.act == Act::None {
        return;
    }
    // SAFETY (caller): the feature is present and the row of `out_hw.1 * c` values exists.
    unsafe {
        for ox in 0..conv.out_hw.1 {
            let px = o.add(ox * c);
            let mut ch = 0;
            while ch + L::N <= c {
                L::load(px.add(ch)).act(&conv.act, ch).store(px.add(ch));
                ch += L::N;
            }
            while ch + 8 <= c {
                V8::load(px.add(ch)).act(&conv.act, ch).store(px.add(ch));
                ch += 8;
            }
            for ch in ch..c {
                *px.add(ch) = conv.act.at(*px.add(ch), ch);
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
        let bias: [L; R] = std::array::from_fn(|r| L::load(conv.bias.as_ptr().add(ch + r * L::N)));
        let mut acc = [bias; P];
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
        for (p, a) in acc.iter().enumerate() {
            let op = o.add((ox + p) * c + ch);
            for (r, v) in a.iter().enumerate() {
                v.act(&conv.act, ch + r * L::N).store(op.add(r * L::N));
            }
        }
    }
}

/// Depthwise, pixels `ox..ox + P` of row `oy`, every channel: wide channel blocks alone, narrow
/// ones beside the next pixels' so that at least four sums are in flight.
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
    // SAFETY (caller): as `depthwise_tile`; the blocks stay within `c`.
    unsafe {
        while ch + 4 * L::N <= c {
            for p in 0..P {
                depthwise_tile::<L, 4, 1>(conv, x, o, (oy, ox + p, ch), kys.clone(), kxs.clone());
            }
            ch += 4 * L::N;
        }
        while ch + 2 * L::N <= c {
            depthwise_tile::<L, 2, P>(conv, x, o, (oy, ox, ch), kys.clone(), kxs.clone());
            ch += 2 * L::N;
        }
        while ch + L::N <= c {
            depthwise_tile::<L, 1, P>(conv, x, o, (oy, ox, ch), kys.clone(), kxs.clone());
            ch += L::N;
        }
        while ch + 8 <= c {
            depthwise_tile::<V8, 1, P>(conv, x, o, (oy, ox, ch), kys.clone(), kxs.clone());
            ch += 8;
        }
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
/// registers. Columns whose taps all lie in the input go four at a time.
#[inline(always)]
unsafe fn depthwise<L: Lanes>(conv: &Conv, x: &[f32], out: &mut [f32]) {
    let c = conv.cin;
    let (oh, ow) = conv.out_hw;
    let (x, out) = (x.as_ptr(), out.as_mut_ptr());
    let full = 0..conv.kernel.1;
    // SAFETY (caller): the feature is present and the buffers hold the conv's sizes; `rows`
    // and `taps_x` keep every tap inside the input.
    unsafe {
        for oy in 0..oh {
            let o = out.add(oy * ow * c);
            let (kys, _) = rows(conv, oy);
            let mut ox = 0;
            while ox < ow {
                let kxs = taps_x(conv, ox);
                if kxs == full && ox + 4 <= ow && taps_x(conv, ox + 3) == full {
                    depthwise_pixels::<L, 4>(conv, x, o, (oy, ox), kys.clone(), kxs);
                    ox += 4;
                } else {
                    depthwise_pixels::<L, 1>(conv, x, o, (oy, ox), kys.clone(), kxs);
                    ox += 1;
                }
            }
        }
    }
}

/// `o[ox] += splat(s[ox]) * wt` over channel block `co..co + M::N` of the columns `cols`.
#[inline(always)]
unsafe fn splat_columns<M: Lanes>(
    o: *mut f32,
    os: usize,
    s: *const f32,
    ss: usize,
    wt: M,
    cols: std::ops::Range<usize>,
) {
    // SAFETY (caller): the feature is present and every column's values exist.
    unsafe {
        for ox in cols {
            let po = o.add(ox * os);
            M::fmadd(M::splat(*s.add(ox * ss)), wt, M::load(po)).store(po);
        }
    }
}

/// Dense (every input channel into every output channel), in the same order as [`depthwise`]
/// with one more loop over the input channels.
#[inline(always)]
unsafe fn dense<L: Lanes>(conv: &Conv, x: &[f32], out: &mut [f32]) {
    let (cin, cout) = (conv.cin, conv.cout);
    let ((w, kw), (oh, ow), sx) = ((conv.in_hw.1, conv.kernel.1), conv.out_hw, conv.stride.1);
    let (x, out) = (x.as_ptr(), out.as_mut_ptr());
    // SAFETY: as in `depthwise`.
    unsafe {
        for oy in 0..oh {
            let o = out.add(oy * ow * cout);
            start_row(conv, o, cout);
            let (kys, y0) = rows(conv, oy);
            for ky in kys {
                let row = x.add((y0 + ky - conv.pad[0]) * w * cin);
                for kx in 0..kw {
                    let cols = columns(conv, kx);
                    if cols.is_empty() {
                        continue;
                    }
                    let s = row.offset((kx as isize - conv.pad[1] as isize) * cin as isize);
                    for ci in 0..cin {
                        let wt = conv.weights.as_ptr().add(((ky * kw + kx) * cin + ci) * cout);
                        let si = s.add(ci);
                        let mut co = 0;
                        while co + L::N <= cout {
                            splat_columns(o.add(co), cout, si, sx * cin, L::load(wt.add(co)), cols.clone());
                            co += L::N;
                        }
                        while co + 8 <= cout {
                            splat_columns(o.add(co), cout, si, sx * cin, V8::load(wt.add(co)), cols.clone());
                            co += 8;
                        }
                        for co in co..cout {
                            let wv = *wt.add(co);
                            for ox in cols.clone() {
                                let po = o.add(ox * cout + co);
                                *po = (*si.add(ox * sx * cin)).mul_add(wv, *po);
                            }
                        }
                    }
                }
            }
            finish_row::<L>(conv, o, cout);
        }
    }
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
        let bias: [L; R] = std::array::from_fn(|r| L::load(conv.bias.as_ptr().add(co + r * L::N)));
        let mut acc = [bias; P];
        let wp = conv.weights.as_ptr().add(co);
        let xp = x.add(p * cin);
        for ci in 0..cin {
            let wt: [L; R] = std::array::from_fn(|r| L::load(wp.add(ci * cout + r * L::N)));
            for (q, a) in acc.iter_mut().enumerate() {
                let v = L::splat(*xp.add(q * cin + ci));
                for r in 0..R {
                    a[r] = L::fmadd(v, wt[r], a[r]);
                }
            }
        }
        for (q, a) in acc.iter().enumerate() {
            let o = out.add((p + q) * cout + co);
            for (r, v) in a.iter().enumerate() {
                v.act(&conv.act, co + r * L::N).store(o.add(r * L::N));
            }
        }
    }
}

/// Pointwise, pixels `p..p + P`, every output channel.
#[inline(always)]
unsafe fn pointwise_pixels<L: Lanes, const P: usize>(conv: &Conv, x: *const f32, out: *mut f32, p: usize) {
    let (cin, cout) = (conv.cin, conv.cout);
    let mut co = 0;
    // SAFETY (caller): as `pointwise_tile`; the blocks stay within `cout`.
    unsafe {
        // AVX-512 has 32 registers: 6 x 4 sums fit beside the weights.
        while L::N == 16 && co + 4 * L::N <= cout {
            pointwise_tile::<L, 4, P>(conv, x, out, p, co);
            co += 4 * L::N;
        }
        while co + 2 * L::N <= cout {
            pointwise_tile::<L, 2, P>(conv, x, out, p, co);
            co += 2 * L::N;
        }
        while co + L::N <= cout {
            pointwise_tile::<L, 1, P>(conv, x, out, p, co);
            co += L::N;
        }
        while co + 8 <= cout {
            pointwise_tile::<V8, 1, P>(conv, x, out, p, co);
            co += 8;
        }
        for co in co..cout {
            for q in p..p + P {
                let xp = x.add(q * cin);
                let mut a = conv.bias[co];
                for ci in 0..cin {
                    a = (*xp.add(ci)).mul_add(conv.weights[ci * cout + co], a);
                }
                *out.add(q * cout + co) = conv.act.at(a, co);
            }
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

/// Pointwise: a product of the `pixels x cin` input and the `cin x cout` weights, in tiles of 6
/// pixels by up to 64 channels. The larger of the two operands is read once: pixel tiles outer
/// when the input is larger, channel blocks outer when the weights are (the 7 x 7 layers, whose
/// weights exceed the second-level cache).
#[inline(always)]
unsafe fn pointwise<L: Lanes>(conv: &Conv, x: &[f32], out: &mut [f32]) {
    let m = conv.in_hw.0 * conv.in_hw.1;
    let cout = conv.cout;
    let (x, out) = (x.as_ptr(), out.as_mut_ptr());
    // SAFETY (caller): the feature is present and the buffers hold the conv's sizes.
    unsafe {
        if cout <= m {
            let mut p = 0;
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
        // The last few channels one pixel at a time.
        for p in 0..m {
            let xp = x.add(p * conv.cin);
            for c in co..cout {
                let mut a = conv.bias[c];
                for ci in 0..conv.cin {
                    a = (*xp.add(ci)).mul_add(conv.weights[ci * cout + c], a);
                }
                *out.add(p * cout + c) = conv.act.at(a, c);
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
