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

use burn::nn::{Embedding, EmbeddingConfig, LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::{gelu, softmax};
use serde::{Deserialize, Serialize};

use crate::features::{EDGE_WIDTH, NUM_EDGE_FEATURES, NUM_FEATURES};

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

/// Two-layer perceptron with GELU.
#[derive(Module, Debug)]
pub struct Mlp {
    l1: Linear,
    l2: Linear,
}

impl Mlp {
    /// `d_in → d_hidden → d_out`.
    pub fn new(d_in: usize, d_hidden: usize, d_out: usize, device: &Device) -> Self {
        Self {
            l1: LinearConfig::new(d_in, d_hidden).init(device),
            l2: LinearConfig::new(d_hidden, d_out).init(device),
        }
    }
    /// Applies the MLP to the last dimension.
    pub fn forward<const D: usize>(&self, x: Tensor<D>) -> Tensor<D> {
        self.l2.forward(gelu(self.l1.forward(x)))
    }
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
        device: &Device,
    ) -> Self {
        Self {
            category: EmbeddingConfig::new(num_categories, category_dim).init(device),
            mlp: Mlp::new(category_dim + NUM_FEATURES, d_model, d_model, device),
        }
    }
    /// `categories [B,t]`, `features [B,t,NUM_FEATURES]` → `[B,t,d]`.
    pub fn forward(&self, categories: Tensor<2, Int>, features: Tensor<3>) -> Tensor<3> {
        let emb = self.category.forward(categories);
        self.mlp.forward(Tensor::cat(vec![emb, features], 2))
    }
}

/// Per-layer edge projections `W_ek`, `W_ev` (no bias: a bias on the key side is constant per
/// query and would cancel in the softmax anyway).
#[derive(Module, Debug)]
pub struct EdgeProj {
    ek: Linear,
    ev: Linear,
}

/// The per-forward edge context an encoder hands to its layers.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum EdgeCtx {
    /// Materialised edge embedding `E = W_e ẽ`, `[B,t,t,d]`.
    Literal(Tensor<4>),
    /// Raw augmented features `ẽ` `[B,t,t,EDGE_WIDTH]` and the stacked edge weights `[EDGE_WIDTH,d]`.
    Factored(Tensor<4>, Tensor<2>),
}

/// Multi-head attention with an optional edge term.
#[derive(Module, Debug)]
pub struct Attention {
    q: Linear,
    k: Linear,
    v: Linear,
    o: Linear,
    edge: Option<EdgeProj>,
    n_heads: usize,
}

/// Split `[B,t,d]` into heads `[B,h,t,d_k]`.
fn split_heads(x: Tensor<3>, h: usize) -> Tensor<4> {
    let [b, t, d] = x.dims();
    x.reshape([b, t, h, d / h]).swap_dims(1, 2)
}

impl Attention {
    /// New attention block; `with_edges` adds `W_ek`, `W_ev`.
    pub fn new(d: usize, n_heads: usize, with_edges: bool, device: &Device) -> Self {
        assert!(
            d.is_multiple_of(n_heads),
            "d_model must be divisible by n_heads"
        );
        let lin = || LinearConfig::new(d, d).init(device);
        let edge = with_edges.then(|| EdgeProj {
            ek: LinearConfig::new(d, d).with_bias(false).init(device),
            ev: LinearConfig::new(d, d).with_bias(false).init(device),
        });
        Self {
            q: lin(),
            k: lin(),
            v: lin(),
            o: lin(),
            edge,
            n_heads,
        }
    }

    /// Queries `[B,h,t,d_k]`, pre-scaled by `1/√d_k` so both logit terms share the scale.
    pub fn project_q(&self, x: Tensor<3>) -> Tensor<4> {
        let dk = x.dims()[2] / self.n_heads;
        split_heads(self.q.forward(x), self.n_heads).mul_scalar(1.0 / (dk as f32).sqrt())
    }

    /// Keys and values `[B,h,t,d_k]` (what the decoder caches).
    pub fn project_kv(&self, x: Tensor<3>) -> (Tensor<4>, Tensor<4>) {
        (
            split_heads(self.k.forward(x.clone()), self.n_heads),
            split_heads(self.v.forward(x), self.n_heads),
        )
    }

    /// Full attention from projected tensors. `bias` broadcasts to `[B,h,t_q,t_k]`; `edge` is
    /// only honoured for self-attention with edge projections (t_q == t_k).
    pub fn attend(
        &self,
        q: Tensor<4>,
        k: Tensor<4>,
        v: Tensor<4>,
        bias: Option<Tensor<4>>,
        edge: Option<&EdgeCtx>,
    ) -> Tensor<3> {
        let [b, h, tq, dk] = q.dims();
        let mut logits = q.clone().matmul(k.swap_dims(2, 3));
        if let Some(bias) = bias {
            logits = logits + bias;
        }
        let base = softmax(logits.clone(), 3).matmul(v);
        let mut z = base.swap_dims(1, 2).reshape([b, tq, h * dk]);
        if let (Some(proj), Some(ctx)) = (&self.edge, edge) {
            z = z + self.edge_term(proj, q, logits, ctx);
        }
        self.o.forward(z)
    }

