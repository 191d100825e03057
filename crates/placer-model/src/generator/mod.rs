//! The two-stage program generator (paper §5).
//!
//! Pair 1: an encoder over the object tokens (edge attention per config) and a decoder that
//! emits the prefix structure (`And`/`Or`/`Leaf`/EOS). Pair 2: an encoder over the object
//! tokens followed by the embedded structure tokens, and a decoder with one step per leaf that
//! emits the leaf's kind, reference (pointer head over the pair-2 object states) and direction.
//! Within a step the heads are chained (reference conditioned on the kind, direction on kind
//! and reference) so that grammar masks and the distribution agree.
//!
//! This file holds the config and the layers both uses share; `targets` builds the
//! teacher-forcing tensors, `loss` the training loss and `decode` grammar-constrained decoding.

mod decode;
mod loss;
pub use loss::LossCounts;
mod targets;

use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::batch::*;
use crate::encoder::{EncoderConfig, flat_or_nested};
use crate::features::SceneInput;
use crate::nn::{Decoder, Encoder, MASK_BIAS, Mlp, ObjectEncoder, linear_rows};
use crate::program::*;

use targets::{StructBatch, direction_mask, reference_mask};

/// Architecture of the generator (saved as JSON beside the weights, the
/// encoder settings flat among the others: [`crate::encoder`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GeneratorConfig {
    /// Number of category ids (including the caller's reserved ones).
    pub num_categories: usize,
    /// The object encoder and both pairs' encoders.
    #[serde(flatten, deserialize_with = "flat_or_nested")]
    pub encoder: EncoderConfig,
    /// Decoder layers per pair.
    pub decoder_layers: usize,
    /// Longest structure (tokens, without EOS); 15 = at most 8 leaves.
    pub max_structure_len: usize,
    /// The leaf vocabulary the heads are sized and masked by; absent in
    /// checkpoints written before it was recorded, which used the paper's
    /// (`LeafGrammar` reads a missing field so).
    pub grammar: LeafGrammar,
}

impl GeneratorConfig {
    /// The shipped architecture for `num_categories` ids.
    pub fn new(num_categories: usize) -> Self {
        Self {
            num_categories,
            encoder: EncoderConfig::new(),
            decoder_layers: 2,
            max_structure_len: 15,
            grammar: LeafGrammar::paper(),
        }
    }

    /// With these encoder settings.
    pub fn with_encoder(self, encoder: EncoderConfig) -> Self {
        Self { encoder, ..self }
    }

    /// With `decoder_layers` decoder layers per pair.
    pub fn with_decoder_layers(self, decoder_layers: usize) -> Self {
        Self {
            decoder_layers,
            ..self
        }
    }

    /// With structures of at most `max_structure_len` tokens.
    pub fn with_max_structure_len(self, max_structure_len: usize) -> Self {
        Self {
            max_structure_len,
            ..self
        }
    }
}

/// How to pick tokens while decoding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DecodeMode {
    /// Argmax at every step.
    Greedy,
    /// Sample from `softmax(logits / temperature)`; reproducible for a given seed and batch.
    Sample {
        /// Softmax temperature (> 0).
        temperature: f32,
        /// RNG seed.
        seed: u64,
    },
}

/// The generator's parameters.
#[derive(Module, Debug)]
pub struct GeneratorModel {
    objects: ObjectEncoder,
    enc1: Encoder,
    struct_in: Embedding,
    pos1: Embedding,
    dec1: Decoder,
    struct_head: Linear,
    struct2: Embedding,
    pos2: Embedding,
    enc2: Encoder,
    leaf_in: Linear,
    kind_in: Embedding,
    dir_in: Embedding,
    ref_in: Linear,
    leaf_pos: Embedding,
    dec2: Decoder,
    kind_head: Linear,
    kind_cond: Embedding,
    pointer: Mlp,
    ref_cond: Linear,
    dir_head: Mlp,
}

/// Loss terms of one teacher-forced batch.
pub struct GeneratorLoss {
    /// `CE(structure) + CE(kind) + CE(pointer) + CE(direction)`.
    pub total: Tensor<1>,
    /// Programs whose every structure token and leaf attribute is argmax-correct (when asked).
    pub exact: usize,
}

