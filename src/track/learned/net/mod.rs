//! mudra's own inference for MediaPipe's hand models: the ONNX graph read into channels-last
//! steps ([`graph`]) and run by vectorised kernels ([`kernels`]).
//!
//! Why not tract alone: tract 0.23 vectorises depthwise convolutions for WebAssembly only, and
//! on x86-64 they took 57% of the landmark model's time though they hold a tenth of its
//! multiply-adds (`tract --profile`). Channels-last, a depthwise tap is a multiply-add over a
//! pixel's contiguous channels, and a pointwise convolution is one matrix product. The models'
//! tests against the TFLite interpreter's outputs check the result; a graph with anything else
//! in it is left to tract ([`graph::Unsupported`]).

mod graph;
mod kernels;
mod simd;

use std::path::{Path, PathBuf};

use tract_onnx::prelude::Framework;

pub use graph::Unsupported;
use graph::{Graph, Layout, Op};

use crate::{Error, Result};

/// Denormal floats flushed to zero while it lives, and the caller's setting restored after.
///
/// The activations of these models carry values below `f32::MIN_POSITIVE`, and each arithmetic
/// operation on one costs the CPU about a hundred cycles (the landmark model ran 30% slower with
/// them); TFLite's kernels flush them too. The results differ by less than 1e-37.
struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    fn on() -> FlushDenormals {
        #[cfg(target_arch = "x86_64")]
        #[allow(deprecated)] // the intrinsics' replacement is inline assembly
        {
            use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
            // SAFETY: SSE is part of x86-64; bits 15 (flush to zero) and 6 (denormals are zero)
            // change only how denormals round, for this thread until `drop`.
            let saved = unsafe { _mm_getcsr() };
            unsafe { _mm_setcsr(saved | 0x8040) };
            FlushDenormals { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushDenormals {}
    }
}

impl Drop for FlushDenormals {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        #[allow(deprecated)]
        // SAFETY: restores the value read in `on`.
        unsafe {
            std::arch::x86_64::_mm_setcsr(self.saved)
        };
    }
}

/// A planned network: its steps and the buffers they write, reused from run to run.
pub struct Net {
    path: PathBuf,
    graph: Graph,
    /// Which buffer holds each value while it lives.
    slot_of: Vec<usize>,
    buffers: Vec<Vec<f32>>,
}

impl std::fmt::Debug for Net {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Net")
            .field("path", &self.path)
            .field("steps", &self.graph.steps.len())
            .field("buffers", &self.buffers.len())
            .finish()
    }
}

impl Net {
    /// Reads the ONNX model at `path` for an input of shape `[1, c, h, w]`. The outer error is
    /// a file that cannot be read; the inner one, a graph this engine does not compute.
    pub fn load(path: &Path, input_shape: &[usize]) -> Result<std::result::Result<Net, Unsupported>> {
        let proto = tract_onnx::onnx().proto_model_for_path(path).map_err(|e| Error::Model {
            path: path.to_path_buf(),
            message: format!("cannot read the ONNX model: {e:#}"),
        })?;
        let Some(g) = proto.graph.as_ref() else {
            return Ok(Err(Unsupported("the model has no graph".into())));
        };
        Ok(graph::parse(g, input_shape).map(|graph| Net::plan(path, graph)))
    }

    /// Gives each value a buffer, reusing the buffers of values no later step reads.
    fn plan(path: &Path, graph: Graph) -> Net {
        let n = graph.values.len();
        let mut last_read = vec![0usize; n];
        for (i, s) in graph.steps.iter().enumerate() {
            for &v in &s.inputs {
                last_read[v] = i;
            }
        }
        for &o in &graph.outputs {
            last_read[o] = usize::MAX;
        }
        let mut slot_of = vec![usize::MAX; n];
        let mut sizes: Vec<usize> = Vec::new();
        let mut free: Vec<usize> = Vec::new();
        let mut take = |len: usize, free: &mut Vec<usize>| -> usize {
            // The smallest free buffer that holds `len`, else the largest grown, else a new one.
            let fits =
                free.iter().enumerate().filter(|&(_, &s)| sizes[s] >= len).min_by_key(|&(_, &s)| sizes[s]);
            let pick = fits.map(|(i, _)| i).or_else(|| (0..free.len()).max_by_key(|&i| sizes[free[i]]));
            match pick {
                Some(i) => {
                    let s = free.swap_remove(i);
                    sizes[s] = sizes[s].max(len);
                    s
                }
                None => {
                    sizes.push(len);
                    sizes.len() - 1
                }
            }
        };
        slot_of[graph.input] = take(graph.values[graph.input].len(), &mut free);
        for (i, s) in graph.steps.iter().enumerate() {
            slot_of[s.output] = take(graph.values[s.output].len(), &mut free);
            for &v in &s.inputs {
                if last_read[v] == i && !free.contains(&slot_of[v]) {
                    free.push(slot_of[v]);
                }
            }
        }
        let buffers = sizes.iter().map(|&len| vec![0.0; len]).collect();
        Net { path: path.to_path_buf(), graph, slot_of, buffers }
    }

