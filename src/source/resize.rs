//! Image resizing in Rust, for frames that do not come through ffmpeg (image folders, frames in
//! memory).
//!
//! The filter matches ffmpeg's `flags=area` closely: when shrinking an axis, each output pixel is
//! the mean of the source pixels its footprint covers, weighted by the covered fraction (a box
//! filter, which does not alias the way point sampling does); when enlarging an axis it is linear
//! interpolation between the two nearest source centres. Separable: the vertical pass first, then
//! the horizontal one.

/// Taps of one axis: for output `o`, source pixels `start[o] .. start[o] + len[o]` with weights
/// `weights[offset[o] ..]`, which sum to 1.
#[derive(Clone, Debug)]
struct Axis {
    start: Vec<usize>,
    len: Vec<usize>,
    offset: Vec<usize>,
    weights: Vec<f32>,
}

impl Axis {
    fn new(src: usize, dst: usize) -> Axis {
        let mut axis = Axis {
            start: Vec::with_capacity(dst),
            len: Vec::with_capacity(dst),
            offset: Vec::new(),
            weights: Vec::new(),
        };
        let scale = src as f64 / dst as f64;
        for o in 0..dst {
            axis.offset.push(axis.weights.len());
            if scale >= 1.0 {
                let lo = o as f64 * scale;
                let hi = ((o + 1) as f64 * scale).min(src as f64);
                let first = lo.floor() as usize;
                let last = (hi.ceil() as usize).clamp(first + 1, src);
                axis.start.push(first);
                axis.len.push(last - first);
                for j in first..last {
                    let covered = (hi.min((j + 1) as f64) - lo.max(j as f64)).max(0.0);
                    axis.weights.push((covered / scale) as f32);
                }
            } else {
                // Pixel centres at +0.5: the output and source grids span the same extent.
                let c = ((o as f64 + 0.5) * scale - 0.5).clamp(0.0, (src - 1) as f64);
                let j = (c.floor() as usize).min(src - 1);
                let f = c - j as f64;
                if j + 1 < src && f > 0.0 {
                    axis.start.push(j);
                    axis.len.push(2);
                    axis.weights.extend([(1.0 - f) as f32, f as f32]);
                } else {
                    axis.start.push(j);
                    axis.len.push(1);
                    axis.weights.push(1.0);
                }
            }
        }
        axis
    }
}

/// Resizes frames of one size to another, with its weight tables and scratch buffer made once.
#[derive(Clone, Debug)]
pub struct Resizer {
    src: (usize, usize),
    dst: (usize, usize),
    channels: usize,
    x: Axis,
    y: Axis,
    // One output row's column sums (source width x channels), before the horizontal pass.
    acc: Vec<f32>,
    // Both axes shrink by this power of two exactly: the mean of each block, in integers.
    block: Option<usize>,
    block_acc: Vec<u16>,
}

impl Resizer {
    /// A resizer from `src` `(width, height)` to `dst`, for `channels` interleaved bytes per
    /// pixel. All sizes must be at least 1 (callers validate them first).
    pub fn new(src: (usize, usize), dst: (usize, usize), channels: usize) -> Resizer {
        assert!(
            src.0 > 0 && src.1 > 0 && dst.0 > 0 && dst.1 > 0 && channels > 0,
            "Resizer sizes must be positive"
        );
        Resizer {
            src,
            dst,
            channels,
            x: Axis::new(src.0, dst.0),
            y: Axis::new(src.1, dst.1),
            acc: vec![0.0; src.0 * channels],
            block: block_factor(src, dst),
            block_acc: vec![0; src.0 * channels],
        }
    }

    /// Source `(width, height)` this resizer was made for.
    pub fn src(&self) -> (usize, usize) {
        self.src
    }

    /// Output `(width, height)`.
    pub fn dst(&self) -> (usize, usize) {
        self.dst
    }

