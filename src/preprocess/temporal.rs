//! Temporal resampling: which of the decoded frames a gesture keeps.
//!
//! The convention (DESIGN.md) is N frames at indices `round(i * (F - 1) / (N - 1))`, i = 0..N-1,
//! of F decoded: the first and the last frame always, equally spaced in between. [`sample_indices`]
//! computes it in exact integer arithmetic (ties, which need an even N - 1, round up), so no
//! floating-point error can move an index.
//!
//! A live stream has no F until it ends. [`DecimatingBuffer`] then keeps a bounded, evenly strided
//! subset while the stream runs: every frame until it is full, then every second one, every
//! fourth, and so on; N frames chosen from it at the end are uniform over the stream to within
//! one stride, not exactly at the indices above.

use crate::frame::Frame;

/// The N frame indices sampled from F decoded frames: `round(i * (F - 1) / (N - 1))`.
///
/// - `n == 1` gives `[0]` (the i = 0 term of the formula; the 0/0 is taken as 0).
/// - `f < n` repeats frames (still nondecreasing, first 0, last `f - 1`).
/// - `f == 0` or `n == 0` gives an empty list; callers report a video with no frames.
pub fn sample_indices(f: usize, n: usize) -> Vec<usize> {
    if f == 0 || n == 0 {
        return Vec::new();
    }
    if n == 1 {
        return vec![0];
    }
    let (span, steps) = ((f - 1) as u128, (n - 1) as u128);
    // round(a / b) = floor((2a + b) / 2b) for nonnegative a, b > 0.
    (0..n as u128).map(|i| ((2 * i * span + steps) / (2 * steps)) as usize).collect()
}

/// A bounded buffer that keeps an evenly strided subset of a stream of unknown length.
///
/// It holds at most `capacity` frames (at least 2); when full it drops every second kept frame
/// and doubles its stride. Frames are read straight into [`slot`](Self::slot), so no frame is
/// copied and no buffer is allocated once the buffer has filled.
pub struct DecimatingBuffer<F: Frame> {
    kept: Vec<F>,
    spare: Vec<F>,
    pending: Option<F>,
    size: (usize, usize),
    capacity: usize,
    stride: usize,
    seen: usize,
}

impl<F: Frame> DecimatingBuffer<F> {
    /// An empty buffer for frames of `size`, holding at most `capacity` of them (raised to 2).
    pub fn new(size: (usize, usize), capacity: usize) -> Self {
        DecimatingBuffer {
            kept: Vec::new(),
            spare: Vec::new(),
            pending: None,
            size,
            capacity: capacity.max(2),
            stride: 1,
            seen: 0,
        }
    }

    /// `true` when the next frame of the stream is one to keep: read it into [`slot`](Self::slot)
    /// and [`commit`](Self::commit); otherwise skip it and call [`skipped`](Self::skipped).
    pub fn wants_next(&self) -> bool {
        self.seen.is_multiple_of(self.stride)
    }

    /// The buffer the next kept frame is read into.
    pub fn slot(&mut self) -> &mut F {
        let size = self.size;
        let spare = &mut self.spare;
        self.pending.get_or_insert_with(|| spare.pop().unwrap_or_else(|| F::blank(size.0, size.1)))
    }

    /// Keeps the frame just read into [`slot`](Self::slot).
    pub fn commit(&mut self) {
        if let Some(frame) = self.pending.take() {
            self.kept.push(frame);
        }
        self.seen += 1;
        if self.kept.len() >= self.capacity {
            let old = std::mem::take(&mut self.kept);
            for (i, frame) in old.into_iter().enumerate() {
                if i % 2 == 0 { self.kept.push(frame) } else { self.spare.push(frame) }
            }
            self.stride *= 2;
        }
    }

    /// Counts a frame of the stream that was not kept.
    pub fn skipped(&mut self) {
        self.seen += 1;
    }

    /// Frames of the stream seen so far.
    pub fn seen(&self) -> usize {
        self.seen
    }

    /// `true` once the buffer has had to drop frames (the result is then approximate).
    pub fn is_decimated(&self) -> bool {
        self.stride > 1
    }

    /// Frames kept so far.
    pub fn kept(&self) -> usize {
        self.kept.len()
    }