    /// The second summand of the edge-attention formula, `[B,t,d]` (before `W_o`).
    fn edge_term(
        &self,
        proj: &EdgeProj,
        q: Tensor<4>,
        logits: Tensor<4>,
        ctx: &EdgeCtx,
    ) -> Tensor<3> {
        let [b, h, t, dk] = q.dims();
        let qt = q.swap_dims(1, 2); // [B,t,h,dk]
        match ctx {
            EdgeCtx::Literal(emb) => {
                let d = h * dk;
                let flat = emb.clone().reshape([b * t * t, d]);
                // [B,t(i),h,t(j),dk]: W_ek E_i for every query object i.
                let ek = flat
                    .clone()
                    .matmul(proj.ek.weight.val())
                    .reshape([b, t, t, h, dk])
                    .swap_dims(2, 3);
                let ev = flat
                    .matmul(proj.ev.weight.val())
                    .reshape([b, t, t, h, dk])
                    .swap_dims(2, 3);
                let el = qt
                    .unsqueeze_dim::<5>(3)
                    .matmul(ek.swap_dims(3, 4))
                    .reshape([b, t, h, t])
                    .swap_dims(1, 2);
                let a = softmax(logits + el, 3);
                a.swap_dims(1, 2)
                    .unsqueeze_dim::<5>(3)
                    .matmul(ev)
                    .reshape([b, t, h * dk])
            }
            EdgeCtx::Factored(raw, w_full) => {
                let aw = raw.dims()[3];
                // (W_e W_ek) per head as [h, dk, A] so queries map into the raw edge space.
                let kf = w_full
                    .clone()
                    .matmul(proj.ek.weight.val())
                    .reshape([aw, h, dk])
                    .permute([1, 2, 0]);
                let qe = qt
                    .permute([2, 0, 1, 3])
                    .reshape([h, b * t, dk])
                    .matmul(kf)
                    .reshape([h, b, t, aw])
                    .permute([1, 2, 0, 3]);
                let el = qe.matmul(raw.clone().swap_dims(2, 3)).swap_dims(1, 2); // [B,h,t,t]
                let a = softmax(logits + el, 3);
                let ae = a.swap_dims(1, 2).matmul(raw.clone()); // [B,t,h,A]
                let vf = w_full
                    .clone()
                    .matmul(proj.ev.weight.val())
                    .reshape([aw, h, dk])
                    .swap_dims(0, 1); // [h,A,dk]
                ae.permute([2, 0, 1, 3])
                    .reshape([h, b * t, aw])
                    .matmul(vf)
                    .reshape([h, b, t, dk])
                    .permute([1, 2, 0, 3])
                    .reshape([b, t, h * dk])
            }
        }
    }

    /// Self-attention over `x`.
    pub fn self_attention(
        &self,
        x: Tensor<3>,
        bias: Option<Tensor<4>>,
        edge: Option<&EdgeCtx>,
    ) -> Tensor<3> {
        let q = self.project_q(x.clone());
        let (k, v) = self.project_kv(x);
        self.attend(q, k, v, bias, edge)
    }
}

/// Pre-LN transformer encoder layer.
#[derive(Module, Debug)]
pub struct EncoderLayer {
    ln1: LayerNorm,
    attn: Attention,
    ln2: LayerNorm,
    ff: Mlp,
}

/// A stack of encoder layers with an optional shared edge embedding.
#[derive(Module, Debug)]
pub struct Encoder {
    layers: Vec<EncoderLayer>,
    norm: LayerNorm,
    /// `W_e`: raw edge features → `d` (its bias is the constant-1 column of `ẽ`).
    edge_embed: Option<Linear>,
}

impl Encoder {
    /// `n_layers` layers of width `d`.
    pub fn new(
        d: usize,
        n_heads: usize,
        d_ff: usize,
        n_layers: usize,
        edges: bool,
        device: &Device,
    ) -> Self {
        let layers = (0..n_layers)
            .map(|_| EncoderLayer {
                ln1: LayerNormConfig::new(d).init(device),
                attn: Attention::new(d, n_heads, edges, device),
                ln2: LayerNormConfig::new(d).init(device),
                ff: Mlp::new(d, d_ff, d, device),
            })
            .collect();
        Self {
            layers,
            norm: LayerNormConfig::new(d).init(device),
            edge_embed: edges.then(|| LinearConfig::new(NUM_EDGE_FEATURES, d).init(device)),
        }
    }

