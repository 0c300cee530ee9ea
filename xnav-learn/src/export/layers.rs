//! burn's layers, written out twice: as named tensors in PyTorch's names and layouts (a Linear
//! weight is [out, in]), and as ONNX nodes that compute what burn's forward computes.

use burn::nn::attention::MultiHeadAttention;
use burn::nn::transformer::{PositionWiseFeedForward, TransformerDecoder};
use burn::nn::{LayerNorm, Linear};
use burn::prelude::*;

use super::onnx::{Attribute, Graph, Tensor as Values};

/// burn's LayerNorm epsilon in the transformer (`layer_norm_eps`, 1e-5 by default; burn keeps
/// the field private, and Nav-ACT never sets it).
pub const LAYER_NORM_EPSILON: f32 = 1e-5;

/// A burn tensor's shape and values.
pub fn values<const D: usize>(t: Tensor<D>) -> Values {
    let shape = t.dims().to_vec();
    Values { shape, data: t.into_data().try_to_vec::<f32>().expect("f32 tensor") }
}

fn weight_in_out(linear: &Linear) -> Values {
    values(linear.weight.val())
}

fn bias(linear: &Linear) -> Values {
    let out = linear.weight.val().dims()[1];
    linear.bias.as_ref().map_or(Values { shape: vec![out], data: vec![0.0; out] }, |b| values(b.val()))
}

/// `prefix.weight` [out, in] and `prefix.bias` [out].
pub fn linear_tensors(prefix: &str, linear: &Linear) -> Vec<(String, Values)> {
    vec![(format!("{prefix}.weight"), weight_in_out(linear).transposed()), (format!("{prefix}.bias"), bias(linear))]
}

/// `prefix.weight` and `prefix.bias` of a LayerNorm (burn's gamma and beta).
pub fn layer_norm_tensors(prefix: &str, norm: &LayerNorm) -> Vec<(String, Values)> {
    let gamma = values(norm.gamma.val());
    let beta = norm
        .beta
        .as_ref()
        .map_or(Values { shape: gamma.shape.clone(), data: vec![0.0; gamma.data.len()] }, |b| values(b.val()));
    vec![(format!("{prefix}.weight"), gamma), (format!("{prefix}.bias"), beta)]
}

/// The four projections of an attention block: `query`, `key`, `value`, `output`.
pub fn attention_tensors(prefix: &str, mha: &MultiHeadAttention) -> Vec<(String, Values)> {
    [("query", &mha.query), ("key", &mha.key), ("value", &mha.value), ("output", &mha.output)]
        .into_iter()
        .flat_map(|(name, l)| linear_tensors(&format!("{prefix}.{name}"), l))
        .collect()
}

/// `linear_inner` and `linear_outer` of a feed-forward block.
pub fn feedforward_tensors(prefix: &str, pwff: &PositionWiseFeedForward) -> Vec<(String, Values)> {
    let mut out = linear_tensors(&format!("{prefix}.linear_inner"), &pwff.linear_inner);
    out.extend(linear_tensors(&format!("{prefix}.linear_outer"), &pwff.linear_outer));
    out
}

/// `x · W + b`.
pub fn linear(g: &mut Graph, x: &str, prefix: &str, layer: &Linear) -> String {
    g.linear(x, prefix, &weight_in_out(layer), &bias(layer))
}

/// LayerNorm over the last axis.
pub fn layer_norm(g: &mut Graph, x: &str, prefix: &str, norm: &LayerNorm) -> String {
    let t = layer_norm_tensors(prefix, norm);
    let scale = g.constant(&t[0].0, &t[0].1.shape, &t[0].1.data);
    let shift = g.constant(&t[1].0, &t[1].1.shape, &t[1].1.data);
    g.op(
        "LayerNormalization",
        &[x, &scale, &shift],
        &[Attribute::Int("axis", -1), Attribute::Float("epsilon", LAYER_NORM_EPSILON)],
    )
}

/// Exact GELU, `0.5 x (1 + erf(x / √2))`, as burn computes it.
pub fn gelu(g: &mut Graph, x: &str) -> String {
    let root2 = g.constant(&format!("{x}.sqrt2"), &[], &[std::f32::consts::SQRT_2]);
    let half = g.constant(&format!("{x}.half"), &[], &[0.5]);
    let one = g.constant(&format!("{x}.one"), &[], &[1.0]);
    let scaled = g.op("Div", &[x, &root2], &[]);
    let erf = g.op("Erf", &[&scaled], &[]);
    let plus = g.op("Add", &[&erf, &one], &[]);
    let times = g.op("Mul", &[x, &plus], &[]);
    g.op("Mul", &[&times, &half], &[])
}

/// burn's position-wise feed-forward block (its activation is GELU in Nav-ACT's decoder).
pub fn feedforward(g: &mut Graph, x: &str, prefix: &str, pwff: &PositionWiseFeedForward) -> String {
    let inner = linear(g, x, &format!("{prefix}.linear_inner"), &pwff.linear_inner);
    let active = gelu(g, &inner);
    linear(g, &active, &format!("{prefix}.linear_outer"), &pwff.linear_outer)
}

