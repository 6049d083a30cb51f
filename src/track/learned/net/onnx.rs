//! Reading an ONNX graph (MediaPipe's models converted by tflite2onnx) into a [`Graph`]: the
//! path before the `.tflite` reader, kept with tract (`tract` feature) for the tests that compare
//! the two readers and for models only tract computes.
//!
//! Only what MediaPipe's hand models use is read (convolutions of every kind, clip, PReLU, add,
//! sigmoid, mean over the plane, dense layers, max pooling, padding, bilinear resizing, and the
//! transposes, reshapes and concatenations of the detector's head). Anything else, or an
//! attribute outside what [`super::kernels`] computes, is [`Unsupported`](super::graph::Unsupported) and the caller keeps
//! tract.

use std::collections::HashMap;

use tract_onnx::pb::{AttributeProto, NodeProto, TensorProto};

use super::graph::{Graph, Layout, Op, Parse, Step, fuse_activations, same_pads, unsupported, window_out};
use super::kernels::{Act, Conv, ConvKind, Pool, Resize};

fn attr<'a>(node: &'a NodeProto, name: &str) -> Option<&'a AttributeProto> {
    node.attribute.iter().find(|a| a.name == name)
}

fn ints(node: &NodeProto, name: &str) -> Option<Vec<usize>> {
    attr(node, name).map(|a| a.ints.iter().map(|&i| i.max(0) as usize).collect())
}

fn int(node: &NodeProto, name: &str, default: i64) -> i64 {
    attr(node, name).map_or(default, |a| a.i)
}

fn text(node: &NodeProto, name: &str) -> Option<String> {
    attr(node, name).map(|a| String::from_utf8_lossy(&a.s).into_owned())
}

/// A constant tensor's dimensions and values (floats, or integers as floats).
struct Constant {
    dims: Vec<usize>,
    values: Vec<f32>,
}

fn constant(t: &TensorProto) -> Parse<Constant> {
    let dims: Vec<usize> = t.dims.iter().map(|&d| d.max(0) as usize).collect();
    let n: usize = dims.iter().product();
    // ONNX data types: 1 float, 6 int32, 7 int64.
    let values: Vec<f32> = match t.data_type {
        1 if !t.raw_data.is_empty() => {
            t.raw_data.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
        }
        1 => t.float_data.clone(),
        7 if !t.raw_data.is_empty() => t
            .raw_data
            .chunks_exact(8)
            .map(|b| i64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]) as f32)
            .collect(),
        7 => t.int64_data.iter().map(|&v| v as f32).collect(),
        6 if !t.raw_data.is_empty() => {
            t.raw_data.chunks_exact(4).map(|b| i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32).collect()
        }
        6 => t.int32_data.iter().map(|&v| v as f32).collect(),
        other => return unsupported(format!("constant {:?} of data type {other}", t.name)),
    };
    if values.len() != n {
        return unsupported(format!(
            "constant {:?}: {} values for dimensions {dims:?}",
            t.name,
            values.len()
        ));
    }
    Ok(Constant { dims, values })
}

struct Builder {
    constants: HashMap<String, Constant>,
    ids: HashMap<String, usize>,
    values: Vec<Layout>,
    steps: Vec<Step>,
}

impl Builder {
    fn value(&self, name: &str) -> Parse<usize> {
        match self.ids.get(name) {
            Some(&id) => Ok(id),
            None => unsupported(format!("input {name:?} is neither computed nor a graph input")),
        }
    }

    fn constant(&self, name: &str) -> Parse<&Constant> {
        match self.constants.get(name) {
            Some(c) => Ok(c),
            None => unsupported(format!("{name:?} is not a constant")),
        }
    }

    fn define(&mut self, name: &str, layout: Layout) -> usize {
        self.values.push(layout);
        let id = self.values.len() - 1;
        self.ids.insert(name.to_string(), id);
        id
    }

    fn push(&mut self, node: &NodeProto, op: Op, inputs: Vec<usize>, layout: Layout) -> Parse<()> {
        let Some(name) = node.output.first() else {
            return unsupported(format!("{} without output", node.op_type));
        };
        let output = self.define(name, layout);
        self.steps.push(Step { op, inputs, output });
        Ok(())
    }

