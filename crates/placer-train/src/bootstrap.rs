//! The self-training loop (paper §6): iteration 0 trains the generator on
//! naive programs (and the classifier once); each later iteration proposes
//! candidates for a fraction of the training pairs, keeps what the
//! classifier accepts, combines per orientation, and fine-tunes the
//! generator on the new programs from where it stopped.
//!
//! `DIR` (`--out`) holds: `config.json` (this run's [`BootstrapConfig`]),
//! `categories.json`, `classifier/` and `generator/` (model checkpoints of
//! the last finished iteration), `state.json` (iteration, every pair's
//! program, the records), `metrics.jsonl` (one record per iteration) and
//! `work/` (the generator while it trains). Everything is written
//! atomically, so a run killed at any point resumes from the last finished
//! iteration and ends as an uninterrupted run with the same seed would.

use std::path::{Path, PathBuf};
use std::time::Instant;

use placer_data::{
    Dataset, EvalPair, ExtractConfig, LooReport, PredictTask, Rng, Scores, TrainingPair, evaluate,
    has_major_collision, leave_one_out, naive_program, training_pairs,
};
use placer_dsl::{ExecContext, Program, parse_program};
use placer_model::{
    Classifier, ClassifierConfig, DecodeMode, EpochReport, Generator, GeneratorConfig, SceneInput,
    TrainConfig, train_classifier, train_generator,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::classifier_data::{ClassifierDataConfig, cell_placement, classifier_samples, roc_auc};
use crate::encode::{Vocabulary, program_target, scene_input};
use crate::predictor::ModelPredictor;
use crate::search::{
    Candidate, SearchConfig, SearchCounts, carried_modes, combine, propose, sample_cells,
    scored_area, split_candidates,
};
use crate::{TrainError, write_json_atomic};

/// Every count and threshold of a run (saved as `config.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BootstrapConfig {
    pub seed: u64,
    pub train_fraction: f64,
    pub extract: ExtractConfigSer,
    pub generator: GeneratorConfig,
    /// Epochs of iteration 0 (from scratch), at most.
    pub generator_epochs: usize,
    /// Iteration 0 stops after this many epochs without a lower loss on
    /// the val scenes' naive programs and keeps its best epoch (0: never).
    /// Small runs need many epochs for enough optimiser steps, and then
    /// overfit: the 5 % run's val loss is lowest near epoch 11 of 21.
    #[serde(default)]
    pub generator_patience: usize,
    /// Epochs of fine-tuning per later iteration.
    pub finetune_epochs: usize,
    pub generator_batch: usize,
    pub learning_rate: f64,
    pub classifier: ClassifierConfig,
    pub classifier_epochs: usize,
    pub classifier_batch: usize,
    pub classifier_data: ClassifierDataConfig,
    /// Fraction of training pairs searched per iteration.
    pub pairs_per_iteration: f64,
    pub search: SearchConfig,
    /// Metric tolerance of the per-iteration evaluation.
    pub eval_tolerance: f64,
    /// Train both models on a random turn or mirror of each scene, drawn
    /// afresh every epoch (`placer_model::Symmetry`); the generator then
    /// votes over the eight frames when it predicts. Programs live in their
    /// references' frames, so this is free data for a run that would
    /// otherwise see its few scenes many times over (see
    /// [`BootstrapConfig::scaled_for`]). Absent in older configs: off.
    #[serde(default)]
    pub augment: bool,
}

/// The extraction settings, in a serialisable form.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExtractConfigSer {
    pub resolution: f64,
    pub overlap_tolerance: f64,
    pub floor_tolerance: f64,
    pub hit_tolerance: f64,
    pub major_collision: f64,
}

impl From<ExtractConfigSer> for ExtractConfig {
    fn from(e: ExtractConfigSer) -> Self {
        ExtractConfig {
            resolution: e.resolution,
            validity: placer_dsl::ValidityConfig {
                overlap_tolerance: e.overlap_tolerance,
                floor_tolerance: e.floor_tolerance,
            },
            hit_tolerance: e.hit_tolerance,
            major_collision: e.major_collision,
        }
    }
}

