//! Vector quantisation with an LBG (Linde-Buzo-Gray) codebook: System A turns each frame's
//! orientation histogram into one of 16 symbols before its discrete HMMs see it.
//!
//! The algorithm, as `../shared/DESIGN.md` fixes it:
//!
//! 1. Start from one codeword, the centroid of all training vectors.
//! 2. Split every codeword `c` into `c (1 + eps)` and `c (1 - eps)`. A component that is exactly
//!    zero would not move under a multiplicative split, so it is perturbed by `+- eps` times that
//!    dimension's standard deviation over the training vectors instead.
//! 3. Lloyd iterations: assign every vector to its nearest codeword (squared Euclidean distance,
//!    ties to the lower index), move each codeword to the centroid of its cell, until the relative
//!    drop in mean distortion `(D_prev - D) / D_prev` falls below `threshold` (or `D` is zero, or
//!    `max_iter` iterations have run).
//! 4. Repeat 2-3 until the codebook has `size` codewords. When doubling would overshoot (a size that
//!    is not a power of two), only the codewords whose cells have the largest distortion are split,
//!    as many as are needed to reach `size` exactly.
//!
//! An empty cell is never left as a NaN centroid: its codeword is moved onto the training vector that
//! lies farthest from its own codeword inside the cell with the largest distortion, which splits that
//! cell. When every vector already sits exactly on a codeword (fewer distinct vectors than codewords)
//! there is nothing to split: the empty codeword is left as a duplicate of an occupied one. So a
//! codebook is always valid and has exactly `size` codewords; duplicates are simply never chosen by
//! [`Codebook::quantise`] (the lower index wins ties), and the symbols they stand for never occur.

use serde::{Deserialize, Serialize};

use crate::sequence::Sequence;
use crate::{Error, Result};

/// Parameters of the LBG algorithm. Validated by [`LbgConfig::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LbgConfig {
    /// Number of codewords (symbols). System A: 16.
    pub size: usize,
    /// Relative split perturbation: a codeword `c` becomes `c (1 + eps)` and `c (1 - eps)`.
    pub eps: f64,
    /// Lloyd iterations stop when the relative drop in distortion is below this.
    pub threshold: f64,
    /// At most this many Lloyd iterations per codebook size (a guard; rarely reached).
    pub max_iter: usize,
}

impl Default for LbgConfig {
    fn default() -> Self {
        LbgConfig { size: 16, eps: 0.01, threshold: 1e-3, max_iter: 100 }
    }
}

impl LbgConfig {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        if self.size == 0 {
            return Err(Error::config("LBG codebook size must be at least 1 (System A uses 16)"));
        }
        if !(self.eps > 0.0 && self.eps < 1.0) {
            return Err(Error::config(format!(
                "LBG split eps must lie in (0, 1), got {} (0.01 is usual)",
                self.eps
            )));
        }
        if !(self.threshold >= 0.0 && self.threshold.is_finite()) {
            return Err(Error::config(format!(
                "LBG distortion threshold must be finite and non-negative, got {} (1e-3 is usual)",
                self.threshold
            )));
        }
        if self.max_iter == 0 {
            return Err(Error::config("LBG max_iter must be at least 1"));
        }
        Ok(())
    }
}

/// A fitted codebook: `len()` codewords of `dim()` values each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CodebookParts", into = "CodebookParts")]
pub struct Codebook {
    dim: usize,
    /// Row-major, `len() * dim` values.
    words: Vec<f64>,
}

/// The serialised form of a [`Codebook`]: one row per codeword, checked when read back.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct CodebookParts {
    codewords: Vec<Vec<f64>>,
}

impl TryFrom<CodebookParts> for Codebook {
    type Error = Error;
    fn try_from(p: CodebookParts) -> Result<Self> {
        Codebook::from_codewords(&p.codewords)
    }
}

impl From<Codebook> for CodebookParts {
    fn from(c: Codebook) -> Self {
        CodebookParts { codewords: c.words.chunks_exact(c.dim).map(<[f64]>::to_vec).collect() }
    }
}