    /// Chooses `n` frames: exactly [`sample_indices`]`(seen, n)` when nothing was dropped,
    /// otherwise `sample_indices` over the kept frames (stream indices multiples of the stride).
    /// Returns the frames and their indices in the stream; empty if the stream had no frames.
    pub fn finish(self, n: usize) -> (Vec<F>, Vec<usize>) {
        let picks = sample_indices(self.kept.len(), n);
        let indices = picks.iter().map(|&k| k * self.stride).collect();
        (pick(self.kept, &picks), indices)
    }
}

/// Takes `picks` (nondecreasing, in range) out of `frames`, moving a frame for its last use and
/// cloning it only when it repeats.
pub(crate) fn pick<F: Clone>(frames: Vec<F>, picks: &[usize]) -> Vec<F> {
    let mut slots: Vec<Option<F>> = frames.into_iter().map(Some).collect();
    let mut out = Vec::with_capacity(picks.len());
    for (k, &p) in picks.iter().enumerate() {
        let last_use = picks.get(k + 1) != Some(&p);
        let frame = if last_use { slots[p].take() } else { slots[p].clone() };
        if let Some(frame) = frame {
            out.push(frame);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::GrayFrame;

    #[test]
    fn hundred_to_thirty_matches_the_closed_form() {
        let got = sample_indices(100, 30);
        let want: Vec<usize> = (0..30).map(|i| (i as f64 * 99.0 / 29.0).round() as usize).collect();
        assert_eq!(got, want);
        assert_eq!(&got[..5], &[0, 3, 7, 10, 14]);
        assert_eq!(*got.last().unwrap(), 99);
    }

    #[test]
    fn equal_counts_are_the_identity() {
        assert_eq!(sample_indices(30, 30), (0..30).collect::<Vec<_>>());
    }

    #[test]
    fn fewer_frames_repeat() {
        assert_eq!(sample_indices(3, 5), vec![0, 1, 1, 2, 2]);
        assert_eq!(sample_indices(1, 4), vec![0, 0, 0, 0]);
    }

    #[test]
    fn edge_cases() {
        assert_eq!(sample_indices(50, 1), vec![0]);
        assert_eq!(sample_indices(0, 30), Vec::<usize>::new());
        assert_eq!(sample_indices(10, 0), Vec::<usize>::new());
        // A tie rounds up: 1 * 5 / 2 = 2.5 -> 3.
        assert_eq!(sample_indices(6, 3), vec![0, 3, 5]);
    }

    fn run(total: usize, capacity: usize, n: usize) -> (Vec<u8>, Vec<usize>, bool) {
        let mut buf: DecimatingBuffer<GrayFrame> = DecimatingBuffer::new((1, 1), capacity);
        for i in 0..total {
            if buf.wants_next() {
                buf.slot().data[0] = i as u8;
                buf.commit();
            } else {
                buf.skipped();
            }
            assert!(buf.kept() < capacity.max(2));
        }
        assert_eq!(buf.seen(), total);
        let decimated = buf.is_decimated();
        let (frames, idx) = buf.finish(n);
        (frames.iter().map(|f| f.data[0]).collect(), idx, decimated)
    }

    #[test]
    fn short_streams_are_sampled_exactly() {
        let (values, idx, decimated) = run(50, 64, 10);
        assert!(!decimated);
        assert_eq!(idx, sample_indices(50, 10));
        assert_eq!(values, idx.iter().map(|&i| i as u8).collect::<Vec<_>>());
    }

    #[test]
    fn long_streams_stay_bounded_and_near_uniform() {
        let (values, idx, decimated) = run(250, 20, 10);
        assert!(decimated);
        assert_eq!(values, idx.iter().map(|&i| i as u8).collect::<Vec<_>>());
        let exact = sample_indices(250, 10);
        // Within one stride (16 here) of the exact indices.
        for (a, b) in idx.iter().zip(&exact) {
            assert!(a.abs_diff(*b) <= 16, "{idx:?} vs {exact:?}");
        }
    }

    #[test]
    fn pick_moves_and_clones() {
        let v = vec![10, 20, 30];
        assert_eq!(pick(v, &[0, 1, 1, 2, 2]), vec![10, 20, 20, 30, 30]);
    }
}
