//! Iteration 0: naive programs for every pair, the classifier (or several
//! averaged, [`placer_infer::judge`]; trained once, on the run's train
//! scenes, judged on the held-out ones) and the generator trained from
//! scratch on the naive programs, with early stopping on the held-out
//! scenes.

use std::time::Instant;

use placer_data::{ExtractConfig, naive_program, training_pairs};
use placer_dsl::{ExecContext, Program};
use placer_infer::encode::scene_input;
use placer_infer::judge::Judge;
use placer_infer::search::SearchCounts;
use placer_model::{Classifier, Generator, ProgramTarget, SceneInput, TrainData};
use rayon::prelude::*;

use super::config::{judge_seed, train_config};
use super::report::{IterationRecord, Phase, Progress, Seconds, record_line, say};
use super::{EvalSets, Run};
use crate::TrainError;
use crate::classifier_data::{ClassifierDataConfig, classifier_samples, roc_auc};

/// Runs iteration 0; returns every pair's naive program and the record.
/// The trained generator is left in `run.dir.work_generator()`, the
/// classifier in `run.dir.classifier()` (and further judges in
/// `judges/N/`).
pub(super) fn iteration_zero(
    run: &Run,
    sets: &EvalSets,
    iterations: usize,
    progress: Progress,
) -> Result<(Vec<Option<Program>>, IterationRecord), TrainError> {
    let config = run.config;
    let start = Instant::now();
    let extract: ExtractConfig = config.extract.into();
    let programs: Vec<Option<Program>> = run
        .pairs
        .par_iter()
        .zip(&run.contexts)
        .map(|(p, ctx)| {
            Some(
                naive_program(
                    ctx.as_ref()?,
                    &p.partial,
                    p.original,
                    &extract,
                    &run.vocab.grammar,
                )?
                .program,
            )
        })
        .collect();
    say(
        progress,
        &format!(
            "naive extraction: {} of {} pairs have a program",
            programs.iter().filter(|p| p.is_some()).count(),
            programs.len()
        ),
    );
    let (accuracy, auc) = train_the_classifier(run, iterations, progress)?;
    let t = Instant::now();
    let data = run.generator_data(&programs);
    let val_data = generator_val_data(run);
    // With --resume this training continues from its last finished epoch.
    let work = run.dir.work_generator();
    std::fs::create_dir_all(&work).map_err(placer_scene::io_at(&work))?;
    let phase = Phase {
        what: "generator",
        name: "iteration 0: generator".into(),
        iteration: 0,
        iterations,
        phase: 1,
        phases: 2,
        first_epoch: 1,
        epochs: config.generator_epochs,
    };
    let (generator, history) = Generator::train(
        &config.generator,
        &train_config(config, config.generator_epochs, config.generator_batch)
            .with_patience(config.generator_patience),
        TrainData {
            train: &data,
            val: &val_data,
            checkpoint: Some(&work),
            resume: true,
        },
        &mut phase.watch(progress),
    )?;
    if history.len() < config.generator_epochs
        && let Some(best) = placer_model::best_epoch(&history)
    {
        say(
            progress,
            &format!(
                "generator: stopped after epoch {}, keeping epoch {} (val loss {:.4})",
                history.len(),
                best.0,
                best.1
            ),
        );
    }
    say(
        progress,
        &format!("generator: {} parameters", generator.num_params()),
    );
    let finetune = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let e = run.evaluate(&generator, sets, &programs)?;
    let record = IterationRecord {
        iteration: 0,
        val: e.val,
        val_joined: e.val_joined,
        loo_hit: e.loo.as_ref().map(|l| l.hit),
        loo_area: e.loo.as_ref().map(|l| l.area_fraction),
        probe: e.probe,
        programs_changed: 0,
        mean_mask_cells: run.mean_cells(&programs),
        candidates: SearchCounts::default(),
        seconds: Seconds {
            finetune,
            search: 0.0,
            score: 0.0,
            eval: t.elapsed().as_secs_f64(),
            total: start.elapsed().as_secs_f64(),
        },
        classifier_accuracy: Some(accuracy),
        classifier_auc: Some(auc),
    };
    say(progress, &record_line(&record));
    Ok((programs, record))
}

