//! Building blocks shared by the generator and the classifier: the object encoder, attention
//! with the paper's edge term (literal and factored forms), pre-LayerNorm encoder and decoder
//! stacks, and the decoder's key/value cache for incremental decoding.
//!
//! Edge attention (appendix "Edge Attention mechanism"):
//! `Z_i = softmax(q_i K^T / √d_k) V + softmax((q_i K^T + q_i (W_ek E_i)^T) / √d_k) W_ev E_i`,
//! where `E_i[j] = W_e [e_ij; 1]` is a linear embedding of the geometric edge features of
//! object j in object i's frame (`features::edge_features`), shared by all layers of an encoder.
//!
//! *Literal* form: materialises `W_ek E_i` and `W_ev E_i` for every (i, j) as `[B,t,h,t,d_k]`.
//! *Factored* form: because `E` is linear in the raw features, `q_i·(W_ek W_e ẽ_ij)` equals
//! `((W_e W_ek)^T q_i)·ẽ_ij`, so each query is projected once into the 7-wide raw edge space and
//! dotted with the raw features; on the value side `Σ_j a_ij (W_ev W_e ẽ_ij)` equals
//! `(Σ_j a_ij ẽ_ij)(W_e W_ev)`. Nothing of size `[B,t,t,d]` is ever built.

mod attention;
mod cnn;
mod stacks;

pub use attention::{Attention, EdgeCtx, EdgeProj};
pub use cnn::{RasterConfig, RasterNet};
pub use stacks::{Decoder, DecoderLayer, Encoder, EncoderLayer, KvCache, Memory};

use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::{gelu, relu};
use serde::{Deserialize, Serialize};

use crate::features::NUM_FEATURES;

/// Additive bias for masked attention keys / logits. Finite so fully masked rows stay NaN-free.
pub(crate) const MASK_BIAS: f32 = -1.0e9;

/// Which algebraic form of edge attention to run (they are mathematically identical).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum EdgeForm {
    /// Materialise projected edge keys/values per (i, j). Slow; kept as the reference.
    Literal,
    /// Fold the projections into the raw edge features. Default: much faster.
    Factored,
}

/// The hidden activation of every perceptron of a model (recorded in its
/// config; checkpoints that predate the field used GELU).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum Activation {
    /// Exact GELU (through `erf`).
    #[default]
    Gelu,
    /// ReLU, as the PyTorch reference networks use; cheaper, forward and backward.
    Relu,
}

impl<'de> Deserialize<'de> for Activation {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        enum Record {
            Gelu,
            Relu,
        }
        // A missing field reaches an `Option` as `None`: a checkpoint
        // written before the activation was recorded used GELU.
        Ok(match Option::<Record>::deserialize(deserializer)? {
            Some(Record::Relu) => Activation::Relu,
            Some(Record::Gelu) | None => Activation::Gelu,
        })
    }
}

impl Activation {
    pub(crate) fn apply<const D: usize>(self, x: Tensor<D>) -> Tensor<D> {
        match self {
            Activation::Gelu => gelu(x),
            Activation::Relu => relu(x),
        }
    }
}

/// Two-layer perceptron.
#[derive(Module, Debug)]
pub struct Mlp {
    l1: Linear,
    l2: Linear,
    #[module(skip)]
    activation: Activation,
}

impl Mlp {
    /// `d_in → d_hidden → d_out`.
    pub fn new(
        d_in: usize,
        d_hidden: usize,
        d_out: usize,
        activation: Activation,
        device: &Device,
    ) -> Self {
        Self {
            l1: LinearConfig::new(d_in, d_hidden).init(device),
            l2: LinearConfig::new(d_hidden, d_out).init(device),
            activation,
        }
    }
    /// Applies the MLP to the last dimension.
    pub fn forward<const D: usize>(&self, x: Tensor<D>) -> Tensor<D> {
        linear_rows(&self.l2, self.activation.apply(linear_rows(&self.l1, x)))
    }
}

/// `layer` applied to the last dimension of `x`, as one `[rows, d_in] ×
/// [d_in, d_out]` product over all leading dimensions.
///
/// `Linear::forward` on a `[B,t,d]` input keeps Burn's batched form when `t`
/// fills its row tiles or when merging would make the output taller than
/// square, a policy tuned for GPU tiles. On the CPU that means B small
/// products that each pack the same weight again, forward and backward; one
/// tall product packs it once. The rows are the same, so is the result.
pub fn linear_rows<const D: usize>(layer: &Linear, x: Tensor<D>) -> Tensor<D> {
    if D <= 2 {
        return layer.forward(x);
    }
    let mut dims = x.dims();
    let rows = dims[..D - 1].iter().product();
    let y = layer.forward(x.reshape([rows, dims[D - 1]]));
    dims[D - 1] = y.dims()[1];
    y.reshape(dims)
}

/// Paper §5 object encoder: category embedding ‖ raw features → MLP → `d_model`.
#[derive(Module, Debug)]
pub struct ObjectEncoder {
    category: Embedding,
    mlp: Mlp,
}

impl ObjectEncoder {
    /// New encoder for `num_categories` ids.
    pub fn new(
        num_categories: usize,
        category_dim: usize,
        d_model: usize,
        activation: Activation,
        device: &Device,
    ) -> Self {
        Self {
            category: EmbeddingConfig::new(num_categories, category_dim).init(device),
            mlp: Mlp::new(
                category_dim + NUM_FEATURES,
                d_model,
                d_model,
                activation,
                device,
            ),
        }
    }
    /// `categories [B,t]`, `features [B,t,NUM_FEATURES]` → `[B,t,d]`.
    pub fn forward(&self, categories: Tensor<2, Int>, features: Tensor<3>) -> Tensor<3> {
        let emb = self.category.forward(categories);
        self.mlp.forward(Tensor::cat(vec![emb, features], 2))
    }
}