impl BootstrapConfig {
    pub fn new(num_categories: usize, seed: u64, train_fraction: f64) -> BootstrapConfig {
        let d = ExtractConfig::default();
        BootstrapConfig {
            seed,
            train_fraction,
            extract: ExtractConfigSer {
                resolution: d.resolution,
                overlap_tolerance: d.validity.overlap_tolerance,
                floor_tolerance: d.validity.floor_tolerance,
                hit_tolerance: d.hit_tolerance,
                major_collision: d.major_collision,
            },
            generator: GeneratorConfig::new(num_categories),
            generator_epochs: 8,
            generator_patience: 3,
            finetune_epochs: 2,
            generator_batch: 64,
            learning_rate: 1e-3,
            classifier: ClassifierConfig::new(num_categories),
            classifier_epochs: 4,
            classifier_batch: 128,
            classifier_data: ClassifierDataConfig::default(),
            pairs_per_iteration: PAIRS_PER_ITERATION,
            search: SearchConfig::default(),
            eval_tolerance: 0.10,
            augment: false,
        }
    }
}

/// Optimiser steps the generator gets at least in iteration 0 and in each
/// fine-tune, and the fewest epochs. A small run (the 5 % data-sparsity
/// run: 874 pairs, 14 steps an epoch) needs many epochs to see as many
/// steps as the embedded sample (2,268 pairs) in 8 + 2 epochs; a large one
/// (full world-v1, 273 steps an epoch) already has them in 5 + 1, which
/// keeps eight iterations within an hour on two cores.
pub const MIN_STEPS: (usize, usize) = (288, 72);
pub const MIN_EPOCHS: (usize, usize) = (5, 1);
/// Pairs searched per iteration: this fraction of them, but at least
/// [`MIN_SEARCHED_PAIRS`] (all of a smaller run).
pub const PAIRS_PER_ITERATION: f64 = 0.25;
pub const MIN_SEARCHED_PAIRS: usize = 500;
/// Positive classifier samples drawn at least, over all scenes. Each
/// sample is a fresh random subset of a scene with a random query, so a
/// run with few scenes draws more per scene instead of training its
/// classifier on a handful of batches (155 scenes × 4 gave the 5 % run
/// 40 optimiser steps in all and ROC-AUC 0.87).
pub const MIN_CLASSIFIER_POSITIVES: usize = 4_000;

