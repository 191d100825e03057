//! One search step of self-training, over any set of pairs: sample programs
//! from the generator → propose relaxations and split them into
//! single-orientation candidates → score them with the classifier → accept
//! → combine into each pair's new program. A bootstrap iteration runs it on
//! the pairs it chose; `placer search-step` runs it offline on evaluation
//! pairs, so a change to the rule is judged without a retrain.

use std::collections::{HashMap, HashSet};
use std::time::Instant;

use placer_data::PredictTask;
use placer_dsl::{ExecContext, Mask, Program};
use placer_infer::accept::{AcceptRule, Origin, combine};
use placer_infer::encode::{Vocabulary, scene_input};
use placer_infer::judge::Judge;
use placer_infer::predictor::ModelPredictor;
use placer_infer::search::{
    Candidate, SearchCounts, ShareRule, cell_placement, group_scores, mean_score, mean_scores,
    modes, propose, split_candidates, substitute, tied_objects, ties_to_an_object,
};
use placer_infer::templates::Templates;
use placer_model::{DecodeMode, Generator, SceneInput};
use placer_scene::{Rng, Scene};
use rayon::prelude::*;

use super::config::BootstrapConfig;
use crate::TrainError;

/// The models and settings of one step.
pub struct SearchStep<'a> {
    pub config: &'a BootstrapConfig,
    pub vocab: &'a Vocabulary,
    pub generator: &'a Generator,
    pub judge: &'a Judge,
    /// The counted templates `search.template_share` holds proposals to.
    pub templates: Option<&'a Templates>,
    /// The iteration it belongs to (seeds the samples).
    pub iteration: usize,
    /// The iteration's generator; each pair draws from its fork by id.
    pub rng: &'a Rng,
}

/// What a step made.
pub struct Searched {
    /// Each pair's program after the step (its current one where nothing
    /// was accepted).
    pub programs: Vec<Program>,
    pub counts: SearchCounts,
    /// Seconds spent sampling and proposing, and scoring.
    pub seconds: (f64, f64),
    /// Per pair, the cells each judged candidate was scored on and their
    /// scores: what `placer search-step` labels with the pairs' masks.
    pub judged: Vec<Vec<Judged>>,
}

/// One candidate's scored placements.
pub struct Judged {
    pub origin: Origin,
    /// `(orientation, row, column)` of each placement scored.
    pub cells: Vec<(usize, usize, usize)>,
    /// The classifier's real-probability at each.
    pub scores: Vec<f32>,
}

/// A pair's candidates (carried modes of its current program included) and
/// how many programs were proposed for it.
struct PairCandidates {
    candidates: Vec<Candidate>,
    proposed: usize,
    /// Where the query's counted templates bound its answer in the room
    /// ([`Templates::bound_region`]), with `search.template_share`; `None`
    /// where it is off, they bound nothing or their bound cells are none
    /// (every proposal would be refused and the pair's search frozen).
    region: Option<Mask>,
    /// The cells the query's `either` templates add in the room
    /// ([`Templates::added_region`]), with `search.template_admission`.
    added: Option<Mask>,
}

