//! Candidate programs for one pair (paper §6): generator samples and random
//! relaxations (leaf deletions) of the current and sampled programs, in
//! self-training optionally their substitutions ([`substitute`]); those
//! with empty or whole-room masks dropped; multi-orientation programs split
//! into their single-orientation subtrees; then, after classifier scoring,
//! the accepted ones combined ([`crate::accept`]). Self-training and the
//! search at suggestion time share it.

use std::collections::HashSet;

use placer_dsl::{ConstraintKind, Direction, ExecContext, Executor, Mask, Program, Reference};
use placer_scene::{Placement, Rng, Scene};
use serde::{Deserialize, Serialize};

use crate::accept::{AcceptRule, Origin};
pub use crate::score::{group_scores, mean_score, mean_scores};
pub use substitute::{Substitute, substitutions};

mod substitute;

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
    /// Self-training only: the accept threshold set per step from the
    /// classifier itself, as this quantile of its scores at the searched
    /// pairs' own placements (where the objects stood). Classifiers of two
    /// seeds differ in how high they score the same plausible cells, so a
    /// fixed threshold makes one accept far less than the other; a
    /// quantile asks each for the same confidence relative to real
    /// placements. Clamped to 0..=1. Absent in older configs: the fixed
    /// threshold.
    #[serde(default)]
    pub threshold_quantile: Option<f32>,
    /// Self-training only: with `threshold_quantile` (and
    /// `substituted_quantile`), each query category whose step searches at
    /// least this many pairs takes the quantile of its own placements'
    /// scores; the others take the step's. The classifier scores real
    /// nightstands higher than real desks, so one threshold for all asks
    /// too little of the one and too much of the other.
    /// Absent in older configs: one quantile for all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantile_per_category: Option<usize>,
    /// Self-training only: random single substitutions proposed beside
    /// each base and relaxation ([`substitutions`]): another wall, another
    /// object of the same category, or the other side of a leaf's
    /// reference. Absent in older configs: none.
    #[serde(default)]
    pub substitutions: usize,
    /// Which of the three substitutions are drawn. Absent: all.
    #[serde(default)]
    pub substitute: Substitute,
    /// Self-training only: substituted candidates are accepted at this
    /// quantile of the classifier's scores at the pairs' own placements
    /// (as `threshold_quantile`), so that a move to another wall can be
    /// asked to look more real than a relaxation in place. Absent: the
    /// step's threshold.
    #[serde(default)]
    pub substituted_quantile: Option<f32>,
    /// Self-training only: proposals in an orientation the current program
    /// has no mode in are accepted at this quantile of the classifier's
    /// scores at the pairs' own placements (as `threshold_quantile`). A
    /// new orientation is a new wall or a new side of an object: where the
    /// naive program says one wall, the classifier finds a TV stand or a
    /// cabinet as plausible at any other. Absent: the step's threshold.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub new_orientation_quantile: Option<f32>,
    /// Self-training only: the placements a candidate is judged on are
    /// drawn from a stream of the run's seed, the pair and the candidate's
    /// program, the same at every iteration, not from the iteration's. The
    /// classifier does not change between iterations, so otherwise a bad
    /// candidate just under the threshold is drawn again at every
    /// iteration until a lucky draw accepts it. Absent: the iteration's.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub fixed_draws: bool,
    /// Self-training only: a candidate's score is this quantile of its
    /// sampled placements' scores, not their mean, so a relaxation whose
    /// added area is partly implausible (a TV stand anywhere along the wall
    /// its sofa faces) scores that part. Clamped to 0..=1. Absent: the
    /// mean.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_quantile: Option<f32>,
    /// Self-training only: a multi-orientation proposal also becomes one
    /// candidate per orientation it holds that the current program has no
    /// mode in, itself `and` the `align` of a wall of that orientation
    /// ([`orientation_slices`]), besides its single-orientation subtrees.
    /// Without it a relaxation that deletes the `align` of
    /// `and(attach(wall2,up),align(wall2))` (a desk with its back to the
    /// wall) has no single-orientation part and is dropped, so the loop
    /// never proposes the same wall in another orientation (a desk side
    /// on). Not in the current modes' orientations: there a slice of
    /// `attach(wall2,up)` relaxed from `and(attach(wall2,up),face(obj1))`
    /// is the whole wall, and the largest accepted candidate wins (a TV
    /// stand no longer facing its sofa). Absent in older configs: off.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub split_by_orientation: bool,
    /// Self-training only: for a category whose current programs tie the
    /// query to an object ([`ties_to_an_object`]) in a `min_share` of the
    /// step's pairs of it, where the current program is tied, every
    /// proposal must be too, in any orientation. A corner side table's
    /// naive program holds it at its sofa's end; the relaxation deleting
    /// `attach(obj1,left)` holds the whole wall, a proposal of another
    /// orientation (`and(attach(wall2,up),face(wall2))`) another whole
    /// wall, and the classifier finds both as plausible. A bookshelf is
    /// tied to its neighbour only now and then, and there the tie is
    /// chance. Absent: off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keep_object_ties: Option<ShareRule>,
    /// With `keep_object_ties`: a held pair's proposals must tie the query
    /// to an object its current program ties it to, not to any object (a
    /// corner side table to the same sofa, whichever end; a dining chair
    /// to the same table, whichever side; not the side table to the
    /// armchair beside the sofa). Absent: off.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub same_tied_object: bool,
    /// Self-training only: a proposal is accepted only where at least this
    /// share (in 0..=1) of its judged cells lies where its category's
    /// counted templates bound the answer (`templates.json` of the run, or
    /// of the model folder `search-step` reads). The
    /// classifier finds a corner side table anywhere along the sofa's wall
    /// as plausible as at the sofa's end, and a TV stand anywhere along the
    /// wall that faces the sofa; the templates, counted over the training
    /// pieces, hold neither. Only categories whose templates bound the
    /// answer (joined in place of it or `and`-ed with it) are held, and
    /// not in a room where none binds or the bound cells are none.
    /// Absent: off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub template_share: Option<f64>,
    /// Self-training only: a proposal the classifier turns down is still
    /// accepted where at least this share (in 0..=1) of its judged cells
    /// lies in the cells its category's counted templates add beside the
    /// answer (joined `either`): a desk or a sofa a band off the wall,
    /// which the training pieces seldom show and the classifier, learning
    /// where they stand, scores low. Needs the templates, as
    /// `template_share`. Absent: off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub template_admission: Option<f64>,
}

