//! The two-stage program generator (paper §5).
//!
//! Pair 1: an encoder over the object tokens (edge attention per config) and a decoder that
//! emits the prefix structure (`And`/`Or`/`Leaf`/EOS). Pair 2: an encoder over the object
//! tokens followed by the embedded structure tokens, and a decoder with one step per leaf that
//! emits the leaf's kind, reference (pointer head over the pair-2 object states) and direction.
//! Within a step the heads are chained (reference conditioned on the kind, direction on kind
//! and reference) so that grammar masks and the distribution agree.

use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::prelude::*;

use crate::batch::*;
use crate::error::ModelError;
use crate::features::SceneInput;
use crate::nn::{Decoder, EdgeForm, Encoder, KvCache, MASK_BIAS, Mlp, ObjectEncoder};
use crate::program::*;
use crate::rng::{SplitMix64, choose};

/// Architecture of the generator (saved as JSON beside the weights).
#[derive(Config, Debug, PartialEq)]
pub struct GeneratorConfig {
    /// Number of category ids (including the caller's reserved ones).
    pub num_categories: usize,
    /// Model width.
    #[config(default = 128)]
    pub d_model: usize,
    /// Attention heads.
    #[config(default = 4)]
    pub n_heads: usize,
    /// Feed-forward hidden width.
    #[config(default = 256)]
    pub d_ff: usize,
    /// Encoder layers per pair.
    #[config(default = 3)]
    pub encoder_layers: usize,
    /// Decoder layers per pair.
    #[config(default = 2)]
    pub decoder_layers: usize,
    /// Width of the category embedding fed to the object MLP.
    #[config(default = 32)]
    pub category_dim: usize,
    /// Longest structure (tokens, without EOS); 15 = at most 8 leaves.
    #[config(default = 15)]
    pub max_structure_len: usize,
    /// Edge attention in both encoders.
    #[config(default = true)]
    pub edge_attention: bool,
    /// Algebraic form of edge attention.
    #[config(default = "EdgeForm::Factored")]
    pub edge_form: EdgeForm,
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

/// Teacher-forcing tensors built on the host.
struct Targets {
    s: usize,
    lf: usize,
    struct_in: Vec<i64>,
    struct_tgt: Vec<usize>,
    struct_w: Vec<f32>,
    struct_ids: Vec<i64>,
    struct_pad: Vec<bool>,
    leaf_pos: Vec<usize>,
    kinds: Vec<usize>,
    refs: Vec<usize>,
    dirs: Vec<usize>,
    leaf_w: Vec<f32>,
}

fn targets(programs: &[&ProgramTarget]) -> Targets {
    let b = programs.len();
    let s = programs
        .iter()
        .map(|p| p.structure.len())
        .max()
        .unwrap_or(1)
        .max(1);
    let lf = programs
        .iter()
        .map(|p| p.leaves.len())
        .max()
        .unwrap_or(1)
        .max(1);
    let mut t = Targets {
        s,
        lf,
        struct_in: vec![STRUCT_PAD as i64; b * (s + 1)],
        struct_tgt: vec![STRUCT_PAD as usize; b * (s + 1)],
        struct_w: vec![0.0; b * (s + 1)],
        struct_ids: vec![STRUCT_PAD as i64; b * s],
        struct_pad: vec![true; b * s],
        leaf_pos: vec![0; b * lf],
        kinds: vec![0; b * lf],
        refs: vec![0; b * lf],
        dirs: vec![DIR_NULL as usize; b * lf],
        leaf_w: vec![0.0; b * lf],
    };
    for (bi, p) in programs.iter().enumerate() {
        t.struct_in[bi * (s + 1)] = STRUCT_BOS as i64;
        let mut leaf = 0;
        for (k, tok) in p.structure.iter().enumerate() {
            t.struct_in[bi * (s + 1) + k + 1] = tok.id() as i64;
            t.struct_tgt[bi * (s + 1) + k] = tok.id() as usize;
            t.struct_w[bi * (s + 1) + k] = 1.0;
            t.struct_ids[bi * s + k] = tok.id() as i64;
            t.struct_pad[bi * s + k] = false;
            if *tok == StructToken::Leaf {
                t.leaf_pos[bi * lf + leaf] = k;
                leaf += 1;
            }
        }
        t.struct_tgt[bi * (s + 1) + p.structure.len()] = STRUCT_EOS as usize;
        t.struct_w[bi * (s + 1) + p.structure.len()] = 1.0;
        for (k, l) in p.leaves.iter().enumerate() {
            t.kinds[bi * lf + k] = l.kind as usize;
            t.refs[bi * lf + k] = l.reference;
            t.dirs[bi * lf + k] = l.direction as usize;
            t.leaf_w[bi * lf + k] = 1.0;
        }
    }
    t
}

/// Grammar mask rows: `true` where the reference is illegal for the kind.
fn reference_mask(scenes: &[&SceneInput], kinds: &[usize], lf: usize, t: usize) -> Vec<bool> {
    let mut m = vec![true; scenes.len() * lf * t];
    for (bi, sc) in scenes.iter().enumerate() {
        for k in 0..lf {
            for r in 0..sc.tokens.len() {
                m[(bi * lf + k) * t + r] = !reference_allowed(sc, kinds[bi * lf + k] as u32, r);
            }
        }
    }
    m
}

fn direction_mask(kinds: &[usize]) -> Vec<bool> {
    kinds
        .iter()
        .flat_map(|&k| (0..NUM_DIRECTIONS as u32).map(move |d| !direction_allowed(k as u32, d)))
        .collect()
}

/// Encoder-side state shared by training and decoding.
struct Encoded {
    x0: Tensor<3>,
    obj_pad: Vec<bool>,
    obj_bias: Tensor<4>,
    t: usize,
}

impl GeneratorModel {
    /// Fresh parameters for `c` on `device`.
    pub fn new(c: &GeneratorConfig, device: &Device) -> Self {
        let d = c.d_model;
        let ml = max_leaves(c.max_structure_len).max(1);
        let enc = || {
            Encoder::new(
                d,
                c.n_heads,
                c.d_ff,
                c.encoder_layers,
                c.edge_attention,
                device,
            )
        };
        let dec = || Decoder::new(d, c.n_heads, c.d_ff, c.decoder_layers, device);
        Self {
            objects: ObjectEncoder::new(c.num_categories, c.category_dim, d, device),
            enc1: enc(),
            struct_in: EmbeddingConfig::new(STRUCT_VOCAB, d).init(device),
            pos1: EmbeddingConfig::new(c.max_structure_len + 2, d).init(device),
            dec1: dec(),
            struct_head: LinearConfig::new(d, STRUCT_VOCAB).init(device),
            struct2: EmbeddingConfig::new(STRUCT_VOCAB, d).init(device),
            pos2: EmbeddingConfig::new(c.max_structure_len + 1, d).init(device),
            enc2: enc(),
            leaf_in: LinearConfig::new(d, d).init(device),
            kind_in: EmbeddingConfig::new(NUM_KINDS + 1, d).init(device),
            dir_in: EmbeddingConfig::new(NUM_DIRECTIONS + 1, d).init(device),
            ref_in: LinearConfig::new(d, d).init(device),
            leaf_pos: EmbeddingConfig::new(ml, d).init(device),
            dec2: dec(),
            kind_head: LinearConfig::new(d, NUM_KINDS).init(device),
            kind_cond: EmbeddingConfig::new(NUM_KINDS, d).init(device),
            pointer: Mlp::new(d, d, d, device),
            ref_cond: LinearConfig::new(d, d).init(device),
            dir_head: Mlp::new(d, d, NUM_DIRECTIONS, device),
        }
    }

