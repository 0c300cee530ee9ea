//! Nav-ACT's streaming inference for one robot (batch 1), as a deployed policy runs it.
//!
//! Two things make it faster than burn's forward at batch 1:
//! - **Each observation is encoded once.** The three encoders act on each step of the window on
//!   its own, so their outputs for the last `L_o` steps are kept, and each control step encodes
//!   only the new one. The memory positions are added afresh, since a step moves one slot at
//!   every control step.
//! - **The weights are read in the order the products use them.** At batch 1 every product has
//!   at most `L_a` rows (6), and its cost is reading the weights: 17 MB at the paper's sizes.
//!   Each weight matrix is stored once in panels of 16 output columns, row after row, and a
//!   6 × 16 block of sums stays in registers while its panel streams past.
//!
//! The first decoder layer's self-attention block and its cross-attention queries see only the
//! learned queries, so they are computed once, when the engine is built.
//!
//! Every product's output is `bias + Σ_k x_k w_k`, summed in k order with fused multiply-adds,
//! whatever the SIMD width, and the other operations are elementwise or per row. So the streamed actions equal those of [`NavActStream::recompute`], which encodes
//! the whole window and uses no cached value, to the bit. They differ from burn's forward, whose
//! products sum in blocks, in the last bits (the test bounds the difference).

use std::collections::VecDeque;

use burn::nn::attention::MultiHeadAttention;
use burn::nn::transformer::PositionWiseFeedForward;
use burn::nn::{LayerNorm, Linear};
use burn::prelude::*;
use pulp::{Simd, WithSimd};

use xnav_core::config::experiment::DecoderStyle;

use super::navact::{NavAct, NavActShape};
use crate::error::LearnError;
use crate::export::layers::LAYER_NORM_EPSILON;

/// Output columns per weight panel: two 8-lane vectors.
const PANEL: usize = 16;
/// Rows one pass of a panel serves.
const ROWS: usize = 6;

fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    crate::export::layers::values(t).data
}

/// A linear layer with its weight in panels: `panels[p][k][j]` = `W[k, 16 p + j]` (zero past
/// the last column).
struct Dense {
    inputs: usize,
    outputs: usize,
    panels: Vec<f32>,
    bias: Vec<f32>,
}

impl Dense {
    fn of(linear: &Linear) -> Self {
        let [inputs, outputs] = linear.weight.val().dims();
        let weight = floats(linear.weight.val());
        let bias = linear.bias.as_ref().map_or(vec![0.0; outputs], |b| floats(b.val()));
        let count = outputs.div_ceil(PANEL);
        let mut panels = vec![0.0; count * inputs * PANEL];
        for p in 0..count {
            for k in 0..inputs {
                for j in 0..PANEL.min(outputs - p * PANEL) {
                    panels[(p * inputs + k) * PANEL + j] = weight[k * outputs + p * PANEL + j];
                }
            }
        }
        Self { inputs, outputs, panels, bias }
    }

    /// `x` [rows, inputs] → [rows, outputs].
    fn forward(&self, x: &[f32]) -> Vec<f32> {
        let rows = x.len() / self.inputs;
        let mut out = vec![0.0; rows * self.outputs];
        for first in (0..rows).step_by(ROWS) {
            let tile = ROWS.min(rows - first);
            // The tile's rows side by side, so one step k reads one contiguous group.
            let mut columns = vec![[0.0f32; ROWS]; self.inputs];
            for r in 0..tile {
                for (k, c) in columns.iter_mut().enumerate() {
                    c[r] = x[(first + r) * self.inputs + k];
                }
            }
            for p in 0..self.outputs.div_ceil(PANEL) {
                let panel = &self.panels[p * self.inputs * PANEL..(p + 1) * self.inputs * PANEL];
                let sums = panel_sums(panel, &columns);
                for (r, row) in sums.iter().enumerate().take(tile) {
                    for (j, s) in row.iter().enumerate().take(PANEL.min(self.outputs - p * PANEL)) {
                        let o = p * PANEL + j;
                        out[(first + r) * self.outputs + o] = s + self.bias[o];
                    }
                }
            }
        }
        out
    }
}

/// `Σ_k columns[k][r] · panel[k][j]` for the 6 rows r and 16 columns j, in k order.
fn panel_sums(panel: &[f32], columns: &[[f32; ROWS]]) -> [[f32; PANEL]; ROWS] {
    match pulp::x86::V3::try_new() {
        Some(simd) => Simd::vectorize(simd, PanelSums { panel, columns }),
        None => scalar_panel_sums(panel, columns),
    }
}