impl BootstrapConfig {
    /// Epochs, searched fraction and classifier samples for a run of
    /// `pairs` training pairs from `scenes` scenes.
    pub fn scaled_for(mut self, pairs: usize, scenes: usize) -> BootstrapConfig {
        let steps_per_epoch = pairs.div_ceil(self.generator_batch).max(1);
        let epochs = |steps: usize, least: usize| steps.div_ceil(steps_per_epoch).max(least);
        self.generator_epochs = epochs(MIN_STEPS.0, MIN_EPOCHS.0);
        self.finetune_epochs = epochs(MIN_STEPS.1, MIN_EPOCHS.1);
        let least = MIN_SEARCHED_PAIRS.min(pairs);
        self.pairs_per_iteration = if ((pairs as f64 * PAIRS_PER_ITERATION).ceil() as usize) < least
        {
            least as f64 / pairs as f64
        } else {
            PAIRS_PER_ITERATION
        };
        // A run that must pass over its pairs more than the fewest epochs to
        // get its steps trains on symmetries: measured on world-v1 val, they
        // lift the embedded run's final F1 from 0.642 to 0.714 and the 5 %
        // run's from 0.613 to 0.671, and leave the full run (17,478 pairs,
        // 273 steps an epoch) at 0.682 against 0.711 without.
        self.augment = steps_per_epoch * MIN_EPOCHS.0 < MIN_STEPS.0;
        let per_scene = MIN_CLASSIFIER_POSITIVES.div_ceil(scenes.max(1));
        self.classifier_data.samples_per_scene =
            self.classifier_data.samples_per_scene.max(per_scene);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epochs_and_search_scale_with_the_run() {
        let full = BootstrapConfig::new(30, 0, 1.0).scaled_for(17_478, 3_100);
        assert_eq!(
            (
                full.generator_epochs,
                full.finetune_epochs,
                full.pairs_per_iteration
            ),
            (5, 1, 0.25)
        );
        assert_eq!(full.classifier_data.samples_per_scene, 4);
        assert!(!full.augment);
        let embedded = BootstrapConfig::new(30, 0, 1.0).scaled_for(2_268, 400);
        assert_eq!(
            (
                embedded.generator_epochs,
                embedded.finetune_epochs,
                embedded.pairs_per_iteration
            ),
            (8, 2, 0.25)
        );
        assert_eq!(embedded.classifier_data.samples_per_scene, 10);
        assert!(embedded.augment);
        let sparse = BootstrapConfig::new(30, 0, 0.05).scaled_for(874, 155);
        assert_eq!((sparse.generator_epochs, sparse.finetune_epochs), (21, 6));
        assert!((sparse.pairs_per_iteration * 874.0 - 500.0).abs() < 1e-9);
        assert_eq!(sparse.classifier_data.samples_per_scene, 26);
        assert!(sparse.augment);
    }
}

/// What the loop evaluates on after every iteration.
pub struct EvalSets<'a> {
    pub pairs: &'a [EvalPair],
    /// Real rooms for leave-one-out, when given.
    pub real: Option<&'a [placer_scene::Scene]>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Seconds {
    pub finetune: f64,
    pub search: f64,
    pub score: f64,
    pub eval: f64,
    pub total: f64,
}

/// One line of `metrics.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    pub iteration: usize,
    pub val: Scores,
    pub loo_hit: Option<f64>,
    pub loo_area: Option<f64>,
    pub programs_changed: usize,
    pub mean_mask_cells: f64,
    pub candidates: SearchCounts,
    pub seconds: Seconds,
    /// Classifier held-out figures (iteration 0 only, where it is trained).
    pub classifier_accuracy: Option<f64>,
    pub classifier_auc: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct State {
    format: String,
    iteration: usize,
    /// Epochs the generator has been trained for in total.
    generator_epochs: usize,
    programs: Vec<Option<String>>,
    records: Vec<IterationRecord>,
}

const STATE_FORMAT: &str = "placer-bootstrap/1";

/// Callback for progress lines.
pub type Progress<'a> = &'a mut dyn FnMut(&str);

struct Run<'a> {
    config: &'a BootstrapConfig,
    dataset: &'a Dataset,
    vocab: Vocabulary,
    pairs: Vec<TrainingPair>,
    contexts: Vec<Option<ExecContext>>,
    out: PathBuf,
}

fn train_config(config: &BootstrapConfig, epochs: usize, batch: usize) -> TrainConfig {
    TrainConfig::new()
        .with_epochs(epochs)
        .with_batch_size(batch)
        .with_learning_rate(config.learning_rate)
        .with_seed(config.seed)
        .with_augment(config.augment)
}

fn copy_dir(from: &Path, to: &Path) -> Result<(), TrainError> {
    let tmp = to.with_extension("tmp");
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(TrainError::io(&tmp))?;
    for e in std::fs::read_dir(from).map_err(TrainError::io(from))? {
        let e = e.map_err(TrainError::io(from))?;
        std::fs::copy(e.path(), tmp.join(e.file_name())).map_err(TrainError::io(&e.path()))?;
    }
    let _ = std::fs::remove_dir_all(to);
    std::fs::rename(&tmp, to).map_err(TrainError::io(to))?;
    Ok(())
}

