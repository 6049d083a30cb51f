//! A depthwise convolution that tract plans like any of its own ops, for MediaPipe's hand models.
//!
//! tract 0.23 has a vectorised depthwise kernel for WebAssembly only; on x86-64 its generic
//! loop took 57% of the landmark model's time (16 depthwise layers, a tenth of the model's
//! multiply-adds; measured with `tract --profile`). Here every output row is a sum of kernel
//! taps, each a weight times a contiguous slice of a zero-padded input row: loops the compiler
//! vectorises. A stride is handled by splitting the padded plane into one plane per column
//! phase, so that a strided tap is again a contiguous slice.
//!
//! [`replace_depthwise`] swaps every float NCHW depthwise `Conv` of a typed model (one input
//! channel per group, no dilation, constant kernel and bias) for [`Depthwise`]; anything else is
//! left to tract. The models' tests against the TFLite interpreter check the result.

use tract_onnx::prelude::*;
use tract_onnx::tract_core::internal::*;
use tract_onnx::tract_core::ops::cnn::{Conv, KernelFormat};
use tract_onnx::tract_core::ops::nn::DataFormat;

/// One depthwise convolution of an NCHW float tensor of batch 1 and fixed shape.
#[derive(Debug, Clone)]
pub struct Depthwise {
    channels: usize,
    input_hw: (usize, usize),
    kernel_hw: (usize, usize),
    stride: (usize, usize),
    /// Zero rows above and below, columns left and right.
    pad: [usize; 4],
    output_hw: (usize, usize),
    /// `[channel][kernel row][kernel column]`.
    weights: Arc<Vec<f32>>,
    /// One per channel.
    bias: Arc<Vec<f32>>,
}

impl PartialEq for Depthwise {
    fn eq(&self, other: &Self) -> bool {
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        (self.channels, self.input_hw, self.kernel_hw, self.stride, self.pad, self.output_hw)
            == (other.channels, other.input_hw, other.kernel_hw, other.stride, other.pad, other.output_hw)
            && bits(&self.weights) == bits(&other.weights)
            && bits(&self.bias) == bits(&other.bias)
    }
}

// Compared by bits, so equality is reflexive even for NaN weights.
impl Eq for Depthwise {}

impl Depthwise {
    /// The op for `conv` with input shape `input` (`[1, C, H, W]`), `kernel` and `bias`, or
    /// `None` when it is not a depthwise convolution this op computes.
    fn of(conv: &Conv, input: &[usize], kernel: &Tensor, bias: &Tensor) -> TractResult<Option<Depthwise>> {
        let spec = &conv.pool_spec;
        let channels = conv.input_channels();
        let plain = conv.q_params.is_none()
            && spec.data_format == DataFormat::NCHW
            && conv.kernel_fmt == KernelFormat::OIHW
            && conv.group == channels
            && conv.output_channels() == channels
            && spec.kernel_shape.len() == 2
            && spec.dilations.as_ref().is_none_or(|d| d.iter().all(|&d| d == 1))
            && input.len() == 4
            && input[0] == 1
            && input[1] == channels
            && kernel.datum_type() == f32::datum_type()
            && kernel.shape() == [channels, 1, spec.kernel_shape[0], spec.kernel_shape[1]];
        if !plain {
            return Ok(None);
        }
        let bias: Vec<f32> = match (bias.datum_type() == f32::datum_type(), bias.len()) {
            (true, 1) => vec![bias.try_as_plain_ram()?.as_slice::<f32>()?[0]; channels],
            (true, n) if n == channels => bias.try_as_plain_ram()?.as_slice::<f32>()?.to_vec(),
            _ => return Ok(None),
        };
        let (kh, kw) = (spec.kernel_shape[0], spec.kernel_shape[1]);
        let strides = spec.strides.clone().unwrap_or_else(|| tvec![1, 1]);
        let dims = spec.padding.compute(&input[2..], &[kh, kw], &[1, 1], &strides);
        let pad = [dims[0].pad_before, dims[1].pad_before, dims[0].pad_after, dims[1].pad_after];
        let output_hw = (dims[0].convoluted, dims[1].convoluted);
        let (ph, pw) = (input[2] + pad[0] + pad[2], input[3] + pad[1] + pad[3]);
        // The padded plane must hold every tap of every output.
        if ph < kh
            || pw < kw
            || (output_hw.0 - 1) * strides[0] + kh > ph
            || (output_hw.1 - 1) * strides[1] + kw > pw
        {
            return Ok(None);
        }
        Ok(Some(Depthwise {
            channels,
            input_hw: (input[2], input[3]),
            kernel_hw: (kh, kw),
            stride: (strides[0], strides[1]),
            pad,
            output_hw,
            weights: Arc::new(kernel.try_as_plain_ram()?.as_slice::<f32>()?.to_vec()),
            bias: Arc::new(bias),
        }))
    }