/// The same sums one float at a time (`mul_add` is fused, as the vector path's).
fn scalar_panel_sums(panel: &[f32], columns: &[[f32; ROWS]]) -> [[f32; PANEL]; ROWS] {
    let mut sums = [[0.0f32; PANEL]; ROWS];
    for (w, x) in panel.chunks_exact(PANEL).zip(columns) {
        for (row, &xr) in sums.iter_mut().zip(x) {
            for (s, &wj) in row.iter_mut().zip(w) {
                *s = xr.mul_add(wj, *s);
            }
        }
    }
    sums
}

struct PanelSums<'a> {
    panel: &'a [f32],
    columns: &'a [[f32; ROWS]],
}

impl WithSimd for PanelSums<'_> {
    type Output = [[f32; PANEL]; ROWS];

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Self::Output {
        // Called with AVX2 only (8 lanes): two vectors per panel row.
        let (vectors, _) = S::as_simd_f32s(self.panel);
        let zero = simd.splat_f32s(0.0);
        let mut acc = [[zero; 2]; ROWS];
        for (w, x) in vectors.chunks_exact(2).zip(self.columns) {
            for (a, &xr) in acc.iter_mut().zip(x) {
                let xv = simd.splat_f32s(xr);
                a[0] = simd.mul_add_f32s(xv, w[0], a[0]);
                a[1] = simd.mul_add_f32s(xv, w[1], a[1]);
            }
        }
        let mut sums = [[0.0f32; PANEL]; ROWS];
        for (row, a) in sums.iter_mut().zip(&acc) {
            let (left, right) = row.split_at_mut(PANEL / 2);
            simd.partial_store_f32s(left, a[0]);
            simd.partial_store_f32s(right, a[1]);
        }
        sums
    }
}

struct Norm {
    gamma: Vec<f32>,
    beta: Vec<f32>,
}

impl Norm {
    fn of(norm: &LayerNorm) -> Self {
        let gamma = floats(norm.gamma.val());
        let beta = norm.beta.as_ref().map_or(vec![0.0; gamma.len()], |b| floats(b.val()));
        Self { gamma, beta }
    }

    fn forward(&self, x: &[f32]) -> Vec<f32> {
        let d = self.gamma.len();
        let mut out = Vec::with_capacity(x.len());
        for row in x.chunks_exact(d) {
            let mean = row.iter().sum::<f32>() / d as f32;
            let var = row.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / d as f32;
            let scale = 1.0 / (var + LAYER_NORM_EPSILON).sqrt();
            out.extend(row.iter().zip(&self.gamma).zip(&self.beta).map(|((v, g), b)| (v - mean) * scale * g + b));
        }
        out
    }
}

struct Attention {
    query: Dense,
    key: Dense,
    value: Dense,
    output: Dense,
    heads: usize,
}

impl Attention {
    fn of(mha: &MultiHeadAttention) -> Self {
        Self {
            query: Dense::of(&mha.query),
            key: Dense::of(&mha.key),
            value: Dense::of(&mha.value),
            output: Dense::of(&mha.output),
            heads: mha.n_heads,
        }
    }

    /// Projected queries `q` [Lq, d] attending to `memory` [Lk, d] (keys and values alike).
    fn attend(&self, q: &[f32], memory: &[f32]) -> Vec<f32> {
        let (k, v) = (self.key.forward(memory), self.value.forward(memory));
        let d = self.query.outputs;
        let d_k = d / self.heads;
        let (lq, lk) = (q.len() / d, k.len() / d);
        let root = (d_k as f32).sqrt();
        let mut context = vec![0.0; lq * d];
        let mut scores = vec![0.0f32; lk];
        for h in 0..self.heads {
            let part = h * d_k..(h + 1) * d_k;
            for i in 0..lq {
                let qi = &q[i * d..][part.clone()];
                for (j, s) in scores.iter_mut().enumerate() {
                    let kj = &k[j * d..][part.clone()];
                    *s = qi.iter().zip(kj).fold(0.0f32, |acc, (a, b)| acc + a * b) / root;
                }
                let top = scores.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                let mut total = 0.0f32;
                for s in scores.iter_mut() {
                    *s = libm::expf(*s - top);
                    total += *s;
                }
                let ci = &mut context[i * d..][part.clone()];
                for (j, s) in scores.iter().enumerate() {
                    let weight = s / total;
                    for (c, vj) in ci.iter_mut().zip(&v[j * d..][part.clone()]) {
                        *c += weight * vj;
                    }
                }
            }
        }
        self.output.forward(&context)
    }
}

struct FeedForward {
    inner: Dense,
    outer: Dense,
}

