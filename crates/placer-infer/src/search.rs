//! Candidate programs for one pair (paper §6): generator samples and random
//! relaxations (leaf deletions) of the current and sampled programs; those
//! with empty or whole-room masks dropped; multi-orientation programs split
//! into their single-orientation subtrees; then, after classifier scoring,
//! the largest accepted candidate per orientation combined with `or`.

use std::collections::HashSet;

use placer_data::mask_hits;
use placer_dsl::{ExecContext, Executor, Mask, Program};
use placer_model::{Classifier, SceneInput};
use placer_scene::{Placement, Rng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::InferError;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchConfig {
    /// Generator samples per pair.
    pub samples: usize,
    pub temperature: f32,
    /// Random relaxations of each base program.
    pub relaxations: usize,
    /// At most this many leaves deleted by one relaxation.
    pub max_deletions: usize,
    /// A mask covering at least this fraction of the valid cells (of its
    /// orientation) is "the whole room" and dropped.
    pub whole_room: f64,
    /// Which scored candidates are kept.
    #[serde(flatten)]
    pub accept: AcceptRule,
    /// Longest combined program, in leaves (the generator's structure limit).
    pub max_leaves: usize,
    /// The new program must hold the original within this distance.
    pub hit_tolerance: f64,
    /// Accepted candidates or-ed per orientation (largest first, each
    /// adding new cells): the left and the right of a bed face the same
    /// way, and with one mode per orientation only the relaxation covering
    /// the whole wall between them can hold both. Absent in older configs: 1.
    #[serde(default = "one")]
    pub modes_per_orientation: usize,
    /// Combine the least relaxed accepted candidates first (the smallest
    /// masks), not the largest: a relaxation then enters only as a further
    /// mode, where it still adds cells, so one that swallows the current
    /// mode cannot replace it. Absent in older configs: largest first.
    #[serde(default)]
    pub least_relaxed_first: bool,
}

fn one() -> usize {
    1
}

impl Default for SearchConfig {
    fn default() -> Self {
        SearchConfig {
            samples: 4,
            temperature: 1.0,
            relaxations: 3,
            max_deletions: 2,
            whole_room: 0.9,
            accept: AcceptRule {
                samples: 12,
                threshold: 0.7,
                added_area_only: true,
                relative_margin: None,
            },
            max_leaves: 8,
            hit_tolerance: 0.10,
            modes_per_orientation: 1,
            least_relaxed_first: false,
        }
    }
}

/// A single-orientation program with its mask.
#[derive(Clone, Debug)]
pub struct Candidate {
    pub program: Program,
    pub orientation: usize,
    pub mask: Mask,
    pub cells: usize,
    /// Carried over from the current program (not re-scored).
    pub carried: bool,
}

/// What the proposal step did, for the iteration record.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct SearchCounts {
    /// Distinct programs proposed (samples, current, relaxations).
    pub proposed: usize,
    /// Single-orientation candidates kept after dropping empty and
    /// whole-room masks (the carried modes not counted).
    #[serde(alias = "filtered")]
    pub kept: usize,
    /// Kept candidates the classifier accepted.
    pub accepted: usize,
}

/// The bases and their random relaxations, deduplicated, in a fixed order.
pub fn propose(
    current: &Program,
    samples: &[Program],
    rng: &mut Rng,
    config: &SearchConfig,
) -> Vec<Program> {
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    let mut push = |p: Program, out: &mut Vec<Program>| {
        if seen.insert(p.clone()) {
            out.push(p);
        }
    };
    let bases: Vec<Program> = std::iter::once(current.clone())
        .chain(samples.iter().cloned())
        .collect();
    for base in &bases {
        push(base.clone(), &mut out);
        for _ in 0..config.relaxations {
            let mut p = base.clone();
            let deletions = 1 + rng.below(config.max_deletions.max(1));
            for _ in 0..deletions {
                if p.num_leaves() <= 1 {
                    break;
                }
                let leaf = rng.below(p.num_leaves());
                p = p.without_leaf(leaf).expect("more than one leaf");
            }
            push(p, &mut out);
        }
    }
    out
}

fn usable(mask: &Mask, ctx: &ExecContext, k: usize, config: &SearchConfig) -> bool {
    let cells = mask.count_orientation(k);
    cells > 0 && (cells as f64) < config.whole_room * ctx.validity().count_orientation(k) as f64
}