/// burn's multi-head attention without masks: heads of `d_k`, scores divided by √d_k, softmax
/// over the keys. `query` [B, Lq, d], `key` and `value` [B, Lk, d] → [B, Lq, d].
pub fn attention(g: &mut Graph, query: &str, key: &str, value: &str, prefix: &str, mha: &MultiHeadAttention) -> String {
    let (heads, d_k) = (mha.n_heads as i64, mha.d_k as i64);
    let split = g.ints("heads", &[0, 0, heads, d_k]);
    let project = |g: &mut Graph, x: &str, name: &str, layer: &Linear| {
        let y = linear(g, x, &format!("{prefix}.{name}"), layer);
        let y = g.op("Reshape", &[&y, &split], &[]);
        g.op("Transpose", &[&y], &[Attribute::Ints("perm", vec![0, 2, 1, 3])])
    };
    let q = project(g, query, "query", &mha.query);
    let k = project(g, key, "key", &mha.key);
    let v = project(g, value, "value", &mha.value);
    let kt = g.op("Transpose", &[&k], &[Attribute::Ints("perm", vec![0, 1, 3, 2])]);
    let scores = g.op("MatMul", &[&q, &kt], &[]);
    let root = g.constant(&format!("{prefix}.sqrt_d_k"), &[], &[(mha.d_k as f32).sqrt()]);
    let scores = g.op("Div", &[&scores, &root], &[]);
    let weights = g.op("Softmax", &[&scores], &[Attribute::Int("axis", -1)]);
    let context = g.op("MatMul", &[&weights, &v], &[]);
    let context = g.op("Transpose", &[&context], &[Attribute::Ints("perm", vec![0, 2, 1, 3])]);
    let merge = g.ints("merge", &[0, 0, heads * d_k]);
    let context = g.op("Reshape", &[&context, &merge], &[]);
    linear(g, &context, &format!("{prefix}.output"), &mha.output)
}

/// The parameters of a transformer decoder's layers: `prefix.layers.{i}.{self_attn, cross_attn,
/// pwff, norm_1, norm_2, norm_3}`.
pub fn decoder_tensors(prefix: &str, decoder: &TransformerDecoder) -> Vec<(String, Values)> {
    let mut out = Vec::new();
    for (i, layer) in decoder.layers.iter().enumerate() {
        let p = format!("{prefix}.layers.{i}");
        out.extend(attention_tensors(&format!("{p}.self_attn"), &layer.self_attn));
        out.extend(attention_tensors(&format!("{p}.cross_attn"), &layer.cross_attn));
        out.extend(feedforward_tensors(&format!("{p}.pwff"), &layer.pwff));
        for (name, norm) in [("norm_1", &layer.norm_1), ("norm_2", &layer.norm_2), ("norm_3", &layer.norm_3)] {
            out.extend(layer_norm_tensors(&format!("{p}.{name}"), norm));
        }
    }
    out
}

/// burn's pre-norm transformer decoder (`with_norm_first(true)`, no masks, inference) on the
/// target `x` [B, L, d] and `memory` [B, L_m, d]: per layer, self-attention on norm 3, cross-attention
/// on norm 1, the feed-forward block on norm 2, each added to its input.
pub fn prenorm_decoder(g: &mut Graph, x: &str, memory: &str, prefix: &str, decoder: &TransformerDecoder) -> String {
    let mut x = x.to_string();
    for (i, layer) in decoder.layers.iter().enumerate() {
        let p = format!("{prefix}.layers.{i}");
        let r = layer_norm(g, &x, &format!("{p}.norm_3"), &layer.norm_3);
        let a = attention(g, &r, &r, &r, &format!("{p}.self_attn"), &layer.self_attn);
        x = g.op("Add", &[&x, &a], &[]);
        let r = layer_norm(g, &x, &format!("{p}.norm_1"), &layer.norm_1);
        let a = attention(g, &r, memory, memory, &format!("{p}.cross_attn"), &layer.cross_attn);
        x = g.op("Add", &[&x, &a], &[]);
        let r = layer_norm(g, &x, &format!("{p}.norm_2"), &layer.norm_2);
        let f = feedforward(g, &r, &format!("{p}.pwff"), &layer.pwff);
        x = g.op("Add", &[&x, &f], &[]);
    }
    x
}

/// The three encoders' embeddings concatenated plus the first `steps` memory positions:
/// [B, steps, d], as Nav-ACT's and the diffusion denoiser's memory.
pub fn encoder_memory(
    g: &mut Graph,
    inputs: [&str; 3],
    encoders: [&Linear; 3],
    positions: Tensor<2>,
    steps: usize,
) -> (String, String) {
    let [laser, history, proprioception_goal] = inputs;
    let parts = [
        linear(g, laser, "laser", encoders[0]),
        linear(g, history, "history", encoders[1]),
        linear(g, proprioception_goal, "proprioception", encoders[2]),
    ];
    let embedding = g.op("Concat", &[&parts[0], &parts[1], &parts[2]], &[Attribute::Int("axis", 2)]);
    let positions = values(positions);
    let d = positions.shape[1];
    let positions = g.constant("memory_positions", &[1, steps, d], &positions.data[..steps * d]);
    (embedding, positions)
}

/// `x · sigmoid(x)`, as burn's `silu`.
pub fn silu(g: &mut Graph, x: &str) -> String {
    let gate = g.op("Sigmoid", &[x], &[]);
    g.op("Mul", &[x, &gate], &[])
}