    /// `[W_e; b_e]` as `[EDGE_WIDTH, d]`, matching `ẽ = [e; 1]`.
    fn edge_weights(&self) -> Option<Tensor<2>> {
        self.edge_embed.as_ref().map(|l| {
            let w = l.weight.val();
            let bias = l
                .bias
                .as_ref()
                .map(|b| b.val())
                .unwrap_or_else(|| Tensor::zeros([w.dims()[1]], &w.device()));
            Tensor::cat(vec![w, bias.unsqueeze_dim(0)], 0)
        })
    }

    /// Builds the edge context once per forward (shared by every layer).
    pub fn edge_ctx(&self, raw: Option<Tensor<4>>, form: EdgeForm) -> Option<EdgeCtx> {
        let (raw, w) = (raw?, self.edge_weights()?);
        Some(match form {
            EdgeForm::Factored => EdgeCtx::Factored(raw, w),
            EdgeForm::Literal => {
                let [b, t, t2, a] = raw.dims();
                debug_assert_eq!(a, EDGE_WIDTH);
                let d = w.dims()[1];
                EdgeCtx::Literal(
                    raw.reshape([b * t * t2, a])
                        .matmul(w)
                        .reshape([b, t, t2, d]),
                )
            }
        })
    }

    /// `x [B,t,d]`, key `bias [B,1,1,t]`, raw edges `[B,t,t,EDGE_WIDTH]` (ignored without edge
    /// projections) → `[B,t,d]`.
    pub fn forward(
        &self,
        mut x: Tensor<3>,
        bias: Option<Tensor<4>>,
        raw_edges: Option<Tensor<4>>,
        form: EdgeForm,
    ) -> Tensor<3> {
        let ctx = self.edge_ctx(raw_edges, form);
        for layer in &self.layers {
            x = x.clone()
                + layer
                    .attn
                    .self_attention(layer.ln1.forward(x), bias.clone(), ctx.as_ref());
            x = x.clone() + layer.ff.forward(layer.ln2.forward(x));
        }
        self.norm.forward(x)
    }
}

/// Pre-LN transformer decoder layer (causal self-attention, cross-attention, FFN).
#[derive(Module, Debug)]
pub struct DecoderLayer {
    ln1: LayerNorm,
    self_attn: Attention,
    ln2: LayerNorm,
    cross: Attention,
    ln3: LayerNorm,
    ff: Mlp,
}

/// A decoder stack.
#[derive(Module, Debug)]
pub struct Decoder {
    layers: Vec<DecoderLayer>,
    norm: LayerNorm,
}

/// Cross-attention keys/values of the encoder memory, projected once per decode.
#[derive(Debug, Clone)]
pub struct Memory {
    kv: Vec<(Tensor<4>, Tensor<4>)>,
    bias: Option<Tensor<4>>,
}

/// Self-attention key/value cache: one `(K, V)` `[B,h,s,d_k]` per layer, grown by one step at
/// a time so incremental decoding never recomputes the prefix.
#[derive(Debug, Clone, Default)]
pub struct KvCache {
    layers: Vec<Option<(Tensor<4>, Tensor<4>)>>,
}

impl Decoder {
    /// `n_layers` layers of width `d`.
    pub fn new(d: usize, n_heads: usize, d_ff: usize, n_layers: usize, device: &Device) -> Self {
        let layers = (0..n_layers)
            .map(|_| DecoderLayer {
                ln1: LayerNormConfig::new(d).init(device),
                self_attn: Attention::new(d, n_heads, false, device),
                ln2: LayerNormConfig::new(d).init(device),
                cross: Attention::new(d, n_heads, false, device),
                ln3: LayerNormConfig::new(d).init(device),
                ff: Mlp::new(d, d_ff, d, device),
            })
            .collect();
        Self {
            layers,
            norm: LayerNormConfig::new(d).init(device),
        }
    }

    /// Projects the encoder output for every layer's cross-attention.
    pub fn memory(&self, mem: Tensor<3>, bias: Option<Tensor<4>>) -> Memory {
        Memory {
            kv: self
                .layers
                .iter()
                .map(|l| l.cross.project_kv(mem.clone()))
                .collect(),
            bias,
        }
    }

    /// Teacher-forced pass over the whole target sequence `x [B,s,d]`.
    pub fn forward(&self, mut x: Tensor<3>, memory: &Memory) -> Tensor<3> {
        let [_, s, _] = x.dims();
        let causal = causal_bias(s, &x.device());
        for (layer, (mk, mv)) in self.layers.iter().zip(&memory.kv) {
            x = x.clone()
                + layer
                    .self_attn
                    .self_attention(layer.ln1.forward(x), Some(causal.clone()), None);
            let q = layer.cross.project_q(layer.ln2.forward(x.clone()));
            x = x.clone()
                + layer
                    .cross
                    .attend(q, mk.clone(), mv.clone(), memory.bias.clone(), None);
            x = x.clone() + layer.ff.forward(layer.ln3.forward(x));
        }
        self.norm.forward(x)
    }

