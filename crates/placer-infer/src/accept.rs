//! Which candidates a search keeps, and how the kept ones become one
//! program, written once for self-training and suggestion time.
//!
//! A candidate is judged by the classifier's mean real-probability over
//! placements drawn from its judged cells ([`AcceptRule`]). How it is judged
//! depends on where it comes from ([`Origin`]): a mode of the current
//! program in training is carried, a mode of the greedy program at
//! suggestion time is judged on its whole mask, a proposal on what it adds
//! to the mode of its orientation it grows. The kept candidates are
//! combined with `or`: in training the largest per orientation, the
//! original's orientation held ([`combine`]); at suggestion time an
//! accepted greedy mode first ([`choose`]).

use placer_data::mask_hits;
use placer_dsl::{ExecContext, Mask, Program};
use placer_scene::{Placement, Rng};
use serde::{Deserialize, Serialize};

use crate::search::{Candidate, SearchConfig, sample_cells};

/// Where a candidate comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// A mode of the current program (self-training): kept without a
    /// judgement; scored only as the base a proposal must match, with
    /// [`AcceptRule::relative_margin`].
    Carried,
    /// A mode of the greedy program (suggestion time): judged on its whole
    /// mask, and kept as it is when accepted.
    Greedy,
    /// A sample or relaxation: judged on the cells it adds to the mode of
    /// its orientation (see [`AcceptRule::judged_cells`]).
    Proposed,
    /// A substitution of a proposal ([`crate::search::substitute`]): judged
    /// as a proposal, at [`AcceptRule::substituted_threshold`] where set.
    Substituted,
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
    /// Judge a proposal that grows a mode of its orientation on the cells
    /// it adds, not on its whole mask: a relaxation must earn its new area,
    /// or a good old mode averages away a bad new one (the precision loss
    /// of unguarded self-training).
    #[serde(rename = "score_added_area", default)]
    pub added_area_only: bool,
    /// A proposal growing a carried mode must also score within this margin
    /// of that mode's own cells: new area must look as real as the area it
    /// extends. Carried modes are then scored too. Without it a relaxation
    /// that drops the leaf tying a nightstand to its bed is accepted
    /// whenever the classifier finds the rest of the wall plausible, and
    /// the largest accepted mask wins. Absent in older configs: off.
    #[serde(rename = "score_relative_margin", default)]
    pub relative_margin: Option<f32>,
    /// The threshold of substituted candidates; absent: `threshold`.
    #[serde(
        rename = "score_substituted_threshold",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub substituted_threshold: Option<f32>,
    /// The threshold of a proposal (or substitution) in an orientation the
    /// current program has no mode in: another wall for a piece tied to
    /// one. Absent: the proposal's own.
    #[serde(
        rename = "score_new_orientation_threshold",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub new_orientation_threshold: Option<f32>,
}