impl FeedForward {
    fn of(pwff: &PositionWiseFeedForward) -> Self {
        Self { inner: Dense::of(&pwff.linear_inner), outer: Dense::of(&pwff.linear_outer) }
    }

    fn forward(&self, x: &[f32]) -> Vec<f32> {
        let mut hidden = self.inner.forward(x);
        gelu(&mut hidden);
        self.outer.forward(&hidden)
    }
}

/// GELU in its erf form, `x (1 + erf(x / √2)) / 2` (burn's), with erf as a rational function (Eigen's
/// `generic_fast_erf_float`: within 1e-6 of libm's erff, the test checks). libm's erff was a
/// third of the decoder's time.
fn gelu(values: &mut [f32]) {
    match pulp::x86::V3::try_new() {
        Some(simd) => Simd::vectorize(simd, Gelu { values }),
        None => values.iter_mut().for_each(|x| *x = gelu_one(*x)),
    }
}

// Eigen's coefficients as it publishes them; f32 rounds them.
#[allow(clippy::excessive_precision)]
const ERF_NUMERATOR: [f32; 7] = [
    -2.72614225801306e-10,
    2.77068142495902e-08,
    -2.10102402082508e-06,
    -5.69250639462346e-05,
    -7.34990630326855e-04,
    -2.95459980854025e-03,
    -1.60960333262415e-02,
];
#[allow(clippy::excessive_precision)]
const ERF_DENOMINATOR: [f32; 5] =
    [-1.45660718464996e-05, -2.13374055278905e-04, -1.68282697438203e-03, -7.37332916720468e-03, -1.42647390514189e-02];

/// The vector path's arithmetic on one float, operation for operation.
fn gelu_one(x: f32) -> f32 {
    let z = (x * std::f32::consts::FRAC_1_SQRT_2).clamp(-4.0, 4.0);
    let z2 = z * z;
    let p = ERF_NUMERATOR[1..].iter().fold(ERF_NUMERATOR[0], |p, &a| z2.mul_add(p, a)) * z;
    let q = ERF_DENOMINATOR[1..].iter().fold(ERF_DENOMINATOR[0], |q, &b| z2.mul_add(q, b));
    x * (1.0 + p / q) * 0.5
}

struct Gelu<'a> {
    values: &'a mut [f32],
}

impl WithSimd for Gelu<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let (head, tail) = S::as_mut_simd_f32s(self.values);
        let splat = |v: f32| simd.splat_f32s(v);
        for x in head {
            let z = simd.mul_f32s(*x, splat(std::f32::consts::FRAC_1_SQRT_2));
            let z = simd.max_f32s(simd.min_f32s(z, splat(4.0)), splat(-4.0));
            let z2 = simd.mul_f32s(z, z);
            let p = ERF_NUMERATOR[1..].iter().fold(splat(ERF_NUMERATOR[0]), |p, &a| simd.mul_add_f32s(z2, p, splat(a)));
            let p = simd.mul_f32s(p, z);
            let q =
                ERF_DENOMINATOR[1..].iter().fold(splat(ERF_DENOMINATOR[0]), |q, &b| simd.mul_add_f32s(z2, q, splat(b)));
            let erf = simd.div_f32s(p, q);
            *x = simd.mul_f32s(simd.mul_f32s(*x, simd.add_f32s(splat(1.0), erf)), splat(0.5));
        }
        tail.iter_mut().for_each(|x| *x = gelu_one(*x));
    }
}

/// One pre-norm decoder layer: self-attention on norm 3, cross-attention on norm 1, the
/// feed-forward block on norm 2, each added to its input.
struct Layer {
    norm_3: Norm,
    self_attention: Attention,
    norm_1: Norm,
    cross_attention: Attention,
    norm_2: Norm,
    feed_forward: FeedForward,
}

impl Layer {
    /// The self-attention block's output, and the cross-attention queries of it.
    fn self_block(&self, x: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let r = self.norm_3.forward(x);
        let q = self.self_attention.query.forward(&r);
        let attended = self.self_attention.attend(&q, &r);
        let x: Vec<f32> = x.iter().zip(&attended).map(|(a, b)| a + b).collect();
        let cross_queries = self.cross_attention.query.forward(&self.norm_1.forward(&x));
        (x, cross_queries)
    }

    fn rest(&self, x: Vec<f32>, cross_queries: &[f32], memory: &[f32]) -> Vec<f32> {
        let attended = self.cross_attention.attend(cross_queries, memory);
        let x: Vec<f32> = x.iter().zip(&attended).map(|(a, b)| a + b).collect();
        let fed = self.feed_forward.forward(&self.norm_2.forward(&x));
        x.iter().zip(&fed).map(|(a, b)| a + b).collect()
    }
}

