//! The Gaussian of a gesture: the mean and covariance of its frames (System A's gesture model),
//! regularised so that it has a Cholesky factor, and the small dense linear algebra that the
//! Bhattacharyya distance needs (packed Cholesky, log-determinant, triangular solve).
//!
//! Covariances are stored as the packed lower triangle, row by row: entry (i, j), j <= i, is at
//! `i * (i + 1) / 2 + j`. Rows of the factor are then contiguous, which keeps the inner products of
//! the factorisation on plain slices.
//!
//! Orientation histograms make raw covariances singular (the bins of a frame sum to 1, and a bin
//! that never votes has zero variance), so every fitted Gaussian is regularised ([`Regularisation`]).
//! If the regularised matrix still has no Cholesky factor (rounding on a nearly singular matrix),
//! a ridge of growing size is added until it has; only non-finite input can make a fit fail.

use serde::{Deserialize, Serialize};

use crate::sequence::Sequence;
use crate::{Error, Result};

/// How a gesture's sample covariance `S` (d x d) is made positive definite.
///
/// `s` below is the scale of the data: the average variance `trace(S) / d`, or, for a sequence
/// whose frames are all equal (one frame, or a constant gesture), the mean square of its mean
/// vector, or 1 for an all-zero sequence. Relative regularisers keep the Bhattacharyya distance
/// independent of the units of the feature.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Regularisation {
    /// `S + epsilon * s * I`: a ridge relative to the average variance. The default,
    /// `epsilon = 1e-3`, lifts the never-voting and sum-to-one directions of a histogram
    /// covariance well above rounding without changing the well-estimated directions much.
    Ridge {
        /// Relative ridge, > 0.
        epsilon: f64,
    },
    /// `S + epsilon * I`: an absolute ridge, as the NumPy peer does (`1e-6`). Depends on the units
    /// of the feature; offered to reproduce the peer.
    AbsoluteRidge {
        /// Absolute ridge, > 0.
        epsilon: f64,
    },
    /// `(1 - lambda) S + lambda s I`: Ledoit-Wolf-style convex shrinkage towards the scaled
    /// identity with a fixed intensity.
    Shrinkage {
        /// Shrinkage intensity in (0, 1].
        lambda: f64,
    },
}

impl Default for Regularisation {
    fn default() -> Self {
        Regularisation::Ridge { epsilon: 1e-3 }
    }
}

impl Regularisation {
    /// Checks the parameter's range.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Regularisation::Ridge { epsilon } | Regularisation::AbsoluteRidge { epsilon } => {
                if !(epsilon.is_finite() && epsilon > 0.0) {
                    return Err(Error::config(format!(
                        "ridge epsilon must be a finite number > 0 (e.g. 1e-3), got {epsilon}"
                    )));
                }
            }
            Regularisation::Shrinkage { lambda } => {
                if !(lambda.is_finite() && lambda > 0.0 && lambda <= 1.0) {
                    return Err(Error::config(format!(
                        "shrinkage lambda must be in (0, 1] (e.g. 0.1), got {lambda}"
                    )));
                }
            }
        }
        Ok(())
    }

    /// Applies the regulariser in place to the packed covariance `cov` of a gesture with mean `mean`.
    fn apply(&self, mean: &[f64], cov: &mut [f64]) {
        let d = mean.len();
        let s = scale(mean, cov);
        match *self {
            Regularisation::Ridge { epsilon } => add_ridge(cov, d, epsilon * s),
            Regularisation::AbsoluteRidge { epsilon } => add_ridge(cov, d, epsilon),
            Regularisation::Shrinkage { lambda } => {
                cov.iter_mut().for_each(|v| *v *= 1.0 - lambda);
                add_ridge(cov, d, lambda * s);
            }
        }
    }
}

/// A fitted Gaussian: mean, regularised covariance (packed lower triangle) and its log-determinant.
///
/// Always positive definite with a finite log-determinant: [`Gaussian::fit`] and
/// [`Gaussian::new`] make sure of it, and so does deserialisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GaussianData")]
pub struct Gaussian {
    mean: Vec<f64>,
    cov: Vec<f64>,
    log_det: f64,
}

/// The serialised form of a [`Gaussian`], checked before it becomes one.
#[derive(Deserialize)]
struct GaussianData {
    mean: Vec<f64>,
    cov: Vec<f64>,
    log_det: f64,
}