    fn encode_objects(&self, scenes: &[&SceneInput], device: &Device) -> Encoded {
        let batch = scene_batch(scenes, device);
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
        let edges = c.edge_attention.then(|| edge_tensor(scenes, e.t, device));
        let mem1 = self
            .enc1
            .forward(e.x0.clone(), Some(e.obj_bias.clone()), edges, c.edge_form);
        self.dec1.memory(mem1, Some(e.obj_bias.clone()))
    }

    #[allow(clippy::too_many_arguments)]
    /// Pair-2 encoder over objects ‖ structure; returns (all states, object states, bias).
    fn pair2(
        &self,
        c: &GeneratorConfig,
        scenes: &[&SceneInput],
        e: &Encoded,
        struct_ids: Vec<i64>,
        struct_pad: &[bool],
        s: usize,
        device: &Device,
    ) -> (Tensor<3>, Tensor<3>, Tensor<4>) {
        let b = scenes.len();
        let d = c.d_model;
        let ids = int_tensor(struct_ids, [b, s], device);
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
        let edges = c.edge_attention.then(|| edge_tensor(scenes, n, device));
        let mem2 = self.enc2.forward(
            Tensor::cat(vec![e.x0.clone(), xs], 1),
            Some(bias.clone()),
            edges,
            c.edge_form,
        );
        let x2 = mem2.clone().slice([0..b, 0..e.t, 0..d]);
        (mem2, x2, bias)
    }