    /// Runs the network on `input` (`[1, c, h, w]` row-major, as ONNX has it) and returns every
    /// output flattened row-major in ONNX's layout, in the model's output order (unchecked for
    /// NaN: [`super::Engine::run`] checks either engine's outputs).
    pub fn run(&mut self, input: &[f32]) -> Result<Vec<Vec<f32>>> {
        let g = &self.graph;
        let Layout::Spatial { h, w, c } = g.values[g.input] else {
            return Err(Error::data("the network's input is not an image"));
        };
        if input.len() != h * w * c {
            return Err(Error::Model {
                path: self.path.clone(),
                message: format!("input of {} values, the model takes 1 x {c} x {h} x {w}", input.len()),
            });
        }
        let x = &mut self.buffers[self.slot_of[g.input]];
        let plane = h * w;
        for (p, px) in x[..plane * c].chunks_exact_mut(c).enumerate() {
            for (ch, v) in px.iter_mut().enumerate() {
                *v = input[ch * plane + p];
            }
        }
        let _flush = FlushDenormals::on();
        for step in &g.steps {
            let layout = &g.values[step.output];
            let slot = self.slot_of[step.output];
            let mut out = std::mem::take(&mut self.buffers[slot]);
            let o = &mut out[..layout.len()];
            let ins: Vec<&[f32]> =
                step.inputs.iter().map(|&v| &self.buffers[self.slot_of[v]][..g.values[v].len()]).collect();
            let channels = match layout {
                Layout::Spatial { c, .. } => *c,
                Layout::Plain(_) => 1,
            };
            match &step.op {
                Op::Conv(conv) => conv.run(ins[0], o),
                Op::Add(act) => kernels::add(ins[0], ins[1], o, act, channels),
                Op::Act(act) => {
                    o.copy_from_slice(ins[0]);
                    act.apply_all(o, channels);
                }
                Op::Sigmoid => kernels::sigmoid(ins[0], o),
                Op::MeanPlane { hw, c } => kernels::mean_plane(ins[0], o, *hw, *c),
                Op::Dense { k, w, b } => kernels::dense_layer(ins[0], w, b, o, *k),
                Op::MaxPool(pool) => pool.run(ins[0], o),
                Op::Pad { input, before, after, value } => {
                    kernels::pad(ins[0], o, *input, *before, *after, *value)
                }
                Op::Resize(r) => r.run(ins[0], o),
                Op::Copy => o.copy_from_slice(ins[0]),
                Op::Concat { outer, chunks } => kernels::concat(&ins, chunks, *outer, o),
            }
            self.buffers[slot] = out;
        }
        let mut outputs = Vec::with_capacity(g.outputs.len());
        for &v in &g.outputs {
            let data = &self.buffers[self.slot_of[v]][..g.values[v].len()];
            let flat = match g.values[v] {
                // Back to ONNX's channels-first order.
                Layout::Spatial { h, w, c } => {
                    let mut t = vec![0.0; data.len()];
                    for (p, px) in data.chunks_exact(c).enumerate() {
                        for (ch, &val) in px.iter().enumerate() {
                            t[ch * h * w + p] = val;
                        }
                    }
                    t
                }
                Layout::Plain(_) => data.to_vec(),
            };
            outputs.push(flat);
        }
        Ok(outputs)
    }
}