impl TryFrom<GaussianData> for Gaussian {
    type Error = Error;
    fn try_from(g: GaussianData) -> Result<Self> {
        let d = g.mean.len();
        if d == 0 || g.cov.len() != packed_len(d) {
            return Err(Error::data(format!(
                "a stored Gaussian has a mean of {d} values and {} covariance values (expected {})",
                g.cov.len(),
                packed_len(d)
            )));
        }
        let mut l = vec![0.0; packed_len(d)];
        let mut inv = vec![0.0; d];
        let ld = cholesky(d, |k| g.cov[k], &mut l, &mut inv);
        if g.mean.iter().any(|v| !v.is_finite()) || ld.is_none() || !g.log_det.is_finite() {
            return Err(Error::data(
                "a stored Gaussian is not finite and positive definite: the model file is corrupt",
            ));
        }
        Ok(Gaussian { mean: g.mean, cov: g.cov, log_det: g.log_det })
    }
}

impl Gaussian {
    /// Mean and regularised covariance of the rows of `seq` (unbiased, divided by n - 1 like
    /// `numpy.cov`; a one-row sequence has zero sample covariance, so only the regulariser is left).
    ///
    /// Errors for an empty sequence or one with non-finite values.
    pub fn fit(seq: &Sequence, reg: Regularisation) -> Result<Gaussian> {
        reg.validate()?;
        check_sequence(seq, "the gesture")?;
        let d = seq.dim();
        let p = packed_len(d);
        let mut mean = vec![0.0; d];
        let mut cov = vec![0.0; p];
        let mut work = vec![0.0; p + 2 * d];
        let log_det = fit_into(seq, reg, &mut mean, &mut cov, &mut work)?;
        Ok(Gaussian { mean, cov, log_det })
    }

    /// A Gaussian from a mean and a full d x d covariance (row-major, symmetric, positive definite),
    /// used as is (no regularisation).
    pub fn new(mean: Vec<f64>, covariance: &[f64]) -> Result<Gaussian> {
        let d = mean.len();
        if d == 0 || covariance.len() != d * d {
            return Err(Error::data(format!(
                "a Gaussian of dimension {d} needs {} covariance values, got {}",
                d * d,
                covariance.len()
            )));
        }
        if mean.iter().chain(covariance).any(|v| !v.is_finite()) {
            return Err(Error::data("a Gaussian's mean and covariance must be finite"));
        }
        let mut cov = Vec::with_capacity(packed_len(d));
        for i in 0..d {
            for j in 0..=i {
                let (a, b) = (covariance[i * d + j], covariance[j * d + i]);
                if (a - b).abs() > 1e-12 * (a.abs() + b.abs()).max(f64::MIN_POSITIVE) {
                    return Err(Error::data(format!(
                        "the covariance is not symmetric at ({i}, {j}): {a} vs {b}"
                    )));
                }
                cov.push(a);
            }
        }
        let mut l = vec![0.0; packed_len(d)];
        let mut inv = vec![0.0; d];
        let log_det = cholesky(d, |k| cov[k], &mut l, &mut inv)
            .ok_or_else(|| Error::data("the covariance is not positive definite"))?;
        Ok(Gaussian { mean, cov, log_det })
    }

    /// Dimension of the feature vectors.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// The mean vector.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The regularised covariance as the packed lower triangle (entry (i, j), j <= i, at
    /// `i * (i + 1) / 2 + j`).
    pub fn packed_covariance(&self) -> &[f64] {
        &self.cov
    }

    /// The regularised covariance as a full d x d row-major matrix.
    pub fn covariance(&self) -> Vec<f64> {
        let d = self.dim();
        let mut full = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..=i {
                let v = self.cov[i * (i + 1) / 2 + j];
                full[i * d + j] = v;
                full[j * d + i] = v;
            }
        }
        full
    }

    /// Natural log of the determinant of the regularised covariance.
    pub fn log_det(&self) -> f64 {
        self.log_det
    }
}

/// Number of entries of the packed lower triangle of a d x d matrix.
pub(crate) const fn packed_len(d: usize) -> usize {
    d * (d + 1) / 2
}

/// Errors when `seq` has no rows or a non-finite value; `what` names it in the message.
pub(crate) fn check_sequence(seq: &Sequence, what: &str) -> Result<()> {
    if seq.is_empty() {
        return Err(Error::data(format!("{what} is an empty sequence (no frames)")));
    }
    if let Some(k) = seq.as_slice().iter().position(|v| !v.is_finite()) {
        return Err(Error::data(format!(
            "{what} has a non-finite value at frame {}, element {}",
            k / seq.dim(),
            k % seq.dim()
        )));
    }
    Ok(())
}

