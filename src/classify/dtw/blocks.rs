//! Templates interleaved in blocks of [`LANES`](super::LANES), so that one pass of the
//! recurrence serves a whole block, and the LB_Keogh envelopes that prune them.

use std::collections::BTreeMap;

use super::{Band, LANES, SMALL_LANES};
use crate::sequence::Sequence;

/// Up to `lanes` templates of one length, interleaved: value `c` of row `j` of lane `l` is at
/// `data[(j * dim + c) * lanes + l]`. Unused lanes repeat lane 0 and are never reported.
#[derive(Clone, Debug)]
pub(super) struct Block {
    pub(super) len: usize,
    /// [`LANES`] or [`SMALL_LANES`].
    pub(super) lanes: usize,
    pub(super) data: Vec<f64>,
    /// LB_Keogh envelopes (same layout) for queries of the block's own length, when banded.
    pub(super) upper: Vec<f64>,
    pub(super) lower: Vec<f64>,
    /// Template index per used lane.
    pub(super) members: Vec<usize>,
}

/// Groups templates by length into interleaved blocks. Within a length, templates are dealt out
/// class by class in turn (the first of every class, then the second, ...) so that the first
/// blocks give every class a best-so-far that later blocks can be pruned against.
pub(super) fn build_blocks(
    templates: &[Sequence],
    labels: &[usize],
    dim: usize,
    band: Option<Band>,
) -> Vec<Block> {
    let mut by_len: BTreeMap<usize, BTreeMap<usize, Vec<usize>>> = BTreeMap::new();
    for (t, s) in templates.iter().enumerate() {
        by_len.entry(s.len()).or_default().entry(labels[t]).or_default().push(t);
    }
    let mut blocks = Vec::new();
    for (len, per_class) in by_len {
        let mut order = Vec::new();
        let deepest = per_class.values().map(Vec::len).max().unwrap_or(0);
        for r in 0..deepest {
            order.extend(per_class.values().filter_map(|v| v.get(r).copied()));
        }
        for chunk in order.chunks(LANES) {
            // A short last block runs at half width rather than wasting lanes.
            let lanes = if chunk.len() <= SMALL_LANES { SMALL_LANES } else { LANES };
            let mut data = vec![0.0; len * dim * lanes];
            for l in 0..lanes {
                let src = templates[chunk[l.min(chunk.len() - 1)]].as_slice();
                for (k, v) in src.iter().enumerate() {
                    data[k * lanes + l] = *v;
                }
            }
            let (upper, lower) = match band {
                Some(b) => envelopes(&data, len, dim * lanes, b.radius(len, len)),
                None => (Vec::new(), Vec::new()),
            };
            blocks.push(Block { len, lanes, data, upper, lower, members: chunk.to_vec() });
        }
    }
    blocks
}

/// Running max and min over `|j - i| <= w` of every one of the `width` values of a row.
fn envelopes(data: &[f64], m: usize, width: usize, w: usize) -> (Vec<f64>, Vec<f64>) {
    let mut upper = vec![f64::NEG_INFINITY; data.len()];
    let mut lower = vec![f64::INFINITY; data.len()];
    for i in 0..m {
        for j in i.saturating_sub(w)..=(i + w).min(m - 1) {
            for k in 0..width {
                let v = data[j * width + k];
                let o = i * width + k;
                upper[o] = upper[o].max(v);
                lower[o] = lower[o].min(v);
            }
        }
    }
    (upper, lower)
}

/// True when LB_Keogh shows that no lane can beat its threshold. The bound sums its terms in
/// another order than the recurrence does, so it is shrunk by a relative 1e-9 (far above any
/// rounding difference) before it may prune.
#[inline(always)]
pub(super) fn lb_keogh_lanes<const L: usize>(q: &[f64], blk: &Block, thr: &[f64; L]) -> bool {
    let mut lb = [0.0; L];
    for ((&qv, u), lo) in q.iter().zip(blk.upper.chunks_exact(L)).zip(blk.lower.chunks_exact(L)) {
        for l in 0..L {
            let x = if qv > u[l] {
                qv - u[l]
            } else if qv < lo[l] {
                lo[l] - qv
            } else {
                0.0
            };
            lb[l] = x.mul_add(x, lb[l]);
        }
    }
    lb.iter().zip(thr).all(|(l, t)| l * (1.0 - 1e-9) >= *t)
}