/// Executes proposals, drops empty and whole-room ones, and splits the
/// rest into single-orientation candidates (the program itself when it has
/// one orientation, else its single-orientation subtrees).
pub fn split_candidates(
    executor: &mut Executor,
    programs: &[Program],
    config: &SearchConfig,
) -> Vec<Candidate> {
    let ctx = executor.context();
    let total_valid = ctx.validity().count() as f64;
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for p in programs {
        // Most proposals are dropped here, so they run in the executor's
        // reused mask and only the kept ones are copied out.
        let mask = executor.run_reused(p);
        let cells = mask.count();
        if cells == 0 || cells as f64 >= config.whole_room * total_valid {
            continue;
        }
        let orientations = mask.orientations();
        let parts: Vec<(Program, Mask)> = if orientations.len() == 1 {
            vec![(p.clone(), mask.clone())]
        } else {
            p.subtrees()
                .into_iter()
                .skip(1)
                .filter_map(|sub| {
                    let m = executor.run(sub);
                    (m.orientations().len() == 1).then(|| (sub.clone(), m))
                })
                .collect()
        };
        for (program, mask) in parts {
            let k = mask.orientations()[0];
            if usable(&mask, ctx, k, config) && seen.insert(program.clone()) {
                out.push(Candidate {
                    cells: mask.count(),
                    orientation: k,
                    program,
                    mask,
                    carried: false,
                });
            }
        }
    }
    out
}

/// The current program's single-orientation parts, kept as pre-accepted
/// modes so earlier discoveries survive an iteration that proposes less.
pub fn carried_modes(executor: &mut Executor, current: &Program) -> Vec<Candidate> {
    let mut out: Vec<Candidate> = Vec::new();
    for sub in current.subtrees() {
        let mask = executor.run(sub);
        let ks = mask.orientations();
        if ks.len() == 1 && !out.iter().any(|c| c.orientation == ks[0]) {
            out.push(Candidate {
                cells: mask.count(),
                orientation: ks[0],
                program: sub.clone(),
                mask,
                carried: true,
            });
        }
    }
    out
}

/// The one rule that decides which candidates enter the combined program:
/// the classifier's mean real-probability over `samples` placements drawn
/// from the candidate's judged cells must reach `threshold`. Carried modes
/// of the current program are kept without a score.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AcceptRule {
    /// Placements drawn (with replacement) from the judged cells.
    #[serde(rename = "score_samples")]
    pub samples: usize,
    pub threshold: f32,
    /// Judge a candidate that grows the current program's mode of its
    /// orientation on the cells it adds, not on its whole mask: a
    /// relaxation must earn its new area, or a good old mode averages away
    /// a bad new one (the precision loss of unguarded self-training).
    #[serde(rename = "score_added_area", default)]
    pub added_area_only: bool,
    /// A candidate growing a carried mode must also score within this
    /// margin of that mode's own cells: new area must look as real as the
    /// area it extends. Carried modes are then scored too. Without it a
    /// relaxation that drops the leaf tying a nightstand to its bed is
    /// accepted whenever the classifier finds the rest of the wall
    /// plausible, and the largest accepted mask wins. Absent in older
    /// configs: off.
    #[serde(rename = "score_relative_margin", default)]
    pub relative_margin: Option<f32>,
}

impl AcceptRule {
    /// The cells a candidate is judged on: with `added_area_only`, those it
    /// adds to the carried mode of its orientation (all of them when it adds
    /// none, or there is no such mode).
    pub fn judged_cells(&self, candidate: &Candidate, carried: &[&Candidate]) -> Mask {
        let mut area = candidate.mask.clone();
        if self.added_area_only
            && let Some(base) = carried
                .iter()
                .find(|c| c.orientation == candidate.orientation)
        {
            area.and_not_assign(&base.mask);
            if area.is_empty() {
                return candidate.mask.clone();
            }
        }
        area
    }

    /// The `(orientation, row, column)` cells the classifier scores a
    /// candidate on (none for a carried mode).
    pub fn placements(
        &self,
        candidate: &Candidate,
        carried: &[&Candidate],
        rng: &mut Rng,
    ) -> Vec<(usize, usize, usize)> {
        if candidate.carried {
            if self.relative_margin.is_none() {
                return Vec::new();
            }
            return sample_cells(&candidate.mask, self.samples, rng);
        }
        sample_cells(&self.judged_cells(candidate, carried), self.samples, rng)
    }

    /// Whether a candidate with this mean score (over [`Self::placements`])
    /// is kept; `base` is the mean score of the carried mode of its
    /// orientation, where there is one. Carried modes are kept.
    pub fn accepts(&self, candidate: &Candidate, mean_score: f32, base: Option<f32>) -> bool {
        if candidate.carried {
            return true;
        }
        let earned = match (self.relative_margin, base) {
            (Some(margin), Some(base)) => mean_score >= base - margin,
            _ => true,
        };
        mean_score >= self.threshold && earned
    }
}