impl SearchStep<'_> {
    /// Searches `tasks`, whose current programs are `current` and whose
    /// `ids` (their indices in the run) seed their draws.
    pub fn run(
        &self,
        tasks: &[PredictTask],
        ids: &[usize],
        current: &[&Program],
    ) -> Result<Searched, TrainError> {
        let t = Instant::now();
        let samples = self.sample(tasks)?;
        let tie_keeping = (self.config.search.keep_object_ties)
            .map(|rule| {
                let categories = tasks.iter().map(|t| t.query.category.as_str());
                tied_categories(rule, categories.zip(current.iter().copied()))
            })
            .unwrap_or_default();
        let per_pair = self.propose_and_split(tasks, ids, current, &samples, &tie_keeping);
        let search_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let judged = self.score(tasks, ids, &per_pair)?;
        let scores: Vec<Vec<f32>> = (judged.iter())
            .map(|pair| {
                (pair.iter())
                    .map(|j| candidate_score(&j.scores, self.config.search.sample_quantile))
                    .collect()
            })
            .collect();
        let (rules, all) = self.rules(tasks)?;
        let score_s = t.elapsed().as_secs_f64();
        let (programs, mut counts) =
            self.accept_and_combine(tasks, current, &per_pair, &scores, &rules, &tie_keeping);
        counts.threshold = self.config.search.threshold_quantile.map(|_| all.threshold);
        Ok(Searched {
            programs,
            counts,
            seconds: (search_s, score_s),
            judged,
        })
    }

    /// `search.samples` generator samples for each task.
    fn sample(&self, tasks: &[PredictTask]) -> Result<Vec<Vec<Program>>, TrainError> {
        let config = self.config;
        let predictor = ModelPredictor::new(self.generator, self.vocab);
        let mut out: Vec<Vec<Program>> = vec![Vec::new(); tasks.len()];
        for s in 0..config.search.samples {
            let mode = DecodeMode::Sample {
                temperature: config.search.temperature,
                seed: config.seed ^ ((self.iteration * 1000 + s) as u64),
            };
            for (o, p) in out.iter_mut().zip(predictor.programs(tasks, mode)?) {
                o.extend(p);
            }
        }
        Ok(out)
    }

    /// The current program, the samples and their relaxations, executed
    /// and split into single-orientation candidates (sliced per orientation
    /// for the categories not in `tie_keeping`); the current program's own
    /// modes are carried.
    fn propose_and_split(
        &self,
        tasks: &[PredictTask],
        ids: &[usize],
        current: &[&Program],
        samples: &[Vec<Program>],
        tie_keeping: &HashSet<&str>,
    ) -> Vec<PairCandidates> {
        let search = &self.config.search;
        (tasks, ids, current, samples)
            .into_par_iter()
            .map(|(task, &i, current, s)| {
                let mut r = self.rng.fork(1 + i as u64);
                let proposals = propose(current, s, &mut r, search);
                let substituted = substitute(&proposals, task.scene, &mut r, search);
                let mut ex = task.ctx.executor();
                let carried = modes(&mut ex, current, Origin::Carried);
                let held: Vec<usize> = carried.iter().map(|c| c.orientation).collect();
                // A category held to its ties takes its orientation from
                // the object it is tied to: it is not turned.
                let turns = !tie_keeping.contains(task.query.category.as_str());
                let slices = (search.split_by_orientation && turns).then_some(held.as_slice());
                let mut candidates =
                    split_candidates(&mut ex, &proposals, search, Origin::Proposed, slices);
                let mut moved =
                    split_candidates(&mut ex, &substituted, search, Origin::Substituted, slices);
                moved.retain(|c| !candidates.iter().any(|k| k.program == c.program));
                candidates.extend(moved);
                candidates.retain(|c| !carried.iter().any(|k| k.program == c.program));
                candidates.extend(carried);
                let category = &task.query.category;
                let mut cells_of = |setting: Option<f64>, bound: BoundBy| {
                    (setting.and(self.templates))
                        .and_then(|t| bound(t, category, task.scene, task.ctx))
                        .map(|program| ex.run(&program))
                        .filter(|cells| !cells.is_empty())
                };
                let region = cells_of(search.template_share, Templates::bound_region);
                let added = cells_of(search.template_admission, Templates::added_region);
                PairCandidates {
                    candidates,
                    proposed: proposals.len() + substituted.len(),
                    region,
                    added,
                }
            })
            .collect()
    }

    /// Each candidate's placements the accept rule draws for it (none for
    /// carried modes) and their classifier scores, batched over all pairs.
    fn score(
        &self,
        tasks: &[PredictTask],
        ids: &[usize],
        per_pair: &[PairCandidates],
    ) -> Result<Vec<Vec<Judged>>, TrainError> {
        let rule = &self.config.search.accept;
        let cells: Vec<Vec<Vec<(usize, usize, usize)>>> = (ids, per_pair)
            .into_par_iter()
            .map(|(&i, pc)| {
                let mut r = self.rng.fork(1_000_003 + i as u64);
                let carried: Vec<&Candidate> = pc
                    .candidates
                    .iter()
                    .filter(|c| c.origin == Origin::Carried)
                    .collect();
                (pc.candidates.iter())
                    .map(|c| match self.config.search.fixed_draws {
                        true => {
                            let mut fixed = fixed_stream(self.config.seed, i, c);
                            rule.placements(c, &carried, &mut fixed)
                        }
                        false => rule.placements(c, &carried, &mut r),
                    })
                    .collect()
            })
            .collect();
        let groups: Vec<Vec<SceneInput>> = (tasks, &cells)
            .into_par_iter()
            .flat_map_iter(|(task, pair)| {
                pair.iter().map(|cells| {
                    (cells.iter())
                        .map(|&(k, ci, cj)| {
                            let at = cell_placement(task.ctx, k, ci, cj);
                            scene_input(task.scene, self.vocab, task.query, Some(at))
                        })
                        .collect()
                })
            })
            .collect();
        let mut scores = group_scores(self.judge, groups)?.into_iter();
        Ok((cells.into_iter().zip(per_pair))
            .map(|(pair, pc)| {
                (pair.into_iter().zip(&pc.candidates))
                    .map(|(cells, c)| Judged {
                        origin: c.origin,
                        cells,
                        scores: scores.next().unwrap_or_default(),
                    })
                    .collect()
            })
            .collect())
    }

    /// The step's accept rule for each task: the config's, with
    /// `threshold_quantile` its threshold (and `substituted_quantile` that
    /// of substitutions) set to that quantile of the classifier's scores at
    /// the tasks' own placements, per category with
    /// `quantile_per_category`; and the rule of all tasks.
    fn rules(&self, tasks: &[PredictTask]) -> Result<(Vec<AcceptRule>, AcceptRule), TrainError> {
        let search = &self.config.search;
        let rule = search.accept;
        let quantiles = [
            search.threshold_quantile,
            search.substituted_quantile,
            search.new_orientation_quantile,
        ];
        if quantiles.iter().all(Option::is_none) {
            return Ok((vec![rule; tasks.len()], rule));
        }
        let originals: Vec<Vec<SceneInput>> = tasks
            .par_iter()
            .map(|t| vec![scene_input(t.scene, self.vocab, t.query, Some(t.original))])
            .collect();
        let scores = mean_scores(self.judge, originals)?;
        let rule_of = |scores: Vec<f32>| {
            let at = |q: Option<f32>| q.and_then(|q| quantile(scores.clone(), q));
            AcceptRule {
                threshold: at(search.threshold_quantile).unwrap_or(rule.threshold),
                substituted_threshold: at(search.substituted_quantile)
                    .or(rule.substituted_threshold),
                new_orientation_threshold: at(search.new_orientation_quantile)
                    .or(rule.new_orientation_threshold),
                ..rule
            }
        };
        let all = rule_of(scores.clone());
        let rules = match search.quantile_per_category {
            None => vec![all; tasks.len()],
            Some(min) => {
                let categories: Vec<&str> =
                    tasks.iter().map(|t| t.query.category.as_str()).collect();
                score_groups(&categories, &scores, min)
                    .into_iter()
                    .map(|own| own.map_or(all, rule_of))
                    .collect()
            }
        };
        Ok((rules, all))
    }

    /// Keeps the candidates each pair's rule passes (and, for a pair of a
    /// category in `tie_keeping` whose current program is tied to an
    /// object, those tied too) and combines them into each pair's new
    /// program.
    fn accept_and_combine(
        &self,
        tasks: &[PredictTask],
        current: &[&Program],
        per_pair: &[PairCandidates],
        scores: &[Vec<f32>],
        rules: &[AcceptRule],
        tie_keeping: &HashSet<&str>,
    ) -> (Vec<Program>, SearchCounts) {
        let search = &self.config.search;
        let mut counts = SearchCounts::default();
        let mut programs = Vec::with_capacity(tasks.len());
        let each = tasks
            .iter()
            .zip(current)
            .zip(per_pair)
            .zip(scores)
            .zip(rules);
        for ((((task, current), pc), s), rule) in each {
            counts.proposed += pc.proposed;
            counts.kept += pc
                .candidates
                .iter()
                .filter(|c| c.origin != Origin::Carried)
                .count();
            let mut base = [None; 4];
            for (c, s) in pc.candidates.iter().zip(s) {
                if c.origin == Origin::Carried {
                    base[c.orientation] = Some(*s);
                }
            }
            let objects = tied_objects(current);
            let tied = tie_keeping.contains(task.query.category.as_str()) && !objects.is_empty();
            let held = tied.then_some(match search.same_tied_object {
                true => objects.as_slice(),
                false => &[],
            });
            let carried: Vec<&Candidate> = (pc.candidates.iter())
                .filter(|c| c.origin == Origin::Carried)
                .collect();
            // Whether enough of a proposal's judged cells lie in the
            // templates' `cells`; `None` where the setting is off or they
            // bind nothing. A carried mode passes (`lies_inside`).
            let held_in = |c: &Candidate, cells: &Option<Mask>, share: Option<f64>| {
                Some(rule.lies_inside(c, &carried, cells.as_ref()?, share?))
            };
            let in_region = |c| held_in(c, &pc.region, search.template_share).unwrap_or(true);
            let admitted = |c| held_in(c, &pc.added, search.template_admission).unwrap_or(false);
            let accepted: Vec<&Candidate> = pc
                .candidates
                .iter()
                .zip(s)
                .filter(|(c, s)| {
                    let judged = rule.accepts(c, **s, base[c.orientation]) || admitted(c);
                    keeps_ties(c, held) && judged && in_region(c)
                })
                .map(|(c, _)| c)
                .collect();
            counts.accepted += accepted
                .iter()
                .filter(|c| c.origin != Origin::Carried)
                .count();
            programs.push(combine(current, &accepted, task.original, task.ctx, search));
        }
        (programs, counts)
    }
}