/// The previous leaf of each decoder-2 input row (`[B, l]` flattened): its
/// kind, direction and reference, and whether there was one (0 before the
/// first leaf, whose reference is then ignored).
struct PrevLeaves<'a> {
    kind: Vec<i64>,
    dir: Vec<i64>,
    refs: &'a [usize],
    valid: Vec<f32>,
}

/// Encoder-side state shared by training and decoding.
struct Encoded {
    x0: Tensor<3>,
    obj_pad: Vec<bool>,
    obj_bias: Tensor<4>,
    t: usize,
}

impl GeneratorConfig {
    /// Fresh parameters of this architecture on `device`.
    pub fn init(&self, device: &Device) -> GeneratorModel {
        GeneratorModel::new(self, device)
    }
}

impl GeneratorModel {
    /// Fresh parameters for `c` on `device`.
    pub fn new(c: &GeneratorConfig, device: &Device) -> Self {
        let e = &c.encoder;
        let d = e.d_model;
        let g = &c.grammar;
        let ml = max_leaves(c.max_structure_len).max(1);
        let dec = || Decoder::new(d, e.n_heads, e.d_ff, c.decoder_layers, e.activation, device);
        Self {
            objects: e.objects(c.num_categories, device),
            enc1: e.stack(device),
            struct_in: EmbeddingConfig::new(STRUCT_VOCAB, d).init(device),
            pos1: EmbeddingConfig::new(c.max_structure_len + 2, d).init(device),
            dec1: dec(),
            struct_head: LinearConfig::new(d, STRUCT_VOCAB).init(device),
            struct2: EmbeddingConfig::new(STRUCT_VOCAB, d).init(device),
            pos2: EmbeddingConfig::new(c.max_structure_len + 1, d).init(device),
            enc2: e.stack(device),
            leaf_in: LinearConfig::new(d, d).init(device),
            kind_in: EmbeddingConfig::new(g.num_kinds() + 1, d).init(device),
            dir_in: EmbeddingConfig::new(g.num_directions() + 1, d).init(device),
            ref_in: LinearConfig::new(d, d).init(device),
            leaf_pos: EmbeddingConfig::new(ml, d).init(device),
            dec2: dec(),
            kind_head: LinearConfig::new(d, g.num_kinds()).init(device),
            kind_cond: EmbeddingConfig::new(g.num_kinds(), d).init(device),
            pointer: Mlp::new(d, d, d, e.activation, device),
            ref_cond: LinearConfig::new(d, d).init(device),
            dir_head: Mlp::new(d, d, g.num_directions(), e.activation, device),
        }
    }

    fn encode_objects(
        &self,
        c: &GeneratorConfig,
        scenes: &[&SceneInput],
        device: &Device,
    ) -> Encoded {
        let batch = scene_batch(scenes, c.encoder.frame, device);
        let obj_pad = object_padding(&batch);
        let obj_bias = key_bias(&obj_pad, batch.b, batch.t, device);
        let t = batch.t;
        Encoded {
            x0: self.objects.forward(batch.categories, batch.features),
            obj_pad,
            obj_bias,
            t,
        }
    }

    fn pair1_memory(
        &self,
        c: &GeneratorConfig,
        scenes: &[&SceneInput],
        e: &Encoded,
        device: &Device,
    ) -> crate::nn::Memory {
        let edges = c.encoder.edges(scenes, e.t, true, device);
        let mem1 = self.enc1.forward(
            e.x0.clone(),
            Some(e.obj_bias.clone()),
            edges,
            c.encoder.edge_form,
        );
        self.dec1.memory(mem1, Some(e.obj_bias.clone()))
    }

