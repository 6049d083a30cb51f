//! The Gaussian of a gesture: the mean and covariance of its frames (System A's gesture model),
//! regularised so that it has a Cholesky factor, and the small dense linear algebra that the
//! Bhattacharyya distance needs (packed Cholesky, log-determinant, triangular solve).
//!
//! Covariances are stored as the packed upper triangle, row by row: row i holds entries (i, j),
//! j >= i, and starts at `i * (2d + 1 - i) / 2`. The Cholesky factor U (A = U^T U) overwrites it in
//! the same layout, so that every step of the factorisation works on contiguous slices.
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
        let ld = cholesky(d, &mut g.cov.clone(), &mut []);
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
        let mut work = vec![0.0; fit_scratch(d)];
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
            for j in i..d {
                let (a, b) = (covariance[i * d + j], covariance[j * d + i]);
                if (a - b).abs() > 1e-12 * (a.abs() + b.abs()).max(f64::MIN_POSITIVE) {
                    return Err(Error::data(format!(
                        "the covariance is not symmetric at ({i}, {j}): {a} vs {b}"
                    )));
                }
                cov.push(a);
            }
        }
        let log_det = cholesky(d, &mut cov.clone(), &mut [])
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

    /// The regularised covariance as the packed upper triangle, row by row (row i holds the
    /// entries (i, j), j >= i, and starts at `i * (2d + 1 - i) / 2`).
    pub fn packed_covariance(&self) -> &[f64] {
        &self.cov
    }

    /// The regularised covariance as a full d x d row-major matrix.
    pub fn covariance(&self) -> Vec<f64> {
        let d = self.dim();
        let mut full = vec![0.0; d * d];
        for i in 0..d {
            for j in i..d {
                let v = self.cov[row_start(d, i) + j - i];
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

/// Number of entries of the packed triangle of a d x d matrix.
pub(crate) const fn packed_len(d: usize) -> usize {
    d * (d + 1) / 2
}

/// Frames accumulated at once by [`fit_into`].
const FRAME_LANES: usize = 8;

/// Scratch values [`fit_into`] needs for dimension `d`.
pub(crate) const fn fit_scratch(d: usize) -> usize {
    FRAME_LANES * (packed_len(d) + d)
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
/// (d) and `cov` (packed), using `work` (at least `fit_scratch(d)` values) as scratch; returns the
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
    // variance is much smaller than their square. Frames go FRAME_LANES at a time into interleaved
    // accumulators (the lane trick of `cholesky_lanes`: one packed instruction per product
    // instead of a short scalar loop per frame); a last, short block is padded with zero rows,
    // which add nothing.
    {
        let (acc, rest) = work[..fit_scratch(d)].split_at_mut(FRAME_LANES * packed_len(d));
        let acc = acc.as_chunks_mut::<FRAME_LANES>().0;
        let block_t = rest.as_chunks_mut::<FRAME_LANES>().0;
        acc.fill([0.0; FRAME_LANES]);
        for block in seq.as_slice().chunks(FRAME_LANES * d) {
            for (j, (c, m)) in block_t.iter_mut().zip(mean.iter()).enumerate() {
                *c = std::array::from_fn(|p| block.get(p * d + j).map_or(0.0, |v| v - m));
            }
            for i in 0..d {
                let ci = block_t[i];
                let row = &mut acc[row_start(d, i)..row_start(d, i + 1)];
                for (a, cj) in row.iter_mut().zip(&block_t[i..]) {
                    add_mul(a, &ci, cj);
                }
            }
        }
        for (c, a) in cov.iter_mut().zip(acc.iter()) {
            *c = a.iter().sum();
        }
    }
    if n > 1 {
        cov.iter_mut().for_each(|v| *v /= (n - 1) as f64);
    } else {
        cov.fill(0.0);
    }
    reg.apply(mean, cov);

    let l = &mut work[..packed_len(d)];
    l.copy_from_slice(cov);
    if let Some(ld) = cholesky(d, l, &mut []) {
        return Ok(ld);
    }
    // Rounding left the regularised matrix (barely) indefinite: add a growing ridge.
    let s = scale(mean, cov);
    let mut extra = 1e-10 * s;
    for _ in 0..12 {
        add_ridge(cov, d, extra);
        l.copy_from_slice(cov);
        if let Some(ld) = cholesky(d, l, &mut []) {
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
    let trace: f64 = (0..d).map(|i| cov[row_start(d, i)]).sum::<f64>() / d as f64;
    if trace.is_finite() && trace > 0.0 {
        return trace;
    }
    let ms = mean.iter().map(|m| m * m).sum::<f64>() / d as f64;
    if ms.is_finite() && ms > 0.0 { ms } else { 1.0 }
}

fn add_ridge(cov: &mut [f64], d: usize, r: f64) {
    for i in 0..d {
        cov[row_start(d, i)] += r;
    }
}

/// Offset of row `i` in the packed upper triangle of a d x d matrix (row i holds columns i..d).
#[inline(always)]
pub(crate) const fn row_start(d: usize, i: usize) -> usize {
    i * (2 * d + 1 - i) / 2
}

/// Factorises the packed symmetric matrix `u` in place as A = U^T U (U upper triangular, packed
/// like A) and returns `ln det A`, or `None` if A is not positive definite. When `b` holds at
/// least d values, it is overwritten with y solving U^T y = b, so that |y|^2 = b^T A^-1 b.
pub(crate) fn cholesky(d: usize, u: &mut [f64], b: &mut [f64]) -> Option<f64> {
    let [ld] = cholesky_lanes::<1>(d, u.as_chunks_mut().0, b.as_chunks_mut().0);
    ld
}

/// [`cholesky`] of `N` matrices at once, interleaved: entry k of matrix p is `u[k][p]` (and
/// `b[i][p]`). Every scalar step becomes an `N`-wide step, which the compiler vectorises and which
/// spreads the loop overhead of an 18 x 18 factorisation (short, variable-length loops) over `N`
/// pairs. A lane that is not positive definite gets `None` without disturbing the others.
///
/// Right-looking (outer-product) order: each step scales one contiguous row and updates the
/// trailing rows, independent updates rather than a chain of dependent dot products.
#[inline(always)]
pub(crate) fn cholesky_lanes<const N: usize>(
    d: usize,
    u: &mut [[f64; N]],
    b: &mut [[f64; N]],
) -> [Option<f64>; N] {
    let u = &mut u[..packed_len(d)];
    let solve = b.len() >= d;
    let mut ok = [true; N];
    // ln det = sum of ln(pivot); multiply pivots and take one log per lane (a log per pivot would
    // cost as much as the factorisation), folding into `log_acc` before the product leaves a safe
    // range.
    let mut prod = [1.0f64; N];
    let mut log_acc = [0.0f64; N];
    for k in 0..d {
        let (head, tail) = u.split_at_mut(row_start(d, k + 1));
        let row_k = &mut head[row_start(d, k)..];
        let mut inv = [0.0f64; N];
        for p in 0..N {
            let mut pivot = row_k[0][p];
            if !(pivot > 0.0 && pivot.is_finite()) {
                // Keep the lane's arithmetic harmless; its result is discarded.
                ok[p] = false;
                pivot = 1.0;
            }
            let r = pivot.sqrt();
            row_k[0][p] = r;
            inv[p] = 1.0 / r;
            let next = prod[p] * pivot;
            if (1e-200..=1e200).contains(&next) {
                prod[p] = next;
            } else {
                log_acc[p] += prod[p].ln() + pivot.ln();
                prod[p] = 1.0;
            }
        }
        row_k[1..].iter_mut().for_each(|v| mul_assign(v, &inv));
        let row_k = &*row_k;
        if solve {
            let yk = &mut b[k];
            mul_assign(yk, &inv);
            let yk = *yk;
            for (bj, ukj) in b[k + 1..d].iter_mut().zip(&row_k[1..]) {
                sub_mul(bj, &yk, ukj);
            }
        }
        let mut off = 0;
        for (t, uki) in row_k[1..].iter().enumerate() {
            // Row i = k + 1 + t of the trailing block: A[i][j] -= U[k][i] U[k][j], j >= i.
            let tail_k = &row_k[1 + t..];
            let row_i = &mut tail[off..off + tail_k.len()];
            for (a, ukj) in row_i.iter_mut().zip(tail_k) {
                sub_mul(a, uki, ukj);
            }
            off += tail_k.len();
        }
    }
    std::array::from_fn(|p| ok[p].then(|| log_acc[p] + prod[p].ln()))
}

// Whole-array expressions (rather than element-wise updates through iterators) are what LLVM's
// SLP vectoriser turns into packed instructions.
#[inline(always)]
fn mul_assign<const N: usize>(a: &mut [f64; N], x: &[f64; N]) {
    let v = *a;
    *a = std::array::from_fn(|p| v[p] * x[p]);
}

/// a += x * y, lane by lane.
#[inline(always)]
fn add_mul<const N: usize>(a: &mut [f64; N], x: &[f64; N], y: &[f64; N]) {
    let v = *a;
    *a = std::array::from_fn(|p| v[p] + x[p] * y[p]);
}

/// a -= x * y, lane by lane.
#[inline(always)]
fn sub_mul<const N: usize>(a: &mut [f64; N], x: &[f64; N], y: &[f64; N]) {
    let v = *a;
    *a = std::array::from_fn(|p| v[p] - x[p] * y[p]);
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
        // A = [[4,2,0],[2,5,3],[0,3,6]], det = 4*(30-9) - 2*(12) = 60; packed upper rows.
        let a = [4.0, 2.0, 0.0, 5.0, 3.0, 6.0];
        // b = A x for x = (1, -1, 2); then |y|^2 = b^T A^-1 b = x . b
        let b0 = [4.0 - 2.0, 2.0 - 5.0 + 6.0, -3.0 + 12.0];
        let mut y = b0;
        let mut u = a;
        let ld = cholesky(3, &mut u, &mut y).unwrap();
        assert!((ld - 60f64.ln()).abs() < 1e-13);
        let xb = b0[0] - b0[1] + 2.0 * b0[2];
        assert!((y.iter().map(|v| v * v).sum::<f64>() - xb).abs() < 1e-12);
        // U^T U = A
        let full = |i: usize, j: usize| {
            if i <= j { u[row_start(3, i) + j - i] } else { 0.0 }
        };
        let a_full = [[4.0, 2.0, 0.0], [2.0, 5.0, 3.0], [0.0, 3.0, 6.0]];
        for (i, row) in a_full.iter().enumerate() {
            for (j, &aij) in row.iter().enumerate() {
                let v: f64 = (0..3).map(|k| full(k, i) * full(k, j)).sum();
                assert!((v - aij).abs() < 1e-13);
            }
        }
        assert!(cholesky(2, &mut [1.0, 2.0, 1.0], &mut []).is_none());
    }

    #[test]
    fn logdet_survives_tiny_and_huge_pivots() {
        let d = 40;
        let mut a = vec![0.0; packed_len(d)];
        for i in 0..d {
            a[row_start(d, i)] = if i % 2 == 0 { 1e-30 } else { 1e25 };
        }
        let ld = cholesky(d, &mut a, &mut []).unwrap();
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