    /// Computes one channel: `plane` (`H x W`) into `out` (`Ho x Wo`), with `padded` and
    /// `phases` as scratch.
    fn channel(
        &self,
        c: usize,
        plane: &[f32],
        out: &mut [f32],
        padded: &mut Vec<f32>,
        phases: &mut Vec<f32>,
    ) {
        let (h, w) = self.input_hw;
        let (kh, kw) = self.kernel_hw;
        let (sy, sx) = self.stride;
        let (ho, wo) = self.output_hw;
        let [top, left, bottom, right] = self.pad;
        let (ph, pw) = (h + top + bottom, w + left + right);
        padded.clear();
        padded.resize(ph * pw, 0.0);
        for (y, row) in plane.chunks_exact(w).enumerate() {
            let at = (y + top) * pw + left;
            padded[at..at + w].copy_from_slice(row);
        }
        // Column phase p holds padded columns p, p + sx, p + 2sx, ...: tap column k of output
        // column x reads phase k % sx at column x + k / sx.
        let qw = pw.div_ceil(sx);
        let rows: &[f32] = if sx == 1 {
            padded
        } else {
            phases.clear();
            phases.resize(sx * ph * qw, 0.0);
            for p in 0..sx {
                for y in 0..ph {
                    let src = &padded[y * pw..(y + 1) * pw];
                    let dst = &mut phases[(p * ph + y) * qw..(p * ph + y + 1) * qw];
                    for (d, s) in dst.iter_mut().zip(src.iter().skip(p).step_by(sx)) {
                        *d = *s;
                    }
                }
            }
            phases
        };
        let weights = &self.weights[c * kh * kw..(c + 1) * kh * kw];
        let bias = self.bias[c];
        for (oy, orow) in out.chunks_exact_mut(wo).take(ho).enumerate() {
            orow.fill(bias);
            for ky in 0..kh {
                let y = oy * sy + ky;
                for kx in 0..kw {
                    let wgt = weights[ky * kw + kx];
                    let (p, dx) = (kx % sx, kx / sx);
                    let start = (p * ph + y) * qw + dx;
                    let src = &rows[start..start + wo];
                    for (o, s) in orow.iter_mut().zip(src) {
                        *o += wgt * s;
                    }
                }
            }
        }
    }
}

impl Op for Depthwise {
    fn name(&self) -> StaticName {
        "MudraDepthwise".into()
    }

    fn info(&self) -> TractResult<Vec<String>> {
        Ok(vec![format!(
            "{} channels, kernel {:?}, stride {:?}, pad {:?}",
            self.channels, self.kernel_hw, self.stride, self.pad
        )])
    }

    fn validation(&self) -> Validation {
        Validation::Rounding
    }

    op_as_typed_op!();
}

impl EvalOp for Depthwise {
    fn eval(&self, _ctx: &EvalContext, inputs: TVec<TValue>) -> TractResult<TVec<TValue>> {
        let input = args_1!(inputs);
        let (h, w) = self.input_hw;
        let (ho, wo) = self.output_hw;
        ensure!(input.shape() == [1, self.channels, h, w], "depthwise: input {:?}", input.shape());
        let x = input.try_as_plain_ram()?.as_slice::<f32>()?;
        let mut out = vec![0f32; self.channels * ho * wo];
        let (mut padded, mut phases) = (Vec::new(), Vec::new());
        for (c, (plane, o)) in x.chunks_exact(h * w).zip(out.chunks_exact_mut(ho * wo)).enumerate() {
            self.channel(c, plane, o, &mut padded, &mut phases);
        }
        Ok(tvec!(Tensor::from_shape(&[1, self.channels, ho, wo], &out)?.into_tvalue()))
    }

    op_out_of_plan!();
}

