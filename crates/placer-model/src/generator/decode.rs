//! Grammar-constrained batched decoding: the structure token by token, then one step per
//! leaf choosing its kind, reference and direction in turn, with KV caches in both decoders.

use burn::prelude::*;
use placer_scene::Rng;

use super::targets::StructBatch;
use super::{DecodeMode, GeneratorConfig, GeneratorModel, PrevLeaves};
use crate::batch::*;
use crate::error::ModelError;
use crate::features::SceneInput;
use crate::nn::{KvCache, linear_rows};
use crate::program::*;

impl GeneratorModel {
    /// Decodes one program per scene.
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
            if !(0..c.grammar.num_kinds() as u32).any(|k| kind_possible(&c.grammar, s, k)) {
                return Err(ModelError::InvalidInput(
                    "scene has no referenceable token, no program exists".into(),
                ));
            }
        }
        let (temperature, seed) = match mode {
            DecodeMode::Greedy => (None, 0),
            DecodeMode::Sample { temperature, seed }
                if temperature > 0.0 && temperature.is_finite() =>
            {
                (Some(temperature), seed)
            }
            DecodeMode::Sample { temperature, .. } => {
                return Err(ModelError::InvalidInput(format!(
                    "temperature {temperature} must be > 0"
                )));
            }
        };
        let mut picker = Picker {
            temperature,
            rng: Rng::new(seed),
            log_probs: vec![0f32; scenes.len()],
        };
        let refs: Vec<&SceneInput> = scenes.iter().collect();
        let e = self.encode_objects(c, &refs, device);
        let structures = self.decode_structures(c, &refs, &e, &mut picker, device)?;
        let leaves = self.decode_leaves(c, &refs, &e, &structures, &mut picker, device)?;
        Ok(structures
            .into_iter()
            .zip(leaves)
            .zip(picker.log_probs)
            .map(|((structure, leaves), log_prob)| GeneratedProgram {
                structure,
                leaves,
                log_prob,
            })
            .collect())
    }

    /// Stage 1: the prefix structure of every program, token by token.
    fn decode_structures(
        &self,
        c: &GeneratorConfig,
        scenes: &[&SceneInput],
        e: &super::Encoded,
        picker: &mut Picker,
        device: &Device,
    ) -> crate::error::Result<Vec<Vec<StructToken>>> {
        let b = scenes.len();
        let d = c.encoder.d_model;
        let memory1 = self.pair1_memory(c, scenes, e, device);
        let mut grammars = vec![Grammar::new(c.max_structure_len); b];
        let mut structures: Vec<Vec<StructToken>> = vec![Vec::new(); b];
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
            let logits = to_host(linear_rows(
                &self.struct_head,
                self.dec1.step(x, &memory1, &mut cache),
            ))?;
            for bi in 0..b {
                if grammars[bi].is_done() {
                    current[bi] = STRUCT_PAD as i64;
                    continue;
                }
                let row = &logits[bi * STRUCT_VOCAB..(bi + 1) * STRUCT_VOCAB];
                let (tok, lp) = picker.pick(row, |v| grammars[bi].allowed(v as u32));
                picker.log_probs[bi] += lp;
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
        Ok(structures)
    }

    /// Stage 2: each leaf's kind, then reference, then direction, one leaf a step.
    fn decode_leaves(
        &self,
        c: &GeneratorConfig,
        scenes: &[&SceneInput],
        e: &super::Encoded,
        structures: &[Vec<StructToken>],
        picker: &mut Picker,
        device: &Device,
    ) -> crate::error::Result<Vec<Vec<LeafTarget>>> {
        let b = scenes.len();
        let g = &c.grammar;
        let s = structures.iter().map(Vec::len).max().unwrap_or(1).max(1);
        let mut structure = StructBatch::new(b, s);
        let mut leaf_positions: Vec<Vec<usize>> = vec![Vec::new(); b];
        for (bi, st) in structures.iter().enumerate() {
            for (k, tok) in st.iter().enumerate() {
                structure.set(bi, k, *tok);
                if *tok == StructToken::Leaf {
                    leaf_positions[bi].push(k);
                }
            }
        }
        let (mem2, x2, bias2) = self.pair2(c, scenes, e, &structure, device);
        let memory2 = self.dec2.memory(mem2.clone(), Some(bias2));
        let n_steps = leaf_positions.iter().map(Vec::len).max().unwrap_or(0);
        let mut leaves: Vec<Vec<LeafTarget>> = vec![Vec::new(); b];
        let mut cache = KvCache::default();
        let (mut pk, mut pd, mut pr, mut pv) = (
            vec![g.num_kinds() as i64; b],
            vec![g.num_directions() as i64; b],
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
                PrevLeaves {
                    kind: pk.clone(),
                    dir: pd.clone(),
                    refs: &pr,
                    valid: pv.clone(),
                },
                k..k + 1,
            );
            let h = self.dec2.step(x, &memory2, &mut cache);
            let active: Vec<bool> = leaf_positions.iter().map(|v| k < v.len()).collect();
            // A finished program still draws (its choice is discarded), so
            // every row sees the same random stream whatever the others do.
            let mut choose_all =
                |logits: Vec<f32>, width: usize, allowed: &dyn Fn(usize, usize) -> bool| {
                    (0..b)
                        .map(|bi| {
                            let row = &logits[bi * width..(bi + 1) * width];
                            let (v, p) = picker.pick(row, |v| allowed(bi, v));
                            if active[bi] {
                                picker.log_probs[bi] += p;
                            }
                            v
                        })
                        .collect::<Vec<usize>>()
                };
            let kl = to_host(linear_rows(&self.kind_head, h.clone()))?;
            let kinds = choose_all(kl, g.num_kinds(), &|bi, q| {
                kind_possible(g, scenes[bi], q as u32)
            });
            let hk = self.with_kind(h, &kinds, device);
            let rl =
                to_host(self.reference_logits(g, hk.clone(), x2.clone(), scenes, &kinds, device))?;
            let refs_k = choose_all(rl, e.t, &|bi, r| {
                reference_allowed(g, scenes[bi], kinds[bi] as u32, r)
            });
            let dl = to_host(self.direction_logits(g, hk, x2.clone(), &kinds, &refs_k, device))?;
            let dirs = choose_all(dl, g.num_directions(), &|bi, q| {
                direction_allowed(g, kinds[bi] as u32, q as u32)
            });
            for bi in (0..b).filter(|&bi| active[bi]) {
                leaves[bi].push(LeafTarget {
                    kind: kinds[bi] as u32,
                    reference: refs_k[bi],
                    direction: dirs[bi] as u32,
                });
            }
            pk = kinds.iter().map(|&q| q as i64).collect();
            pd = dirs.iter().map(|&q| q as i64).collect();
            pr = refs_k;
            pv = vec![1.0; b];
        }
        Ok(leaves)
    }
}