/// The categories `rule` holds to their ties to objects: those whose
/// current programs tie the query to an object in enough of the tasks,
/// given as `(category, current program)`.
fn tied_categories<'a>(
    rule: ShareRule,
    tasks: impl Iterator<Item = (&'a str, &'a Program)>,
) -> HashSet<&'a str> {
    let mut counts: HashMap<&str, (usize, usize)> = HashMap::new();
    for (category, p) in tasks {
        let c = counts.entry(category).or_default();
        c.0 += usize::from(ties_to_an_object(p));
        c.1 += 1;
    }
    (counts.into_iter())
        .filter(|&(_, (tied, n))| rule.holds(tied, n))
        .map(|(category, _)| category)
        .collect()
}

/// Whether a candidate keeps its pair's ties: a carried mode, any
/// candidate where the pair is not held to a tie (`held` is `None`), or
/// one tied itself: to one of the `held` objects, or to any object where
/// none is named.
fn keeps_ties(c: &Candidate, held: Option<&[usize]>) -> bool {
    match held {
        _ if c.origin == Origin::Carried => true,
        None => true,
        Some([]) => ties_to_an_object(&c.program),
        Some(objects) => tied_objects(&c.program).iter().any(|o| objects.contains(o)),
    }
}

/// For each task, the scores of the tasks of its category where at least
/// `min` share it (`None` for the others).
fn score_groups(categories: &[&str], scores: &[f32], min: usize) -> Vec<Option<Vec<f32>>> {
    let mut by_category: HashMap<&str, Vec<f32>> = HashMap::new();
    for (c, s) in categories.iter().zip(scores) {
        by_category.entry(c).or_default().push(*s);
    }
    (categories.iter())
        .map(|c| Some(by_category[c].clone()).filter(|s| s.len() >= min.max(1)))
        .collect()
}