impl Run<'_> {
    fn generator_data(
        &self,
        programs: &[Option<Program>],
    ) -> Vec<(SceneInput, placer_model::ProgramTarget)> {
        self.pairs
            .iter()
            .zip(programs)
            .filter_map(|(p, prog)| {
                prog.as_ref().map(|prog| {
                    (
                        scene_input(&p.partial, &self.vocab, &p.query, None),
                        program_target(prog, &p.partial),
                    )
                })
            })
            .collect()
    }

    fn evaluate(
        &self,
        generator: &Generator,
        sets: &EvalSets,
    ) -> Result<(Scores, Option<LooReport>), TrainError> {
        let predictor = ModelPredictor::new(generator, &self.vocab);
        let extract: ExtractConfig = self.config.extract.into();
        let table = evaluate(
            sets.pairs,
            &predictor,
            &self.dataset.categories,
            &extract,
            self.config.eval_tolerance,
        )?;
        let loo = match sets.real {
            Some(real) => Some(leave_one_out(
                real,
                &predictor,
                &self.dataset.categories,
                &extract,
                self.config.eval_tolerance,
            )?),
            None => None,
        };
        Ok((table.all().scores, loo))
    }

    fn mean_cells(&self, programs: &[Option<Program>]) -> f64 {
        let cells: Vec<usize> = self
            .contexts
            .par_iter()
            .zip(programs)
            .filter_map(|(c, p)| Some(c.as_ref()?.executor().run(p.as_ref()?).count()))
            .collect();
        cells.iter().sum::<usize>() as f64 / cells.len().max(1) as f64
    }
}

