//! A gesture as the classifiers see it: a sequence of feature vectors, one per frame (or per time
//! step for series data), stored row-major.

use serde::{Deserialize, Serialize};

/// `len()` rows of `dim` values each, row-major. Video gestures have one row per sampled frame;
/// time series (gloves, accelerometers, fingertip paths) one row per time step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sequence {
    dim: usize,
    data: Vec<f64>,
}

impl Sequence {
    /// An empty sequence of vectors of size `dim`.
    pub fn new(dim: usize) -> Self {
        Sequence { dim, data: Vec::new() }
    }

    /// Wraps row-major data; `data.len()` must be a multiple of `dim`.
    pub fn from_vec(dim: usize, data: Vec<f64>) -> crate::Result<Self> {
        if dim == 0 || !data.len().is_multiple_of(dim) {
            return Err(crate::Error::data(format!(
                "a sequence of {} values cannot be split into rows of {dim}",
                data.len()
            )));
        }
        Ok(Sequence { dim, data })
    }

    /// Builds a sequence from rows, which must all have the same length.
    pub fn from_rows(rows: &[Vec<f64>]) -> crate::Result<Self> {
        let dim = rows.first().map_or(0, |r| r.len());
        if rows.iter().any(|r| r.len() != dim) {
            return Err(crate::Error::data("rows of a sequence differ in length"));
        }
        Self::from_vec(dim.max(1), rows.concat())
    }

    /// Appends one row.
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.dim, "row length does not match the sequence's dimension");
        self.data.extend_from_slice(row);
    }

    /// Size of each vector.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of rows (frames, time steps).
    pub fn len(&self) -> usize {
        self.data.len() / self.dim
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// All rows in order.
    pub fn rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.data.chunks_exact(self.dim)
    }

    /// The row-major values.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// The mean over rows (System B's gesture feature). All zeros for an empty sequence.
    pub fn mean(&self) -> Vec<f64> {
        let mut m = vec![0.0; self.dim];
        for r in self.rows() {
            for (a, b) in m.iter_mut().zip(r) {
                *a += b;
            }
        }
        let n = self.len().max(1) as f64;
        m.iter_mut().for_each(|a| *a /= n);
        m
    }
}
