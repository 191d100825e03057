//! One self-training iteration after the first, as named phases:
//! choose pairs → search them ([`super::step`]) → fine-tune → evaluate.

use std::time::Instant;

use placer_dsl::Program;
use placer_infer::judge::Judge;
use placer_model::{Generator, TrainData};
use placer_scene::Rng;

use super::config::train_config;
use super::report::{IterationRecord, Phase, Progress, Seconds, progress_bar, say};
use super::step::SearchStep;
use super::{EvalSets, Run};
use crate::TrainError;

/// Which iteration runs.
pub(super) struct Step {
    /// This iteration (1-based: iteration 0 is [`super::zero`]).
    pub iteration: usize,
    /// The last iteration of the run.
    pub iterations: usize,
    /// The generator's total epoch count after this iteration's fine-tune.
    pub generator_epochs: usize,
}

/// Runs one iteration: updates `programs` and fine-tunes the generator in
/// `run.dir.work_generator()`, which must hold the generator of the last
/// finished iteration.
pub(super) fn run_iteration(
    run: &Run,
    judge: &Judge,
    programs: &mut [Option<Program>],
    step: Step,
    sets: &EvalSets,
    progress: Progress,
) -> Result<IterationRecord, TrainError> {
    let Step {
        iteration,
        iterations,
        generator_epochs,
    } = step;
    let start = Instant::now();
    let config = run.config;
    let mut seconds = Seconds::default();
    let generator = Generator::load(run.dir.work_generator())?;
    let rng = Rng::new(config.seed ^ (iteration as u64).wrapping_mul(0x9E37_79B9));
    let chosen = choose_pairs(run, programs, &rng);
    say(
        progress,
        &format!(
            "{} iteration {iteration}/{iterations}: searching {} pairs",
            progress_bar(iteration - 1, iterations),
            chosen.len()
        ),
    );
    let search = Phase {
        what: "search",
        name: format!("iteration {iteration}/{iterations}: searching"),
        iteration,
        iterations,
        phase: 0,
        phases: 2,
        first_epoch: 1,
        epochs: 1,
    };
    search.at(progress, 0, chosen.len());
    let tasks: Vec<_> = chosen.iter().map(|&i| run.task(i)).collect();
    let current: Vec<&Program> = chosen
        .iter()
        .map(|&i| programs[i].as_ref().expect("chosen pairs have programs"))
        .collect();
    let searched = SearchStep {
        config,
        vocab: &run.vocab,
        generator: &generator,
        judge,
        templates: run.templates.as_ref(),
        iteration,
        rng: &rng,
    }
    .run(&tasks, &chosen, &current)?;
    seconds.search = searched.seconds.0;
    seconds.score = searched.seconds.1;
    let counts = searched.counts;
    let mut changed = 0;
    for (&i, new) in chosen.iter().zip(searched.programs) {
        if programs[i].as_ref() != Some(&new) {
            changed += 1;
            programs[i] = Some(new);
        }
    }
    search.at(progress, chosen.len(), chosen.len());
    say(
        progress,
        &format!(
            "iteration {iteration}: {} proposed, {} candidates, {} accepted{}, {changed} programs changed",
            counts.proposed,
            counts.kept,
            counts.accepted,
            counts
                .threshold
                .map_or_else(String::new, |t| format!(" at threshold {t:.3}"))
        ),
    );
    let t = Instant::now();
    let data = run.generator_data(programs);
    let finetune = Phase {
        what: "generator",
        name: format!("iteration {iteration}/{iterations}: fine-tuning"),
        iteration,
        iterations,
        phase: 1,
        phases: 2,
        first_epoch: generator_epochs + 1 - config.finetune_epochs.min(generator_epochs),
        epochs: config.finetune_epochs,
    };
    let (generator, _) = Generator::train(
        &config.generator,
        &train_config(config, generator_epochs, config.generator_batch),
        TrainData {
            train: &data,
            val: &[],
            checkpoint: Some(&run.dir.work_generator()),
            resume: true,
        },
        &mut finetune.watch(progress),
    )?;
    seconds.finetune = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let e = run.evaluate(&generator, sets, programs)?;
    seconds.eval = t.elapsed().as_secs_f64();
    seconds.total = start.elapsed().as_secs_f64();
    Ok(IterationRecord {
        iteration,
        val: e.val,
        val_joined: e.val_joined,
        loo_hit: e.loo.as_ref().map(|l| l.hit),
        loo_area: e.loo.as_ref().map(|l| l.area_fraction),
        probe: e.probe,
        programs_changed: changed,
        mean_mask_cells: run.mean_cells(programs),
        candidates: counts,
        seconds,
        classifier_accuracy: None,
        classifier_auc: None,
    })
}

/// The pairs searched this iteration: a seeded `searched_fraction` of those
/// with a program and a context, in pair order.
fn choose_pairs(run: &Run, programs: &[Option<Program>], rng: &Rng) -> Vec<usize> {
    let mut chosen: Vec<usize> = (0..run.pairs.len())
        .filter(|&i| programs[i].is_some() && run.contexts[i].is_some())
        .collect();
    rng.fork(0).shuffle(&mut chosen);
    chosen.truncate(((chosen.len() as f64) * run.config.searched_fraction).ceil() as usize);
    chosen.sort_unstable();
    chosen
}