    fn spatial(&self, id: usize, op: &str) -> Parse<(usize, usize, usize)> {
        match self.values[id] {
            Layout::Spatial { h, w, c } => Ok((h, w, c)),
            ref other => unsupported(format!("{op} on a {other:?} tensor")),
        }
    }

    fn node(&mut self, node: &NodeProto) -> Parse<()> {
        let op = node.op_type.as_str();
        let first = node.input.first().map(String::as_str).unwrap_or("");
        match op {
            "Conv" => {
                let x = self.value(first)?;
                let (h, w, cin) = self.spatial(x, op)?;
                let conv = self.conv(node, (h, w, cin))?;
                let (oh, ow) = conv.out_hw;
                let layout = Layout::Spatial { h: oh, w: ow, c: conv.cout };
                self.push(node, Op::Conv(conv), vec![x], layout)
            }
            "Clip" => {
                let x = self.value(first)?;
                let bound = |i: usize, attr_name: &str, default: f32| -> Parse<f32> {
                    match node.input.get(i).filter(|s| !s.is_empty()) {
                        Some(name) => match self.constant(name)?.values.as_slice() {
                            [v] => Ok(*v),
                            _ => unsupported("Clip with a non-scalar bound"),
                        },
                        None => Ok(attr(node, attr_name).map_or(default, |a| a.f)),
                    }
                };
                let act = Act::Clip(bound(1, "min", f32::NEG_INFINITY)?, bound(2, "max", f32::INFINITY)?);
                let layout = self.values[x].clone();
                self.push(node, Op::Act(act), vec![x], layout)
            }
            "PRelu" => {
                let x = self.value(first)?;
                let (_, _, c) = self.spatial(x, op)?;
                let slope = self.constant(node.input.get(1).map_or("", String::as_str))?;
                if slope.values.len() != c {
                    return unsupported("PRelu slopes not one per channel");
                }
                let act = Act::PRelu(slope.values.clone());
                let layout = self.values[x].clone();
                self.push(node, Op::Act(act), vec![x], layout)
            }
            "Add" => {
                let a = self.value(first)?;
                let b = self.value(node.input.get(1).map_or("", String::as_str))?;
                if self.values[a] != self.values[b] {
                    return unsupported("Add of tensors of different shapes");
                }
                let layout = self.values[a].clone();
                self.push(node, Op::Add(Act::None), vec![a, b], layout)
            }
            "Sigmoid" => {
                let x = self.value(first)?;
                let layout = self.values[x].clone();
                self.push(node, Op::Sigmoid, vec![x], layout)
            }
            "ReduceMean" => {
                let x = self.value(first)?;
                let (h, w, c) = self.spatial(x, op)?;
                if ints(node, "axes").as_deref() != Some(&[2, 3]) {
                    return unsupported("ReduceMean over axes other than the plane");
                }
                let layout = if int(node, "keepdims", 1) == 0 {
                    Layout::Plain(vec![1, c])
                } else {
                    Layout::Spatial { h: 1, w: 1, c }
                };
                self.push(node, Op::MeanPlane { hw: h * w, c }, vec![x], layout)
            }
            "Gemm" => self.gemm(node),
            "MaxPool" => {
                let x = self.value(first)?;
                let (h, w, c) = self.spatial(x, op)?;
                let kernel = ints(node, "kernel_shape").unwrap_or_default();
                let strides = ints(node, "strides").unwrap_or_else(|| vec![1, 1]);
                let [kh, kw] = kernel[..] else { return unsupported("MaxPool not 2-D") };
                let [sy, sx] = strides[..] else { return unsupported("MaxPool strides not 2-D") };
                if int(node, "ceil_mode", 0) != 0
                    || ints(node, "dilations").is_some_and(|d| d.iter().any(|&d| d != 1))
                {
                    return unsupported("MaxPool with ceil_mode or dilations");
                }
                let (pads, out_hw) = self.window(node, (h, w), (kh, kw), (sy, sx))?;
                let pool = Pool { c, in_hw: (h, w), kernel: (kh, kw), stride: (sy, sx), pad: pads, out_hw };
                let layout = Layout::Spatial { h: out_hw.0, w: out_hw.1, c };
                self.push(node, Op::MaxPool(pool), vec![x], layout)
            }
            "Pad" => {
                let x = self.value(first)?;
                let (h, w, c) = self.spatial(x, op)?;
                if text(node, "mode").is_some_and(|m| m != "constant") {
                    return unsupported("Pad not constant");
                }
                let pads: Vec<usize> = match node.input.get(1).filter(|s| !s.is_empty()) {
                    Some(name) => {
                        let p = self.constant(name)?;
                        if p.values.iter().any(|&v| v < 0.0) {
                            return unsupported("Pad with negative pads");
                        }
                        p.values.iter().map(|&v| v as usize).collect()
                    }
                    None => ints(node, "pads").unwrap_or_default(),
                };
                let value = match node.input.get(2).filter(|s| !s.is_empty()) {
                    Some(name) => self.constant(name)?.values.first().copied().unwrap_or(0.0),
                    None => attr(node, "value").map_or(0.0, |a| a.f),
                };
                let [0, cb, hb, wb, 0, ce, he, we] = pads[..] else { return unsupported("Pad of the batch") };
                let layout = Layout::Spatial { h: h + hb + he, w: w + wb + we, c: c + cb + ce };
                let op = Op::Pad { input: [h, w, c], before: [hb, wb, cb], after: [he, we, ce], value };
                self.push(node, op, vec![x], layout)
            }
            "Resize" => {
                let x = self.value(first)?;
                let (h, w, c) = self.spatial(x, op)?;
                if text(node, "mode").as_deref() != Some("linear")
                    || text(node, "coordinate_transformation_mode").as_deref() != Some("half_pixel")
                {
                    return unsupported("Resize other than linear with half-pixel centres");
                }
                let sizes = match node.input.get(3).filter(|s| !s.is_empty()) {
                    Some(name) => self.constant(name)?.values.clone(),
                    None => return unsupported("Resize by scales"),
                };
                let [n, sc, oh, ow] = sizes[..] else { return unsupported("Resize sizes not 4-D") };
                if n != 1.0 || sc as usize != c || oh < 1.0 || ow < 1.0 {
                    return unsupported("Resize of batch or channels");
                }
                let resize = Resize { c, in_hw: (h, w), out_hw: (oh as usize, ow as usize) };
                let layout = Layout::Spatial { h: oh as usize, w: ow as usize, c };
                self.push(node, Op::Resize(resize), vec![x], layout)
            }
            "Transpose" => {
                let x = self.value(first)?;
                let (h, w, c) = self.spatial(x, op)?;
                // NCHW to NHWC is how the data already lies.
                if ints(node, "perm").as_deref() != Some(&[0, 2, 3, 1]) {
                    return unsupported("Transpose other than to channels-last");
                }
                self.push(node, Op::Copy, vec![x], Layout::Plain(vec![1, h, w, c]))
            }
            "Reshape" => {
                let x = self.value(first)?;
                if matches!(self.values[x], Layout::Spatial { h, w, .. } if h * w > 1) {
                    return unsupported("Reshape of a channels-last tensor");
                }
                let n = self.values[x].len();
                let target = self.constant(node.input.get(1).map_or("", String::as_str))?.values.clone();
                let known: usize = target.iter().filter(|&&d| d > 0.0).map(|&d| d as usize).product();
                let mut dims = Vec::with_capacity(target.len());
                for &d in &target {
                    dims.push(match d {
                        d if d > 0.0 => d as usize,
                        -1.0 if known > 0 && n.is_multiple_of(known) => n / known,
                        _ => return unsupported("Reshape with a zero dimension"),
                    });
                }
                if dims.iter().product::<usize>() != n {
                    return unsupported("Reshape that changes the number of values");
                }
                self.push(node, Op::Copy, vec![x], Layout::Plain(dims))
            }
            "Concat" => {
                let ids = node.input.iter().map(|n| self.value(n)).collect::<Parse<Vec<_>>>()?;
                let mut shapes = Vec::new();
                for &id in &ids {
                    match &self.values[id] {
                        Layout::Plain(d) => shapes.push(d.clone()),
                        _ => return unsupported("Concat of channels-last tensors"),
                    }
                }
                let rank = shapes[0].len() as i64;
                let axis = int(node, "axis", 0);
                let axis = if axis < 0 { axis + rank } else { axis } as usize;
                if axis >= rank as usize
                    || shapes.iter().any(|s| {
                        s.len() != rank as usize || (0..s.len()).any(|i| i != axis && s[i] != shapes[0][i])
                    })
                {
                    return unsupported("Concat of mismatched shapes");
                }
                let outer: usize = shapes[0][..axis].iter().product();
                let chunks = shapes.iter().map(|s| s[axis..].iter().product()).collect();
                let mut dims = shapes[0].clone();
                dims[axis] = shapes.iter().map(|s| s[axis]).sum();
                self.push(node, Op::Concat { outer, chunks }, ids, Layout::Plain(dims))
            }
            other => unsupported(format!("operator {other}")),
        }
    }

