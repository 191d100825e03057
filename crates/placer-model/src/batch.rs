//! Host-side batching: pads a slice of scenes to a common token count and uploads the
//! category ids, feature rows, key-padding biases and edge tensors the encoders consume.

use burn::prelude::*;

use crate::error::{ModelError, Result};
use crate::features::{
    EDGE_WIDTH, Frame, NUM_EDGE_FEATURES, NUM_FEATURES, SceneInput, edge_features_in,
    token_features,
};
use crate::nn::MASK_BIAS;

/// Padded object tokens of a batch.
pub(crate) struct SceneBatch {
    pub b: usize,
    pub t: usize,
    pub lens: Vec<usize>,
    pub categories: Tensor<2, Int>,
    pub features: Tensor<3>,
}

/// Pads `scenes` to the longest one.
pub(crate) fn scene_batch(scenes: &[&SceneInput], frame: Frame, device: &Device) -> SceneBatch {
    let b = scenes.len();
    let t = scenes
        .iter()
        .map(|s| s.tokens.len())
        .max()
        .unwrap_or(1)
        .max(1);
    let mut cats = vec![0i64; b * t];
    let mut feats = vec![0f32; b * t * NUM_FEATURES];
    for (bi, s) in scenes.iter().enumerate() {
        for (ti, tok) in s.tokens.iter().enumerate() {
            cats[bi * t + ti] = tok.category as i64;
            let row = token_features(tok, ti == s.query, frame);
            feats[(bi * t + ti) * NUM_FEATURES..][..NUM_FEATURES].copy_from_slice(&row);
        }
    }
    SceneBatch {
        b,
        t,
        lens: scenes.iter().map(|s| s.tokens.len()).collect(),
        categories: Tensor::from_data(TensorData::new(cats, [b, t]), device),
        features: Tensor::from_data(TensorData::new(feats, [b, t, NUM_FEATURES]), device),
    }
}

/// `[B,t,1]`: 1 at each scene's query token, 0 elsewhere (to add a learned
/// vector to that token alone).
pub(crate) fn query_indicator(scenes: &[&SceneInput], t: usize, device: &Device) -> Tensor<3> {
    let b = scenes.len();
    let onehot: Vec<f32> = (0..b * t)
        .map(|k| (k % t == scenes[k / t].query) as u8 as f32)
        .collect();
    float_tensor(onehot, [b, t, 1], device)
}

/// The encoder states `h [B,t,d]` read out as `[B, 2d]`: the mean over each
/// scene's real tokens (`pad` as [`object_padding`] gives it, `lens` the
/// token counts), then its query token's state.
pub(crate) fn pooled_with_query(
    h: Tensor<3>,
    pad: &[bool],
    lens: &[usize],
    scenes: &[&SceneInput],
    device: &Device,
) -> Tensor<2> {
    let [b, t, d] = h.dims();
    let valid: Vec<f32> = pad.iter().map(|&p| (!p) as u8 as f32).collect();
    let counts: Vec<f32> = lens.iter().map(|&n| n as f32).collect();
    let pooled = (h.clone() * float_tensor(valid, [b, t, 1], device))
        .sum_dim(1)
        .reshape([b, d])
        / float_tensor(counts, [b, 1], device);
    let queries: Vec<usize> = scenes.iter().map(|s| s.query).collect();
    let q = gather_rows(h, &queries, 1).reshape([b, d]);
    Tensor::cat(vec![pooled, q], 1)
}

/// `[B,1,1,n]` additive key bias from a host padding mask (`true` = hidden).
pub(crate) fn key_bias(hidden: &[bool], b: usize, n: usize, device: &Device) -> Tensor<4> {
    let data: Vec<f32> = hidden
        .iter()
        .map(|&h| if h { MASK_BIAS } else { 0.0 })
        .collect();
    Tensor::from_data(TensorData::new(data, [b, 1, 1, n]), device)
}

/// Object padding mask `[B*t]`.
pub(crate) fn object_padding(batch: &SceneBatch) -> Vec<bool> {
    (0..batch.b * batch.t)
        .map(|k| k % batch.t >= batch.lens[k / batch.t])
        .collect()
}

