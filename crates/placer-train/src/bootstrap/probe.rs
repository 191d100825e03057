//! The loop measured on the rooms it trains on (`--probe`: exhaustive pairs
//! of train rooms, world-v1's `pairs/train-probe`). A probe pair whose
//! partial scene is one of the run's training pairs is scored after every
//! iteration twice: the loop's current target for that pair (what it
//! teaches), and the generator's own program (what it learned). The first
//! bounds the second; their gap is how much the generator fails to imitate.
//! A run with templates scores both again joined with them, as its model
//! answers.

use std::collections::{BTreeMap, HashMap};

use placer_data::{EvalPair, EvalTable, Scores, eval_contexts, eval_tasks};
use placer_dsl::{ExecContext, Program};
use placer_model::Generator;
use serde::{Deserialize, Serialize};

use super::Run;
use crate::TrainError;
use crate::offline::{joined_target, targets_table};
use rayon::prelude::*;

/// The probe pairs found among a run's training pairs.
pub(super) struct Probe {
    pairs: Vec<EvalPair>,
    contexts: Vec<ExecContext>,
    /// Each probe pair's index among the run's training pairs.
    index: Vec<usize>,
}

/// What `metrics.jsonl` records of the probe after an iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProbeRecord {
    /// Probe pairs found among the run's training pairs.
    pub pairs: usize,
    /// The loop's targets of those pairs.
    pub targets: Scores,
    /// The generator's greedy programs on them.
    pub model: Scores,
    /// Per query category: `[targets F1, model F1]`.
    pub f1_by_category: BTreeMap<String, [f64; 2]>,
    /// Per room type: `[targets F1, model F1]`; absent in older records.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub f1_by_room_type: BTreeMap<String, [f64; 2]>,
    /// The same with targets and answers joined with the run's templates
    /// (`--templates`), as its model answers; absent without them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joined: Option<Box<ProbeRecord>>,
}

impl Probe {
    /// The pairs of `probe` whose scene and query are a training pair of
    /// `run` (the same scene id, the same number of objects placed before
    /// it, the same category); an error when none is.
    pub(super) fn new(run: &Run, probe: &[EvalPair]) -> Result<Probe, TrainError> {
        let of: HashMap<(&str, usize), usize> = run
            .pairs
            .iter()
            .enumerate()
            .map(|(i, p)| ((run.split.train[p.scene].id.as_str(), p.object), i))
            .collect();
        let (mut pairs, mut index) = (Vec::new(), Vec::new());
        for p in probe {
            let key = (p.pair.scene.id.as_str(), p.pair.scene.objects.len());
            if let Some(&i) = of.get(&key)
                && run.pairs[i].query.category == p.pair.query.category
                && run.contexts[i].is_some()
            {
                pairs.push(p.clone());
                index.push(i);
            }
        }
        if pairs.is_empty() {
            return Err(TrainError::Config(format!(
                "--probe: none of its {} pairs is a training pair of this run (pairs of train rooms, placed in scene order)",
                probe.len()
            )));
        }
        let validity = placer_data::ExtractConfig::from(run.config.extract).validity;
        let contexts = eval_contexts(&pairs, &run.dataset.categories, validity)?;
        Ok(Probe {
            pairs,
            contexts,
            index,
        })
    }

    /// The probe's figures for the run's current `programs` and `generator`;
    /// with the run's templates, the same joined with them too.
    pub(super) fn record(
        &self,
        run: &Run,
        generator: &Generator,
        programs: &[Option<Program>],
    ) -> Result<ProbeRecord, TrainError> {
        let tolerance = run.config.eval_tolerance;
        let current: Vec<Option<Program>> =
            self.index.iter().map(|&i| programs[i].clone()).collect();
        let (model, joined_model) = run.answered(generator, &self.pairs, &self.contexts)?;
        let targets = targets_table(&self.pairs, &self.contexts, &current, tolerance);
        let mut record = self.figures(&targets, &model);
        if let (Some(templates), Some(joined_model)) = (&run.templates, joined_model) {
            let extract = run.config.extract.into();
            let tasks = eval_tasks(&self.pairs, &self.contexts, &run.dataset.categories);
            let joined: Vec<Option<Program>> = (tasks.par_iter().zip(&current))
                .map(|(t, p)| p.as_ref().map(|p| joined_target(templates, t, p, &extract)))
                .collect();
            let joined = targets_table(&self.pairs, &self.contexts, &joined, tolerance);
            record.joined = Some(Box::new(self.figures(&joined, &joined_model)));
        }
        Ok(record)
    }

    /// The record of the probe's `targets` and `model` answers, scored.
    fn figures(&self, targets: &EvalTable, model: &EvalTable) -> ProbeRecord {
        let by = |t: &EvalTable, m: &EvalTable, key: fn(&EvalTable) -> Vec<(String, f64)>| {
            let model: HashMap<String, f64> = key(m).into_iter().collect();
            (key(t).into_iter())
                .map(|(k, f1)| {
                    let m = model.get(&k).copied().unwrap_or(0.0);
                    (k, [f1, m])
                })
                .collect::<BTreeMap<String, [f64; 2]>>()
        };
        let f1_by_category = by(targets, model, |t| {
            (t.per_category.iter())
                .map(|r| (r.category.clone(), r.scores.f1))
                .collect()
        });
        let f1_by_room_type = by(targets, model, |t| {
            (t.rows.iter())
                .filter(|r| r.room_type != "all")
                .map(|r| (r.room_type.clone(), r.scores.f1))
                .collect()
        });
        ProbeRecord {
            pairs: self.pairs.len(),
            targets: targets.all().scores,
            model: model.all().scores,
            f1_by_category,
            f1_by_room_type,
            joined: None,
        }
    }
}