    /// Bytes per pixel.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Resizes `src` (row-major, `channels` bytes a pixel, the source size) into `dst` (the output
    /// size). Equal sizes copy.
    pub fn resize(&mut self, src: &[u8], dst: &mut [u8]) {
        let c = self.channels;
        let (sw, sh) = self.src;
        let (dw, dh) = self.dst;
        assert_eq!(src.len(), sw * sh * c, "Resizer: source buffer does not match its size");
        assert_eq!(dst.len(), dw * dh * c, "Resizer: output buffer does not match its size");
        if self.src == self.dst {
            dst.copy_from_slice(src);
            return;
        }
        if let Some(k) = self.block {
            self.blocks(k, src, dst);
            return;
        }
        // The vertical pass first, over whole source rows (contiguous, so the loop is
        // vectorised), then the horizontal one over the few output rows only: a 640x480 frame
        // shrunk to 160 wide took 3.5-5.5 ms the other way round, 1 ms this way.
        let stride = sw * c;
        for (o, out) in dst.chunks_exact_mut(dw * c).enumerate() {
            let (s, n, off) = (self.y.start[o], self.y.len[o], self.y.offset[o]);
            self.acc.fill(0.0);
            for (k, &w) in self.y.weights[off..off + n].iter().enumerate() {
                let row = &src[(s + k) * stride..(s + k + 1) * stride];
                for (acc, &v) in self.acc.iter_mut().zip(row) {
                    *acc += v as f32 * w;
                }
            }
            // The pixel size as a constant where it is a common one, so that the loop over a
            // pixel's bytes unrolls.
            match c {
                1 => horizontal::<1>(&self.x, &self.acc, out),
                3 => horizontal::<3>(&self.x, &self.acc, out),
                4 => horizontal::<4>(&self.x, &self.acc, out),
                _ => horizontal_any(&self.x, c, &self.acc, out),
            }
        }
    }
}

impl Resizer {
    /// Shrinks by `k` (a power of two, dividing both sides) on both axes: each output byte is
    /// its k x k block's sum, rounded, over k², in integers (the weights, 1/k, are exact in
    /// `f32`, so the general path gives the same bytes, at 0.38-0.40 ms for a 640x480 frame
    /// shrunk to 160x120 against 0.15-0.18).
    fn blocks(&mut self, k: usize, src: &[u8], dst: &mut [u8]) {
        let c = self.channels;
        let stride = self.src.0 * c;
        let shift = 2 * k.trailing_zeros();
        let half = 1u32 << (shift - 1);
        for (o, out) in dst.chunks_exact_mut(self.dst.0 * c).enumerate() {
            let rows = &src[o * k * stride..(o + 1) * k * stride];
            for (a, &v) in self.block_acc.iter_mut().zip(&rows[..stride]) {
                *a = u16::from(v);
            }
            for row in rows.chunks_exact(stride).skip(1) {
                for (a, &v) in self.block_acc.iter_mut().zip(row) {
                    *a += u16::from(v);
                }
            }
            // The common pixel size and factor as constants, so that the sums unroll.
            match (c, k) {
                (3, 4) => block_row::<3, 4>(&self.block_acc, out, half, shift),
                (3, 2) => block_row::<3, 2>(&self.block_acc, out, half, shift),
                _ => {
                    for (px, cols) in out.chunks_exact_mut(c).zip(self.block_acc.chunks_exact(k * c)) {
                        for (ch, p) in px.iter_mut().enumerate() {
                            let sum: u32 = cols[ch..].iter().step_by(c).map(|&v| u32::from(v)).sum();
                            *p = ((sum + half) >> shift) as u8;
                        }
                    }
                }
            }
        }
    }
}

/// One output row of [`Resizer::blocks`] from its column sums, for pixels of `C` bytes and
/// blocks of `K`.
fn block_row<const C: usize, const K: usize>(sums: &[u16], out: &mut [u8], half: u32, shift: u32) {
    for (px, cols) in out.chunks_exact_mut(C).zip(sums.chunks_exact(K * C)) {
        let mut acc = [0u32; C];
        for tap in cols.chunks_exact(C) {
            for (a, &v) in acc.iter_mut().zip(tap) {
                *a += u32::from(v);
            }
        }
        for (p, a) in px.iter_mut().zip(acc) {
            *p = ((a + half) >> shift) as u8;
        }
    }
}

/// The power of two (2 to 16, so that a block's sum fits in `u16`) by which `src` shrinks to
/// `dst` exactly on both axes, if there is one.
fn block_factor(src: (usize, usize), dst: (usize, usize)) -> Option<usize> {
    let k = src.0 / dst.0.max(1);
    let exact = dst.0 * k == src.0 && dst.1 * k == src.1;
    (exact && k.is_power_of_two() && (2..=16).contains(&k)).then_some(k)
}

/// One output row of pixels of `C` bytes from a row of column sums, rounded to bytes.
fn horizontal<const C: usize>(x: &Axis, row: &[f32], out: &mut [u8]) {
    for (o, px) in out.chunks_exact_mut(C).enumerate() {
        let (s, n, off) = (x.start[o], x.len[o], x.offset[o]);
        let mut acc = [0.0f32; C];
        for (tap, &w) in row[s * C..(s + n) * C].chunks_exact(C).zip(&x.weights[off..off + n]) {
            for (a, &v) in acc.iter_mut().zip(tap) {
                *a += v * w;
            }
        }
        for (p, a) in px.iter_mut().zip(acc) {
            *p = (a + 0.5).clamp(0.0, 255.0) as u8;
        }
    }
}