/// Trains the classifier into `run.dir.classifier()`, and the run's
/// further judges into `judges/N/` (each resuming there with --resume),
/// and returns the held-out accuracy and ROC-AUC of their mean.
fn train_the_classifier(
    run: &Run,
    iterations: usize,
    progress: Progress,
) -> Result<(f64, f64), TrainError> {
    let config = run.config;
    let extract: ExtractConfig = config.extract.into();
    let t = Instant::now();
    // Only the scenes of this run's pairs: a --train-fraction run sees that
    // fraction of the data, for the classifier too.
    let used: std::collections::BTreeSet<usize> = run.pairs.iter().map(|p| p.scene).collect();
    let scenes: Vec<placer_scene::Scene> = used
        .into_iter()
        .map(|i| run.split.train[i].clone())
        .collect();
    let val_scenes = run.validation_scenes();
    // The held-out set stays the same size whatever the run draws for
    // training, so its figures compare across runs.
    let held_out = ClassifierDataConfig {
        samples_per_scene: ClassifierDataConfig::default().samples_per_scene,
        ..config.classifier_data
    };
    let val = classifier_samples(
        val_scenes,
        &run.vocab,
        extract.validity,
        extract.resolution,
        &held_out,
        config.seed ^ 1,
    );
    let count = config.judges + 1;
    let mut classifiers = (0..count)
        .map(|i| train_one_classifier(run, i, &scenes, &val, iterations, progress))
        .collect::<Result<Vec<_>, _>>()?;
    let first = classifiers.remove(0);
    let judge = Judge::with(first, classifiers);
    let inputs: Vec<SceneInput> = val.iter().map(|v| v.0.clone()).collect();
    let labels: Vec<bool> = val.iter().map(|v| v.1).collect();
    let probs = judge.score(&inputs)?;
    let accuracy = probs
        .iter()
        .zip(&labels)
        .filter(|(p, l)| (**p >= 0.5) == **l)
        .count() as f64
        / labels.len().max(1) as f64;
    let auc = roc_auc(&probs, &labels);
    say(
        progress,
        &format!(
            "classifier{} held-out accuracy {accuracy:.3}, ROC-AUC {auc:.3} ({:.0} s)",
            if count > 1 { "s' mean" } else { "" },
            t.elapsed().as_secs_f64()
        ),
    );
    Ok((accuracy, auc))
}

/// Trains classifier `i` of the run's (0: `classifier/`, then
/// `judges/i/`) from its own seed on samples of `scenes`.
fn train_one_classifier(
    run: &Run,
    i: usize,
    scenes: &[placer_scene::Scene],
    val: &[(SceneInput, bool)],
    iterations: usize,
    progress: Progress,
) -> Result<Classifier, TrainError> {
    let config = run.config;
    let extract: ExtractConfig = config.extract.into();
    let count = config.judges + 1;
    let seed = judge_seed(config.seed, i);
    let train = classifier_samples(
        scenes,
        &run.vocab,
        extract.validity,
        extract.resolution,
        &config.classifier_data,
        seed,
    );
    let name = format!("classifier{}", ordinal(i, count));
    say(
        progress,
        &format!(
            "{name}: {} training samples, {} held out",
            train.len(),
            val.len()
        ),
    );
    let phase = Phase {
        what: "classifier",
        name: format!("iteration 0: {name}"),
        iteration: 0,
        iterations,
        phase: 0,
        phases: 2,
        first_epoch: 1,
        epochs: config.classifier_epochs,
    };
    let dir = match i {
        0 => run.dir.classifier(),
        _ => run.dir.judge(i),
    };
    let train_config =
        train_config(config, config.classifier_epochs, config.classifier_batch).with_seed(seed);
    let (classifier, _) = Classifier::train(
        &config.classifier,
        &train_config,
        TrainData {
            train: &train,
            val,
            checkpoint: Some(&dir),
            resume: true,
        },
        &mut phase.watch(progress),
    )?;
    Ok(classifier)
}

/// " 2 of 3" for the second of three classifiers; nothing for one alone.
fn ordinal(i: usize, count: usize) -> String {
    if count > 1 {
        format!(" {} of {count}", i + 1)
    } else {
        String::new()
    }
}

/// Naive programs of (up to 512) pairs of the validation scenes, for the
/// generator's per-epoch validation figure.
fn generator_val_data(run: &Run) -> Vec<(SceneInput, ProgramTarget)> {
    let extract: ExtractConfig = run.config.extract.into();
    let pairs = training_pairs(run.validation_scenes(), 1.0, 0);
    pairs
        .par_iter()
        .take(512)
        .filter_map(|p| {
            let ctx = ExecContext::new(
                &p.partial,
                &run.dataset.categories,
                &p.query,
                extract.resolution,
                extract.validity,
            )
            .ok()?;
            let e = naive_program(&ctx, &p.partial, p.original, &extract, &run.vocab.grammar)?;
            Some((
                scene_input(&p.partial, &run.vocab, &p.query, None),
                run.target(&e.program, &p.partial),
            ))
        })
        .collect()
}