impl TypedOp for Depthwise {
    fn output_facts(&self, inputs: &[&TypedFact]) -> TractResult<TVec<TypedFact>> {
        ensure!(inputs.len() == 1 && inputs[0].datum_type == f32::datum_type());
        Ok(tvec!(f32::fact([1, self.channels, self.output_hw.0, self.output_hw.1])))
    }

    as_op!();
}

/// Replaces every depthwise convolution of `model` that [`Depthwise`] computes; returns how
/// many it replaced.
pub fn replace_depthwise(model: &mut TypedModel) -> TractResult<usize> {
    let mut replaced = 0;
    for id in model.eval_order()? {
        let node = model.node(id);
        let Some(conv) = node.op_as::<Conv>() else { continue };
        if node.inputs.len() != 3 {
            continue;
        }
        let facts: Vec<&TypedFact> =
            node.inputs.iter().map(|&o| model.outlet_fact(o)).collect::<TractResult<_>>()?;
        let (Some(input), Some(kernel), Some(bias)) =
            (facts[0].shape.as_concrete(), facts[1].konst.as_ref(), facts[2].konst.as_ref())
        else {
            continue;
        };
        let Some(op) = Depthwise::of(conv, input, kernel, bias)? else { continue };
        let mut patch = TypedModelPatch::default();
        let tap = patch.tap_model(model, node.inputs[0])?;
        let wire = patch.wire_node(&node.name, op, &[tap])?;
        patch.shunt_outside(model, id.into(), wire[0])?;
        patch.obliterate(id)?;
        patch.apply(model)?;
        replaced += 1;
    }
    Ok(replaced)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A direct depthwise convolution, element by element, for comparison.
    fn direct(dw: &Depthwise, x: &[f32]) -> Vec<f32> {
        let (h, w) = dw.input_hw;
        let (kh, kw) = dw.kernel_hw;
        let (ho, wo) = dw.output_hw;
        let mut out = vec![0f32; dw.channels * ho * wo];
        for c in 0..dw.channels {
            for oy in 0..ho {
                for ox in 0..wo {
                    let mut s = dw.bias[c];
                    for ky in 0..kh {
                        for kx in 0..kw {
                            let y = (oy * dw.stride.0 + ky) as isize - dw.pad[0] as isize;
                            let xx = (ox * dw.stride.1 + kx) as isize - dw.pad[1] as isize;
                            if y >= 0 && xx >= 0 && (y as usize) < h && (xx as usize) < w {
                                s += dw.weights[(c * kh + ky) * kw + kx]
                                    * x[(c * h + y as usize) * w + xx as usize];
                            }
                        }
                    }
                    out[(c * ho + oy) * wo + ox] = s;
                }
            }
        }
        out
    }

    #[test]
    fn matches_a_direct_convolution_for_strides_and_paddings() {
        for (k, stride, pad, h, w) in [
            (3, 1, [1, 1, 1, 1], 7, 9),
            (5, 1, [2, 2, 2, 2], 8, 8),
            (5, 2, [1, 1, 2, 2], 9, 12),
            (3, 2, [0, 0, 1, 1], 6, 7),
        ] {
            let channels = 3;
            let (ph, pw) = (h + pad[0] + pad[2], w + pad[1] + pad[3]);
            let output_hw = ((ph - k) / stride + 1, (pw - k) / stride + 1);
            let dw = Depthwise {
                channels,
                input_hw: (h, w),
                kernel_hw: (k, k),
                stride: (stride, stride),
                pad,
                output_hw,
                weights: Arc::new((0..channels * k * k).map(|i| ((i * 7 % 11) as f32 - 5.0) / 4.0).collect()),
                bias: Arc::new(vec![0.5, -1.0, 2.0]),
            };
            let x: Vec<f32> = (0..channels * h * w).map(|i| ((i * 13 % 17) as f32 - 8.0) / 3.0).collect();
            let input = Tensor::from_shape(&[1, channels, h, w], &x).unwrap();
            let got = dw.eval(&EvalContext::out_of_plan(), tvec!(input.into_tvalue())).unwrap();
            let got = got[0].try_as_plain_ram().unwrap().as_slice::<f32>().unwrap();
            for (a, b) in got.iter().zip(direct(&dw, &x)) {
                assert!((a - b).abs() < 1e-4, "k {k} stride {stride}: {a} vs {b}");
            }
        }
    }
}
