//! The teacher-forced training loss of the generator.

use burn::prelude::*;

use super::targets::targets;
use super::{GeneratorConfig, GeneratorLoss, GeneratorModel, PrevLeaves};
use crate::batch::*;
use crate::features::SceneInput;
use crate::nn::linear_rows;
use crate::program::*;

/// What a batch's generator loss divides its sums by: the structure tokens
/// (each program's with its end token) and the leaves of the whole batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LossCounts {
    /// Structure targets, end tokens included.
    pub structure: usize,
    /// Leaf targets.
    pub leaves: usize,
}

impl LossCounts {
    /// The counts of a batch of programs.
    pub fn of<'a>(programs: impl IntoIterator<Item = &'a ProgramTarget>) -> Self {
        programs.into_iter().fold(
            Self {
                structure: 0,
                leaves: 0,
            },
            |c, p| Self {
                structure: c.structure + p.structure.len() + 1,
                leaves: c.leaves + p.leaves.len(),
            },
        )
    }
}

impl GeneratorModel {
    /// Teacher-forced loss `CE(structure) + CE(kind) + CE(pointer) + CE(direction)`, each term
    /// the mean over the batch's targets.
    pub fn loss(
        &self,
        c: &GeneratorConfig,
        items: &[(&SceneInput, &ProgramTarget)],
        device: &Device,
        want_exact: bool,
    ) -> crate::error::Result<GeneratorLoss> {
        self.loss_share(c, items, None, device, want_exact)
    }

    /// [`loss`](Self::loss) of a part of a batch, each term divided by the whole batch's
    /// `counts` (`None`: this part's own), so that the parts' losses and gradients add up to
    /// the whole batch's.
    pub fn loss_share(
        &self,
        c: &GeneratorConfig,
        items: &[(&SceneInput, &ProgramTarget)],
        counts: Option<LossCounts>,
        device: &Device,
        want_exact: bool,
    ) -> crate::error::Result<GeneratorLoss> {
        let scenes: Vec<&SceneInput> = items.iter().map(|i| i.0).collect();
        let programs: Vec<&ProgramTarget> = items.iter().map(|i| i.1).collect();
        for (s, p) in items {
            s.validate(c.num_categories)?;
            p.validate(s, c.max_structure_len, &c.grammar)?;
        }
        let b = items.len();
        let d = c.encoder.d_model;
        let tg = targets(&programs, &c.grammar);
        let e = self.encode_objects(c, &scenes, device);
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
        let struct_logits = linear_rows(&self.struct_head, h1);
        let (n_struct, n_leaves) = (counts.map(|c| c.structure), counts.map(|c| c.leaves));
        let l_struct = cross_entropy(
            struct_logits.clone(),
            &tg.struct_tgt,
            &tg.struct_w,
            n_struct,
        );
        // Pair 2.
        let (mem2, x2, bias2) = self.pair2(c, &scenes, &e, &tg.structure, device);
        let lf = tg.lf;
        let mut prev_kind = vec![c.grammar.num_kinds() as i64; b * lf];
        let mut prev_dir = vec![c.grammar.num_directions() as i64; b * lf];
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
            PrevLeaves {
                kind: prev_kind,
                dir: prev_dir,
                refs: &prev_ref,
                valid: prev_valid,
            },
            0..lf,
        );
        let memory2 = self.dec2.memory(mem2, Some(bias2));
        let h = self.dec2.forward(input, &memory2);
        let kind_logits = linear_rows(&self.kind_head, h.clone());
        let hk = self.with_kind(h, &tg.kinds, device);
        let ref_logits = self.reference_logits(
            &c.grammar,
            hk.clone(),
            x2.clone(),
            &scenes,
            &tg.kinds,
            device,
        );
        let dir_logits = self.direction_logits(&c.grammar, hk, x2, &tg.kinds, &tg.refs, device);
        let total = l_struct
            + cross_entropy(kind_logits.clone(), &tg.kinds, &tg.leaf_w, n_leaves)
            + cross_entropy(ref_logits.clone(), &tg.refs, &tg.leaf_w, n_leaves)
            + cross_entropy(dir_logits.clone(), &tg.dirs, &tg.leaf_w, n_leaves);
        let mut exact = 0;
        if want_exact {
            let sp = argmax_rows(&to_host(struct_logits)?, STRUCT_VOCAB);
            let kp = argmax_rows(&to_host(kind_logits)?, c.grammar.num_kinds());
            let rp = argmax_rows(&to_host(ref_logits)?, e.t);
            let dp = argmax_rows(&to_host(dir_logits)?, c.grammar.num_directions());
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
}