    /// The pads and output size of a sliding window (a convolution's or a pooling's) over
    /// `hw`; a zero stride or kernel, or a kernel larger than its padded input, is refused.
    fn window(
        &self,
        node: &NodeProto,
        hw: (usize, usize),
        k: (usize, usize),
        s: (usize, usize),
    ) -> Parse<([usize; 4], (usize, usize))> {
        if s.0 == 0 || s.1 == 0 {
            return unsupported(format!("{} with a zero stride", node.op_type));
        }
        let p = self.pads(node, hw, k, s)?;
        Ok((p, window_out(&node.op_type, hw, k, s, p)?))
    }

    /// Explicit pads `[top, left, bottom, right]`, from `pads` or `auto_pad`.
    fn pads(
        &self,
        node: &NodeProto,
        hw: (usize, usize),
        k: (usize, usize),
        s: (usize, usize),
    ) -> Parse<[usize; 4]> {
        match text(node, "auto_pad").as_deref() {
            None | Some("NOTSET") => match ints(node, "pads") {
                None => Ok([0; 4]),
                Some(p) if p.len() == 4 => Ok([p[0], p[1], p[2], p[3]]),
                Some(_) => unsupported("pads not 2-D"),
            },
            Some("VALID") => Ok([0; 4]),
            Some(mode @ ("SAME_UPPER" | "SAME_LOWER")) => Ok(same_pads(hw, k, s, mode == "SAME_LOWER")),
            Some(other) => unsupported(format!("auto_pad {other}")),
        }
    }

