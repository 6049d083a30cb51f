//! The One Euro filter (Casiez, Roussel and Vogel, CHI 2012), the low-pass filter whose cutoff
//! rises with the signal's speed that MediaPipe itself uses to steady live landmarks: slow
//! movements are smoothed hard (jitter is what a still arm shows), fast ones followed closely
//! (lag is what a moving arm shows). Written here rather than taken from a crate: the crates that
//! offer it pull in nalgebra for twenty lines of arithmetic.
//!
//! This one filters a vector at once, with one cutoff from the speed of the whole vector, so that
//! the components of a direction are smoothed alike.

/// The filter's settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct OneEuroParams {
    /// Cutoff at rest (Hz): lower smooths a still arm more and lags more.
    pub min_cutoff_hz: f64,
    /// How fast the cutoff rises with speed (per unit of the signal a second).
    pub beta: f64,
    /// Cutoff of the speed estimate (Hz).
    pub d_cutoff_hz: f64,
}

impl OneEuroParams {
    /// No filtering: every value passes unchanged.
    pub const OFF: OneEuroParams =
        OneEuroParams { min_cutoff_hz: f64::INFINITY, beta: 0.0, d_cutoff_hz: 1.0 };

    /// The lag of a still-to-slow signal (s), the most the filter delays: a first-order low-pass
    /// at the rest cutoff delays by at most `1 / (2 pi fc)`.
    pub fn rest_lag_s(&self) -> f64 {
        if self.min_cutoff_hz.is_finite() { 1.0 / (std::f64::consts::TAU * self.min_cutoff_hz) } else { 0.0 }
    }
}

/// The smoothing factor of a first-order low-pass at `cutoff` for a step of `dt`.
fn alpha(cutoff: f64, dt: f64) -> f64 {
    if !cutoff.is_finite() {
        return 1.0;
    }
    let tau = 1.0 / (std::f64::consts::TAU * cutoff);
    1.0 / (1.0 + tau / dt)
}

/// The filter's state for a vector of `N` components.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OneEuro<const N: usize> {
    params: OneEuroParams,
    // Last time, filtered value and filtered speed.
    last: Option<(f64, [f64; N], [f64; N])>,
}

impl<const N: usize> OneEuro<N> {
    /// A filter that has seen nothing yet.
    pub fn new(params: OneEuroParams) -> Self {
        OneEuro { params, last: None }
    }

    /// Forgets the past: the next value passes unchanged.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Filters `x` taken at `t` (s); a time that does not advance returns the last value.
    pub fn filter(&mut self, t: f64, x: [f64; N]) -> [f64; N] {
        let Some((t0, prev, dprev)) = self.last else {
            self.last = Some((t, x, [0.0; N]));
            return x;
        };
        let dt = t - t0;
        if dt.is_nan() || dt <= 0.0 {
            return prev;
        }
        let p = &self.params;
        let ad = alpha(p.d_cutoff_hz, dt);
        let d: [f64; N] = std::array::from_fn(|i| dprev[i] + ad * ((x[i] - prev[i]) / dt - dprev[i]));
        let speed = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let a = alpha(p.min_cutoff_hz + p.beta * speed, dt);
        let y: [f64; N] = std::array::from_fn(|i| prev[i] + a * (x[i] - prev[i]));
        self.last = Some((t, y, d));
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_passes_and_a_step_is_followed_faster_with_a_higher_beta() {
        let p = OneEuroParams { min_cutoff_hz: 1.0, beta: 0.0, d_cutoff_hz: 1.0 };
        let mut f = OneEuro::<1>::new(p);
        for k in 0..10 {
            assert_eq!(f.filter(k as f64 / 30.0, [2.0]), [2.0]);
        }
        let step = |beta: f64| {
            let mut f = OneEuro::<1>::new(OneEuroParams { beta, ..p });
            f.filter(0.0, [0.0]);
            (1..=5).map(|k| f.filter(k as f64 / 30.0, [1.0])[0]).last().unwrap()
        };
        let (slow, fast) = (step(0.0), step(5.0));
        assert!(slow > 0.0 && slow < fast && fast <= 1.0, "{slow} {fast}");
        // First order at 1 Hz, 30 Hz steps: 1 - (1 - alpha)^5.
        let a = alpha(1.0, 1.0 / 30.0);
        assert!((slow - (1.0 - (1.0 - a).powi(5))).abs() < 1e-12);
    }

    #[test]
    fn off_passes_everything_and_time_that_stands_still_changes_nothing() {
        let mut f = OneEuro::<2>::new(OneEuroParams::OFF);
        f.filter(0.0, [0.0, 0.0]);
        assert_eq!(f.filter(0.1, [3.0, -1.0]), [3.0, -1.0]);
        assert_eq!(f.filter(0.1, [9.0, 9.0]), [3.0, -1.0]);
        assert_eq!(OneEuroParams::OFF.rest_lag_s(), 0.0);
    }
}