    /// One incremental step: `x [B,1,d]` is the newest input; returns its output `[B,1,d]`.
    pub fn step(&self, mut x: Tensor<3>, memory: &Memory, cache: &mut KvCache) -> Tensor<3> {
        cache.layers.resize(self.layers.len(), None);
        for ((layer, (mk, mv)), slot) in self
            .layers
            .iter()
            .zip(&memory.kv)
            .zip(cache.layers.iter_mut())
        {
            let h = layer.ln1.forward(x.clone());
            let q = layer.self_attn.project_q(h.clone());
            let (k, v) = layer.self_attn.project_kv(h);
            let (k, v) = match slot.take() {
                Some((pk, pv)) => (Tensor::cat(vec![pk, k], 2), Tensor::cat(vec![pv, v], 2)),
                None => (k, v),
            };
            *slot = Some((k.clone(), v.clone()));
            // The newest position may see every cached one: no causal mask needed.
            x = x.clone() + layer.self_attn.attend(q, k, v, None, None);
            let q = layer.cross.project_q(layer.ln2.forward(x.clone()));
            x = x.clone()
                + layer
                    .cross
                    .attend(q, mk.clone(), mv.clone(), memory.bias.clone(), None);
            x = x.clone() + layer.ff.forward(layer.ln3.forward(x));
        }
        self.norm.forward(x)
    }
}

/// `[1,1,s,s]` additive mask hiding future positions.
pub(crate) fn causal_bias(s: usize, device: &Device) -> Tensor<4> {
    let data: Vec<f32> = (0..s * s)
        .map(|k| if k % s > k / s { MASK_BIAS } else { 0.0 })
        .collect();
    Tensor::from_data(TensorData::new(data, [1, 1, s, s]), device)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;

    fn max_abs_diff<const D: usize>(a: Tensor<D>, b: Tensor<D>) -> f32 {
        (a - b).abs().max().into_scalar::<f32>()
    }

    #[test]
    fn literal_and_factored_edge_attention_agree() {
        let device = Device::flex();
        device.seed(7);
        let (b, t, d) = (2, 5, 16);
        let enc = Encoder::new(d, 4, 32, 2, true, &device);
        let x = Tensor::<3>::random([b, t, d], Distribution::Normal(0.0, 1.0), &device);
        let mut raw = Tensor::<4>::random(
            [b, t, t, EDGE_WIDTH],
            Distribution::Normal(0.0, 1.0),
            &device,
        );
        raw = raw.slice_fill([0..b, 0..t, 0..t, NUM_EDGE_FEATURES..EDGE_WIDTH], 1.0);
        // Mask the last key of the second scene as padding.
        let mut bias = vec![0.0f32; b * t];
        bias[b * t - 1] = MASK_BIAS;
        let bias = Tensor::<4>::from_data(TensorData::new(bias, [b, 1, 1, t]), &device);
        let lit = enc.forward(
            x.clone(),
            Some(bias.clone()),
            Some(raw.clone()),
            EdgeForm::Literal,
        );
        let fac = enc.forward(
            x.clone(),
            Some(bias.clone()),
            Some(raw.clone()),
            EdgeForm::Factored,
        );
        let diff = max_abs_diff(lit.clone(), fac);
        assert!(diff < 1e-5, "literal vs factored differ by {diff}");
        // And the edge term matters: dropping it changes the output.
        let plain = enc.forward(x, Some(bias), None, EdgeForm::Factored);
        assert!(max_abs_diff(lit, plain) > 1e-3);
    }

    #[test]
    fn kv_cached_steps_match_the_full_causal_pass() {
        let device = Device::flex();
        device.seed(11);
        let (b, s, tm, d) = (2, 4, 3, 16);
        let dec = Decoder::new(d, 4, 32, 2, &device);
        let mem = Tensor::<3>::random([b, tm, d], Distribution::Normal(0.0, 1.0), &device);
        let memory = dec.memory(mem, None);
        let x = Tensor::<3>::random([b, s, d], Distribution::Normal(0.0, 1.0), &device);
        let full = dec.forward(x.clone(), &memory);
        let mut cache = KvCache::default();
        let steps: Vec<Tensor<3>> = (0..s)
            .map(|i| dec.step(x.clone().slice([0..b, i..i + 1, 0..d]), &memory, &mut cache))
            .collect();
        let diff = max_abs_diff(full, Tensor::cat(steps, 1));
        assert!(diff < 1e-5, "cached decoding differs by {diff}");
    }
}