/// Augmented edge tensor `[B,n,n,EDGE_WIDTH]`: real features between the first `len` object
/// positions of each scene, zeros elsewhere, and the constant-1 column everywhere. With
/// `query_unplaced` each scene's query has no placement of its own (the generator's).
pub(crate) fn edge_tensor(
    scenes: &[&SceneInput],
    n: usize,
    frame: Frame,
    query_unplaced: bool,
    device: &Device,
) -> Tensor<4> {
    let b = scenes.len();
    let mut data = vec![0f32; b * n * n * EDGE_WIDTH];
    for (bi, s) in scenes.iter().enumerate() {
        for i in 0..n {
            for j in 0..n {
                let base = ((bi * n + i) * n + j) * EDGE_WIDTH;
                data[base + NUM_EDGE_FEATURES] = 1.0;
                if i < s.tokens.len() && j < s.tokens.len() {
                    let unplaced = |k: usize| query_unplaced && k == s.query;
                    data[base..base + NUM_EDGE_FEATURES].copy_from_slice(&edge_features_in(
                        &s.tokens[i],
                        &s.tokens[j],
                        frame,
                        unplaced(i),
                        unplaced(j),
                    ));
                }
            }
        }
    }
    Tensor::from_data(TensorData::new(data, [b, n, n, EDGE_WIDTH]), device)
}

/// Rows `x[b, idx[b*L + l]]` as `[B,L,d]`.
pub(crate) fn gather_rows(x: Tensor<3>, idx: &[usize], l: usize) -> Tensor<3> {
    let [b, t, d] = x.dims();
    let flat: Vec<i64> = idx
        .iter()
        .enumerate()
        .map(|(k, &i)| ((k / l) * t + i) as i64)
        .collect();
    let idx = Tensor::<1, Int>::from_data(TensorData::new(flat, [b * l]), &x.device());
    x.reshape([b * t, d]).select(0, idx).reshape([b, l, d])
}

/// Int tensor from host ids.
pub(crate) fn int_tensor<const D: usize>(
    ids: Vec<i64>,
    shape: [usize; D],
    device: &Device,
) -> Tensor<D, Int> {
    Tensor::from_data(TensorData::new(ids, shape), device)
}

/// Float tensor from host values.
pub(crate) fn float_tensor<const D: usize>(
    v: Vec<f32>,
    shape: [usize; D],
    device: &Device,
) -> Tensor<D> {
    Tensor::from_data(TensorData::new(v, shape), device)
}

/// Bool tensor from host values.
pub(crate) fn bool_tensor<const D: usize>(
    v: Vec<bool>,
    shape: [usize; D],
    device: &Device,
) -> Tensor<D, Bool> {
    Tensor::from_data(TensorData::new(v, shape), device)
}

/// Reads a float tensor back to the host.
pub(crate) fn to_host<const D: usize>(x: Tensor<D>) -> Result<Vec<f32>> {
    x.into_data()
        .try_to_vec::<f32>()
        .map_err(|e| ModelError::Readback(format!("{e:?}")))
}

/// Cross-entropy of `logits [B,L,V]` against `targets` (`[B*L]`), summed over the entries
/// with `weights > 0` and divided by `denominator`, or by their count when it is `None` (the
/// mean). A part of a batch passes the whole batch's count, so the parts' losses add up to
/// the batch's.
pub(crate) fn cross_entropy(
    logits: Tensor<3>,
    targets: &[usize],
    weights: &[f32],
    denominator: Option<usize>,
) -> Tensor<1> {
    let [b, l, _] = logits.dims();
    let device = logits.device();
    let logp = burn::tensor::activation::log_softmax(logits, 2);
    let idx = int_tensor(
        targets.iter().map(|&t| t as i64).collect(),
        [b, l, 1],
        &device,
    );
    let picked = logp.gather(2, idx).reshape([b * l]);
    let w = float_tensor(weights.to_vec(), [b * l], &device);
    let count = denominator
        .unwrap_or_else(|| weights.iter().filter(|w| **w > 0.0).count())
        .max(1) as f32;
    picked.mul(w).sum().neg().div_scalar(count)
}

/// Host argmax over the last axis of a `[.., V]` row-major buffer.
pub(crate) fn argmax_rows(values: &[f32], v: usize) -> Vec<usize> {
    values
        .chunks(v)
        .map(|row| {
            row.iter()
                .enumerate()
                .fold(
                    (0, f32::NEG_INFINITY),
                    |a, (i, &x)| if x > a.1 { (i, x) } else { a },
                )
                .0
        })
        .collect()
}
