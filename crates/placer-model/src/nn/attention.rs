//! Multi-head attention with the paper's edge term, in its literal and
//! factored forms (the module doc of `nn` gives the formula).

use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::softmax;

use super::linear_rows;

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
        split_heads(linear_rows(&self.q, x), self.n_heads).mul_scalar(1.0 / (dk as f32).sqrt())
    }

    /// Keys and values `[B,h,t,d_k]` (what the decoder caches).
    pub fn project_kv(&self, x: Tensor<3>) -> (Tensor<4>, Tensor<4>) {
        (
            split_heads(linear_rows(&self.k, x.clone()), self.n_heads),
            split_heads(linear_rows(&self.v, x), self.n_heads),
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
        linear_rows(&self.o, z)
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