impl Codebook {
    /// A codebook from explicit codewords (all of one non-zero length, finite values).
    pub fn from_codewords(codewords: &[Vec<f64>]) -> Result<Self> {
        let dim = codewords.first().map_or(0, Vec::len);
        if dim == 0 {
            return Err(Error::data("a codebook needs at least one codeword of at least one value"));
        }
        if codewords.iter().any(|w| w.len() != dim) {
            return Err(Error::data("the codewords of a codebook differ in length"));
        }
        if codewords.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::data("a codebook holds a non-finite value"));
        }
        Ok(Codebook { dim, words: codewords.concat() })
    }

    /// Runs LBG on `vectors`, row-major with rows of `dim` values.
    pub fn fit(cfg: &LbgConfig, vectors: &[f64], dim: usize) -> Result<Self> {
        cfg.validate()?;
        if dim == 0 || !vectors.len().is_multiple_of(dim) {
            return Err(Error::data(format!(
                "LBG training data of {} values cannot be split into vectors of {dim}",
                vectors.len()
            )));
        }
        if vectors.is_empty() {
            return Err(Error::data("LBG needs at least one training vector"));
        }
        if vectors.iter().any(|v| !v.is_finite()) {
            return Err(Error::data("LBG training data holds a non-finite value (NaN or infinity)"));
        }
        Ok(Lbg::new(cfg, vectors, dim).run())
    }

    /// Runs LBG on every row of every sequence (all must share one dimension).
    pub fn fit_sequences(cfg: &LbgConfig, sequences: &[Sequence]) -> Result<Self> {
        let dim = sequences.first().map_or(0, Sequence::dim);
        if sequences.iter().any(|s| s.dim() != dim) {
            return Err(Error::data("LBG training sequences differ in vector size"));
        }
        let all: Vec<f64> = sequences.iter().flat_map(|s| s.as_slice().iter().copied()).collect();
        Self::fit(cfg, &all, dim)
    }

    /// Size of each codeword.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of codewords (the alphabet size of the symbols).
    pub fn len(&self) -> usize {
        self.words.len() / self.dim
    }

    /// Always false: a codebook has at least one codeword.
    pub fn is_empty(&self) -> bool {
        self.words.is_empty()
    }

    /// Codeword `k`.
    pub fn codeword(&self, k: usize) -> &[f64] {
        &self.words[k * self.dim..(k + 1) * self.dim]
    }

    /// Index of the codeword nearest to `v` (squared Euclidean distance, ties to the lower index).
    ///
    /// `v` should have [`dim`](Self::dim) values; only the first `min(v.len(), dim)` are compared
    /// (check the size first, as [`quantise_sequence`](Self::quantise_sequence) does). A vector
    /// holding NaN maps to codeword 0.
    pub fn quantise(&self, v: &[f64]) -> usize {
        nearest(&self.words, self.dim, v).0
    }

    /// The symbol of every row of `seq`.
    pub fn quantise_sequence(&self, seq: &Sequence) -> Result<Vec<usize>> {
        if seq.dim() != self.dim {
            return Err(Error::data(format!(
                "a sequence of {}-value vectors cannot be quantised with a codebook of {}-value \
                 codewords; use the feature settings the codebook was trained with",
                seq.dim(),
                self.dim
            )));
        }
        Ok(seq.rows().map(|r| self.quantise(r)).collect())
    }

    /// Mean squared distance of the rows of `vectors` (row-major, rows of `dim()`) to their
    /// nearest codeword; 0 for no vectors.
    pub fn distortion(&self, vectors: &[f64]) -> f64 {
        let n = vectors.len() / self.dim;
        if n == 0 {
            return 0.0;
        }
        let total: f64 = vectors.chunks_exact(self.dim).map(|v| nearest(&self.words, self.dim, v).1).sum();
        total / n as f64
    }
}

/// (index, squared distance) of the codeword nearest to `v`.
fn nearest(words: &[f64], dim: usize, v: &[f64]) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (k, w) in words.chunks_exact(dim).enumerate() {
        let d: f64 = w.iter().zip(v).map(|(a, b)| (a - b) * (a - b)).sum();
        if d < best.1 {
            best = (k, d);
        }
    }
    best
}

/// Working state of one LBG run.
struct Lbg<'a> {
    cfg: &'a LbgConfig,
    data: &'a [f64],
    dim: usize,
    /// Per-dimension standard deviation: the split step for zero components.
    spread: Vec<f64>,
    words: Vec<f64>,
    assign: Vec<usize>,
    dist: Vec<f64>,
}

