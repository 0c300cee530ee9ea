//! Nav-ACT (Section IV.B.3): three linear encoders (laser 128, history 220, and proprioception 30
//! with the goal 2 — the paper names three encoders and four inputs, so the goal joins the
//! proprioception encoder, the one that holds the robot's own state) whose outputs are
//! concatenated into one step embedding of width d; the last L_o step embeddings, each with a
//! learned position embedding, are the memory of a transformer decoder whose L_a learned queries
//! cross-attend to it and emit L_a unified actions in one pass (no autoregression).

use burn::module::Param;
use burn::nn::attention::MhaInput;
use burn::nn::transformer::{TransformerDecoder, TransformerDecoderConfig, TransformerDecoderInput};
use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;

use xnav_core::config::experiment::{DecoderStyle, Distillation};
use xnav_core::task::layout::{Layout, unified_action_layout};

use super::init::{ParameterStart, normal_rows};

use crate::error::LearnError;

/// Sizes that fix the network's shape.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NavActShape {
    /// Width of the laser input.
    pub laser: usize,
    /// Width of the history input.
    pub history: usize,
    /// Width of the proprioception input (with the gait clock, if any).
    pub proprioception: usize,
    /// Width of the goal input.
    pub goal: usize,
    /// The laser encoder's output width.
    pub laser_width: usize,
    /// The history encoder's output width.
    pub history_width: usize,
    /// The proprioception-and-goal encoder's output width.
    pub proprioception_width: usize,
    /// Observations in the input window L_o.
    pub observation_steps: usize,
    /// Actions per chunk L_a.
    pub chunk_length: usize,
    /// Decoder layers.
    pub layers: usize,
    /// Attention heads.
    pub heads: usize,
    /// Width of the decoder's feed-forward layers.
    pub feedforward: usize,
    /// Dropout in the decoder.
    pub dropout: f64,
    /// Width of the unified action.
    pub actions: usize,
    /// [`Decoder::query_init_std`](xnav_core::config::experiment::Decoder); 0.02 in policies
    /// saved before it existed.
    #[serde(default = "default_query_init_std")]
    pub query_init_std: f64,
    /// [`Decoder::style`](xnav_core::config::experiment::Decoder); pre-norm in policies saved
    /// before it existed.
    #[serde(default)]
    pub style: DecoderStyle,
}

fn default_query_init_std() -> f64 {
    0.02
}

impl NavActShape {
    /// The shape for a method's window and chunk in the experiment's unified space and distillation settings.
    pub fn new(
        observation: &Layout,
        distillation: &Distillation,
        observation_steps: usize,
        chunk_length: usize,
    ) -> Self {
        let size = |name: &str| observation.slice(name).map_or(0, |s| s.len);
        Self {
            laser: size("laser"),
            history: size("history"),
            // The gait clock, when there is one, is encoded with the proprioception.
            proprioception: size("proprioception") + size("gait_clock"),
            goal: size("goal"),
            laser_width: distillation.encoders.laser,
            history_width: distillation.encoders.history,
            proprioception_width: distillation.encoders.proprioception,
            observation_steps,
            chunk_length,
            layers: distillation.decoder.layers,
            heads: distillation.decoder.heads,
            feedforward: distillation.decoder.feedforward,
            dropout: distillation.decoder.dropout,
            actions: unified_action_layout().size(),
            query_init_std: distillation.decoder.query_init_std,
            style: distillation.decoder.style,
        }
    }

    /// Whether sizes read from a file describe a network that can be built: every size from 1
    /// (0 for an absent input) to 2^16, and at most 64 layers, steps or heads.
    pub fn check(&self) -> Result<(), LearnError> {
        const MAX_SIZE: usize = 1 << 16;
        let sizes = [
            ("laser", self.laser),
            ("history", self.history),
            ("proprioception", self.proprioception),
            ("goal", self.goal),
            ("laser_width", self.laser_width),
            ("history_width", self.history_width),
            ("proprioception_width", self.proprioception_width),
            ("feedforward", self.feedforward),
            ("actions", self.actions),
        ];
        if let Some((name, v)) = sizes.iter().find(|(_, v)| *v > MAX_SIZE) {
            return Err(LearnError::Invalid(format!("{name} is {v} (at most {MAX_SIZE})")));
        }
        let counts = [
            ("observation_steps", self.observation_steps),
            ("chunk_length", self.chunk_length),
            ("layers", self.layers),
            ("heads", self.heads),
        ];
        if let Some((name, v)) = counts.iter().find(|(_, v)| *v == 0 || *v > 64) {
            return Err(LearnError::Invalid(format!("{name} is {v} (1 to 64)")));
        }
        if self.actions == 0 || self.model_width() == 0 || !self.model_width().is_multiple_of(self.heads) {
            return Err(LearnError::Invalid(format!(
                "{} actions and a step embedding of {} for {} heads",
                self.actions,
                self.model_width(),
                self.heads
            )));
        }
        if !(self.query_init_std.is_finite() && self.query_init_std > 0.0) {
            return Err(LearnError::Invalid(format!("query_init_std {} (must be positive)", self.query_init_std)));
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return Err(LearnError::Invalid(format!("dropout {} (must be in [0, 1))", self.dropout)));
        }
        Ok(())
    }