/// A property the search holds a category to where at least `min_share`
/// of the step's pairs of it show it, among categories with at least
/// `min_pairs` pairs in the step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShareRule {
    pub min_share: f64,
    pub min_pairs: usize,
}

impl ShareRule {
    /// Whether `shown` of `pairs` pairs meet the rule.
    pub fn holds(&self, shown: usize, pairs: usize) -> bool {
        pairs >= self.min_pairs.max(1) && shown as f64 >= self.min_share * pairs as f64
    }
}

fn one() -> usize {
    1
}

impl SearchConfig {
    /// The first setting that judges proposals by counted templates, which
    /// then must be given.
    pub fn template_setting(&self) -> Option<&'static str> {
        match (self.template_share, self.template_admission) {
            (Some(_), _) => Some("search.template_share"),
            (None, Some(_)) => Some("search.template_admission"),
            (None, None) => None,
        }
    }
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
                substituted_threshold: None,
                new_orientation_threshold: None,
            },
            max_leaves: 8,
            hit_tolerance: 0.10,
            modes_per_orientation: 1,
            least_relaxed_first: false,
            threshold_quantile: None,
            quantile_per_category: None,
            substitutions: 0,
            substitute: Substitute::default(),
            substituted_quantile: None,
            new_orientation_quantile: None,
            fixed_draws: false,
            sample_quantile: None,
            split_by_orientation: false,
            keep_object_ties: None,
            same_tied_object: false,
            template_share: None,
            template_admission: None,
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
    /// Where it comes from, which decides how it is judged.
    pub origin: Origin,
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
    /// The threshold they were accepted at, where `threshold_quantile` set
    /// it (over several steps: the last one's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f32>,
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

/// `config.substitutions` random substitutions of each proposal in
/// `scene`, deduplicated and none of them a proposal, in a fixed order.
pub fn substitute(
    proposals: &[Program],
    scene: &Scene,
    rng: &mut Rng,
    config: &SearchConfig,
) -> Vec<Program> {
    let mut seen: HashSet<Program> = proposals.iter().cloned().collect();
    let mut out = Vec::new();
    for p in proposals {
        for q in substitutions(p, scene, config.substitute, config.substitutions, rng) {
            if seen.insert(q.clone()) {
                out.push(q);
            }
        }
    }
    out
}