/// The classifier's mean real-probability over each group of placements
/// (1 for an empty group: a carried mode is not judged), batched over all
/// groups.
pub fn mean_scores(
    classifier: &Classifier,
    groups: Vec<Vec<SceneInput>>,
) -> Result<Vec<f32>, InferError> {
    let sizes: Vec<usize> = groups.iter().map(Vec::len).collect();
    let flat: Vec<SceneInput> = groups.into_iter().flatten().collect();
    // Chunks are scored side by side, one per core (each alone, as it
    // would be in turn).
    let probs: Vec<f32> = flat
        .par_chunks(512)
        .map(|chunk| classifier.score(chunk))
        .collect::<Result<Vec<Vec<f32>>, _>>()?
        .concat();
    let mut at = 0;
    Ok(sizes
        .into_iter()
        .map(|n| {
            at += n;
            if n == 0 {
                1.0
            } else {
                probs[at - n..at].iter().sum::<f32>() / n as f32
            }
        })
        .collect())
}

/// The centre and heading of mask cell `(k, i, j)`.
pub fn cell_placement(ctx: &ExecContext, k: usize, i: usize, j: usize) -> Placement {
    Placement {
        position: [ctx.grid().x(j), ctx.grid().y(i)],
        heading: 90.0 * k as f64,
    }
}

/// `n` cells drawn uniformly from the mask (with replacement).
pub fn sample_cells(mask: &Mask, n: usize, rng: &mut Rng) -> Vec<(usize, usize, usize)> {
    let cells: Vec<_> = mask.cells().collect();
    if cells.is_empty() {
        return Vec::new();
    }
    (0..n).map(|_| cells[rng.below(cells.len())]).collect()
}

/// The new program: per orientation the largest accepted candidate, the
/// original's orientation restricted to candidates holding the original
/// (falling back to the current program), or-ed together, cut to
/// `max_leaves` by dropping the smallest other modes.
pub fn combine(
    current: &Program,
    accepted: &[&Candidate],
    original: Placement,
    ctx: &ExecContext,
    config: &SearchConfig,
) -> Program {
    let k0 = original.orientation();
    let grid = *ctx.grid();
    let holds = |c: &Candidate| {
        mask_hits(
            &c.mask,
            &grid,
            original.position,
            config.hit_tolerance,
            Some(k0),
        )
    };
    // The order candidates are preferred in: largest mask first (fewer
    // leaves on ties), or with `least_relaxed_first` the smallest.
    let first = |a: &&Candidate, b: &&Candidate| {
        let by_size = a
            .cells
            .cmp(&b.cells)
            .then_with(|| b.program.num_leaves().cmp(&a.program.num_leaves()));
        if config.least_relaxed_first {
            by_size.reverse()
        } else {
            by_size
        }
    };
    let largest = |pred: &dyn Fn(&Candidate) -> bool| {
        accepted.iter().copied().filter(|c| pred(c)).max_by(first)
    };
    let main = largest(&|c| c.orientation == k0 && holds(c))
        .map(|c| c.program.clone())
        .unwrap_or_else(|| {
            // Keep the current program's part that holds the original.
            let mut ex = ctx.executor();
            current
                .subtrees()
                .into_iter()
                .find(|s| {
                    let m = ex.run(s);
                    m.orientations() == [k0]
                        && mask_hits(&m, &grid, original.position, config.hit_tolerance, Some(k0))
                })
                .cloned()
                .unwrap_or_else(|| current.clone())
        });
    let mut others: Vec<&Candidate> = (0..4)
        .filter(|&k| k != k0)
        .filter_map(|k| largest(&|c| c.orientation == k))
        .collect();
    others.sort_by_key(|c| std::cmp::Reverse(c.cells));
    let mut leaves = main.num_leaves();
    let mut program = main;
    let mut add = |program: Program, c: &Candidate| {
        if leaves + c.program.num_leaves() > config.max_leaves {
            return (program, false);
        }
        leaves += c.program.num_leaves();
        (Program::or(program, c.program.clone()), true)
    };
    for c in others {
        program = add(program, c).0;
    }
    if config.modes_per_orientation > 1 {
        // Further accepted candidates, largest first, where each still adds
        // a tenth of its cells to what is covered.
        let mut covered = ctx.executor().run(&program);
        let mut rest: Vec<&Candidate> = accepted.to_vec();
        if config.least_relaxed_first {
            rest.sort_by(|a, b| first(b, a));
        } else {
            rest.sort_by_key(|c| std::cmp::Reverse(c.cells));
        }
        let mut per_k = [1usize; 4];
        for c in rest {
            if per_k[c.orientation] >= config.modes_per_orientation {
                continue;
            }
            let mut new = c.mask.clone();
            new.and_not_assign(&covered);
            if new.count() * 10 < c.cells {
                continue;
            }
            per_k[c.orientation] += 1;
            let added;
            (program, added) = add(program, c);
            if added {
                covered.or_assign(&c.mask);
            }
        }
    }
    program
}

#[cfg(test)]
mod tests;
