//! Self-training measured offline: the targets that search steps make from
//! each evaluation pair's naive program (extracted from its `original`
//! placement, as iteration 0 does for a training pair), scored against the
//! pair's exhaustive mask. A change to the search, its accept rule or the
//! classifier is judged on these figures in seconds; a full retrain only
//! confirms it.

use placer_data::{
    EvalPair, EvalTable, ExtractConfig, PairScores, PredictTask, eval_contexts, eval_tasks,
    mask_hits, naive_program, score,
};
use placer_dsl::{ExecContext, Mask, Program};
use placer_infer::model::{TrainedModel, join_answer};
use placer_infer::search::SearchCounts;
use placer_infer::templates::Templates;
use placer_scene::Rng;
use rayon::prelude::*;

use crate::TrainError;
use crate::bootstrap::BootstrapConfig;
use crate::bootstrap::step::SearchStep;

mod audit;
pub use audit::{CellAudit, audit};

/// The targets after each step (step 0: the naive programs).
#[derive(Debug, serde::Serialize)]
pub struct TargetStep {
    pub step: usize,
    /// Pairs whose program this step changed (0 at step 0).
    pub changed: usize,
    pub candidates: SearchCounts,
    pub table: EvalTable,
    /// The targets joined with the model's counted templates as its answers
    /// are ([`joined_target`]), when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joined: Option<EvalTable>,
    /// The classifier on the cells this step judged (none at step 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub classifier: Option<CellAudit>,
    /// Each pair's target after this step, in input order (its scores are
    /// `table.per_pair`).
    #[serde(skip)]
    pub programs: Vec<Option<Program>>,
}

/// Runs `steps` search steps with `model`'s generator and classifier over
/// `pairs`, from their naive programs; `config` gives the extraction, the
/// search and the seed. A pair without a naive program keeps an empty
/// target (it scores 0, as a training pair without one teaches nothing).
/// With `join`, each step's targets are also scored joined with the
/// model's templates.
pub fn target_steps(
    pairs: &[EvalPair],
    model: &TrainedModel,
    config: &BootstrapConfig,
    steps: usize,
    tolerance: f64,
    join: bool,
) -> Result<Vec<TargetStep>, TrainError> {
    let join = join.then_some("--join-templates");
    let templates = model_templates(model, join, "join the targets with")?;
    let held_to = model_templates(
        model,
        config.search.template_setting(),
        "judge proposals by",
    )?;
    let judge = model.judge.as_ref().ok_or_else(|| {
        TrainError::Config("the model has no classifier/, which search needs".into())
    })?;
    let extract: ExtractConfig = config.extract.into();
    let categories = &model.vocab.table;
    let contexts = eval_contexts(pairs, categories, extract.validity)?;
    let tasks = eval_tasks(pairs, &contexts, categories);
    let mut programs: Vec<Option<Program>> = tasks
        .par_iter()
        .map(|t| {
            naive_program(t.ctx, t.scene, t.original, &extract, &model.vocab.grammar)
                .map(|e| e.program)
        })
        .collect();
    let table = |programs: &[Option<Program>]| targets_table(pairs, &contexts, programs, tolerance);
    let joined = |programs: &[Option<Program>]| {
        templates.map(|t| {
            let joined: Vec<Option<Program>> = (tasks.par_iter().zip(programs))
                .map(|(task, p)| p.as_ref().map(|p| joined_target(t, task, p, &extract)))
                .collect();
            table(&joined)
        })
    };
    let mut out = vec![TargetStep {
        step: 0,
        changed: 0,
        candidates: SearchCounts::default(),
        table: table(&programs),
        joined: joined(&programs),
        classifier: None,
        programs: programs.clone(),
    }];
    for step in 1..=steps {
        let ids: Vec<usize> = (0..pairs.len())
            .filter(|&i| programs[i].is_some())
            .collect();
        let chosen: Vec<PredictTask> = ids.iter().map(|&i| tasks[i]).collect();
        let current: Vec<&Program> = ids.iter().filter_map(|&i| programs[i].as_ref()).collect();
        // Seeded as a bootstrap iteration of the same number is.
        let rng = Rng::new(config.seed ^ (step as u64).wrapping_mul(0x9E37_79B9));
        let searched = SearchStep {
            config,
            vocab: &model.vocab,
            generator: &model.generator,
            judge,
            templates: held_to,
            iteration: step,
            rng: &rng,
        }
        .run(&chosen, &ids, &current)?;
        let classifier = Some(audit(pairs, &ids, &searched.judged));
        let mut changed = 0;
        for (&i, new) in ids.iter().zip(searched.programs) {
            if programs[i].as_ref() != Some(&new) {
                changed += 1;
                programs[i] = Some(new);
            }
        }
        out.push(TargetStep {
            step,
            changed,
            candidates: searched.counts,
            table: table(&programs),
            joined: joined(&programs),
            classifier,
            programs: programs.clone(),
        });
    }
    Ok(out)
}

/// The model folder's templates where a setting wants them (`wanted_by`,
/// to `purpose`); an error naming the setting where it has none.
fn model_templates<'m>(
    model: &'m TrainedModel,
    wanted_by: Option<&str>,
    purpose: &str,
) -> Result<Option<&'m Templates>, TrainError> {
    match (wanted_by, &model.templates) {
        (None, _) => Ok(None),
        (Some(_), Some(t)) => Ok(Some(t)),
        (Some(what), None) => Err(TrainError::Config(format!(
            "{what}: the model folder has no templates.json to {purpose}"
        ))),
    }
}

/// `program` joined as a model's answer is
/// ([`placer_infer::model::join_answer`]), where the joined program still
/// holds the pair's original placement (as its naive program does); else
/// `program` itself. An answer that leaves out the one placement known to
/// be right is no target.
pub fn joined_target(
    templates: &Templates,
    task: &PredictTask,
    program: &Program,
    extract: &ExtractConfig,
) -> Program {
    let Some(joined) = join_answer(Some(templates), task, Some(program.clone())) else {
        return program.clone();
    };
    let mask = task.ctx.executor().run(&joined);
    let k = Some(task.original.orientation());
    let grid = task.ctx.grid();
    if mask_hits(
        &mask,
        grid,
        task.original.position,
        extract.hit_tolerance,
        k,
    ) {
        joined
    } else {
        program.clone()
    }
}

/// `programs` (one per pair; `None` predicts nothing) scored against the
/// pairs' masks, executed in `contexts`.
pub fn targets_table(
    pairs: &[EvalPair],
    contexts: &[ExecContext],
    programs: &[Option<Program>],
    tolerance: f64,
) -> EvalTable {
    let per_pair: Vec<PairScores> = (pairs, contexts, programs)
        .into_par_iter()
        .map(|(p, ctx, program)| {
            let grid = ctx.grid();
            let mask = match program {
                Some(program) => ctx.executor().run(program),
                None => Mask::empty(grid.width, grid.height),
            };
            PairScores {
                id: p.pair.id.clone(),
                room_type: p.pair.scene.room_type.clone(),
                category: p.pair.query.category.clone(),
                scores: score(&mask, &p.truth, grid, &p.pair.original, tolerance),
            }
        })
        .collect();
    EvalTable::from_scores("targets", tolerance, per_pair)
}