fn usable(mask: &Mask, ctx: &ExecContext, k: usize, config: &SearchConfig) -> bool {
    let cells = mask.count_orientation(k);
    cells > 0 && (cells as f64) < config.whole_room * ctx.validity().count_orientation(k) as f64
}

/// Executes proposals, drops empty and whole-room ones, and splits the
/// rest into single-orientation candidates of `origin` (the program itself
/// when it has one orientation, else its single-orientation subtrees and,
/// with `slices` given, its orientation slices in the orientations
/// `slices` does not hold).
pub fn split_candidates(
    executor: &mut Executor,
    programs: &[Program],
    config: &SearchConfig,
    origin: Origin,
    slices: Option<&[usize]>,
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
            let mut parts: Vec<(Program, Mask)> = (p.subtrees().into_iter().skip(1))
                .filter_map(|sub| {
                    let m = executor.run(sub);
                    (m.orientations().len() == 1).then(|| (sub.clone(), m))
                })
                .collect();
            // A slice is one leaf longer than the proposal, and no
            // candidate may be longer than the generator can write.
            if let Some(held) = slices.filter(|_| p.num_leaves() < config.max_leaves) {
                let new: Vec<usize> = (orientations.iter().copied())
                    .filter(|k| !held.contains(k))
                    .collect();
                for slice in orientation_slices(ctx, p, &new) {
                    let m = executor.run(&slice);
                    parts.push((slice, m));
                }
            }
            parts
        };
        for (program, mask) in parts {
            let k = mask.orientations()[0];
            if usable(&mask, ctx, k, config) && seen.insert(program.clone()) {
                out.push(Candidate {
                    cells: mask.count(),
                    orientation: k,
                    program,
                    mask,
                    origin,
                });
            }
        }
    }
    out
}

/// `program` restricted to each of `orientations`: `and(program,
/// align(wallN))` with wall N the first of that orientation (a closed
/// rectilinear room has walls of all four; an orientation no wall has
/// gets no slice).
pub fn orientation_slices(
    ctx: &ExecContext,
    program: &Program,
    orientations: &[usize],
) -> Vec<Program> {
    (orientations.iter())
        .filter_map(|&k| {
            let wall = (0..ctx.num_walls())
                .find(|&w| ctx.reference_box(Reference::Wall(w)).map(|(_, o)| o) == Some(k))?;
            let align = Program::leaf(
                ConstraintKind::Align,
                Reference::Wall(wall),
                Direction::Null,
            );
            Some(Program::and(program.clone(), align))
        })
        .collect()
}

/// Whether `program` places the query relative to an object of the scene:
/// a leaf other than `align` (which only turns it) names one.
pub fn ties_to_an_object(program: &Program) -> bool {
    object_ties(program).next().is_some()
}

/// The objects `program` places the query relative to: those its leaves
/// other than `align` name, in leaf order (repeats kept).
pub fn tied_objects(program: &Program) -> Vec<usize> {
    object_ties(program).collect()
}

fn object_ties(program: &Program) -> impl Iterator<Item = usize> + '_ {
    (program.leaves().into_iter())
        .filter(|c| c.kind != ConstraintKind::Align)
        .filter_map(|c| match c.reference {
            Reference::Object(i) => Some(i),
            Reference::Wall(_) => None,
        })
}

/// A program's single-orientation parts (its modes, one per orientation),
/// as candidates of `origin`: the current program's are carried, kept so
/// that earlier discoveries survive an iteration that proposes less; the
/// greedy program's are judged at suggestion time. A mode is one of the
/// [`Program::or_parts`], never a child of an `and`: that child holds
/// more than the program (the `align` leaf of an empty term is a whole
/// room).
pub fn modes(executor: &mut Executor, program: &Program, origin: Origin) -> Vec<Candidate> {
    let mut out: Vec<Candidate> = Vec::new();
    for sub in program.or_parts() {
        let mask = executor.run(sub);
        let ks = mask.orientations();
        if ks.len() == 1 && !out.iter().any(|c| c.orientation == ks[0]) {
            out.push(Candidate {
                cells: mask.count(),
                orientation: ks[0],
                program: sub.clone(),
                mask,
                origin,
            });
        }
    }
    out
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

#[cfg(test)]
pub(crate) mod tests;