/// Picks tokens greedily or by sampling, from one seeded stream, and sums
/// each row's log-probability of what it picked.
struct Picker {
    temperature: Option<f32>,
    rng: Rng,
    log_probs: Vec<f32>,
}

impl Picker {
    /// The token chosen from `logits` among those `allowed`, and its log-probability.
    fn pick(&mut self, logits: &[f32], allowed: impl Fn(usize) -> bool) -> (usize, f32) {
        let row: Vec<f32> = logits
            .iter()
            .enumerate()
            .map(|(v, &l)| if allowed(v) { l } else { f32::NEG_INFINITY })
            .collect();
        choose(&row, self.temperature, &mut self.rng)
    }
}

/// Index chosen by greedy argmax (`temperature == None`) or by sampling `softmax(logits / T)`.
/// Entries at `f32::NEG_INFINITY` (masked) are never chosen. Returns (index, log-probability).
fn choose(logits: &[f32], temperature: Option<f32>, rng: &mut Rng) -> (usize, f32) {
    let t = temperature.unwrap_or(1.0).max(1e-4);
    let max = logits.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
    let weights: Vec<f32> = logits
        .iter()
        .map(|&l| {
            if l == f32::NEG_INFINITY {
                0.0
            } else {
                ((l - max) / t).exp()
            }
        })
        .collect();
    let total: f32 = weights.iter().sum();
    let idx = match temperature {
        None => {
            logits
                .iter()
                .enumerate()
                .fold(
                    (0, f32::NEG_INFINITY),
                    |acc, (i, &l)| if l > acc.1 { (i, l) } else { acc },
                )
                .0
        }
        Some(_) => {
            let mut u = rng.next_f32() * total;
            let mut pick = weights.iter().rposition(|&w| w > 0.0).unwrap_or(0);
            for (i, &w) in weights.iter().enumerate() {
                if w > 0.0 && u < w {
                    pick = i;
                    break;
                }
                u -= w;
            }
            pick
        }
    };
    // Log-probability under the tempered distribution actually sampled from.
    (idx, (weights[idx] / total).ln())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masked_entries_never_chosen() {
        let mut rng = Rng::new(3);
        let logits = [f32::NEG_INFINITY, 0.0, f32::NEG_INFINITY, -1.0];
        for _ in 0..200 {
            let (i, lp) = choose(&logits, Some(1.0), &mut rng);
            assert!(i == 1 || i == 3);
            assert!(lp <= 0.0);
        }
        assert_eq!(choose(&logits, None, &mut rng).0, 1);
    }
}
