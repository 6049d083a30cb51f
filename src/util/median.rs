//! The one median of byte images (frames, backgrounds): per value, over several frames, each
//! frame optionally registered by a translation. Below the tracker's registered background and
//! preprocessing's static background, so that both take the same median.
//!
//! The rule for an even count: the median of `k` samples is the `k / 2`-th smallest (0-based),
//! the upper of the two middle values. It is a value some frame showed (an average of two
//! middles would be a colour no frame had), and the sorting network reads it off directly.
//! (Measurements' medians, [`super::stats::median`], average the two middles; they are numbers,
//! not pixels.)

/// Values per block of the median's sorting network: the block's samples of every frame (32 x 256
/// bytes for 32 frames) stay in L1 while all comparators run over them.
const MEDIAN_BLOCK: usize = 256;
/// Most frames whose median goes through the sorting network.
const NETWORK_MAX: usize = 96;

/// Per-pixel, per-channel median of `frames` (each `w * h * channels` bytes), every frame `i`
/// registered by `shifts[i]`: frame pixel `(x, y)` shows background pixel `(x - dx, y - dy)`.
/// Background pixels that no shifted frame covers take the unshifted median.
///
/// The median of `k` covered samples is the `k / 2`-th smallest (0-based). It is found by a
/// sorting network run on all values at once (plain min/max over byte slices, which the compiler
/// vectorises) instead of a selection per value: a sample a frame does not cover is 0, so after
/// sorting it sits below the covered ones and the median is at rank `m - k + k / 2`.
pub(crate) fn median_background(
    frames: &[&[u8]],
    shifts: &[(i32, i32)],
    w: usize,
    h: usize,
    channels: usize,
) -> Vec<u8> {
    let m = frames.len();
    let n = w * h * channels;
    if m == 0 {
        return vec![0; n];
    }
    if m > NETWORK_MAX {
        return median_by_selection(frames, shifts, w, h, channels);
    }
    // Plane j holds frame j's sample of every background value.
    let mut planes = vec![0u8; m * n];
    let mut count = vec![0u32; w * h];
    for ((f, &(dx, dy)), plane) in frames.iter().zip(shifts).zip(planes.chunks_exact_mut(n)) {
        let (x0, x1) = covered(dx, w);
        if x0 >= x1 {
            continue;
        }
        for y in 0..h {
            let sy = y as i32 + dy;
            if sy < 0 || sy >= h as i32 {
                continue;
            }
            let src = (sy as usize * w + (x0 as i32 + dx) as usize) * channels;
            let dst = (y * w + x0) * channels;
            let len = (x1 - x0) * channels;
            plane[dst..dst + len].copy_from_slice(&f[src..src + len]);
            count[y * w + x0..y * w + x1].iter_mut().for_each(|c| *c += 1);
        }
    }
    let network = sorting_network(m);
    for start in (0..n).step_by(MEDIAN_BLOCK) {
        let len = MEDIAN_BLOCK.min(n - start);
        for &(a, b) in &network {
            // a < b: split so that both planes' blocks can be borrowed at once.
            let (lo, hi) = planes.split_at_mut(b * n);
            let pa = &mut lo[a * n + start..a * n + start + len];
            let pb = &mut hi[start..start + len];
            for (x, y) in pa.iter_mut().zip(pb.iter_mut()) {
                let (u, v) = (*x, *y);
                *x = u.min(v);
                *y = u.max(v);
            }
        }
    }
    (0..n)
        .map(|i| match count[i / channels] as usize {
            0 => unshifted_median(frames, i),
            k => planes[(m - k + k / 2) * n + i],
        })
        .collect()
}

/// The columns `x0..x1` of the background that a frame shifted by `dx` covers.
fn covered(dx: i32, w: usize) -> (usize, usize) {
    ((-dx).max(0) as usize, (w as i32 - dx).clamp(0, w as i32) as usize)
}

/// The median of every frame's value `i`, unshifted.
fn unshifted_median(frames: &[&[u8]], i: usize) -> u8 {
    let mut v: Vec<u8> = frames.iter().map(|f| f[i]).collect();
    let mid = v.len() / 2;
    *v.select_nth_unstable(mid).1
}

/// [`median_background`] by a selection per value, for many frames (where a sorting network's
/// `m log^2 m` comparators cost more than selections).
fn median_by_selection(
    frames: &[&[u8]],
    shifts: &[(i32, i32)],
    w: usize,
    h: usize,
    channels: usize,
) -> Vec<u8> {
    let m = frames.len();
    // Every background value's samples side by side.
    let mut vals = vec![0u8; w * h * channels * m];
    let mut count = vec![0usize; w * h];
    for (f, &(dx, dy)) in frames.iter().zip(shifts) {
        let (x0, x1) = covered(dx, w);
        for y in 0..h {
            let sy = y as i32 + dy;
            if sy < 0 || sy >= h as i32 {
                continue;
            }
            for x in x0..x1 {
                let p = y * w + x;
                let src = (sy as usize * w + (x as i32 + dx) as usize) * channels;
                for c in 0..channels {
                    vals[(p * channels + c) * m + count[p]] = f[src + c];
                }
                count[p] += 1;
            }
        }
    }
    (0..w * h * channels)
        .map(|i| match count[i / channels] {
            0 => unshifted_median(frames, i),
            k => *vals[i * m..i * m + k].select_nth_unstable(k / 2).1,
        })
        .collect()
}