    /// d: the step-embedding width.
    pub fn model_width(&self) -> usize {
        self.laser_width + self.history_width + self.proprioception_width
    }
}

/// The Nav-ACT network: three encoders, learned memory positions and queries, a transformer decoder and a linear head.
#[derive(Module, Debug)]
pub struct NavAct {
    laser: Linear,
    history: Linear,
    proprioception: Linear,
    memory_positions: Param<Tensor<2>>,
    queries: Param<Tensor<2>>,
    decoder: TransformerDecoder,
    head: Linear,
    #[module(skip)]
    style: DecoderStyle,
}

impl NavAct {
    /// A fresh network of `shape`.
    pub fn new(shape: &NavActShape, device: &Device) -> Self {
        Self::build(shape, device, ParameterStart::Drawn)
    }

    /// A network of `shape` for a saved file to fill; nothing is drawn.
    pub fn unloaded(shape: &NavActShape, device: &Device) -> Self {
        Self::build(shape, device, ParameterStart::Unloaded)
    }

    fn build(shape: &NavActShape, device: &Device, start: ParameterStart) -> Self {
        let d = shape.model_width();
        let init = |rows: usize| normal_rows(rows, d, shape.query_init_std, start, device);
        Self {
            laser: LinearConfig::new(shape.laser, shape.laser_width).init(device),
            history: LinearConfig::new(shape.history, shape.history_width).init(device),
            proprioception: LinearConfig::new(shape.proprioception + shape.goal, shape.proprioception_width)
                .init(device),
            memory_positions: init(shape.observation_steps),
            queries: init(shape.chunk_length),
            decoder: TransformerDecoderConfig::new(d, shape.feedforward, shape.heads, shape.layers)
                .with_dropout(shape.dropout)
                .with_norm_first(true)
                .init(device),
            head: LinearConfig::new(d, shape.actions).init(device),
            style: shape.style,
        }
    }

    /// `laser` [B, L_o, 128], `history` [B, L_o, 220], `proprioception_goal` [B, L_o, 32] →
    /// chunks [B, L_a, 14].
    pub fn forward(&self, laser: Tensor<3>, history: Tensor<3>, proprioception_goal: Tensor<3>) -> Tensor<3> {
        let [batch, steps, _] = laser.dims();
        let embedding = Tensor::cat(
            vec![
                self.laser.forward(laser),
                self.history.forward(history),
                self.proprioception.forward(proprioception_goal),
            ],
            2,
        );
        let d = embedding.dims()[2];
        let positions = self.memory_positions.val().slice([0..steps, 0..d]).unsqueeze::<3>();
        let [queries, _] = self.queries.val().dims();
        let queries = self.queries.val().unsqueeze::<3>().expand([batch, queries, d]);
        let decoded = match self.style {
            DecoderStyle::PreNorm => self.decoder.forward(TransformerDecoderInput::new(queries, embedding + positions)),
            DecoderStyle::Act => act_decoder(&self.decoder, queries, embedding, positions.expand([batch, steps, d])),
        };
        self.head.forward(decoded)
    }
}

/// A Nav-ACT network's layers, for engines that run them outside burn
/// ([`super::streaming::NavActStream`]).
pub(crate) struct NavActParts<'a> {
    /// The laser, history and proprioception-and-goal encoders.
    pub encoders: [&'a Linear; 3],
    pub memory_positions: Tensor<2>,
    pub queries: Tensor<2>,
    pub decoder: &'a TransformerDecoder,
    pub head: &'a Linear,
}

impl NavAct {
    pub(crate) fn parts(&self) -> NavActParts<'_> {
        NavActParts {
            encoders: [&self.laser, &self.history, &self.proprioception],
            memory_positions: self.memory_positions.val(),
            queries: self.queries.val(),
            decoder: &self.decoder,
            head: &self.head,
        }
    }
}

impl NavAct {
    /// The parameters with PyTorch's names and layouts (`python/xnav_policy.py` loads them).
    pub fn named_tensors(&self) -> Vec<(String, crate::export::onnx::Tensor)> {
        use crate::export::layers::{decoder_tensors, linear_tensors, values};
        let mut out = linear_tensors("laser", &self.laser);
        out.extend(linear_tensors("history", &self.history));
        out.extend(linear_tensors("proprioception", &self.proprioception));
        out.push(("memory_positions".into(), values(self.memory_positions.val())));
        out.push(("queries".into(), values(self.queries.val())));
        out.extend(decoder_tensors("decoder", &self.decoder));
        out.extend(linear_tensors("head", &self.head));
        out
    }