impl AcceptRule {
    /// The cells a proposal is judged on: with `added_area_only`, those it
    /// adds to the mode of its orientation among `bases` (all of them when
    /// it adds none, or there is no such mode).
    pub fn judged_cells(&self, candidate: &Candidate, bases: &[&Candidate]) -> Mask {
        let mut area = candidate.mask.clone();
        if self.added_area_only
            && let Some(base) = bases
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
    /// candidate on: a proposal's judged cells (`bases` the modes it may
    /// grow), a greedy mode's whole mask, a carried mode's whole mask with
    /// `relative_margin` and none without.
    pub fn placements(
        &self,
        candidate: &Candidate,
        bases: &[&Candidate],
        rng: &mut Rng,
    ) -> Vec<(usize, usize, usize)> {
        match candidate.origin {
            Origin::Carried if self.relative_margin.is_none() => Vec::new(),
            Origin::Carried | Origin::Greedy => sample_cells(&candidate.mask, self.samples, rng),
            Origin::Proposed | Origin::Substituted => {
                sample_cells(&self.judged_cells(candidate, bases), self.samples, rng)
            }
        }
    }

    /// Whether at least `share` of the cells a proposal is judged on
    /// ([`Self::judged_cells`], `bases` the modes it may grow) lie in
    /// `region`; a carried mode is not held to it. The share is compared
    /// as a ratio, so that a candidate exactly at it passes.
    pub fn lies_inside(
        &self,
        candidate: &Candidate,
        bases: &[&Candidate],
        region: &Mask,
        share: f64,
    ) -> bool {
        if candidate.origin == Origin::Carried {
            return true;
        }
        let mut judged = self.judged_cells(candidate, bases);
        let all = judged.count();
        judged.and_assign(region);
        all == 0 || judged.count() as f64 / all as f64 >= share
    }

    /// Whether a candidate with this mean score (over [`Self::placements`])
    /// is kept; `base` is the mean score of the carried mode of its
    /// orientation, where there is one. Carried modes are kept.
    pub fn accepts(&self, candidate: &Candidate, mean_score: f32, base: Option<f32>) -> bool {
        let own = match candidate.origin {
            Origin::Substituted => self.substituted_threshold.unwrap_or(self.threshold),
            _ => self.threshold,
        };
        let proposal = matches!(candidate.origin, Origin::Proposed | Origin::Substituted);
        let threshold = match self.new_orientation_threshold {
            Some(t) if proposal && base.is_none() => t,
            _ => own,
        };
        let passes = mean_score >= threshold;
        match candidate.origin {
            Origin::Carried => true,
            Origin::Greedy => passes,
            Origin::Proposed | Origin::Substituted => {
                let earned = match (self.relative_margin, base) {
                    (Some(margin), Some(base)) => mean_score >= base - margin,
                    _ => true,
                };
                passes && earned
            }
        }
    }
}

/// Self-training's new program: per orientation the largest accepted
/// candidate, the original's orientation restricted to candidates holding
/// the original (falling back to the current program's part that holds
/// it), or-ed together, cut to `max_leaves` by dropping the smallest other
/// modes; a mode adding no cell to what is covered is left out.
pub fn combine(
    current: &Program,
    accepted: &[&Candidate],
    original: Placement,
    ctx: &ExecContext,
    config: &SearchConfig,
) -> Program {
    let k0 = original.orientation();
    let holds = |c: &Candidate| holds_original(&c.mask, original, ctx, config);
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
        .unwrap_or_else(|| held_part(current, original, ctx, config));
    let mut others: Vec<&Candidate> = (0..4)
        .filter(|&k| k != k0)
        .filter_map(|k| largest(&|c| c.orientation == k))
        .collect();
    others.sort_by_key(|c| std::cmp::Reverse(c.cells));
    let mut covered = ctx.executor().run(&main);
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
        // A mode the main part already covers (a carried mode of a
        // multi-orientation current program) would only repeat itself.
        let mut new = c.mask.clone();
        new.and_not_assign(&covered);
        if new.is_empty() {
            continue;
        }
        let added;
        (program, added) = add(program, c);
        if added {
            covered.or_assign(&c.mask);
        }
    }
    if config.modes_per_orientation > 1 {
        // Further accepted candidates, largest first, where each still adds
        // a tenth of its cells to what is covered.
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

/// Whether `mask` holds the original placement, in its orientation,
/// within the search's hit tolerance.
fn holds_original(
    mask: &Mask,
    original: Placement,
    ctx: &ExecContext,
    config: &SearchConfig,
) -> bool {
    let k = Some(original.orientation());
    mask_hits(mask, ctx.grid(), original.position, config.hit_tolerance, k)
}

/// The current program's part that holds the original (when no accepted
/// candidate of its orientation does): a single-orientation one of its
/// [`Program::or_parts`], else the smallest of them that holds it in its
/// orientation, else all of it.
/// Not the whole program when a part will do: its other modes are
/// candidates of their own and would be or-ed in twice.
fn held_part(
    current: &Program,
    original: Placement,
    ctx: &ExecContext,
    config: &SearchConfig,
) -> Program {
    let mut ex = ctx.executor();
    let holding: Vec<(&Program, Mask)> = current
        .or_parts()
        .into_iter()
        .map(|s| (s, ex.run(s)))
        .filter(|(_, m)| holds_original(m, original, ctx, config))
        .collect();
    let single = (holding.iter()).find(|(_, m)| m.orientations() == [original.orientation()]);
    single
        .or_else(|| holding.iter().min_by_key(|(_, m)| m.count()))
        .map(|(s, _)| (*s).clone())
        .unwrap_or_else(|| current.clone())
}

/// Suggestion time's program: per orientation the greedy mode when the rule
/// accepts it, else the best-scoring accepted proposal (none when nothing is
/// accepted); the picks or-ed, largest first, within `max_leaves`. `None`
/// when nothing is picked. (Keeping the largest accepted candidate, as
/// training does, lost on dev: with no answer to hold, it trades too much
/// precision for recall.)
pub fn choose(
    candidates: &[Candidate],
    scores: &[f32],
    rule: &AcceptRule,
    max_leaves: usize,
) -> Option<Program> {
    let mut picks: Vec<&Candidate> = (0..4)
        .filter_map(|k| {
            let of_k = || {
                candidates
                    .iter()
                    .zip(scores)
                    .filter(move |(c, _)| c.orientation == k)
            };
            match of_k().find(|(c, _)| c.origin == Origin::Greedy) {
                Some((c, s)) if rule.accepts(c, *s, None) => Some(c),
                _ => of_k()
                    .filter(|(c, s)| rule.accepts(c, **s, None))
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map(|(c, _)| c),
            }
        })
        .collect();
    picks.sort_by_key(|c| std::cmp::Reverse(c.cells));
    let mut program: Option<Program> = None;
    let mut leaves = 0;
    for c in picks {
        if leaves + c.program.num_leaves() > max_leaves {
            continue;
        }
        leaves += c.program.num_leaves();
        program = Some(match program {
            None => c.program.clone(),
            Some(p) => Program::or(p, c.program.clone()),
        });
    }
    program
}

#[cfg(test)]
mod tests;
