//! Temporal resampling: which of the decoded frames a gesture keeps.
//!
//! The convention (DESIGN.md) is N frames at indices `round(i * (F - 1) / (N - 1))`, i = 0..N-1,
//! of F decoded: the first and the last frame always, equally spaced in between. [`sample_indices`]
//! computes it in exact integer arithmetic (ties, which need an even N - 1, round up), so no
//! floating-point error can move an index.
//!
//! A live stream has no F until it ends; the source stage then keeps an evenly strided subset
//! while the stream runs and these indices are taken among it
//! (`crate::source::sampled::DecimatingBuffer`), uniform over the stream to within one stride.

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