impl<'a> Lbg<'a> {
    fn new(cfg: &'a LbgConfig, data: &'a [f64], dim: usize) -> Self {
        let n = data.len() / dim;
        let mut mean = vec![0.0; dim];
        for v in data.chunks_exact(dim) {
            mean.iter_mut().zip(v).for_each(|(m, x)| *m += x);
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut spread = vec![0.0; dim];
        for v in data.chunks_exact(dim) {
            spread.iter_mut().zip(v.iter().zip(&mean)).for_each(|(s, (x, m))| *s += (x - m).powi(2));
        }
        spread.iter_mut().for_each(|s| *s = (*s / n as f64).sqrt());
        Lbg { cfg, data, dim, spread, words: mean, assign: vec![0; n], dist: vec![0.0; n] }
    }

    fn k(&self) -> usize {
        self.words.len() / self.dim
    }

    fn run(mut self) -> Codebook {
        self.lloyd();
        while self.k() < self.cfg.size {
            let k = self.k();
            let n_split = k.min(self.cfg.size - k);
            // Split the cells with the largest distortion first (all of them when doubling fits).
            let cell = self.cell_distortions();
            let mut order: Vec<usize> = (0..k).collect();
            order.sort_by(|&a, &b| cell[b].total_cmp(&cell[a]).then(a.cmp(&b)));
            for &c in &order[..n_split] {
                let (lo, hi) = self.split(c);
                self.words[c * self.dim..(c + 1) * self.dim].copy_from_slice(&lo);
                self.words.extend_from_slice(&hi);
            }
            self.lloyd();
        }
        Codebook { dim: self.dim, words: self.words }
    }

    /// The two halves of codeword `c`.
    fn split(&self, c: usize) -> (Vec<f64>, Vec<f64>) {
        let w = &self.words[c * self.dim..(c + 1) * self.dim];
        let step: Vec<f64> = w
            .iter()
            .zip(&self.spread)
            .map(|(&x, &s)| if x != 0.0 { self.cfg.eps * x.abs() } else { self.cfg.eps * s })
            .collect();
        let hi = w.iter().zip(&step).map(|(x, d)| x + d).collect();
        let lo = w.iter().zip(&step).map(|(x, d)| x - d).collect();
        (lo, hi)
    }

    /// Assigns every vector to its nearest codeword; returns the mean distortion.
    fn assign(&mut self) -> f64 {
        let mut total = 0.0;
        for (i, v) in self.data.chunks_exact(self.dim).enumerate() {
            let (k, d) = nearest(&self.words, self.dim, v);
            self.assign[i] = k;
            self.dist[i] = d;
            total += d;
        }
        total / self.assign.len() as f64
    }

    fn cell_distortions(&self) -> Vec<f64> {
        let mut cell = vec![0.0; self.k()];
        for (&a, &d) in self.assign.iter().zip(&self.dist) {
            cell[a] += d;
        }
        cell
    }

    /// Lloyd iterations at the current size until the relative distortion drop is small.
    fn lloyd(&mut self) {
        let mut prev = self.assign();
        for _ in 0..self.cfg.max_iter {
            self.update_centroids();
            let d = self.assign();
            if d == 0.0 || (prev - d) / prev < self.cfg.threshold {
                break;
            }
            prev = d;
        }
    }

    /// Moves every codeword to the centroid of its cell, refilling empty cells.
    fn update_centroids(&mut self) {
        let (k, dim) = (self.k(), self.dim);
        let mut sum = vec![0.0; k * dim];
        let mut count = vec![0usize; k];
        for (v, &a) in self.data.chunks_exact(dim).zip(&self.assign) {
            count[a] += 1;
            sum[a * dim..(a + 1) * dim].iter_mut().zip(v).for_each(|(s, x)| *s += x);
        }
        for c in 0..k {
            if count[c] > 0 {
                let inv = 1.0 / count[c] as f64;
                for (w, s) in self.words[c * dim..(c + 1) * dim].iter_mut().zip(&sum[c * dim..]) {
                    *w = s * inv;
                }
            }
        }
        for c in (0..k).filter(|&c| count[c] == 0) {
            self.refill(c);
        }
    }

    /// Moves the empty codeword `c` onto the vector farthest from its codeword in the cell with
    /// the largest distortion, and re-assigns that vector, so the next assignment splits that cell.
    fn refill(&mut self, c: usize) {
        let cell = self.cell_distortions();
        let big = (0..cell.len()).max_by(|&a, &b| cell[a].total_cmp(&cell[b]).then(b.cmp(&a)));
        let Some(big) = big else { return };
        let far = (0..self.assign.len())
            .filter(|&i| self.assign[i] == big)
            .max_by(|&a, &b| self.dist[a].total_cmp(&self.dist[b]).then(b.cmp(&a)));
        let dim = self.dim;
        match far {
            Some(i) if self.dist[i] > 0.0 => {
                let v = &self.data[i * dim..(i + 1) * dim];
                self.words[c * dim..(c + 1) * dim].copy_from_slice(v);
                self.assign[i] = c;
                self.dist[i] = 0.0;
            }
            // Every vector sits on a codeword already: keep a duplicate (never chosen).
            _ => {
                let src = self.words[big * dim..(big + 1) * dim].to_vec();
                self.words[c * dim..(c + 1) * dim].copy_from_slice(&src);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `per` points around each of `centres` with uniform noise of half-width `noise`.
    fn clusters(centres: &[[f64; 2]], per: usize, noise: f64, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::new();
        for c in centres {
            for _ in 0..per {
                out.push(c[0] + rng.random_range(-noise..noise));
                out.push(c[1] + rng.random_range(-noise..noise));
            }
        }
        out
    }

    #[test]
    fn finds_well_separated_clusters() {
        let centres = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [10.0, 10.0]];
        let data = clusters(&centres, 50, 0.5, 1);
        let cfg = LbgConfig { size: 4, ..LbgConfig::default() };
        let cb = Codebook::fit(&cfg, &data, 2).unwrap();
        assert_eq!(cb.len(), 4);
        for c in &centres {
            let k = cb.quantise(c);
            let w = cb.codeword(k);
            assert!((w[0] - c[0]).abs() < 0.3 && (w[1] - c[1]).abs() < 0.3, "{w:?} vs {c:?}");
        }
        // Every cluster gets its own symbol, and every point of a cluster the same one.
        let syms: Vec<usize> = data.chunks_exact(2).map(|v| cb.quantise(v)).collect();
        let mut firsts: Vec<usize> = (0..4).map(|c| syms[c * 50]).collect();
        for c in 0..4 {
            assert!(syms[c * 50..(c + 1) * 50].iter().all(|&s| s == firsts[c]));
        }
        firsts.sort();
        firsts.dedup();
        assert_eq!(firsts.len(), 4);
    }

    #[test]
    fn size_not_a_power_of_two() {
        let centres = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]];
        let data = clusters(&centres, 40, 0.5, 2);
        let cb = Codebook::fit(&LbgConfig { size: 3, ..LbgConfig::default() }, &data, 2).unwrap();
        assert_eq!(cb.len(), 3);
        // Three clusters, three codewords: the distortion is that of the noise only.
        assert!(cb.distortion(&data) < 0.2, "{}", cb.distortion(&data));
        let cb = Codebook::fit(&LbgConfig { size: 7, ..LbgConfig::default() }, &data, 2).unwrap();
        assert_eq!(cb.len(), 7);
    }

    #[test]
    fn distortion_never_increases_with_size_and_no_nan() {
        let data = clusters(&[[1.0, 2.0], [3.0, -1.0]], 100, 2.0, 3);
        let mut prev = f64::INFINITY;
        for size in [1, 2, 4, 8, 16] {
            let cb = Codebook::fit(&LbgConfig { size, ..LbgConfig::default() }, &data, 2).unwrap();
            assert!(cb.words.iter().all(|v| v.is_finite()));
            let d = cb.distortion(&data);
            assert!(d <= prev * (1.0 + 1e-9), "size {size}: {d} > {prev}");
            prev = d;
        }
    }

    #[test]
    fn empty_cell_is_refilled() {
        // 99 points at the origin and one far outlier: the split of the global centroid puts both
        // halves near the origin, one of which loses every point; the refill must catch the outlier.
        let mut data = vec![0.0; 2 * 99];
        data.extend_from_slice(&[100.0, 100.0]);
        let cb = Codebook::fit(&LbgConfig { size: 2, ..LbgConfig::default() }, &data, 2).unwrap();
        assert!(cb.words.iter().all(|v| v.is_finite()));
        assert_ne!(cb.quantise(&[0.0, 0.0]), cb.quantise(&[100.0, 100.0]));
        assert_eq!(cb.distortion(&data), 0.0);

        // Direct check of the refill on a crafted state: codeword 1 owns nothing.
        let data = [0.0, 1.0, 2.0, 9.0, 10.0];
        let cfg = LbgConfig { size: 3, ..LbgConfig::default() };
        let mut l = Lbg::new(&cfg, &data, 1);
        l.words = vec![1.0, 50.0, 9.5];
        l.assign();
        l.update_centroids();
        assert!(l.words.iter().all(|v| v.is_finite()));
        // Cell 0 ({0,1,2}, distortion 2) is the largest; its farthest point (0, tie to lower
        // index with 2) takes over the empty codeword.
        assert_eq!(l.words[1], 0.0);
    }

    #[test]
    fn fewer_distinct_vectors_than_codewords_gives_valid_codebook() {
        let data = [1.0, 1.0, 1.0, 5.0, 5.0, 9.0];
        let cb = Codebook::fit(&LbgConfig { size: 16, ..LbgConfig::default() }, &data, 1).unwrap();
        assert_eq!(cb.len(), 16);
        assert!(cb.words.iter().all(|v| v.is_finite()));
        assert_eq!(cb.distortion(&data), 0.0);
        let syms: Vec<usize> = [1.0, 5.0, 9.0].iter().map(|v| cb.quantise(&[*v])).collect();
        assert!(syms[0] != syms[1] && syms[1] != syms[2] && syms[0] != syms[2]);

        // A single repeated vector, and a zero centroid (the multiplicative split cannot move it).
        let cb = Codebook::fit(&LbgConfig::default(), &[0.0, 0.0, 0.0, 0.0], 2).unwrap();
        assert_eq!(cb.len(), 16);
        assert!(cb.words.iter().all(|v| *v == 0.0));
        let cb = Codebook::fit(&LbgConfig { size: 2, ..LbgConfig::default() }, &[-1.0, 1.0], 1).unwrap();
        assert_eq!(cb.distortion(&[-1.0, 1.0]), 0.0);
    }

    #[test]
    fn bad_input_is_an_error() {
        let cfg = LbgConfig::default();
        assert!(Codebook::fit(&cfg, &[], 2).is_err());
        assert!(Codebook::fit(&cfg, &[1.0, 2.0, 3.0], 2).is_err());
        assert!(Codebook::fit(&cfg, &[1.0, f64::NAN], 2).is_err());
        assert!(Codebook::fit(&LbgConfig { size: 0, ..cfg.clone() }, &[1.0], 1).is_err());
        assert!(Codebook::fit(&LbgConfig { eps: 0.0, ..cfg }, &[1.0], 1).is_err());
        let cb = Codebook::from_codewords(&[vec![0.0, 0.0], vec![1.0, 1.0]]).unwrap();
        let seq = Sequence::from_vec(3, vec![0.0; 6]).unwrap();
        assert!(cb.quantise_sequence(&seq).is_err());
        assert!(cb.quantise(&[f64::NAN, 0.0]) < 2);
    }

    #[test]
    fn serde_round_trip() {
        let data = clusters(&[[0.0, 0.0], [5.0, 5.0]], 20, 1.0, 4);
        let cb = Codebook::fit(&LbgConfig { size: 4, ..LbgConfig::default() }, &data, 2).unwrap();
        let json = serde_json::to_string(&cb).unwrap();
        let back: Codebook = serde_json::from_str(&json).unwrap();
        assert_eq!((back.len(), back.dim()), (cb.len(), cb.dim()));
        // serde_json's default float parser may be one ulp off (its `float_roundtrip` feature is off).
        assert!(back.words.iter().zip(&cb.words).all(|(a, b)| (a - b).abs() <= 1e-15 * b.abs()));
        assert!(serde_json::from_str::<Codebook>(r#"{"codewords":[[1.0],[1.0,2.0]]}"#).is_err());
        assert!(serde_json::from_str::<Codebook>(r#"{"codewords":[]}"#).is_err());
    }
}