/// What the accept rule compares for a candidate: its placements' mean
/// score, or their quantile `q` (1 when none was scored).
fn candidate_score(scores: &[f32], q: Option<f32>) -> f32 {
    match q {
        Some(q) => quantile(scores.to_vec(), q).unwrap_or(1.0),
        None => mean_score(scores),
    }
}

/// The `q`-quantile of `values` (the lower one of two neighbours; `q`
/// clamped to 0..=1), `None` for no values.
fn quantile(mut values: Vec<f32>, q: f32) -> Option<f32> {
    values.sort_by(f32::total_cmp);
    let last = values.len().checked_sub(1)?;
    Some(values[(q.clamp(0.0, 1.0) * last as f32).floor() as usize])
}

/// [`Templates::bound_region`] or [`Templates::added_region`].
type BoundBy = fn(&Templates, &str, &Scene, &ExecContext) -> Option<Program>;

/// The stream `search.fixed_draws` judges candidate `c` of pair `i` on:
/// of the run's seed, the pair and the candidate's program and
/// orientation, whatever the iteration.
fn fixed_stream(seed: u64, i: usize, c: &Candidate) -> Rng {
    // FNV-1a: a hash that no Rust release changes.
    let text = format!("{}#{}", c.program, c.orientation);
    let hash = (text.bytes()).fold(0xCBF2_9CE4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3)
    });
    Rng::new(seed).fork(i as u64).fork(hash)
}

#[cfg(test)]
mod tests {
    use placer_dsl::{Mask, parse_program};

    use super::*;

    #[test]
    fn a_fixed_draw_depends_on_the_seed_pair_and_candidate_alone() {
        let candidate = |text: &str, orientation| Candidate {
            program: parse_program(text).unwrap(),
            orientation,
            mask: Mask::empty(1, 1),
            cells: 1,
            origin: Origin::Proposed,
        };
        let a = candidate("attach(wall0,up)", 0);
        let draw = |seed, i, c: &Candidate| fixed_stream(seed, i, c).next_u64();
        // The same candidate again (another iteration builds it anew).
        assert_eq!(
            draw(3, 5, &a),
            draw(3, 5, &candidate("attach(wall0,up)", 0))
        );
        for other in [
            draw(4, 5, &a),
            draw(3, 6, &a),
            draw(3, 5, &candidate("attach(wall1,up)", 0)),
            draw(3, 5, &candidate("attach(wall0,up)", 1)),
        ] {
            assert_ne!(draw(3, 5, &a), other);
        }
    }