/// Fits the regularised Gaussian of `seq` (non-empty, finite, checked by the caller) into `mean`
/// (d) and `cov` (packed), using `work` (at least packed_len(d) + 2d values) as scratch; returns the
/// log-determinant. Allocation-free, for the per-gesture hot path.
pub(crate) fn fit_into(
    seq: &Sequence,
    reg: Regularisation,
    mean: &mut [f64],
    cov: &mut [f64],
    work: &mut [f64],
) -> Result<f64> {
    let d = seq.dim();
    let n = seq.len();
    mean.fill(0.0);
    for r in seq.rows() {
        mean.iter_mut().zip(r).for_each(|(m, v)| *m += v);
    }
    mean.iter_mut().for_each(|m| *m /= n as f64);

    // Two passes (centre, then accumulate) for accuracy: histogram bins are small numbers whose
    // variance is much smaller than their square.
    let (l, rest) = work.split_at_mut(packed_len(d));
    let (inv, rest) = rest.split_at_mut(d);
    let centred = &mut rest[..d];
    cov.fill(0.0);
    for r in seq.rows() {
        centred.iter_mut().zip(r.iter().zip(mean.iter())).for_each(|(c, (v, m))| *c = v - m);
        for i in 0..d {
            let ci = centred[i];
            let row = &mut cov[i * (i + 1) / 2..][..i + 1];
            row.iter_mut().zip(&centred[..=i]).for_each(|(a, cj)| *a += ci * cj);
        }
    }
    if n > 1 {
        cov.iter_mut().for_each(|v| *v /= (n - 1) as f64);
    } else {
        cov.fill(0.0);
    }
    reg.apply(mean, cov);

    if let Some(ld) = cholesky(d, |k| cov[k], l, inv) {
        return Ok(ld);
    }
    // Rounding left the regularised matrix (barely) indefinite: add a growing ridge.
    let s = scale(mean, cov);
    let mut extra = 1e-10 * s;
    for _ in 0..12 {
        add_ridge(cov, d, extra);
        if let Some(ld) = cholesky(d, |k| cov[k], l, inv) {
            return Ok(ld);
        }
        extra *= 10.0;
    }
    Err(Error::data(format!(
        "the covariance of a {n}-frame gesture of dimension {d} has no Cholesky factor even with a \
         ridge of {extra:e}; check the features for extreme values"
    )))
}

/// The scale `s` of [`Regularisation`]: average variance, else mean square of the mean, else 1.
fn scale(mean: &[f64], cov: &[f64]) -> f64 {
    let d = mean.len();
    let trace: f64 = (0..d).map(|i| cov[i * (i + 1) / 2 + i]).sum::<f64>() / d as f64;
    if trace.is_finite() && trace > 0.0 {
        return trace;
    }
    let ms = mean.iter().map(|m| m * m).sum::<f64>() / d as f64;
    if ms.is_finite() && ms > 0.0 { ms } else { 1.0 }
}

fn add_ridge(cov: &mut [f64], d: usize, r: f64) {
    for i in 0..d {
        cov[i * (i + 1) / 2 + i] += r;
    }
}

/// Cholesky factor L (packed lower, into `l`) of the packed symmetric matrix whose entry k is
/// `a(k)`, with `inv[i] = 1 / L[i][i]`; returns `ln det A`, or `None` if A is not positive definite.
///
/// `a` is a closure so that the Bhattacharyya kernel can factorise (S1 + S2) / 2 without writing
/// the average out first.
#[inline(always)]
pub(crate) fn cholesky(
    d: usize,
    a: impl Fn(usize) -> f64,
    l: &mut [f64],
    inv: &mut [f64],
) -> Option<f64> {
    let l = &mut l[..packed_len(d)];
    let inv = &mut inv[..d];
    // ln det = sum of ln(pivot); multiply pivots and take one log (18 logs per pair would cost more
    // than the factorisation), folding into `log_acc` before the product leaves a safe range.
    let mut prod = 1.0f64;
    let mut log_acc = 0.0f64;
    for i in 0..d {
        let ri = i * (i + 1) / 2;
        for j in 0..i {
            let rj = j * (j + 1) / 2;
            let s = a(ri + j) - dot(&l[ri..ri + j], &l[rj..rj + j]);
            l[ri + j] = s * inv[j];
        }
        let pivot = a(ri + i) - dot(&l[ri..ri + i], &l[ri..ri + i]);
        if !(pivot > 0.0 && pivot.is_finite()) {
            return None;
        }
        let r = pivot.sqrt();
        l[ri + i] = r;
        inv[i] = 1.0 / r;
        let next = prod * pivot;
        if (1e-200..=1e200).contains(&next) {
            prod = next;
        } else {
            log_acc += prod.ln() + pivot.ln();
            prod = 1.0;
        }
    }
    Some(log_acc + prod.ln())
}

/// Solves L y = b in place (`b` becomes y) for the packed factor of [`cholesky`].
#[inline(always)]
pub(crate) fn forward_solve(d: usize, l: &[f64], inv: &[f64], b: &mut [f64]) {
    for i in 0..d {
        let ri = i * (i + 1) / 2;
        let s = b[i] - dot(&l[ri..ri + i], &b[..i]);
        b[i] = s * inv[i];
    }
}