/// Comparators `(a, b)`, `a < b`, of Batcher's odd-even merge sort for `n` values: after every
/// `(a, b)` in order puts the smaller value at `a`, the values are sorted. Built for the next
/// power of two; comparators reaching past `n` are dropped (as if the missing values were
/// larger than all others, which such a comparator would leave in place).
fn sorting_network(n: usize) -> Vec<(usize, usize)> {
    let size = n.next_power_of_two();
    let mut out = Vec::new();
    let mut p = 1;
    while p < size {
        let mut k = p;
        while k >= 1 {
            let mut j = k % p;
            while j + k < size {
                for i in 0..k.min(size - j - k) {
                    let (a, b) = (i + j, i + j + k);
                    if a / (2 * p) == b / (2 * p) && b < n {
                        out.push((a, b));
                    }
                }
                j += 2 * k;
            }
            k /= 2;
        }
        p *= 2;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorting_networks_sort() {
        // The 0-1 principle: a network that sorts every 0/1 input sorts everything.
        for n in 1..=14 {
            let net = sorting_network(n);
            for bits in 0u32..1 << n {
                let mut v: Vec<u32> = (0..n).map(|i| (bits >> i) & 1).collect();
                for &(a, b) in &net {
                    if v[a] > v[b] {
                        v.swap(a, b);
                    }
                }
                assert!(v.windows(2).all(|p| p[0] <= p[1]), "n {n} input {bits:b}");
            }
        }
        // Larger sizes on pseudo-random inputs.
        let mut seed = 12345u64;
        for n in [15, 17, 30, 32, 33, 64, 100] {
            let net = sorting_network(n);
            for _ in 0..200 {
                let mut v: Vec<u64> = (0..n)
                    .map(|_| {
                        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                        seed >> 58
                    })
                    .collect();
                let mut want = v.clone();
                want.sort();
                for &(a, b) in &net {
                    if v[a] > v[b] {
                        v.swap(a, b);
                    }
                }
                assert_eq!(v, want, "n {n}");
            }
        }
    }

    #[test]
    fn median_matches_a_selection() {
        // Against the plain definition, with shifts that leave some values covered by few frames
        // and some by none.
        let (w, h, c) = (7, 5, 3);
        let mut seed = 99u64;
        let mut byte = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 56) as u8
        };
        for m in [1, 2, 3, 8, 31, 97] {
            let frames: Vec<Vec<u8>> = (0..m).map(|_| (0..w * h * c).map(|_| byte()).collect()).collect();
            let shifts: Vec<(i32, i32)> =
                (0..m).map(|i: i32| ((i % 5) - 2 + 3 * (i % 2), (i % 3) - 1)).collect();
            let refs: Vec<&[u8]> = frames.iter().map(|f| f.as_slice()).collect();
            let got = median_background(&refs, &shifts, w, h, c);
            assert_eq!(got, median_by_selection(&refs, &shifts, w, h, c));
            for y in 0..h as i32 {
                for x in 0..w as i32 {
                    for ch in 0..c {
                        let i = ((y * w as i32 + x) as usize) * c + ch;
                        let mut v: Vec<u8> = refs
                            .iter()
                            .zip(&shifts)
                            .filter_map(|(f, &(dx, dy))| {
                                let (sx, sy) = (x + dx, y + dy);
                                (sx >= 0 && sy >= 0 && sx < w as i32 && sy < h as i32)
                                    .then(|| f[(sy as usize * w + sx as usize) * c + ch])
                            })
                            .collect();
                        if v.is_empty() {
                            v = refs.iter().map(|f| f[i]).collect();
                        }
                        let k = v.len();
                        assert_eq!(got[i], *v.select_nth_unstable(k / 2).1, "m {m} at {x},{y},{ch}");
                    }
                }
            }
        }
    }

    #[test]
    fn median_ignores_a_minority() {
        let a = [10u8, 10, 10, 10];
        let b = [200u8, 10, 10, 10];
        let frames: Vec<&[u8]> = vec![&a, &a, &b];
        let bg = median_background(&frames, &[(0, 0); 3], 2, 2, 1);
        assert_eq!(bg, vec![10; 4]);
        // A frame shifted right by one shows background pixel 0 at its pixel 1.
        let s = [0u8, 50, 0, 60];
        let bg = median_background(&[&s], &[(1, 0)], 2, 2, 1);
        // Background column 1 is seen by no shifted frame: it keeps the unshifted value.
        assert_eq!(bg, vec![50, 50, 60, 60]);
    }
}
