//! Search at suggestion time: the bootstrap's own proposal machinery
//! ([`crate::search`]) run on the user's room, where no answer is known.
//!
//! The greedy program's single-orientation modes and the candidates made
//! from generator samples and relaxations are judged by the classifier. Per
//! orientation a greedy mode the classifier accepts is kept as it is; one it
//! rejects, or a missing one, gives way to the best-scoring accepted
//! candidate. A greedy mode is judged on its whole mask; a candidate that
//! grows an accepted greedy mode on the cells it adds, as in training.
//! (Keeping the largest accepted candidate, as training does, lost on dev:
//! with no answer to hold, it trades too much precision for recall.)

use std::borrow::Cow;

use placer_data::{DataError, PredictTask, Predictor};
use placer_dsl::{Mask, Program};
use placer_model::{Classifier, DecodeMode, SceneInput};
use placer_scene::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::InferError;
use crate::encode::scene_input;
use crate::predictor::{ModelPredictor, run_programs};
use crate::search::{
    AcceptRule, Candidate, SearchConfig, carried_modes, cell_placement, mean_scores, propose,
    sample_cells, split_candidates,
};

/// Every count and threshold of the search (chosen on world-v1 dev).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuggestSearch {
    /// Generator samples per task, besides the greedy program.
    pub samples: usize,
    pub temperature: f32,
    /// Random relaxations (leaf deletions) of each base program.
    pub relaxations: usize,
    /// Placements drawn from a candidate's judged cells.
    pub score_samples: usize,
    /// Mean real-probability a candidate needs to be kept.
    pub threshold: f32,
    /// Longest combined program, in leaves.
    pub max_leaves: usize,
    pub seed: u64,
}

impl Default for SuggestSearch {
    fn default() -> Self {
        SuggestSearch {
            samples: 8,
            temperature: 1.0,
            relaxations: 2,
            score_samples: 8,
            threshold: 0.5,
            max_leaves: 8,
            seed: 0,
        }
    }
}

impl SuggestSearch {
    /// The bootstrap search settings its proposal steps read.
    fn proposal_config(&self) -> SearchConfig {
        SearchConfig {
            samples: self.samples,
            temperature: self.temperature,
            relaxations: self.relaxations,
            max_leaves: self.max_leaves,
            ..SearchConfig::default()
        }
    }
}

/// The model's greedy program, refined by search with its classifier.
pub struct SearchPredictor<'a> {
    pub model: ModelPredictor<'a>,
    pub classifier: &'a Classifier,
    pub search: SuggestSearch,
}

/// One task's candidates: the greedy modes (`carried`) first.
struct TaskCandidates {
    greedy: Option<Program>,
    candidates: Vec<Candidate>,
}

