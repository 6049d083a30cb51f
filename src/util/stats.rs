//! Order statistics of measurements: the one median, quantile and median-with-95th-percentile of
//! the crate (the tracker's tip width, evaluation timings, the report's tables, benchmarks).
//!
//! The three keep their own conventions on purpose: [`median`] is the plain middle (mean of the
//! two middle values), [`quantile`] interpolates like NumPy's default, and [`median_p95`] takes
//! the 95th percentile by nearest rank, as the report has always printed it.

/// Median of `v` (sorted in place): the middle value, or the mean of the two middle values for an
/// even count; 0 for an empty slice. NaN-free input assumed (NaNs sort last by `total_cmp`).
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    middle(v)
}

/// The median of a sorted, non-empty slice.
fn middle(s: &[f64]) -> f64 {
    let n = s.len();
    if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) }
}

/// The finite values of `v`, sorted.
fn sorted_finite(v: &[f64]) -> Vec<f64> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(|a, b| a.total_cmp(b));
    s
}

/// The `q`-quantile (0..=1) of the finite values of `values` by linear interpolation (NumPy's
/// default); 0 when none is finite.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let v = sorted_finite(values);
    if v.is_empty() {
        return 0.0;
    }
    let pos = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// Median and 95th percentile (nearest rank) of the finite values of `v`; `None` when none is.
pub fn median_p95(v: &[f64]) -> Option<(f64, f64)> {
    let s = sorted_finite(v);
    if s.is_empty() {
        return None;
    }
    let n = s.len();
    let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n);
    Some((middle(&s), s[rank - 1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_of_odd_even_and_empty() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&mut []), 0.0);
    }

    #[test]
    fn quantiles_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert!((quantile(&v, 0.95) - 3.85).abs() < 1e-12);
        assert_eq!(quantile(&[], 0.5), 0.0);
    }

    #[test]
    fn median_and_p95_skip_non_finite_values() {
        assert_eq!(median_p95(&[f64::NAN, f64::INFINITY]), None);
        let v: Vec<f64> = (1..=20).map(f64::from).chain([f64::NAN]).collect();
        assert_eq!(median_p95(&v), Some((10.5, 19.0)));
        assert_eq!(median_p95(&[4.0]), Some((4.0, 4.0)));
    }
}
