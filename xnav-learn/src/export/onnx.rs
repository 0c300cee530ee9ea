//! A small ONNX writer: the protobuf wire format of the few `onnx.proto` messages a policy
//! graph needs (model, graph, node, attribute, tensor, value info), written by hand from the
//! schema's field numbers. No protobuf or ONNX crate is needed: the messages are few, the
//! format is stable (IR version 8, opset 17), and a dependency would cost more compile time than
//! these 200 lines. onnxruntime reads the result (`tests/export.rs`).

/// The ONNX operator set the graphs use (17: `LayerNormalization`).
pub const OPSET: i64 = 17;
/// The IR version that goes with opset 17.
const IR_VERSION: i64 = 8;
/// `TensorProto.DataType.FLOAT`.
const FLOAT: i64 = 1;
/// `TensorProto.DataType.INT64`.
const INT64: i64 = 7;
/// `TensorProto.DataType.DOUBLE`: the diffusion sampler's state, kept in f64 as xnav keeps it.
pub const DOUBLE: i64 = 11;

/// One protobuf message being written.
#[derive(Default, Clone)]
struct Message(Vec<u8>);

impl Message {
    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.0.push((v as u8) | 0x80);
            v >>= 7;
        }
        self.0.push(v as u8);
    }

    fn tag(&mut self, field: u32, wire: u8) {
        self.varint(u64::from(field) << 3 | u64::from(wire));
    }

    fn int(&mut self, field: u32, v: i64) {
        self.tag(field, 0);
        self.varint(v as u64);
    }

    fn float(&mut self, field: u32, v: f32) {
        self.tag(field, 5);
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    fn bytes(&mut self, field: u32, b: &[u8]) {
        self.tag(field, 2);
        self.varint(b.len() as u64);
        self.0.extend_from_slice(b);
    }

    fn string(&mut self, field: u32, s: &str) {
        self.bytes(field, s.as_bytes());
    }

    fn message(&mut self, field: u32, m: &Message) {
        self.bytes(field, &m.0);
    }
}