    fn conv(&self, node: &NodeProto, (h, w, cin): (usize, usize, usize)) -> Parse<Conv> {
        let weight = self.constant(node.input.get(1).map_or("", String::as_str))?;
        let [cout, per_group, kh, kw] = weight.dims[..] else { return unsupported("Conv kernel not 4-D") };
        let group = int(node, "group", 1) as usize;
        if ints(node, "dilations").is_some_and(|d| d.iter().any(|&d| d != 1)) {
            return unsupported("dilated Conv");
        }
        let strides = ints(node, "strides").unwrap_or_else(|| vec![1, 1]);
        let [sy, sx] = strides[..] else { return unsupported("Conv strides not 2-D") };
        let (pad, out_hw) = self.window(node, (h, w), (kh, kw), (sy, sx))?;
        let bias = match node.input.get(2).filter(|s| !s.is_empty()) {
            Some(name) => self.constant(name)?.values.clone(),
            None => vec![0.0; cout],
        };
        if bias.len() != cout {
            return unsupported("Conv bias not one per output channel");
        }
        let wv = &weight.values;
        // The kernels read weights output-channel-fastest.
        let (kind, weights) = if group == 1 && per_group == cin {
            if kh == 1 && kw == 1 && sy == 1 && sx == 1 && pad == [0; 4] {
                (ConvKind::Pointwise, super::graph::pointwise_weights(wv, cin, cout))
            } else {
                let mut t = vec![0.0; kh * kw * cin * cout];
                for o in 0..cout {
                    for i in 0..cin {
                        for y in 0..kh {
                            for x in 0..kw {
                                t[((y * kw + x) * cin + i) * cout + o] =
                                    wv[((o * cin + i) * kh + y) * kw + x];
                            }
                        }
                    }
                }
                (ConvKind::Dense, t)
            }
        } else if group == cin && cout == cin && per_group == 1 {
            let mut t = vec![0.0; kh * kw * cin];
            for c in 0..cin {
                for y in 0..kh {
                    for x in 0..kw {
                        t[(y * kw + x) * cin + c] = wv[(c * kh + y) * kw + x];
                    }
                }
            }
            (ConvKind::Depthwise, t)
        } else {
            return unsupported(format!("grouped Conv ({group} groups of {per_group})"));
        };
        Ok(Conv {
            kind,
            cin,
            cout,
            kernel: (kh, kw),
            stride: (sy, sx),
            pad,
            in_hw: (h, w),
            out_hw,
            weights,
            bias,
            act: Act::None,
        })
    }