/// Inner product with four independent accumulators, so that the sum pipelines (and vectorises)
/// without reassociation by the compiler.
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut s = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq(dim: usize, v: &[f64]) -> Sequence {
        Sequence::from_vec(dim, v.to_vec()).unwrap()
    }

    #[test]
    fn covariance_matches_numpy_cov() {
        // numpy.cov([[1,2],[3,5],[4,4],[0,1]], rowvar=False) = [[10/3, 3], [3, 10/3]]
        let s = seq(2, &[1.0, 2.0, 3.0, 5.0, 4.0, 4.0, 0.0, 1.0]);
        let g = Gaussian::fit(&s, Regularisation::AbsoluteRidge { epsilon: 1e-15 }).unwrap();
        assert_eq!(g.mean(), &[2.0, 3.0]);
        let c = g.covariance();
        let want = [10.0 / 3.0, 3.0, 3.0, 10.0 / 3.0];
        for (a, b) in c.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{c:?}");
        }
        let det: f64 = want[0] * want[3] - want[1] * want[2];
        assert!((g.log_det() - det.ln()).abs() < 1e-12);
    }

    #[test]
    fn cholesky_solves_and_logdet() {
        // A = [[4,2,0],[2,5,3],[0,3,6]], det = 4*(30-9) - 2*(12) = 60
        let a = [4.0, 2.0, 5.0, 0.0, 3.0, 6.0];
        let (mut l, mut inv) = ([0.0; 6], [0.0; 3]);
        let ld = cholesky(3, |k| a[k], &mut l, &mut inv).unwrap();
        assert!((ld - 60f64.ln()).abs() < 1e-13);
        // b = L y; check L (L^T x) = A x by solving with b = A x for x = (1, -1, 2).
        let b0 = [4.0 - 2.0, 2.0 - 5.0 + 6.0, -3.0 + 12.0];
        let mut y = b0;
        forward_solve(3, &l, &inv, &mut y);
        // |y|^2 = b^T A^-1 b = x^T A x = x . b
        let xb = 1.0 * b0[0] - b0[1] + 2.0 * b0[2];
        assert!((y.iter().map(|v| v * v).sum::<f64>() - xb).abs() < 1e-12);
        assert!(cholesky(2, |k| [1.0, 2.0, 1.0][k], &mut l, &mut inv).is_none());
    }

    #[test]
    fn logdet_survives_tiny_and_huge_pivots() {
        let d = 40;
        let mut a = vec![0.0; packed_len(d)];
        for i in 0..d {
            a[i * (i + 1) / 2 + i] = if i % 2 == 0 { 1e-30 } else { 1e25 };
        }
        let (mut l, mut inv) = (vec![0.0; a.len()], vec![0.0; d]);
        let ld = cholesky(d, |k| a[k], &mut l, &mut inv).unwrap();
        let want = 20.0 * (1e-30f64.ln() + 1e25f64.ln());
        assert!((ld - want).abs() < 1e-9 * want.abs(), "{ld} vs {want}");
    }

    #[test]
    fn degenerate_sequences_are_regularised() {
        for reg in [
            Regularisation::default(),
            Regularisation::Shrinkage { lambda: 0.1 },
            Regularisation::AbsoluteRidge { epsilon: 1e-6 },
        ] {
            for s in [seq(3, &[0.0; 9]), seq(3, &[0.2, 0.3, 0.5]), seq(3, &[1.0, 0.0, 0.0].repeat(5))] {
                let g = Gaussian::fit(&s, reg).unwrap();
                assert!(g.log_det().is_finite());
            }
        }
        assert!(Gaussian::fit(&Sequence::new(3), Regularisation::default()).is_err());
        assert!(Gaussian::fit(&seq(1, &[f64::NAN]), Regularisation::default()).is_err());
        assert!(Regularisation::Shrinkage { lambda: 0.0 }.validate().is_err());
        assert!(Regularisation::Ridge { epsilon: f64::INFINITY }.validate().is_err());
    }

    #[test]
    fn shrinkage_blends_towards_scaled_identity() {
        let s = seq(2, &[1.0, 2.0, 3.0, 5.0, 4.0, 4.0, 0.0, 1.0]);
        let g = Gaussian::fit(&s, Regularisation::Shrinkage { lambda: 0.5 }).unwrap();
        // trace/d = 10/3; 0.5 S + 0.5 (10/3) I
        let want = [10.0 / 3.0, 1.5, 1.5, 10.0 / 3.0];
        for (a, b) in g.covariance().iter().zip(want) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
