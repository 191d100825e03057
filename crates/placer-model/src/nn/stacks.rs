//! Pre-LayerNorm encoder and decoder stacks, the encoder's shared edge
//! context, and the decoder's key/value cache for incremental decoding.

use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::prelude::*;

use super::{Activation, Attention, EdgeCtx, EdgeForm, MASK_BIAS, Mlp};
use crate::features::{EDGE_WIDTH, NUM_EDGE_FEATURES};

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
        activation: Activation,
        device: &Device,
    ) -> Self {
        let layers = (0..n_layers)
            .map(|_| EncoderLayer {
                ln1: LayerNormConfig::new(d).init(device),
                attn: Attention::new(d, n_heads, edges, device),
                ln2: LayerNormConfig::new(d).init(device),
                ff: Mlp::new(d, d_ff, d, activation, device),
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
    pub fn new(
        d: usize,
        n_heads: usize,
        d_ff: usize,
        n_layers: usize,
        activation: Activation,
        device: &Device,
    ) -> Self {
        let layers = (0..n_layers)
            .map(|_| DecoderLayer {
                ln1: LayerNormConfig::new(d).init(device),
                self_attn: Attention::new(d, n_heads, false, device),
                ln2: LayerNormConfig::new(d).init(device),
                cross: Attention::new(d, n_heads, false, device),
                ln3: LayerNormConfig::new(d).init(device),
                ff: Mlp::new(d, d_ff, d, activation, device),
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
    use crate::features::{EDGE_WIDTH, NUM_EDGE_FEATURES};
    use burn::tensor::Distribution;

    fn max_abs_diff<const D: usize>(a: Tensor<D>, b: Tensor<D>) -> f32 {
        (a - b).abs().max().into_scalar::<f32>()
    }

    #[test]
    fn literal_and_factored_edge_attention_agree() {
        let device = Device::flex();
        device.seed(7);
        let (b, t, d) = (2, 5, 16);
        let enc = Encoder::new(d, 4, 32, 2, true, Activation::Gelu, &device);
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
        let dec = Decoder::new(d, 4, 32, 2, Activation::Gelu, &device);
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

    #[test]
    fn the_perceptrons_use_the_configured_activation() {
        let device = Device::flex();
        let (b, t, d) = (2, 5, 16);
        let gelu = Encoder::new(d, 4, 32, 1, false, Activation::Gelu, &device);
        // The same weights (the activation is not a parameter), so only the
        // activation differs.
        let relu = Encoder::new(d, 4, 32, 1, false, Activation::Relu, &device)
            .load_record(gelu.clone().into_record());
        let x = Tensor::<3>::random([b, t, d], Distribution::Normal(0.0, 1.0), &device);
        let run = |enc: &Encoder| enc.forward(x.clone(), None, None, EdgeForm::Factored);
        assert!(max_abs_diff(run(&gelu), run(&relu)) > 1e-3);
        let reloaded = Encoder::new(d, 4, 32, 1, false, Activation::Gelu, &device)
            .load_record(gelu.clone().into_record());
        assert_eq!(max_abs_diff(run(&gelu), run(&reloaded)), 0.0);
    }
}
