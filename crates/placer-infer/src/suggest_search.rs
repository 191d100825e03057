//! Search at suggestion time: the bootstrap's own proposal machinery
//! ([`crate::search`]) run on the user's room, where no answer is known.
//!
//! The greedy program's single-orientation modes and the candidates made
//! from generator samples and relaxations are judged by the classifier. Per
//! orientation a greedy mode the classifier accepts is kept as it is; one it
//! rejects, or a missing one, gives way to the best-scoring accepted
//! candidate. A greedy mode is judged on its whole mask; a candidate that
//! grows an accepted greedy mode on the cells it adds, as in training (the
//! rule and the choice: [`crate::accept`]).

use placer_data::{DataError, PredictTask, Predictor};
use placer_dsl::{Mask, Program};
use placer_model::{DecodeMode, SceneInput};
use placer_scene::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::InferError;
use crate::accept::{AcceptRule, Origin, choose};
use crate::encode::scene_input;
use crate::judge::Judge;
use crate::predictor::{ModelPredictor, run_programs};
use crate::search::{
    Candidate, SearchConfig, cell_placement, mean_scores, modes, propose, split_candidates,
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

    /// The rule its candidates are judged by.
    fn rule(&self) -> AcceptRule {
        AcceptRule {
            samples: self.score_samples,
            threshold: self.threshold,
            added_area_only: true,
            relative_margin: None,
            substituted_threshold: None,
            new_orientation_threshold: None,
        }
    }
}

/// The model's greedy program, refined by search with its judge.
pub struct SearchPredictor<'a> {
    pub model: ModelPredictor<'a>,
    pub judge: &'a Judge,
    pub search: SuggestSearch,
}

/// One task's candidates: the greedy modes first.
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
                let mut greedy = modes(&mut ex, base, Origin::Greedy);
                let mut fresh =
                    split_candidates(&mut ex, &proposals, &config, Origin::Proposed, None);
                fresh.retain(|c| !greedy.iter().any(|k| k.program == c.program));
                greedy.extend(fresh);
                TaskCandidates {
                    greedy: Some(base.clone()),
                    candidates: greedy,
                }
            })
            .collect();
        let scores = self.score(tasks, &per_task).map_err(data_error)?;
        Ok(per_task
            .iter()
            .zip(&scores)
            .map(|(tc, s)| {
                choose(
                    &tc.candidates,
                    s,
                    &self.search.rule(),
                    self.search.max_leaves,
                )
                .or_else(|| tc.greedy.clone())
            })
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

    /// Each candidate's mean classifier score over the placements the rule
    /// draws for it: the greedy modes first, then the proposals, judged on
    /// what they add to an accepted greedy mode of their orientation.
    fn score(
        &self,
        tasks: &[PredictTask],
        per_task: &[TaskCandidates],
    ) -> Result<Vec<Vec<f32>>, InferError> {
        let rule = self.search.rule();
        let mut scores: Vec<Vec<f32>> = per_task
            .iter()
            .map(|tc| vec![0.0; tc.candidates.len()])
            .collect();
        let none = vec![Vec::new(); per_task.len()];
        self.score_of(tasks, per_task, Origin::Greedy, &none, &mut scores)?;
        let accepted_greedy: Vec<Vec<&Candidate>> = per_task
            .iter()
            .zip(&scores)
            .map(|(tc, s)| {
                tc.candidates
                    .iter()
                    .zip(s)
                    .filter(|(c, s)| c.origin == Origin::Greedy && rule.accepts(c, **s, None))
                    .map(|(c, _)| c)
                    .collect()
            })
            .collect();
        self.score_of(
            tasks,
            per_task,
            Origin::Proposed,
            &accepted_greedy,
            &mut scores,
        )?;
        Ok(scores)
    }

    /// Scores the candidates of `origin` into `scores`, `bases` being each
    /// task's modes they may grow; each task draws from its own fork.
    fn score_of(
        &self,
        tasks: &[PredictTask],
        per_task: &[TaskCandidates],
        origin: Origin,
        bases: &[Vec<&Candidate>],
        scores: &mut [Vec<f32>],
    ) -> Result<(), InferError> {
        let rule = self.search.rule();
        let groups: Vec<Vec<SceneInput>> = tasks
            .par_iter()
            .zip(per_task)
            .zip(bases)
            .enumerate()
            .flat_map_iter(|(i, ((t, tc), bases))| {
                let mut rng = Rng::new(self.search.seed ^ 0x5c0e).fork(i as u64);
                tc.candidates
                    .iter()
                    .map(|c| {
                        if c.origin != origin {
                            return Vec::new();
                        }
                        rule.placements(c, bases, &mut rng)
                            .into_iter()
                            .map(|(k, ci, cj)| {
                                let at = cell_placement(t.ctx, k, ci, cj);
                                scene_input(t.scene, self.model.vocab, t.query, Some(at))
                            })
                            .collect()
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        let mut means = mean_scores(self.judge, groups)?.into_iter();
        for (tc, s) in per_task.iter().zip(scores) {
            for ((c, s), mean) in tc.candidates.iter().zip(s).zip(means.by_ref()) {
                if c.origin == origin {
                    *s = mean;
                }
            }
        }
        Ok(())
    }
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
