//! Teacher-forcing tensors of a batch of programs, built on the host, and the grammar masks
//! of the leaf heads.

use crate::features::SceneInput;
use crate::program::*;

/// A batch's structure tokens as the second encoder reads them: ids
/// `[B, len]` padded with `STRUCT_PAD`, and which of them are padding.
pub(super) struct StructBatch {
    pub(super) ids: Vec<i64>,
    pub(super) pad: Vec<bool>,
    pub(super) len: usize,
}

impl StructBatch {
    /// `b` rows of `len` padding tokens.
    pub(super) fn new(b: usize, len: usize) -> StructBatch {
        StructBatch {
            ids: vec![STRUCT_PAD as i64; b * len],
            pad: vec![true; b * len],
            len,
        }
    }

    /// Token `k` of row `bi`.
    pub(super) fn set(&mut self, bi: usize, k: usize, token: StructToken) {
        self.ids[bi * self.len + k] = token.id() as i64;
        self.pad[bi * self.len + k] = false;
    }
}

/// Teacher-forcing tensors built on the host.
pub(super) struct Targets {
    pub(super) s: usize,
    pub(super) lf: usize,
    pub(super) struct_in: Vec<i64>,
    pub(super) struct_tgt: Vec<usize>,
    pub(super) struct_w: Vec<f32>,
    pub(super) structure: StructBatch,
    pub(super) leaf_pos: Vec<usize>,
    pub(super) kinds: Vec<usize>,
    pub(super) refs: Vec<usize>,
    pub(super) dirs: Vec<usize>,
    pub(super) leaf_w: Vec<f32>,
}

/// `grammar` gives the padding leaves' direction (its `null`, as the
/// checkpoints were trained with).
pub(super) fn targets(programs: &[&ProgramTarget], grammar: &LeafGrammar) -> Targets {
    let padding_direction = grammar
        .direction_id(placer_dsl::Direction::Null)
        .unwrap_or(0);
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
        structure: StructBatch::new(b, s),
        leaf_pos: vec![0; b * lf],
        kinds: vec![0; b * lf],
        refs: vec![0; b * lf],
        dirs: vec![padding_direction; b * lf],
        leaf_w: vec![0.0; b * lf],
    };
    for (bi, p) in programs.iter().enumerate() {
        t.struct_in[bi * (s + 1)] = STRUCT_BOS as i64;
        let mut leaf = 0;
        for (k, tok) in p.structure.iter().enumerate() {
            t.struct_in[bi * (s + 1) + k + 1] = tok.id() as i64;
            t.struct_tgt[bi * (s + 1) + k] = tok.id() as usize;
            t.struct_w[bi * (s + 1) + k] = 1.0;
            t.structure.set(bi, k, *tok);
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
pub(super) fn reference_mask(
    grammar: &LeafGrammar,
    scenes: &[&SceneInput],
    kinds: &[usize],
    lf: usize,
    t: usize,
) -> Vec<bool> {
    let mut m = vec![true; scenes.len() * lf * t];
    for (bi, sc) in scenes.iter().enumerate() {
        for k in 0..lf {
            for r in 0..sc.tokens.len() {
                m[(bi * lf + k) * t + r] =
                    !reference_allowed(grammar, sc, kinds[bi * lf + k] as u32, r);
            }
        }
    }
    m
}

pub(super) fn direction_mask(grammar: &LeafGrammar, kinds: &[usize]) -> Vec<bool> {
    kinds
        .iter()
        .flat_map(|&k| {
            (0..grammar.num_directions() as u32)
                .map(move |d| !direction_allowed(grammar, k as u32, d))
        })
        .collect()
}