    #[allow(clippy::too_many_arguments)]
    /// Decoder-2 input for leaf step(s): structure state + previous leaf's attributes + position.
    fn leaf_inputs(
        &self,
        mem2: Tensor<3>,
        x2: Tensor<3>,
        t_obj: usize,
        leaf_pos: &[usize],
        prev_kind: Vec<i64>,
        prev_dir: Vec<i64>,
        prev_ref: &[usize],
        prev_valid: Vec<f32>,
        first_pos: usize,
        l: usize,
    ) -> Tensor<3> {
        let [b, _, d] = mem2.dims();
        let device = mem2.device();
        let at: Vec<usize> = leaf_pos.iter().map(|p| t_obj + p).collect();
        let state = self.leaf_in.forward(gather_rows(mem2, &at, l));
        let kind = self.kind_in.forward(int_tensor(prev_kind, [b, l], &device));
        let dir = self.dir_in.forward(int_tensor(prev_dir, [b, l], &device));
        let refs = self.ref_in.forward(gather_rows(x2, prev_ref, l))
            * float_tensor(prev_valid, [b, l, 1], &device);
        let pos = self
            .leaf_pos
            .weight
            .val()
            .slice([first_pos..first_pos + l, 0..d])
            .unsqueeze_dim::<3>(0);
        state + kind + dir + refs + pos
    }