    /// Pair-2 encoder over objects ‖ structure; returns (all states, object states, bias).
    fn pair2(
        &self,
        c: &GeneratorConfig,
        scenes: &[&SceneInput],
        e: &Encoded,
        structure: &StructBatch,
        device: &Device,
    ) -> (Tensor<3>, Tensor<3>, Tensor<4>) {
        let b = scenes.len();
        let d = c.encoder.d_model;
        let s = structure.len;
        let struct_pad = &structure.pad;
        let ids = int_tensor(structure.ids.clone(), [b, s], device);
        let pos = self
            .pos2
            .weight
            .val()
            .slice([0..s, 0..d])
            .unsqueeze_dim::<3>(0);
        let xs = self.struct2.forward(ids) + pos;
        let n = e.t + s;
        let mut hidden = Vec::with_capacity(b * n);
        for bi in 0..b {
            hidden.extend_from_slice(&e.obj_pad[bi * e.t..(bi + 1) * e.t]);
            hidden.extend_from_slice(&struct_pad[bi * s..(bi + 1) * s]);
        }
        let bias = key_bias(&hidden, b, n, device);
        let edges = c.encoder.edges(scenes, n, true, device);
        let mem2 = self.enc2.forward(
            Tensor::cat(vec![e.x0.clone(), xs], 1),
            Some(bias.clone()),
            edges,
            c.encoder.edge_form,
        );
        let x2 = mem2.clone().slice([0..b, 0..e.t, 0..d]);
        (mem2, x2, bias)
    }

    /// Decoder-2 input for leaf steps `steps` (`l` of them): structure
    /// state + previous leaf's attributes + position.
    fn leaf_inputs(
        &self,
        mem2: Tensor<3>,
        x2: Tensor<3>,
        t_obj: usize,
        leaf_pos: &[usize],
        prev: PrevLeaves<'_>,
        steps: std::ops::Range<usize>,
    ) -> Tensor<3> {
        let PrevLeaves {
            kind: prev_kind,
            dir: prev_dir,
            refs: prev_ref,
            valid: prev_valid,
        } = prev;
        let (first_pos, l) = (steps.start, steps.len());
        let [b, _, d] = mem2.dims();
        let device = mem2.device();
        let at: Vec<usize> = leaf_pos.iter().map(|p| t_obj + p).collect();
        let state = linear_rows(&self.leaf_in, gather_rows(mem2, &at, l));
        let kind = self.kind_in.forward(int_tensor(prev_kind, [b, l], &device));
        let dir = self.dir_in.forward(int_tensor(prev_dir, [b, l], &device));
        let refs = linear_rows(&self.ref_in, gather_rows(x2, prev_ref, l))
            * float_tensor(prev_valid, [b, l, 1], &device);
        let pos = self
            .leaf_pos
            .weight
            .val()
            .slice([first_pos..first_pos + l, 0..d])
            .unsqueeze_dim::<3>(0);
        state + kind + dir + refs + pos
    }

    /// The leaf state conditioned on each leaf's kind (the kind head reads `h` itself).
    fn with_kind(&self, h: Tensor<3>, kinds: &[usize], device: &Device) -> Tensor<3> {
        let [b, l, _] = h.dims();
        let ids = kinds.iter().map(|&k| k as i64).collect();
        h + self.kind_cond.forward(int_tensor(ids, [b, l], device))
    }

    /// Pointer logits over the `t` pair-2 object states, illegal references masked.
    fn reference_logits(
        &self,
        grammar: &LeafGrammar,
        hk: Tensor<3>,
        x2: Tensor<3>,
        scenes: &[&SceneInput],
        kinds: &[usize],
        device: &Device,
    ) -> Tensor<3> {
        let [b, l, d] = hk.dims();
        let t = x2.dims()[1];
        let logits = self
            .pointer
            .forward(hk)
            .matmul(x2.swap_dims(1, 2))
            .div_scalar((d as f32).sqrt());
        logits.mask_fill(
            bool_tensor(
                reference_mask(grammar, scenes, kinds, l, t),
                [b, l, t],
                device,
            ),
            MASK_BIAS,
        )
    }

    /// Direction logits, conditioned on kind and reference, illegal directions masked.
    fn direction_logits(
        &self,
        grammar: &LeafGrammar,
        hk: Tensor<3>,
        x2: Tensor<3>,
        kinds: &[usize],
        refs: &[usize],
        device: &Device,
    ) -> Tensor<3> {
        let [b, l, _] = hk.dims();
        let hd = hk + linear_rows(&self.ref_cond, gather_rows(x2, refs, l));
        self.dir_head.forward(hd).mask_fill(
            bool_tensor(
                direction_mask(grammar, kinds),
                [b, l, grammar.num_directions()],
                device,
            ),
            MASK_BIAS,
        )
    }
}