/// Runs (or resumes) `iterations` self-training iterations into `out`.
pub fn bootstrap(
    config: &BootstrapConfig,
    dataset: &Dataset,
    sets: &EvalSets,
    out: &Path,
    iterations: usize,
    resume: bool,
    progress: Progress,
) -> Result<Vec<IterationRecord>, TrainError> {
    std::fs::create_dir_all(out).map_err(TrainError::io(out))?;
    let vocab = Vocabulary::new(dataset.categories.clone());
    if config.generator.num_categories != vocab.num_categories() {
        return Err(TrainError::Config(format!(
            "generator has {} categories, the table needs {}",
            config.generator.num_categories,
            vocab.num_categories()
        )));
    }
    let extract: ExtractConfig = config.extract.into();
    let pairs = training_pairs(&dataset.train, config.train_fraction, config.seed);
    let collided: Vec<bool> = dataset
        .train
        .iter()
        .map(|s| has_major_collision(s, extract.major_collision))
        .collect();
    progress(&format!(
        "{} training pairs from {} scenes",
        pairs.len(),
        dataset.train.len()
    ));
    let contexts: Vec<Option<ExecContext>> = pairs
        .par_iter()
        .map(|p| {
            (!collided[p.scene])
                .then(|| {
                    ExecContext::new(
                        &p.partial,
                        &dataset.categories,
                        p.query.size,
                        extract.resolution,
                        extract.validity,
                    )
                    .ok()
                })
                .flatten()
        })
        .collect();
    let run = Run {
        config,
        dataset,
        vocab,
        pairs,
        contexts,
        out: out.to_path_buf(),
    };
    let state_path = out.join("state.json");
    let config_path = out.join("config.json");
    let generator_dir = out.join("generator");
    let work_dir = out.join("work").join("generator");
    let classifier_dir = out.join("classifier");

    let mut state = if resume && state_path.exists() {
        let saved: BootstrapConfig = read_json(&config_path)?;
        if &saved != config {
            return Err(TrainError::Config(format!(
                "{}: this run was started with other settings (seed, data fraction or counts); resume with the same ones",
                config_path.display()
            )));
        }
        let state: State = read_json(&state_path)?;
        if state.format != STATE_FORMAT || state.programs.len() != run.pairs.len() {
            return Err(TrainError::Config(format!(
                "{}: does not match this dataset",
                state_path.display()
            )));
        }
        progress(&format!("resuming after iteration {}", state.iteration));
        state
    } else {
        write_json_atomic(&config_path, config)?;
        write_json_atomic(
            &out.join("categories.json"),
            &categories_json(&dataset.categories),
        )?;
        if !resume {
            // A fresh run must not pick up checkpoints of an earlier one.
            for dir in [&work_dir, &classifier_dir, &generator_dir] {
                let _ = std::fs::remove_dir_all(dir);
            }
        }
        iteration_zero(
            &run,
            sets,
            &state_path,
            &generator_dir,
            &work_dir,
            &classifier_dir,
            progress,
        )?
    };
    let classifier = Classifier::load(&classifier_dir)?;
    let mut programs: Vec<Option<Program>> = state
        .programs
        .iter()
        .map(|p| {
            p.as_ref()
                .map(|t| parse_program(t).expect("state holds printed programs"))
        })
        .collect();
    for iteration in state.iteration + 1..=iterations {
        let start = Instant::now();
        let mut seconds = Seconds::default();
        // The generator as of the last finished iteration.
        copy_dir(&generator_dir, &work_dir)?;
        let generator = Generator::load(&work_dir)?;
        let rng = Rng::new(config.seed ^ (iteration as u64).wrapping_mul(0x9E37_79B9));
        let mut chosen: Vec<usize> = (0..run.pairs.len())
            .filter(|&i| programs[i].is_some() && run.contexts[i].is_some())
            .collect();
        rng.fork(0).shuffle(&mut chosen);
        chosen.truncate(((chosen.len() as f64) * config.pairs_per_iteration).ceil() as usize);
        chosen.sort_unstable();
        progress(&format!(
            "{} iteration {iteration}/{iterations}: searching {} pairs",
            progress_bar(iteration - 1, iterations),
            chosen.len()
        ));
        let t = Instant::now();
        let samples = sample_programs(&run, &generator, &chosen, iteration, config)?;
        let per_pair: Vec<(Vec<Candidate>, usize)> = chosen
            .par_iter()
            .zip(&samples)
            .map(|(&i, s)| {
                let ctx = run.contexts[i]
                    .as_ref()
                    .expect("chosen pairs have contexts");
                let current = programs[i].as_ref().expect("chosen pairs have programs");
                let mut r = rng.fork(1 + i as u64);
                let proposals = propose(current, s, &mut r, &config.search);
                let mut ex = ctx.executor();
                let mut cands = split_candidates(&mut ex, &proposals, &config.search);
                let carried = carried_modes(&mut ex, current);
                cands.retain(|c| !carried.iter().any(|k| k.program == c.program));
                cands.extend(carried);
                (cands, proposals.len())
            })
            .collect();
        seconds.search = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let scores = score_candidates(&run, &classifier, &chosen, &per_pair, &rng, config)?;
        seconds.score = t.elapsed().as_secs_f64();
        let mut counts = SearchCounts::default();
        let mut changed = 0;
        for ((&i, (cands, proposed)), s) in chosen.iter().zip(&per_pair).zip(&scores) {
            counts.proposed += proposed;
            counts.filtered += cands.iter().filter(|c| !c.carried).count();
            let accepted: Vec<&Candidate> = cands
                .iter()
                .zip(s)
                .filter(|(c, s)| c.carried || **s >= config.search.threshold)
                .map(|(c, _)| c)
                .collect();
            counts.accepted += accepted.iter().filter(|c| !c.carried).count();
            let ctx = run.contexts[i]
                .as_ref()
                .expect("chosen pairs have contexts");
            let current = programs[i].as_ref().expect("chosen pairs have programs");
            let new = combine(
                current,
                &accepted,
                run.pairs[i].original,
                ctx,
                &config.search,
            );
            if &new != current {
                changed += 1;
                programs[i] = Some(new);
            }
        }
        progress(&format!(
            "iteration {iteration}: {} proposed, {} candidates, {} accepted, {changed} programs changed",
            counts.proposed, counts.filtered, counts.accepted
        ));
        let t = Instant::now();
        let epochs = state.generator_epochs + config.finetune_epochs;
        let data = run.generator_data(&programs);
        let (generator, _) = train_generator(
            &config.generator,
            &train_config(config, epochs, config.generator_batch),
            &data,
            &[],
            Some(&work_dir),
            true,
            &mut |r: &EpochReport| progress(&epoch_line("generator", r)),
        )?;
        seconds.finetune = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let (val, loo) = run.evaluate(&generator, sets)?;
        seconds.eval = t.elapsed().as_secs_f64();
        seconds.total = start.elapsed().as_secs_f64();
        let record = IterationRecord {
            iteration,
            val,
            loo_hit: loo.as_ref().map(|l| l.hit),
            loo_area: loo.as_ref().map(|l| l.area_fraction),
            programs_changed: changed,
            mean_mask_cells: run.mean_cells(&programs),
            candidates: counts,
            seconds,
            classifier_accuracy: None,
            classifier_auc: None,
        };
        progress(&format!(
            "{} {}",
            progress_bar(iteration, iterations),
            record_line(&record)
        ));
        copy_dir(&work_dir, &generator_dir)?;
        state.iteration = iteration;
        state.generator_epochs = epochs;
        state.programs = programs
            .iter()
            .map(|p| p.as_ref().map(|p| p.to_string()))
            .collect();
        state.records.push(record);
        write_json_atomic(&state_path, &state)?;
        write_metrics(&run.out, &state.records)?;
    }
    Ok(state.records)
}