/// A node attribute.
#[derive(Debug, Clone)]
pub enum Attribute {
    /// A float.
    Float(&'static str, f32),
    /// An integer.
    Int(&'static str, i64),
    /// A list of integers.
    Ints(&'static str, Vec<i64>),
}

impl Attribute {
    fn encode(&self) -> Message {
        let mut m = Message::default();
        match self {
            Attribute::Float(name, v) => {
                m.string(1, name);
                m.float(2, *v);
                m.int(20, 1);
            }
            Attribute::Int(name, v) => {
                m.string(1, name);
                m.int(3, *v);
                m.int(20, 2);
            }
            Attribute::Ints(name, vs) => {
                m.string(1, name);
                for v in vs {
                    m.int(8, *v);
                }
                m.int(20, 7);
            }
        }
        m
    }
}

/// A dimension of a graph input or output: fixed, or named (the batch).
#[derive(Debug, Clone)]
pub enum Dim {
    /// A fixed size.
    Fixed(usize),
    /// A size given at run time, by name.
    Named(&'static str),
}

fn value_info(name: &str, dims: &[Dim]) -> Message {
    let mut shape = Message::default();
    for d in dims {
        let mut dim = Message::default();
        match d {
            Dim::Fixed(n) => dim.int(1, *n as i64),
            Dim::Named(s) => dim.string(2, s),
        }
        shape.message(1, &dim);
    }
    let mut tensor = Message::default();
    tensor.int(1, FLOAT);
    tensor.message(2, &shape);
    let mut ty = Message::default();
    ty.message(1, &tensor);
    let mut info = Message::default();
    info.string(1, name);
    info.message(2, &ty);
    info
}

/// A graph being built: nodes in order, their weights as initializers, and the named inputs and
/// outputs. Every value gets a fresh name, so nodes are written as plain function calls.
#[derive(Default)]
pub struct Graph {
    nodes: Vec<Message>,
    initializers: Vec<Message>,
    inputs: Vec<Message>,
    outputs: Vec<Message>,
    counter: usize,
    /// Initializers by name: a weight used again (an unrolled sampler calls its denoiser many
    /// times) is stored once.
    named: std::collections::HashSet<String>,
}

impl Graph {
    fn fresh(&mut self, hint: &str) -> String {
        self.counter += 1;
        format!("{hint}_{}", self.counter)
    }

    /// Declares a float input.
    pub fn input(&mut self, name: &str, dims: &[Dim]) -> String {
        self.inputs.push(value_info(name, dims));
        name.to_string()
    }

    /// Declares `value` a float output named `name` (an Identity node gives it that name).
    pub fn output(&mut self, value: &str, name: &str, dims: &[Dim]) {
        let mut node = Message::default();
        node.string(1, value);
        node.string(2, name);
        node.string(4, "Identity");
        self.nodes.push(node);
        self.outputs.push(value_info(name, dims));
    }

    /// A float constant of shape `dims` (an initializer named after `name`).
    /// A constant already defined under `name` is that one: give distinct values distinct names.
    pub fn constant(&mut self, name: &str, dims: &[usize], data: &[f32]) -> String {
        assert_eq!(dims.iter().product::<usize>(), data.len(), "{name}: {dims:?} does not hold {} values", data.len());
        self.initializer(name, dims, FLOAT, data.iter().flat_map(|x| x.to_le_bytes()).collect())
    }

    /// A float64 constant, as [`Self::constant`].
    pub fn constant_f64(&mut self, name: &str, dims: &[usize], data: &[f64]) -> String {
        assert_eq!(dims.iter().product::<usize>(), data.len(), "{name}: {dims:?} does not hold {} values", data.len());
        self.initializer(name, dims, DOUBLE, data.iter().flat_map(|x| x.to_le_bytes()).collect())
    }

    fn initializer(&mut self, name: &str, dims: &[usize], data_type: i64, bytes: Vec<u8>) -> String {
        if !self.named.insert(name.to_string()) {
            return name.to_string();
        }
        let mut t = Message::default();
        for d in dims {
            t.int(1, *d as i64);
        }
        t.int(2, data_type);
        t.string(8, name);
        t.bytes(9, &bytes);
        self.initializers.push(t);
        name.to_string()
    }

    /// A 1-d int64 constant (shapes, axes, indices).
    pub fn ints(&mut self, hint: &str, data: &[i64]) -> String {
        let name = self.fresh(hint);
        let mut t = Message::default();
        t.int(1, data.len() as i64);
        t.int(2, INT64);
        t.string(8, &name);
        t.bytes(9, &data.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>());
        self.initializers.push(t);
        name
    }

    /// A node of `op` on `inputs`; returns its (single) output's name.
    pub fn op(&mut self, op: &str, inputs: &[&str], attributes: &[Attribute]) -> String {
        let output = self.fresh(&op.to_lowercase());
        let mut node = Message::default();
        for i in inputs {
            node.string(1, i);
        }
        node.string(2, &output);
        node.string(3, &output);
        node.string(4, op);
        for a in attributes {
            node.message(5, &a.encode());
        }
        self.nodes.push(node);
        output
    }

    /// The serialized `ModelProto`.
    pub fn to_model(&self, name: &str, doc: &str) -> Vec<u8> {
        let mut graph = Message::default();
        for n in &self.nodes {
            graph.message(1, n);
        }
        graph.string(2, name);
        for t in &self.initializers {
            graph.message(5, t);
        }
        for i in &self.inputs {
            graph.message(11, i);
        }
        for o in &self.outputs {
            graph.message(12, o);
        }
        let mut opset = Message::default();
        opset.string(1, "");
        opset.int(2, OPSET);
        let mut model = Message::default();
        model.int(1, IR_VERSION);
        model.string(2, "xnav");
        model.string(3, env!("CARGO_PKG_VERSION"));
        model.string(6, doc);
        model.message(7, &graph);
        model.message(8, &opset);
        model.0
    }

    /// `x · W + b` with `W` [in, out] (burn's layout) and `b` [out], as MatMul and Add.
    pub fn linear(&mut self, x: &str, name: &str, weight: &Tensor, bias: &Tensor) -> String {
        let w = self.constant(&format!("{name}.weight_in_out"), &weight.shape, &weight.data);
        let b = self.constant(&format!("{name}.bias"), &bias.shape, &bias.data);
        let y = self.op("MatMul", &[x, &w], &[]);
        self.op("Add", &[&y, &b], &[])
    }
}

/// A named float tensor, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Tensor {
    /// Its shape.
    pub shape: Vec<usize>,
    /// Its values.
    pub data: Vec<f32>,
}

impl Tensor {
    /// The transpose of a 2-d tensor.
    pub fn transposed(&self) -> Tensor {
        let [rows, cols] = [self.shape[0], self.shape[1]];
        let mut data = vec![0.0; self.data.len()];
        for r in 0..rows {
            for c in 0..cols {
                data[c * rows + r] = self.data[r * cols + c];
            }
        }
        Tensor { shape: vec![cols, rows], data }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_and_negative_ints_follow_the_wire_format() {
        let mut m = Message::default();
        m.varint(300);
        assert_eq!(m.0, [0xAC, 0x02]);
        let mut m = Message::default();
        m.int(1, -1);
        assert_eq!(m.0.len(), 11, "a negative int64 is ten varint bytes after its tag");
        assert_eq!(&m.0[..2], &[0x08, 0xFF]);
    }

    #[test]
    fn a_transpose_swaps_rows_and_columns() {
        let t = Tensor { shape: vec![2, 3], data: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0] };
        assert_eq!(t.transposed(), Tensor { shape: vec![3, 2], data: vec![1.0, 4.0, 2.0, 5.0, 3.0, 6.0] });
    }
}