impl SearchPredictor<'_> {
    /// One program per task (`None` where the generator gave nothing
    /// executable, greedy or sampled).
    pub fn programs(&self, tasks: &[PredictTask]) -> Result<Vec<Option<Program>>, DataError> {
        let greedy = self.model.greedy_programs(tasks)?;
        let samples = self.samples(tasks)?;
        let config = self.search.proposal_config();
        let per_task: Vec<TaskCandidates> = tasks
            .par_iter()
            .zip(greedy)
            .zip(samples)
            .enumerate()
            .map(|(i, ((t, greedy), samples))| {
                let Some(base) = greedy.as_ref().or(samples.first()) else {
                    return TaskCandidates {
                        greedy,
                        candidates: Vec::new(),
                    };
                };
                let mut rng = Rng::new(self.search.seed).fork(i as u64);
                let proposals = propose(base, &samples, &mut rng, &config);
                let mut ex = t.ctx.executor();
                let mut carried = carried_modes(&mut ex, base);
                let mut fresh = split_candidates(&mut ex, &proposals, &config);
                fresh.retain(|c| !carried.iter().any(|k| k.program == c.program));
                carried.extend(fresh);
                TaskCandidates {
                    greedy: Some(base.clone()),
                    candidates: carried,
                }
            })
            .collect();
        let scores = self.score(tasks, &per_task).map_err(data_error)?;
        Ok(per_task
            .iter()
            .zip(&scores)
            .map(|(tc, s)| choose(tc, s, &self.search))
            .collect())
    }

    /// `samples` generator samples per task, decoded in one batch.
    fn samples(&self, tasks: &[PredictTask]) -> Result<Vec<Vec<Program>>, DataError> {
        let n = self.search.samples;
        let mut out: Vec<Vec<Program>> = vec![Vec::new(); tasks.len()];
        if n == 0 {
            return Ok(out);
        }
        let repeated: Vec<PredictTask> = tasks
            .iter()
            .flat_map(|t| std::iter::repeat_n(*t, n))
            .collect();
        let mode = DecodeMode::Sample {
            temperature: self.search.temperature,
            seed: self.search.seed,
        };
        let decoded = self.model.programs(&repeated, mode)?;
        for (o, chunk) in out.iter_mut().zip(decoded.chunks(n)) {
            o.extend(chunk.iter().flatten().cloned());
        }
        Ok(out)
    }

    /// Each candidate's mean classifier score: greedy modes on their whole
    /// mask first, then the others on the cells they add to an accepted
    /// greedy mode of their orientation (their whole mask when there is
    /// none).
    fn score(
        &self,
        tasks: &[PredictTask],
        per_task: &[TaskCandidates],
    ) -> Result<Vec<Vec<f32>>, InferError> {
        let n = self.search.score_samples;
        let rule = AcceptRule {
            samples: n,
            threshold: self.search.threshold,
            added_area_only: true,
            relative_margin: None,
        };
        let inputs = |pick: &(
                           dyn for<'c> Fn(usize, &'c Candidate) -> Option<Cow<'c, Mask>> + Sync
                       )|
         -> Vec<Vec<SceneInput>> {
            tasks
                .par_iter()
                .zip(per_task)
                .enumerate()
                .flat_map_iter(|(i, (t, tc))| {
                    let mut rng = Rng::new(self.search.seed ^ 0x5c0e).fork(i as u64);
                    tc.candidates
                        .iter()
                        .map(|c| {
                            let Some(cells) = pick(i, c) else {
                                return Vec::new();
                            };
                            sample_cells(&cells, n, &mut rng)
                                .into_iter()
                                .map(|(k, ci, cj)| {
                                    let at = cell_placement(t.ctx, k, ci, cj);
                                    scene_input(t.scene, self.model.vocab, t.query, Some(at))
                                })
                                .collect()
                        })
                        .collect::<Vec<_>>()
                })
                .collect()
        };
        let flat_index: Vec<(usize, usize)> = per_task
            .iter()
            .enumerate()
            .flat_map(|(i, tc)| (0..tc.candidates.len()).map(move |j| (i, j)))
            .collect();
        let mut scores: Vec<Vec<f32>> = per_task
            .iter()
            .map(|tc| vec![0.0; tc.candidates.len()])
            .collect();
        let greedy_scores = mean_scores(
            self.classifier,
            inputs(&|_, c| c.carried.then_some(Cow::Borrowed(&c.mask))),
        )?;
        for (&(i, j), s) in flat_index.iter().zip(&greedy_scores) {
            if per_task[i].candidates[j].carried {
                scores[i][j] = *s;
            }
        }
        let accepted_greedy: Vec<Vec<&Candidate>> = per_task
            .iter()
            .zip(&scores)
            .map(|(tc, s)| {
                tc.candidates
                    .iter()
                    .zip(s)
                    .filter(|(c, s)| c.carried && **s >= self.search.threshold)
                    .map(|(c, _)| c)
                    .collect()
            })
            .collect();
        let other_scores = mean_scores(
            self.classifier,
            inputs(&|i, c| {
                (!c.carried).then(|| Cow::Owned(rule.judged_cells(c, &accepted_greedy[i])))
            }),
        )?;
        for (&(i, j), s) in flat_index.iter().zip(&other_scores) {
            if !per_task[i].candidates[j].carried {
                scores[i][j] = *s;
            }
        }
        Ok(scores)
    }
}