fn categories_json(table: &placer_scene::CategoryTable) -> serde_json::Value {
    serde_json::json!({"format": "placer-categories/1", "categories": table.categories()})
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, TrainError> {
    let text = std::fs::read_to_string(path).map_err(TrainError::io(path))?;
    serde_json::from_str(&text).map_err(|e| TrainError::Config(format!("{}: {e}", path.display())))
}

fn write_metrics(out: &Path, records: &[IterationRecord]) -> Result<(), TrainError> {
    let mut text = String::new();
    for r in records {
        text += &serde_json::to_string(r).expect("records serialise");
        text.push('\n');
    }
    crate::write_atomic(&out.join("metrics.jsonl"), text.as_bytes())
}

/// `[####----]`: `done` of `total` iterations finished.
pub fn progress_bar(done: usize, total: usize) -> String {
    const WIDTH: usize = 20;
    let filled = (done * WIDTH)
        .checked_div(total)
        .unwrap_or(WIDTH)
        .min(WIDTH);
    format!("[{}{}]", "#".repeat(filled), "-".repeat(WIDTH - filled))
}

pub fn epoch_line(what: &str, r: &EpochReport) -> String {
    let val = match (r.val_loss, r.val_accuracy) {
        (Some(l), Some(a)) => format!(", val loss {l:.4}, val accuracy {:.1}%", 100.0 * a),
        _ => String::new(),
    };
    format!(
        "  {what} epoch {}: loss {:.4}{val} ({:.0} samples/s)",
        r.epoch, r.train_loss, r.samples_per_sec
    )
}

pub fn record_line(r: &IterationRecord) -> String {
    format!(
        "iteration {}: val precision {:.3} recall {:.3} F1 {:.3} hit {:.3}{} ({:.0} s)",
        r.iteration,
        r.val.precision,
        r.val.recall,
        r.val.f1,
        r.val.hit,
        match (r.loo_hit, r.loo_area) {
            (Some(h), Some(a)) => format!("; real leave-one-out hit {h:.3} area {a:.3}"),
            _ => String::new(),
        },
        r.seconds.total
    )
}

fn iteration_zero(
    run: &Run,
    sets: &EvalSets,
    state_path: &Path,
    generator_dir: &Path,
    work_dir: &Path,
    classifier_dir: &Path,
    progress: Progress,
) -> Result<State, TrainError> {
    let config = run.config;
    let start = Instant::now();
    let extract: ExtractConfig = config.extract.into();
    let programs: Vec<Option<Program>> = run
        .pairs
        .par_iter()
        .zip(&run.contexts)
        .map(|(p, ctx)| {
            Some(naive_program(ctx.as_ref()?, &p.partial, p.original, &extract)?.program)
        })
        .collect();
    progress(&format!(
        "naive extraction: {} of {} pairs have a program",
        programs.iter().filter(|p| p.is_some()).count(),
        programs.len()
    ));
    // The classifier: trained once, on train scenes; judged on val scenes.
    let t = Instant::now();
    // Only the scenes of this run's pairs: a --train-fraction run sees that
    // fraction of the data, for the classifier too.
    let used: std::collections::BTreeSet<usize> = run.pairs.iter().map(|p| p.scene).collect();
    let scenes: Vec<placer_scene::Scene> = used
        .into_iter()
        .map(|i| run.dataset.train[i].clone())
        .collect();
    let train = classifier_samples(
        &scenes,
        &run.vocab,
        extract.validity,
        extract.resolution,
        &config.classifier_data,
        config.seed,
    );
    let val_scenes = if run.dataset.val.is_empty() {
        &run.dataset.train[..]
    } else {
        &run.dataset.val[..]
    };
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
    progress(&format!(
        "classifier: {} training samples, {} held out",
        train.len(),
        val.len()
    ));
    let (classifier, _) = train_classifier(
        &config.classifier,
        &train_config(config, config.classifier_epochs, config.classifier_batch),
        &train,
        &val,
        Some(classifier_dir),
        true,
        &mut |r: &EpochReport| progress(&epoch_line("classifier", r)),
    )?;
    let inputs: Vec<SceneInput> = val.iter().map(|v| v.0.clone()).collect();
    let labels: Vec<bool> = val.iter().map(|v| v.1).collect();
    let probs = classifier.score(&inputs)?;
    let accuracy = probs
        .iter()
        .zip(&labels)
        .filter(|(p, l)| (**p >= 0.5) == **l)
        .count() as f64
        / labels.len().max(1) as f64;
    let auc = roc_auc(&probs, &labels);
    progress(&format!(
        "classifier held-out accuracy {accuracy:.3}, ROC-AUC {auc:.3} ({:.0} s)",
        t.elapsed().as_secs_f64()
    ));
    let t = Instant::now();
    let data = run.generator_data(&programs);
    let val_data = generator_val_data(run);
    // With --resume the classifier and this training continue from their
    // last finished epoch (the checkpoints in classifier/ and work/).
    std::fs::create_dir_all(work_dir).map_err(TrainError::io(work_dir))?;
    let (generator, history) = train_generator(
        &config.generator,
        &train_config(config, config.generator_epochs, config.generator_batch)
            .with_patience(config.generator_patience),
        &data,
        &val_data,
        Some(work_dir),
        true,
        &mut |r: &EpochReport| progress(&epoch_line("generator", r)),
    )?;
    if history.len() < config.generator_epochs
        && let Some(best) = placer_model::best_epoch(&history)
    {
        progress(&format!(
            "generator: stopped after epoch {}, keeping epoch {} (val loss {:.4})",
            history.len(),
            best.0,
            best.1
        ));
    }
    progress(&format!("generator: {} parameters", generator.num_params()));
    let finetune = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (val_scores, loo) = run.evaluate(&generator, sets)?;
    let record = IterationRecord {
        iteration: 0,
        val: val_scores,
        loo_hit: loo.as_ref().map(|l| l.hit),
        loo_area: loo.as_ref().map(|l| l.area_fraction),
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
    progress(&record_line(&record));
    copy_dir(work_dir, generator_dir)?;
    let state = State {
        format: STATE_FORMAT.to_string(),
        iteration: 0,
        generator_epochs: config.generator_epochs,
        programs: programs
            .iter()
            .map(|p| p.as_ref().map(|p| p.to_string()))
            .collect(),
        records: vec![record],
    };
    write_json_atomic(state_path, &state)?;
    write_metrics(&run.out, &state.records)?;
    Ok(state)
}

/// Naive programs of (up to 512) val-scene pairs, for the generator's
/// per-epoch validation figure.
fn generator_val_data(run: &Run) -> Vec<(SceneInput, placer_model::ProgramTarget)> {
    let extract: ExtractConfig = run.config.extract.into();
    let pairs = training_pairs(&run.dataset.val, 1.0, 0);
    pairs
        .par_iter()
        .take(512)
        .filter_map(|p| {
            let ctx = ExecContext::new(
                &p.partial,
                &run.dataset.categories,
                p.query.size,
                extract.resolution,
                extract.validity,
            )
            .ok()?;
            let e = naive_program(&ctx, &p.partial, p.original, &extract)?;
            Some((
                scene_input(&p.partial, &run.vocab, &p.query, None),
                program_target(&e.program, &p.partial),
            ))
        })
        .collect()
}

fn sample_programs(
    run: &Run,
    generator: &Generator,
    chosen: &[usize],
    iteration: usize,
    config: &BootstrapConfig,
) -> Result<Vec<Vec<Program>>, TrainError> {
    let predictor = ModelPredictor::new(generator, &run.vocab);
    let tasks: Vec<PredictTask> = chosen
        .iter()
        .map(|&i| PredictTask {
            scene: &run.pairs[i].partial,
            query: &run.pairs[i].query,
            ctx: run.contexts[i]
                .as_ref()
                .expect("chosen pairs have contexts"),
            categories: &run.dataset.categories,
            original: run.pairs[i].original,
        })
        .collect();
    let mut out: Vec<Vec<Program>> = vec![Vec::new(); chosen.len()];
    for s in 0..config.search.samples {
        let mode = DecodeMode::Sample {
            temperature: config.search.temperature,
            seed: config.seed ^ ((iteration * 1000 + s) as u64),
        };
        for (o, p) in out.iter_mut().zip(predictor.programs(&tasks, mode)?) {
            o.extend(p);
        }
    }
    Ok(out)
}

fn score_candidates(
    run: &Run,
    classifier: &Classifier,
    chosen: &[usize],
    per_pair: &[(Vec<Candidate>, usize)],
    rng: &Rng,
    config: &BootstrapConfig,
) -> Result<Vec<Vec<f32>>, TrainError> {
    // One classifier input per sampled placement, batched over all pairs.
    let inputs: Vec<Vec<Vec<SceneInput>>> = chosen
        .par_iter()
        .zip(per_pair)
        .map(|(&i, (cands, _))| {
            let p = &run.pairs[i];
            let ctx = run.contexts[i]
                .as_ref()
                .expect("chosen pairs have contexts");
            let mut r = rng.fork(1_000_003 + i as u64);
            let carried: Vec<&Candidate> = cands.iter().filter(|c| c.carried).collect();
            cands
                .iter()
                .map(|c| {
                    if c.carried {
                        return Vec::new();
                    }
                    let area = scored_area(c, &carried, &config.search);
                    sample_cells(&area, config.search.score_samples, &mut r)
                        .into_iter()
                        .map(|(k, ci, cj)| {
                            scene_input(
                                &p.partial,
                                &run.vocab,
                                &p.query,
                                Some(cell_placement(ctx, k, ci, cj)),
                            )
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let flat: Vec<SceneInput> = inputs.iter().flatten().flatten().cloned().collect();
    let mut probs = Vec::with_capacity(flat.len());
    for chunk in flat.chunks(512) {
        probs.extend(classifier.score(chunk)?);
    }
    let mut at = 0;
    Ok(inputs
        .iter()
        .map(|cands| {
            cands
                .iter()
                .map(|samples| {
                    let n = samples.len();
                    let mean = if n == 0 {
                        1.0
                    } else {
                        probs[at..at + n].iter().sum::<f32>() / n as f32
                    };
                    at += n;
                    mean
                })
                .collect()
        })
        .collect())
}