    /// [`Self::forward`] as ONNX nodes (inference: dropout off) on the standardised inputs
    /// `laser`, `history`, `proprioception_goal` [B, `steps`, ·]; returns the standardised chunks
    /// [B, L_a, 14].
    pub fn to_onnx(&self, g: &mut crate::export::onnx::Graph, inputs: [&str; 3], steps: usize) -> String {
        use crate::export::layers::{
            attention, encoder_memory, feedforward, layer_norm, linear, prenorm_decoder, values,
        };
        let laser = inputs[0];
        let (embedding, positions) = encoder_memory(
            g,
            inputs,
            [&self.laser, &self.history, &self.proprioception],
            self.memory_positions.val(),
            steps,
        );
        let d = self.memory_positions.val().dims()[1];
        let queries = values(self.queries.val());
        let chunk = queries.shape[0];
        let queries = g.constant("queries", &[1, chunk, d], &queries.data);
        // The queries expanded over the batch: [B, L_a, d], B read off the laser input.
        let shape = g.op("Shape", &[laser], &[]);
        let (zero, one) = (g.ints("zero", &[0]), g.ints("one", &[1]));
        let batch = g.op("Slice", &[&shape, &zero, &one], &[]);
        let rest = g.ints("chunk_and_width", &[chunk as i64, d as i64]);
        let target_shape = g.op("Concat", &[&batch, &rest], &[crate::export::onnx::Attribute::Int("axis", 0)]);
        let queries = g.op("Expand", &[&queries, &target_shape], &[]);
        let mut x;
        match self.style {
            DecoderStyle::PreNorm => {
                let memory = g.op("Add", &[&embedding, &positions], &[]);
                x = prenorm_decoder(g, &queries, &memory, "decoder", &self.decoder);
            }
            DecoderStyle::Act => {
                let keys = g.op("Add", &[&embedding, &positions], &[]);
                let nothing = g.constant("zero_target", &[], &[0.0]);
                x = g.op("Mul", &[&queries, &nothing], &[]);
                for (i, layer) in self.decoder.layers.iter().enumerate() {
                    let p = format!("decoder.layers.{i}");
                    let q = g.op("Add", &[&x, &queries], &[]);
                    let a = attention(g, &q, &q, &x, &format!("{p}.self_attn"), &layer.self_attn);
                    let sum = g.op("Add", &[&x, &a], &[]);
                    x = layer_norm(g, &sum, &format!("{p}.norm_1"), &layer.norm_1);
                    let q = g.op("Add", &[&x, &queries], &[]);
                    let a = attention(g, &q, &keys, &embedding, &format!("{p}.cross_attn"), &layer.cross_attn);
                    let sum = g.op("Add", &[&x, &a], &[]);
                    x = layer_norm(g, &sum, &format!("{p}.norm_2"), &layer.norm_2);
                    let f = feedforward(g, &x, &format!("{p}.pwff"), &layer.pwff);
                    let sum = g.op("Add", &[&x, &f], &[]);
                    x = layer_norm(g, &sum, &format!("{p}.norm_3"), &layer.norm_3);
                }
            }
        }
        linear(g, &x, "head", &self.head)
    }
}

/// ACT's decoder (DETR's `TransformerDecoderLayer.forward_post`) on burn's layers, whose
/// parameters it uses as they are: the target starts at zero, every layer adds the query
/// embeddings to its attention queries and the memory positions to its cross-attention keys,
/// and each sublayer's residual sum is layer-normalised (norm 1, 2, 3 in that order).
fn act_decoder(
    decoder: &TransformerDecoder,
    queries: Tensor<3>,
    memory: Tensor<3>,
    memory_positions: Tensor<3>,
) -> Tensor<3> {
    let keys = memory.clone() + memory_positions;
    let mut x = queries.zeros_like();
    for layer in &decoder.layers {
        let q = x.clone() + queries.clone();
        let attended = layer.self_attn.forward(MhaInput::new(q.clone(), q, x.clone())).context;
        x = layer.norm_1.forward(x + layer.dropout.forward(attended));
        let attended =
            layer.cross_attn.forward(MhaInput::new(x.clone() + queries.clone(), keys.clone(), memory.clone())).context;
        x = layer.norm_2.forward(x + layer.dropout.forward(attended));
        let fed = layer.pwff.forward(x.clone());
        x = layer.norm_3.forward(x + layer.dropout.forward(fed));
    }
    x
}