/// Per orientation: the greedy mode when the classifier accepts it, else
/// the best-scoring accepted candidate (none when nothing is accepted); the
/// picks or-ed, largest first, within `max_leaves`. The greedy program when
/// nothing is picked.
fn choose(tc: &TaskCandidates, scores: &[f32], search: &SuggestSearch) -> Option<Program> {
    let t = search.threshold;
    let mut picks: Vec<&Candidate> = (0..4)
        .filter_map(|k| {
            let of_k = || {
                tc.candidates
                    .iter()
                    .zip(scores)
                    .filter(move |(c, _)| c.orientation == k)
            };
            match of_k().find(|(c, _)| c.carried) {
                Some((c, s)) if *s >= t => Some(c),
                _ => of_k()
                    .filter(|(_, s)| **s >= t)
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map(|(c, _)| c),
            }
        })
        .collect();
    picks.sort_by_key(|c| std::cmp::Reverse(c.cells));
    let mut program: Option<Program> = None;
    let mut leaves = 0;
    for c in picks {
        if leaves + c.program.num_leaves() > search.max_leaves {
            continue;
        }
        leaves += c.program.num_leaves();
        program = Some(match program {
            None => c.program.clone(),
            Some(p) => Program::or(p, c.program.clone()),
        });
    }
    program.or_else(|| tc.greedy.clone())
}

fn data_error(e: InferError) -> DataError {
    DataError::Other(e.to_string())
}

impl Predictor for SearchPredictor<'_> {
    fn name(&self) -> &str {
        "model+search"
    }

    fn predict(&self, task: &PredictTask) -> Result<Mask, DataError> {
        Ok(self.predict_batch(std::slice::from_ref(task))?.remove(0))
    }

    fn predict_batch(&self, tasks: &[PredictTask]) -> Result<Vec<Mask>, DataError> {
        Ok(run_programs(tasks, self.programs(tasks)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use placer_dsl::parse_program;

    fn candidate(program: &str, orientation: usize, cells: usize, carried: bool) -> Candidate {
        Candidate {
            program: parse_program(program).unwrap(),
            orientation,
            mask: Mask::empty(4, 4),
            cells,
            carried,
        }
    }

    fn chosen(candidates: Vec<Candidate>, scores: &[f32]) -> Option<String> {
        let tc = TaskCandidates {
            greedy: Some(parse_program("attach(wall0,up)").unwrap()),
            candidates,
        };
        choose(&tc, scores, &SuggestSearch::default()).map(|p| p.to_string())
    }

    #[test]
    fn accepted_greedy_modes_stay_and_rejected_ones_give_way() {
        let c = || {
            vec![
                candidate("attach(wall0,up)", 0, 10, true),
                candidate("attach(wall1,up)", 1, 30, true),
                candidate("and(attach(wall1,up),align(wall1))", 1, 5, false),
                candidate("and(attach(wall1,up),face(wall3))", 1, 8, false),
                candidate("attach(wall2,up)", 2, 50, false),
            ]
        };
        // Greedy 0 accepted; greedy 1 rejected, replaced by its best
        // accepted candidate (not the largest); orientation 2 added.
        assert_eq!(
            chosen(c(), &[0.9, 0.2, 0.8, 0.6, 0.7]).as_deref(),
            Some("or(or(attach(wall2,up),attach(wall0,up)),and(attach(wall1,up),align(wall1)))")
        );
        // An accepted greedy mode is kept even when a candidate scores higher.
        assert_eq!(
            chosen(c(), &[0.9, 0.6, 0.95, 0.1, 0.1]).as_deref(),
            Some("or(attach(wall1,up),attach(wall0,up))")
        );
        // Nothing accepted: the greedy program as it was.
        assert_eq!(chosen(c(), &[0.1; 5]).as_deref(), Some("attach(wall0,up)"));
    }
}