    #[test]
    fn categories_mostly_tied_to_an_object_keep_their_ties() {
        let p = |s: &str| parse_program(s).unwrap();
        let tied = p("and(attach(wall0,up),attach(obj1,left))");
        let turned = p("and(attach(wall0,up),align(obj1))");
        let programs = [
            ("nightstand", &tied),
            ("nightstand", &tied),
            ("nightstand", &tied),
            ("nightstand", &turned),
            ("bookshelf", &tied),
            ("bookshelf", &turned),
            ("stool", &tied),
        ];
        let rule = ShareRule {
            min_share: 0.75,
            min_pairs: 2,
        };
        let keeping = tied_categories(rule, programs.into_iter());
        // 3 of 4, 1 of 2, and one pair, too few to tell.
        assert_eq!(keeping, HashSet::from(["nightstand"]));
        let candidate = |program: &Program, orientation, origin| Candidate {
            program: program.clone(),
            orientation,
            mask: Mask::empty(1, 1),
            cells: 1,
            origin,
        };
        // Held to a tie: in every orientation, not only the current one's.
        let any: Option<&[usize]> = Some(&[]);
        for k in [1, 2] {
            assert!(!keeps_ties(&candidate(&turned, k, Origin::Proposed), any));
            assert!(!keeps_ties(
                &candidate(&turned, k, Origin::Substituted),
                any
            ));
            assert!(keeps_ties(&candidate(&tied, k, Origin::Proposed), any));
            assert!(keeps_ties(&candidate(&turned, k, Origin::Carried), any));
            assert!(keeps_ties(&candidate(&turned, k, Origin::Proposed), None));
        }
        // Held to the same object: tied to obj1, not to obj2 alone.
        let same: Option<&[usize]> = Some(&[1]);
        let other = p("and(attach(wall0,up),attach(obj2,left))");
        let both = p("or(attach(obj2,left),attach(obj1,right))");
        assert!(!keeps_ties(&candidate(&other, 1, Origin::Proposed), same));
        assert!(keeps_ties(&candidate(&other, 1, Origin::Proposed), any));
        assert!(keeps_ties(&candidate(&both, 1, Origin::Proposed), same));
        assert!(keeps_ties(&candidate(&other, 1, Origin::Carried), same));
    }

    #[test]
    fn a_candidate_scores_its_mean_or_a_quantile_of_its_placements() {
        let s = [0.9, 0.2, 0.7, 0.6];
        assert!((candidate_score(&s, None) - 0.6).abs() < 1e-6);
        assert_eq!(candidate_score(&s, Some(0.0)), 0.2);
        assert_eq!(candidate_score(&s, Some(0.5)), 0.6);
        // A carried mode is not scored: it passes either way.
        assert_eq!(candidate_score(&[], None), 1.0);
        assert_eq!(candidate_score(&[], Some(0.25)), 1.0);
    }

    #[test]
    fn categories_with_enough_pairs_take_their_own_scores() {
        let groups = score_groups(&["desk", "bed", "desk", "chair"], &[0.1, 0.9, 0.3, 0.5], 2);
        assert_eq!(
            groups,
            vec![Some(vec![0.1, 0.3]), None, Some(vec![0.1, 0.3]), None]
        );
        let all_own = score_groups(&["desk", "bed"], &[0.1, 0.9], 0);
        assert_eq!(all_own, vec![Some(vec![0.1]), Some(vec![0.9])]);
    }

    #[test]
    fn quantiles_of_scores() {
        let v = vec![0.9, 0.1, 0.5, 0.7, 0.3];
        assert_eq!(quantile(v.clone(), 0.0), Some(0.1));
        assert_eq!(quantile(v.clone(), 0.25), Some(0.3));
        assert_eq!(quantile(v.clone(), 0.5), Some(0.5));
        assert_eq!(quantile(v.clone(), 1.0), Some(0.9));
        assert_eq!(quantile(v, 2.0), Some(0.9));
        assert_eq!(quantile(Vec::new(), 0.5), None);
    }
}