/// Nav-ACT at batch 1 with the last `L_o` step encodings kept between control steps.
pub struct NavActStream {
    encoders: [Dense; 3],
    positions: Vec<f32>,
    queries: Vec<f32>,
    layers: Vec<Layer>,
    head: Dense,
    /// The first layer's self-attention block on the queries, and its cross-attention queries.
    first: (Vec<f32>, Vec<f32>),
    observation_steps: usize,
    width: usize,
    encoded: VecDeque<Vec<f32>>,
    encodings: usize,
}

impl NavActStream {
    /// The engine for `net` of `shape`. Only the pre-norm decoder (the pipeline's) is
    /// supported.
    pub fn new(net: &NavAct, shape: &NavActShape) -> Result<Self, LearnError> {
        if shape.style != DecoderStyle::PreNorm {
            return Err(LearnError::Invalid(format!(
                "streaming inference supports the pre-norm decoder, not {:?}",
                shape.style
            )));
        }
        let parts = net.parts();
        let layers: Vec<Layer> = parts
            .decoder
            .layers
            .iter()
            .map(|l| Layer {
                norm_3: Norm::of(&l.norm_3),
                self_attention: Attention::of(&l.self_attn),
                norm_1: Norm::of(&l.norm_1),
                cross_attention: Attention::of(&l.cross_attn),
                norm_2: Norm::of(&l.norm_2),
                feed_forward: FeedForward::of(&l.pwff),
            })
            .collect();
        let queries = floats(parts.queries);
        let first = layers[0].self_block(&queries);
        Ok(Self {
            encoders: [Dense::of(parts.encoders[0]), Dense::of(parts.encoders[1]), Dense::of(parts.encoders[2])],
            positions: floats(parts.memory_positions),
            queries,
            layers,
            head: Dense::of(parts.head),
            first,
            observation_steps: shape.observation_steps,
            width: shape.model_width(),
            encoded: VecDeque::new(),
            encodings: 0,
        })
    }

    /// Forgets the episode's observations.
    pub fn reset(&mut self) {
        self.encoded.clear();
    }

    fn encode(&self, laser: &[f32], history: &[f32], proprioception_goal: &[f32]) -> Vec<f32> {
        let mut e = self.encoders[0].forward(laser);
        e.extend(self.encoders[1].forward(history));
        e.extend(self.encoders[2].forward(proprioception_goal));
        e
    }

    /// Encodes this control step's standardised inputs and keeps the last `L_o` encodings. An
    /// episode's first observation fills the whole window, as in training.
    pub fn observe(&mut self, laser: &[f32], history: &[f32], proprioception_goal: &[f32]) {
        let e = self.encode(laser, history, proprioception_goal);
        self.encodings += 1;
        while self.encoded.len() < self.observation_steps {
            self.encoded.push_back(e.clone());
        }
        self.encoded.push_back(e);
        self.encoded.pop_front();
    }

    /// The standardised chunk [L_a × 14] for the kept window. Panics before the first
    /// [`Self::observe`].
    pub fn predict(&self) -> Vec<f32> {
        assert!(!self.encoded.is_empty(), "observe before predict");
        let memory = self.memory(self.encoded.iter().map(Vec::as_slice));
        self.decode(&memory, true)
    }

    /// The same chunk computed from nothing kept: every step of `window` (standardised inputs,
    /// oldest first, `L_o` of them) encoded, and the first layer's constant part recomputed.
    pub fn recompute(&self, window: &[[&[f32]; 3]]) -> Vec<f32> {
        assert_eq!(window.len(), self.observation_steps, "a window holds observation_steps observations");
        let encoded: Vec<Vec<f32>> = window.iter().map(|[l, h, p]| self.encode(l, h, p)).collect();
        let memory = self.memory(encoded.iter().map(Vec::as_slice));
        self.decode(&memory, false)
    }

    /// Step encodings run through the encoders so far (one per [`Self::observe`]).
    pub fn encodings(&self) -> usize {
        self.encodings
    }