    fn gemm(&mut self, node: &NodeProto) -> Parse<()> {
        let x = self.value(node.input.first().map_or("", String::as_str))?;
        let k = match &self.values[x] {
            Layout::Plain(d) if d.len() == 2 && d[0] == 1 => d[1],
            Layout::Spatial { h: 1, w: 1, c } => *c,
            other => return unsupported(format!("Gemm on {other:?}")),
        };
        if int(node, "transA", 0) != 0
            || attr(node, "alpha").is_some_and(|a| a.f != 1.0)
            || attr(node, "beta").is_some_and(|a| a.f != 1.0)
        {
            return unsupported("Gemm with transA, alpha or beta");
        }
        let b = self.constant(node.input.get(1).map_or("", String::as_str))?;
        let trans_b = int(node, "transB", 0) != 0;
        let n = match (trans_b, &b.dims[..]) {
            (true, &[n, kk]) if kk == k => n,
            (false, &[kk, n]) if kk == k => n,
            _ => return unsupported("Gemm weights of the wrong shape"),
        };
        let mut w = vec![0.0; n * k];
        for j in 0..n {
            for i in 0..k {
                w[j * k + i] = if trans_b { b.values[j * k + i] } else { b.values[i * n + j] };
            }
        }
        let bias = match node.input.get(2).filter(|s| !s.is_empty()) {
            Some(name) => match self.constant(name)?.values.as_slice() {
                [v] => vec![*v; n],
                v if v.len() == n => v.to_vec(),
                _ => return unsupported("Gemm bias of the wrong shape"),
            },
            None => vec![0.0; n],
        };
        self.push(node, Op::Dense { k, w, b: bias }, vec![x], Layout::Plain(vec![1, n]))
    }
}

/// Reads `graph` for an input of ONNX shape `[1, c, h, w]`.
pub fn parse(graph: &tract_onnx::pb::GraphProto, input_shape: &[usize]) -> Parse<Graph> {
    let [1, c, h, w] = input_shape[..] else { return unsupported("an input other than [1, c, h, w]") };
    let mut b =
        Builder { constants: HashMap::new(), ids: HashMap::new(), values: Vec::new(), steps: Vec::new() };
    for t in &graph.initializer {
        b.constants.insert(t.name.clone(), constant(t)?);
    }
    let inputs: Vec<&str> =
        graph.input.iter().map(|i| i.name.as_str()).filter(|n| !b.constants.contains_key(*n)).collect();
    let [input_name] = inputs[..] else { return unsupported("a graph with more than one input") };
    let input = b.define(input_name, Layout::Spatial { h, w, c });
    for node in &graph.node {
        if node.op_type == "Constant" {
            let Some(t) = attr(node, "value").and_then(|a| a.t.as_ref()) else {
                return unsupported("a Constant without a tensor value");
            };
            let Some(name) = node.output.first() else { return unsupported("a Constant without output") };
            b.constants.insert(name.clone(), constant(t)?);
            continue;
        }
        b.node(node)?;
    }
    let outputs = graph.output.iter().map(|o| b.value(&o.name)).collect::<Parse<Vec<_>>>()?;
    let mut graph = Graph { values: b.values, input, outputs, steps: b.steps };
    fuse_activations(&mut graph);
    Ok(graph)
}