    /// Teacher-forced loss `CE(structure) + CE(kind) + CE(pointer) + CE(direction)`.
    pub fn loss(
        &self,
        c: &GeneratorConfig,
        items: &[(&SceneInput, &ProgramTarget)],
        device: &Device,
        want_exact: bool,
    ) -> crate::error::Result<GeneratorLoss> {
        let scenes: Vec<&SceneInput> = items.iter().map(|i| i.0).collect();
        let programs: Vec<&ProgramTarget> = items.iter().map(|i| i.1).collect();
        for (s, p) in items {
            s.validate(c.num_categories)?;
            p.validate(s, c.max_structure_len)?;
        }
        let b = items.len();
        let d = c.d_model;
        let tg = targets(&programs);
        let e = self.encode_objects(&scenes, device);
        // Pair 1.
        let memory1 = self.pair1_memory(c, &scenes, &e, device);
        let s1 = tg.s + 1;
        let pos1 = self
            .pos1
            .weight
            .val()
            .slice([0..s1, 0..d])
            .unsqueeze_dim::<3>(0);
        let h1 = self.dec1.forward(
            self.struct_in
                .forward(int_tensor(tg.struct_in.clone(), [b, s1], device))
                + pos1,
            &memory1,
        );
        let struct_logits = self.struct_head.forward(h1);
        let l_struct = cross_entropy(struct_logits.clone(), &tg.struct_tgt, &tg.struct_w);
        // Pair 2.
        let (mem2, x2, bias2) = self.pair2(
            c,
            &scenes,
            &e,
            tg.struct_ids.clone(),
            &tg.struct_pad,
            tg.s,
            device,
        );
        let lf = tg.lf;
        let mut prev_kind = vec![NUM_KINDS as i64; b * lf];
        let mut prev_dir = vec![NUM_DIRECTIONS as i64; b * lf];
        let mut prev_ref = vec![0usize; b * lf];
        let mut prev_valid = vec![0f32; b * lf];
        for bi in 0..b {
            for k in 1..lf {
                prev_kind[bi * lf + k] = tg.kinds[bi * lf + k - 1] as i64;
                prev_dir[bi * lf + k] = tg.dirs[bi * lf + k - 1] as i64;
                prev_ref[bi * lf + k] = tg.refs[bi * lf + k - 1];
                prev_valid[bi * lf + k] = 1.0;
            }
        }
        let input = self.leaf_inputs(
            mem2.clone(),
            x2.clone(),
            e.t,
            &tg.leaf_pos,
            prev_kind,
            prev_dir,
            &prev_ref,
            prev_valid,
            0,
            lf,
        );
        let memory2 = self.dec2.memory(mem2, Some(bias2));
        let h = self.dec2.forward(input, &memory2);
        let (kind_logits, ref_logits, dir_logits) =
            self.heads(h, x2, &scenes, &tg.kinds, &tg.refs, lf, e.t, device);
        let total = l_struct
            + cross_entropy(kind_logits.clone(), &tg.kinds, &tg.leaf_w)
            + cross_entropy(ref_logits.clone(), &tg.refs, &tg.leaf_w)
            + cross_entropy(dir_logits.clone(), &tg.dirs, &tg.leaf_w);
        let mut exact = 0;
        if want_exact {
            let sp = argmax_rows(&to_host(struct_logits)?, STRUCT_VOCAB);
            let kp = argmax_rows(&to_host(kind_logits)?, NUM_KINDS);
            let rp = argmax_rows(&to_host(ref_logits)?, e.t);
            let dp = argmax_rows(&to_host(dir_logits)?, NUM_DIRECTIONS);
            for bi in 0..b {
                let s_ok = (0..s1).all(|k| {
                    tg.struct_w[bi * s1 + k] == 0.0 || sp[bi * s1 + k] == tg.struct_tgt[bi * s1 + k]
                });
                let l_ok = (0..lf).all(|k| {
                    let i = bi * lf + k;
                    tg.leaf_w[i] == 0.0
                        || (kp[i] == tg.kinds[i] && rp[i] == tg.refs[i] && dp[i] == tg.dirs[i])
                });
                exact += (s_ok && l_ok) as usize;
            }
        }
        Ok(GeneratorLoss { total, exact })
    }

    /// Chained heads for `l` leaf states `h [B,l,d]`, conditioned on the given kinds/refs.
    #[allow(clippy::too_many_arguments)]
    fn heads(
        &self,
        h: Tensor<3>,
        x2: Tensor<3>,
        scenes: &[&SceneInput],
        kinds: &[usize],
        refs: &[usize],
        l: usize,
        t: usize,
        device: &Device,
    ) -> (Tensor<3>, Tensor<3>, Tensor<3>) {
        let b = scenes.len();
        let d = h.dims()[2];
        let kind_logits = self.kind_head.forward(h.clone());
        let hk = h + self.kind_cond.forward(int_tensor(
            kinds.iter().map(|&k| k as i64).collect(),
            [b, l],
            device,
        ));
        let v = self.pointer.forward(hk.clone());
        let ref_logits = v
            .matmul(x2.clone().swap_dims(1, 2))
            .div_scalar((d as f32).sqrt());
        let ref_logits = ref_logits.mask_fill(
            bool_tensor(reference_mask(scenes, kinds, l, t), [b, l, t], device),
            MASK_BIAS,
        );
        let hd = hk + self.ref_cond.forward(gather_rows(x2, refs, l));
        let dir_logits = self.dir_head.forward(hd).mask_fill(
            bool_tensor(direction_mask(kinds), [b, l, NUM_DIRECTIONS], device),
            MASK_BIAS,
        );
        (kind_logits, ref_logits, dir_logits)
    }