    fn memory<'a>(&self, encoded: impl Iterator<Item = &'a [f32]>) -> Vec<f32> {
        let d = self.width;
        encoded
            .enumerate()
            .flat_map(|(s, e)| e.iter().zip(&self.positions[s * d..(s + 1) * d]).map(|(a, b)| a + b))
            .collect()
    }

    fn decode(&self, memory: &[f32], cached: bool) -> Vec<f32> {
        let mut x = self.queries.clone();
        for (i, layer) in self.layers.iter().enumerate() {
            let (target, cross_queries) =
                if i == 0 && cached { (self.first.0.clone(), self.first.1.clone()) } else { layer.self_block(&x) };
            x = layer.rest(target, &cross_queries, memory);
        }
        self.head.forward(&x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(style: DecoderStyle) -> NavActShape {
        NavActShape {
            laser: 128,
            history: 220,
            proprioception: 30,
            goal: 2,
            laser_width: 64,
            history_width: 32,
            proprioception_width: 32,
            observation_steps: 4,
            chunk_length: 6,
            layers: 2,
            heads: 4,
            feedforward: 256,
            dropout: 0.1,
            actions: 14,
            query_init_std: 0.02,
            style,
        }
    }

    fn step_inputs(t: usize, s: &NavActShape) -> [Vec<f32>; 3] {
        let wave = |n: usize, phase: f32| (0..n).map(|i| (i as f32 * 0.37 + t as f32 * 0.11 + phase).sin()).collect();
        [wave(s.laser, 0.0), wave(s.history, 1.0), wave(s.proprioception + s.goal, 2.0)]
    }

    #[test]
    fn streamed_actions_equal_a_full_recompute_to_the_bit_and_burns_forward_closely() {
        let s = shape(DecoderStyle::PreNorm);
        let device = Device::flex();
        let net = NavAct::new(&s, &device);
        let mut stream = NavActStream::new(&net, &s).unwrap();
        let steps: Vec<[Vec<f32>; 3]> = (0..40).map(|t| step_inputs(t, &s)).collect();
        let mut worst = 0.0f32;
        for episode in 0..2 {
            stream.reset();
            for t in 0..20 {
                let now = &steps[episode * 20 + t];
                stream.observe(&now[0], &now[1], &now[2]);
                let streamed = stream.predict();
                // The window as the policy builds it: the first observation repeated.
                let window: Vec<[&[f32]; 3]> = (0..4)
                    .map(|slot| {
                        let at = &steps[episode * 20 + (t + slot).saturating_sub(3)];
                        [at[0].as_slice(), at[1].as_slice(), at[2].as_slice()]
                    })
                    .collect();
                assert_eq!(streamed, stream.recompute(&window), "episode {episode}, step {t}");
                let input = |i: usize| {
                    let values: Vec<f32> = window.iter().flat_map(|w| w[i].iter().copied()).collect();
                    let width = values.len() / 4;
                    Tensor::<3>::from_data(TensorData::new(values, [1, 4, width]), &device)
                };
                let burn = floats(net.forward(input(0), input(1), input(2)));
                assert_eq!(burn.len(), streamed.len());
                worst = streamed.iter().zip(&burn).map(|(a, b)| (a - b).abs()).fold(worst, f32::max);
            }
        }
        assert_eq!(stream.encodings(), 40, "one encoding per control step");
        assert!(worst < 1e-5, "streamed and burn's forward differ by {worst}");
    }

    #[test]
    fn the_vector_and_scalar_panel_sums_round_alike() {
        let panel: Vec<f32> = (0..37 * PANEL).map(|i| ((i * 7919 % 1000) as f32 * 1e-3 - 0.5) * 3.7).collect();
        let columns: Vec<[f32; ROWS]> =
            (0..37).map(|k| std::array::from_fn(|r| ((k * 31 + r * 17) % 101) as f32 * 0.013 - 0.6)).collect();
        assert_eq!(panel_sums(&panel, &columns), scalar_panel_sums(&panel, &columns));
    }

    #[test]
    fn the_rational_erf_stays_within_a_millionth_of_libms_and_both_paths_agree() {
        let xs: Vec<f32> = (-8000..=8000).map(|i| i as f32 * 1e-3).collect();
        let mut vector = xs.clone();
        gelu(&mut vector);
        for (x, g) in xs.iter().zip(&vector) {
            assert_eq!(*g, gelu_one(*x), "at {x}");
            let exact = 0.5 * x * (1.0 + libm::erff(x / std::f32::consts::SQRT_2));
            assert!((g - exact).abs() <= 1e-6 * x.abs().max(1.0), "GELU({x}) = {g}, libm gives {exact}");
        }
    }

    #[test]
    fn the_act_style_decoder_is_refused_with_a_reason() {
        let s = shape(DecoderStyle::Act);
        let net = NavAct::new(&s, &Device::flex());
        let err = NavActStream::new(&net, &s).err().expect("refused").to_string();
        assert!(err.contains("pre-norm"), "{err}");
    }
}
