//! The transfer functions H of System B's filters, on the uncentred DFT grid.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The shape of a low- or high-pass transfer function.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum FilterShape {
    /// 1 inside D <= D0, 0 outside.
    Ideal,
    /// 1 / (1 + (D/D0)^(2n)).
    Butterworth {
        /// The order n (at least 1).
        order: u32,
    },
    /// exp(-D^2 / (2 D0^2)).
    Gaussian,
}

impl FilterShape {
    /// The low-pass value at distance `d` from the origin, cutoff `d0`.
    fn low(self, d: f64, d0: f64) -> f64 {
        match self {
            FilterShape::Ideal => {
                if d <= d0 {
                    1.0
                } else {
                    0.0
                }
            }
            // powf, not powi: the exponent 2n may exceed i32; inf gives 0, never NaN.
            FilterShape::Butterworth { order } => 1.0 / (1.0 + (d / d0).powf(2.0 * order as f64)),
            FilterShape::Gaussian => (-(d * d) / (2.0 * d0 * d0)).exp(),
        }
    }
}

/// The frequency-domain filter applied to the zero-padded frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "pass", rename_all = "snake_case")]
pub enum FilterConfig {
    /// Keep frequencies within `cutoff` (D0, in DFT samples of the padded grid).
    Low {
        /// Ideal, Butterworth or Gaussian.
        shape: FilterShape,
        /// D0 > 0.
        cutoff: f64,
    },
    /// 1 - the low-pass of the same shape and cutoff.
    High {
        /// Ideal, Butterworth or Gaussian.
        shape: FilterShape,
        /// D0 > 0.
        cutoff: f64,
    },
    /// Zero discs of `radius` around each (u, v) centre and its mirror (-u, -v).
    Notch {
        /// (u, v) = (row frequency, column frequency) on the padded grid; wrapped, so -3 and P-3
        /// are the same.
        centres: Vec<[i64; 2]>,
        /// Disc radius > 0: a frequency at wrapped distance <= radius is removed.
        radius: f64,
    },
}

impl Default for FilterConfig {
    /// Gaussian low-pass, D0 = 35 (a quarter of 140, as the peer benchmark uses).
    fn default() -> Self {
        FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 35.0 }
    }
}

impl FilterConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        match self {
            FilterConfig::Low { shape, cutoff } | FilterConfig::High { shape, cutoff } => {
                if !(cutoff.is_finite() && *cutoff > 0.0) {
                    return Err(Error::config(format!(
                        "fourier filter: cutoff is {cutoff}, it must be a finite distance > 0 in DFT samples (35 suits 150x140 frames)"
                    )));
                }
                if let FilterShape::Butterworth { order: 0 } = shape {
                    return Err(Error::config(
                        "fourier filter: Butterworth order must be at least 1 (2 is usual)",
                    ));
                }
            }
            FilterConfig::Notch { centres, radius } => {
                if centres.is_empty() {
                    return Err(Error::config(
                        "fourier filter: a notch filter needs at least one [u, v] centre",
                    ));
                }
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(Error::config(format!(
                        "fourier filter: notch radius is {radius}, it must be a finite distance > 0 in DFT samples"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The transfer function H on the uncentred `p` x `q` grid, row-major (`h[u * q + v]`).
    /// Symmetric: H(u, v) = H(-u, -v), so a real image stays real.
    pub fn transfer(&self, p: usize, q: usize) -> Vec<f64> {
        // Signed frequency of index i on an n-point grid.
        let signed = |i: usize, n: usize| {
            if i <= n / 2 { i as f64 } else { i as f64 - n as f64 }
        };
        // Distance between indices on an n-point ring.
        let ring = |a: i64, b: i64, n: usize| {
            let d = (a - b).rem_euclid(n as i64);
            d.min(n as i64 - d) as f64
        };
        let mut h = vec![0.0; p * q];
        for u in 0..p {
            for v in 0..q {
                let (fu, fv) = (signed(u, p), signed(v, q));
                let d = (fu * fu + fv * fv).sqrt();
                h[u * q + v] = match self {
                    FilterConfig::Low { shape, cutoff } => shape.low(d, *cutoff),
                    FilterConfig::High { shape, cutoff } => 1.0 - shape.low(d, *cutoff),
                    FilterConfig::Notch { centres, radius } => {
                        let hit = centres.iter().any(|&[cu, cv]| {
                            [1, -1].iter().any(|&s| {
                                let du = ring(u as i64, s * cu, p);
                                let dv = ring(v as i64, s * cv, q);
                                (du * du + dv * dv).sqrt() <= *radius
                            })
                        });
                        if hit { 0.0 } else { 1.0 }
                    }
                };
            }
        }
        h
    }
}