/// Mean squared error over the chunk (eq. 11), counting only valid action dimensions and
/// unpadded chunk steps: `mask` [B, L_a, 14] is 1 where a target exists, 0 elsewhere.
pub fn masked_mse(prediction: Tensor<3>, target: Tensor<3>, mask: Tensor<3>) -> Tensor<1> {
    let error = (prediction - target).powi_scalar(2) * mask.clone();
    error.sum() / mask.sum().clamp_min(1.0)
}

/// The L1 variant of Table V.
pub fn masked_l1(prediction: Tensor<3>, target: Tensor<3>, mask: Tensor<3>) -> Tensor<1> {
    let error = (prediction - target).abs() * mask.clone();
    error.sum() / mask.sum().clamp_min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use xnav_core::config::experiment::{Decoder, DecoderStyle, Encoders, PolicyTraining};
    use xnav_core::task::layout::Layout;

    fn paper_shape() -> NavActShape {
        let layout = Layout::from_terms(&[("goal", 2), ("proprioception", 30), ("history", 220), ("laser", 128)]);
        let distillation = Distillation {
            encoders: Encoders { laser: 128, history: 64, proprioception: 64 },
            decoder: Decoder {
                layers: 4,
                heads: 4,
                feedforward: 1024,
                dropout: 0.1,
                query_init_std: 0.02,
                style: DecoderStyle::PreNorm,
            },
            training: PolicyTraining {
                epochs: 100,
                batch_size: 256,
                learning_rate: 1e-4,
                weight_decay: 1e-3,
                validation_fraction: 0.05,
            },
            epochs_by_method: Default::default(),
            student_seed: 0,
            on_policy_by_method: Default::default(),
        };
        NavActShape::new(&layout, &distillation, 4, 6)
    }

    #[test]
    fn the_paper_sized_network_has_the_papers_shapes_and_about_five_million_parameters() {
        let device = Device::flex();
        let shape = paper_shape();
        let net = crate::device::seeded(&device, 1, || NavAct::new(&shape, &device));
        let b = 3;
        let out = net.forward(
            Tensor::zeros([b, 4, 128], &device),
            Tensor::zeros([b, 4, 220], &device),
            Tensor::zeros([b, 4, 32], &device),
        );
        assert_eq!(out.dims(), [b, 6, 14]);
        let params = net.num_params();
        // The paper says ~5 M; 4 norm-first layers of d = 256 with d_ff = 1024 hold 4.2 M, the
        // encoders, queries and head the rest.
        assert!((4_000_000..6_000_000).contains(&params), "{params} parameters");
    }

    #[test]
    fn a_saved_network_loads_back_to_identical_outputs() {
        let device = Device::flex();
        let mut shape = paper_shape();
        (shape.laser_width, shape.history_width, shape.proprioception_width, shape.layers, shape.feedforward) =
            (16, 8, 8, 1, 32);
        let net = crate::device::seeded(&device, 4, || NavAct::new(&shape, &device));
        let path = std::env::temp_dir().join(format!("xnav-navact-{}.bpk", std::process::id()));
        net.clone().save_file(&path).unwrap();
        let loaded =
            crate::device::load_module(crate::device::seeded(&device, 99, || NavAct::new(&shape, &device)), &path)
                .unwrap();
        // Loaded into memory: the file may go.
        let _ = std::fs::remove_file(&path);
        let input = |w: usize| Tensor::<3>::random([2, 4, w], burn::tensor::Distribution::Normal(0.0, 1.0), &device);
        let (l, h, p) = {
            let _stream = crate::device::hold_stream(&device, 5);
            (input(128), input(220), input(32))
        };
        let a = net.forward(l.clone(), h.clone(), p.clone()).into_data().try_to_vec::<f32>().unwrap();
        let b = loaded.forward(l, h, p).into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn the_masked_loss_ignores_invalid_dimensions() {
        let device = Device::flex();
        let prediction = Tensor::<3>::from_data(TensorData::new(vec![1.0f32, 5.0, 2.0, -7.0], [1, 2, 2]), &device);
        let target = Tensor::<3>::from_data(TensorData::new(vec![0.0f32, 0.0, 0.0, 0.0], [1, 2, 2]), &device);
        let mask = Tensor::<3>::from_data(TensorData::new(vec![1.0f32, 0.0, 1.0, 0.0], [1, 2, 2]), &device);
        // Only 1² and 2² count: (1 + 4) / 2.
        let loss = masked_mse(prediction.clone(), target.clone(), mask.clone()).into_scalar::<f32>();
        assert!((loss - 2.5).abs() < 1e-6, "{loss}");
        let l1 = masked_l1(prediction, target, mask).into_scalar::<f32>();
        assert!((l1 - 1.5).abs() < 1e-6, "{l1}");
    }
}