    /// Grammar-constrained batched decoding with KV caches in both decoders.
    pub fn generate(
        &self,
        c: &GeneratorConfig,
        scenes: &[SceneInput],
        mode: DecodeMode,
        device: &Device,
    ) -> crate::error::Result<Vec<GeneratedProgram>> {
        if scenes.is_empty() {
            return Ok(Vec::new());
        }
        for s in scenes {
            s.validate(c.num_categories)?;
            if !(0..NUM_KINDS as u32).any(|k| kind_possible(s, k)) {
                return Err(ModelError::InvalidInput(
                    "scene has no referenceable token, no program exists".into(),
                ));
            }
        }
        let (temperature, seed) = match mode {
            DecodeMode::Greedy => (None, 0),
            DecodeMode::Sample { temperature, seed } => {
                if !(temperature > 0.0 && temperature.is_finite()) {
                    return Err(ModelError::InvalidInput(format!(
                        "temperature {temperature} must be > 0"
                    )));
                }
                (Some(temperature), seed)
            }
        };
        let mut rng = SplitMix64::new(seed);
        let refs: Vec<&SceneInput> = scenes.iter().collect();
        let b = scenes.len();
        let d = c.d_model;
        let e = self.encode_objects(&refs, device);
        let memory1 = self.pair1_memory(c, &refs, &e, device);

        // Stage 1: structure.
        let mut grammars = vec![Grammar::new(c.max_structure_len); b];
        let mut structures: Vec<Vec<StructToken>> = vec![Vec::new(); b];
        let mut log_probs = vec![0f32; b];
        let mut current = vec![STRUCT_BOS as i64; b];
        let mut cache = KvCache::default();
        for step in 0..=c.max_structure_len {
            let pos = self
                .pos1
                .weight
                .val()
                .slice([step..step + 1, 0..d])
                .unsqueeze_dim::<3>(0);
            let x = self
                .struct_in
                .forward(int_tensor(current.clone(), [b, 1], device))
                + pos;
            let logits = to_host(
                self.struct_head
                    .forward(self.dec1.step(x, &memory1, &mut cache)),
            )?;
            for bi in 0..b {
                if grammars[bi].is_done() {
                    current[bi] = STRUCT_PAD as i64;
                    continue;
                }
                let row: Vec<f32> = (0..STRUCT_VOCAB)
                    .map(|v| {
                        if grammars[bi].allowed(v as u32) {
                            logits[bi * STRUCT_VOCAB + v]
                        } else {
                            f32::NEG_INFINITY
                        }
                    })
                    .collect();
                let (tok, lp) = choose(&row, temperature, &mut rng);
                log_probs[bi] += lp;
                grammars[bi].push(tok as u32);
                if let Some(st) = StructToken::from_id(tok as u32) {
                    structures[bi].push(st);
                }
                current[bi] = tok as i64;
            }
            if grammars.iter().all(Grammar::is_done) {
                break;
            }
        }

        // Stage 2: leaf attributes.
        let s = structures.iter().map(Vec::len).max().unwrap_or(1).max(1);
        let mut struct_ids = vec![STRUCT_PAD as i64; b * s];
        let mut struct_pad = vec![true; b * s];
        let mut leaf_positions: Vec<Vec<usize>> = vec![Vec::new(); b];
        for (bi, st) in structures.iter().enumerate() {
            for (k, tok) in st.iter().enumerate() {
                struct_ids[bi * s + k] = tok.id() as i64;
                struct_pad[bi * s + k] = false;
                if *tok == StructToken::Leaf {
                    leaf_positions[bi].push(k);
                }
            }
        }
        let (mem2, x2, bias2) = self.pair2(c, &refs, &e, struct_ids, &struct_pad, s, device);
        let memory2 = self.dec2.memory(mem2.clone(), Some(bias2));
        let n_steps = leaf_positions.iter().map(Vec::len).max().unwrap_or(0);
        let mut leaves: Vec<Vec<LeafTarget>> = vec![Vec::new(); b];
        let mut cache = KvCache::default();
        let (mut pk, mut pd, mut pr, mut pv) = (
            vec![NUM_KINDS as i64; b],
            vec![NUM_DIRECTIONS as i64; b],
            vec![0usize; b],
            vec![0f32; b],
        );
        for k in 0..n_steps {
            let lp: Vec<usize> = leaf_positions
                .iter()
                .map(|v| v.get(k).copied().unwrap_or(0))
                .collect();
            let x = self.leaf_inputs(
                mem2.clone(),
                x2.clone(),
                e.t,
                &lp,
                pk.clone(),
                pd.clone(),
                &pr,
                pv.clone(),
                k,
                1,
            );
            let h = self.dec2.step(x, &memory2, &mut cache);
            let active: Vec<bool> = leaf_positions.iter().map(|v| k < v.len()).collect();
            // Kind.
            let kl = to_host(self.kind_head.forward(h.clone()))?;
            let mut kinds = vec![0usize; b];
            for bi in 0..b {
                let row: Vec<f32> = (0..NUM_KINDS)
                    .map(|q| {
                        if kind_possible(&scenes[bi], q as u32) {
                            kl[bi * NUM_KINDS + q]
                        } else {
                            f32::NEG_INFINITY
                        }
                    })
                    .collect();
                let (q, p) = choose(&row, temperature, &mut rng);
                kinds[bi] = q;
                if active[bi] {
                    log_probs[bi] += p;
                }
            }
            // Reference (pointer over pair-2 object states).
            let hk = h + self.kind_cond.forward(int_tensor(
                kinds.iter().map(|&q| q as i64).collect(),
                [b, 1],
                device,
            ));
            let v = self.pointer.forward(hk.clone());
            let rl = to_host(
                v.matmul(x2.clone().swap_dims(1, 2))
                    .div_scalar((d as f32).sqrt()),
            )?;
            let mut refs_k = vec![0usize; b];
            for bi in 0..b {
                let row: Vec<f32> = (0..e.t)
                    .map(|r| {
                        if reference_allowed(&scenes[bi], kinds[bi] as u32, r) {
                            rl[bi * e.t + r]
                        } else {
                            f32::NEG_INFINITY
                        }
                    })
                    .collect();
                let (r, p) = choose(&row, temperature, &mut rng);
                refs_k[bi] = r;
                if active[bi] {
                    log_probs[bi] += p;
                }
            }
            // Direction.
            let hd = hk + self.ref_cond.forward(gather_rows(x2.clone(), &refs_k, 1));
            let dl = to_host(self.dir_head.forward(hd))?;
            for bi in 0..b {
                let row: Vec<f32> = (0..NUM_DIRECTIONS)
                    .map(|q| {
                        if direction_allowed(kinds[bi] as u32, q as u32) {
                            dl[bi * NUM_DIRECTIONS + q]
                        } else {
                            f32::NEG_INFINITY
                        }
                    })
                    .collect();
                let (dir, p) = choose(&row, temperature, &mut rng);
                if active[bi] {
                    log_probs[bi] += p;
                    leaves[bi].push(LeafTarget {
                        kind: kinds[bi] as u32,
                        reference: refs_k[bi],
                        direction: dir as u32,
                    });
                }
                pd[bi] = dir as i64;
            }
            pk = kinds.iter().map(|&q| q as i64).collect();
            pr = refs_k;
            pv = vec![1.0; b];
        }
        Ok(structures
            .into_iter()
            .zip(leaves)
            .zip(log_probs)
            .map(|((structure, leaves), log_prob)| GeneratedProgram {
                structure,
                leaves,
                log_prob,
            })
            .collect())
    }
}