/// [`horizontal`] for pixels of any size `c`.
fn horizontal_any(x: &Axis, c: usize, row: &[f32], out: &mut [u8]) {
    for (o, px) in out.chunks_exact_mut(c).enumerate() {
        let (s, n, off) = (x.start[o], x.len[o], x.offset[o]);
        for (ch, p) in px.iter_mut().enumerate() {
            let mut a = 0.0f32;
            for (k, &w) in x.weights[off..off + n].iter().enumerate() {
                a += row[(s + k) * c + ch] * w;
            }
            *p = (a + 0.5).clamp(0.0, 255.0) as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halving_is_the_mean_of_2x2_blocks() {
        let src: Vec<u8> = (0..16).map(|v| v * 10).collect();
        let mut r = Resizer::new((4, 4), (2, 2), 1);
        let mut out = vec![0; 4];
        r.resize(&src, &mut out);
        // Block means of [0,10,40,50], [20,30,60,70], ...
        assert_eq!(out, vec![25, 45, 105, 125]);
    }

    #[test]
    fn fractional_footprint_weights_cover_partial_pixels() {
        // 3 -> 2: output 0 covers pixel 0 and half of pixel 1.
        let mut r = Resizer::new((3, 1), (2, 1), 1);
        let mut out = vec![0; 2];
        r.resize(&[0, 90, 180], &mut out);
        assert_eq!(out, vec![30, 150]);
    }

    #[test]
    fn flat_images_stay_flat_in_every_direction() {
        for &(src, dst) in &[((640, 480), (150, 140)), ((7, 5), (20, 13)), ((1, 1), (3, 2)), ((5, 9), (5, 9))]
        {
            let mut r = Resizer::new(src, dst, 3);
            let data = vec![200u8; src.0 * src.1 * 3];
            let mut out = vec![0; dst.0 * dst.1 * 3];
            r.resize(&data, &mut out);
            assert!(out.iter().all(|&v| v == 200), "{src:?} -> {dst:?}");
        }
    }

    #[test]
    fn every_pixel_size_resizes_each_channel_alike() {
        // 1, 3 and 4 bytes a pixel take the unrolled loops, 2 and 5 the general one: each
        // channel must come out as that channel resized alone.
        let (src, dst) = ((13, 9), (5, 4));
        let plane: Vec<u8> = (0..src.0 * src.1).map(|i| (i * 37 % 251) as u8).collect();
        let mut alone = vec![0; dst.0 * dst.1];
        Resizer::new(src, dst, 1).resize(&plane, &mut alone);
        for c in 1..=5 {
            let data: Vec<u8> = plane.iter().flat_map(|&v| std::iter::repeat_n(v, c)).collect();
            let mut out = vec![0; dst.0 * dst.1 * c];
            Resizer::new(src, dst, c).resize(&data, &mut out);
            for (i, px) in out.chunks_exact(c).enumerate() {
                assert!(px.iter().all(|&v| v == alone[i]), "{c} bytes a pixel, pixel {i}: {px:?}");
            }
        }
    }

    #[test]
    fn shrinking_by_a_power_of_two_gives_the_general_paths_bytes() {
        // The block path against the weighted one (forced by clearing `block`), on noise.
        for (src, dst, c) in [((640, 480), (160, 120), 3), ((16, 8), (8, 4), 1), ((64, 32), (4, 2), 4)] {
            let data: Vec<u8> = (0..src.0 * src.1 * c).map(|i| (i * 7919 % 256) as u8).collect();
            let mut fast = Resizer::new(src, dst, c);
            assert!(fast.block.is_some(), "{src:?} -> {dst:?}");
            let mut slow = fast.clone();
            slow.block = None;
            let (mut a, mut b) = (vec![0; dst.0 * dst.1 * c], vec![0; dst.0 * dst.1 * c]);
            fast.resize(&data, &mut a);
            slow.resize(&data, &mut b);
            assert_eq!(a, b, "{src:?} -> {dst:?}");
        }
        assert_eq!(block_factor((640, 480), (320, 240)), Some(2));
        assert_eq!(block_factor((640, 480), (213, 160)), None, "3 is no power of two");
        assert_eq!(block_factor((640, 480), (160, 121)), None, "not the same factor");
        assert_eq!(block_factor((640, 480), (20, 15)), None, "32x32 blocks overflow u16");
    }

    #[test]
    fn enlarging_interpolates_linearly() {
        let mut r = Resizer::new((2, 1), (4, 1), 1);
        let mut out = vec![0; 4];
        r.resize(&[0, 100], &mut out);
        // Centres at 0.25 and 0.75 of the way map to source positions -0.25, 0.25, 0.75, 1.25.
        assert_eq!(out, vec![0, 25, 75, 100]);
    }
}
