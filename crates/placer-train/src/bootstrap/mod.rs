//! The self-training loop (paper §6): iteration 0 trains the generator on
//! naive programs (and the classifier once, [`zero`]); each later iteration
//! proposes candidates for a fraction of the training pairs, keeps what the
//! classifier accepts, combines per orientation, and fine-tunes the
//! generator on the new programs from where it stopped ([`iteration`]).
//!
//! The run folder is a [`ModelDir`]. Everything is written atomically, so a
//! run killed at any point resumes from the last finished iteration and
//! ends as an uninterrupted run with the same seed would.

mod config;
mod iteration;
mod probe;
mod report;
pub mod step;
mod zero;

pub use config::{
    BootstrapConfig, ExtractConfigSer, MIN_CLASSIFIER_POSITIVES, MIN_EPOCHS, MIN_SEARCHED_PAIRS,
    MIN_STEPS, SEARCHED_FRACTION,
};
pub use probe::ProbeRecord;
use report::say;
pub use report::{
    IterationRecord, Progress, RunEvent, Seconds, epoch_line, progress_bar, record_line,
    records_table,
};

use std::path::Path;

use placer_data::{
    Dataset, EvalPair, EvalTable, ExtractConfig, LooReport, PredictTask, SceneSplit, Scores,
    TrainingPair, eval_contexts, eval_tasks, leave_one_out, pair_contexts, split_scenes,
    training_pairs,
};
use placer_dsl::{ExecContext, Program, parse_program};
use placer_infer::encode::{Vocabulary, program_target, scene_input};
use placer_infer::judge::Judge;
use placer_infer::layout::ModelDir;
use placer_infer::model::join_answer;
use placer_infer::predictor::ModelPredictor;
use placer_infer::templates::Templates;
use placer_infer::write_json_atomic;
use placer_model::{Generator, ProgramTarget, SceneInput};
use placer_scene::{recover_replaced_dir, replace_dir_with_copy};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::TrainError;
use crate::offline::targets_table;

/// What the loop evaluates on after every iteration.
pub struct EvalSets<'a> {
    pub pairs: &'a [EvalPair],
    /// Real rooms for leave-one-out, when given.
    pub real: Option<&'a [placer_scene::Scene]>,
    /// Exhaustive pairs of train rooms, to score the loop's own targets on
    /// ([`probe`]), when given.
    pub probe: Option<&'a [EvalPair]>,
    /// The text of a `templates.json` (`--templates`): the run's model
    /// carries it, and its answers and targets are also scored joined with
    /// it, as the model answers. What the loop teaches changes only where
    /// the config holds proposals to them (`search.template_share`).
    pub templates: Option<&'a str>,
}

/// `state.json`: where a run stands after its last finished iteration.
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

/// What every phase of a run reads: its settings, data and folder.
struct Run<'a> {
    config: &'a BootstrapConfig,
    dataset: &'a Dataset,
    vocab: Vocabulary,
    /// The train scenes the run learns from, and those it validates on.
    split: SceneSplit,
    pairs: Vec<TrainingPair>,
    /// Each pair's executor context; `None` for pairs of scenes with a
    /// major collision (or a grid too large), which are never searched.
    contexts: Vec<Option<ExecContext>>,
    dir: ModelDir,
    /// The probe pairs found among `pairs`, when the run has them.
    probe: Option<probe::Probe>,
    /// The counted templates its model carries (`templates.json`).
    templates: Option<Templates>,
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
    // Bad templates are refused before the folder is claimed.
    let given = (sets.templates)
        .map(|text| Ok::<_, TrainError>((text, Templates::parse(text, &dataset.categories)?)))
        .transpose()?;
    let saved = resume && ModelDir::new(out).templates().is_file();
    if let Some(setting) = config.search.template_setting()
        && given.is_none()
        && !saved
    {
        return Err(TrainError::Config(format!(
            "{setting} judges proposals by counted templates: give them with --templates"
        )));
    }
    ModelDir::new(out).claim(resume)?;
    let mut run = Run::new(config, dataset, ModelDir::new(out))?;
    if let Some(pairs) = sets.probe {
        run.probe = Some(probe::Probe::new(&run, pairs)?);
    }
    run.templates = run_templates(&run.dir, given, resume, &dataset.categories)?;
    let scenes: std::collections::BTreeSet<usize> = run.pairs.iter().map(|p| p.scene).collect();
    say(
        progress,
        &format!(
            "{} training pairs from {} scenes ({} held out for validation)",
            run.pairs.len(),
            scenes.len(),
            run.split.held_out.len()
        ),
    );
    let dir = &run.dir;
    if resume {
        // A run killed while it replaced a folder left the old one aside.
        for d in [dir.generator(), dir.work_generator()] {
            recover_replaced_dir(&d)?;
        }
    }
    let mut state = if resume && dir.state().exists() {
        let state = run.resumed_state()?;
        say(
            progress,
            &format!("resuming after iteration {}", state.iteration),
        );
        state
    } else {
        write_json_atomic(&dir.config(), config)?;
        dir.write_categories(&dataset.categories)?;
        if !resume {
            // A fresh run must not pick up checkpoints of an earlier one.
            for d in [dir.work_generator(), dir.classifier(), dir.generator()] {
                let _ = std::fs::remove_dir_all(d);
            }
            let _ = std::fs::remove_dir_all(dir.judges_folder());
        }
        let (programs, record) = zero::iteration_zero(&run, sets, iterations, progress)?;
        let mut state = State {
            format: STATE_FORMAT.to_string(),
            iteration: 0,
            generator_epochs: config.generator_epochs,
            programs: Vec::new(),
            records: Vec::new(),
        };
        run.finish_iteration(&mut state, &programs, record)?;
        state
    };
    let judge = Judge::load(dir)?
        .ok_or_else(|| TrainError::Config(format!("{}: no classifier/", dir.root().display())))?;
    let mut programs = saved_programs(&state, &dir.state())?;
    for i in state.iteration + 1..=iterations {
        // Start from the generator as of the last finished iteration.
        replace_dir_with_copy(&dir.generator(), &dir.work_generator())?;
        state.generator_epochs += config.finetune_epochs;
        let record = iteration::run_iteration(
            &run,
            &judge,
            &mut programs,
            iteration::Step {
                iteration: i,
                iterations,
                generator_epochs: state.generator_epochs,
            },
            sets,
            progress,
        )?;
        say(
            progress,
            &format!("{} {}", progress_bar(i, iterations), record_line(&record)),
        );
        state.iteration = i;
        run.finish_iteration(&mut state, &programs, record)?;
    }
    Ok(state.records)
}

/// The run's counted templates: `given` (then written into the run
/// folder) or, resuming without it, the folder's own. A resumed run that
/// has finished an iteration refuses templates other than those it
/// started with, none included: its records would hold joined figures
/// from some iteration on only.
fn run_templates(
    dir: &ModelDir,
    given: Option<(&str, Templates)>,
    resume: bool,
    table: &placer_scene::CategoryTable,
) -> Result<Option<Templates>, TrainError> {
    let path = dir.templates();
    let saved = match resume && path.is_file() {
        true => Some(placer_scene::read_document(&path)?),
        false => None,
    };
    match (given, saved) {
        (Some((text, _)), saved)
            if resume && dir.state().is_file() && Some(text) != saved.as_deref() =>
        {
            Err(TrainError::Config(format!(
                "--templates: this run was started with other templates or none ({}); resume with the same ones",
                path.display()
            )))
        }
        (Some((text, templates)), _) => {
            placer_scene::write_atomically(&path, text.as_bytes())?;
            Ok(Some(templates))
        }
        (None, Some(saved)) => Ok(Some(Templates::parse(&saved, table)?)),
        (None, None) => {
            // A fresh run's model carries no templates of an earlier one.
            if !resume {
                let _ = std::fs::remove_file(&path);
            }
            Ok(None)
        }
    }
}

/// The programs of a saved state; one that does not parse (a state file
/// edited or damaged) is an error naming it.
fn saved_programs(state: &State, path: &Path) -> Result<Vec<Option<Program>>, TrainError> {
    let parse = |(n, text): (usize, &Option<String>)| {
        text.as_ref()
            .map(|t| {
                parse_program(t).map_err(|e| {
                    TrainError::Config(format!(
                        "{}: programs[{n}] {t:?} does not parse ({e}); start a new run",
                        path.display()
                    ))
                })
            })
            .transpose()
    };
    state.programs.iter().enumerate().map(parse).collect()
}

impl<'a> Run<'a> {
    fn new(
        config: &'a BootstrapConfig,
        dataset: &'a Dataset,
        dir: ModelDir,
    ) -> Result<Run<'a>, TrainError> {
        let vocab =
            Vocabulary::with_grammar(dataset.categories.clone(), config.generator.grammar.clone());
        if config.generator.num_categories != vocab.num_categories() {
            return Err(TrainError::Config(format!(
                "generator has {} categories, the table needs {}",
                config.generator.num_categories,
                vocab.num_categories()
            )));
        }
        let extract: ExtractConfig = config.extract.into();
        let split = split_scenes(&dataset.train, config.holdout_fraction, config.seed);
        let pairs = training_pairs(&split.train, config.train_fraction, config.seed);
        // A pair whose grid cannot be built is never searched, like one of
        // a scene with a major collision.
        let contexts: Vec<Option<ExecContext>> =
            pair_contexts(&split.train, &pairs, &dataset.categories, &extract)
                .into_iter()
                .map(|c| c.and_then(Result::ok))
                .collect();
        Ok(Run {
            config,
            dataset,
            vocab,
            split,
            pairs,
            contexts,
            dir,
            probe: None,
            templates: None,
        })
    }

    /// The saved state of an interrupted run, checked against this one.
    fn resumed_state(&self) -> Result<State, TrainError> {
        let saved: BootstrapConfig = read_json(&self.dir.config())?;
        if &saved != self.config {
            return Err(TrainError::Config(format!(
                "{}: this run was started with other settings (seed, data fraction or counts); resume with the same ones",
                self.dir.config().display()
            )));
        }
        let state: State = read_json(&self.dir.state())?;
        if state.format != STATE_FORMAT || state.programs.len() != self.pairs.len() {
            return Err(TrainError::Config(format!(
                "{}: does not match this dataset",
                self.dir.state().display()
            )));
        }
        Ok(state)
    }

    /// Makes the trained generator the run's, then records the iteration:
    /// after this a killed run resumes from here.
    fn finish_iteration(
        &self,
        state: &mut State,
        programs: &[Option<Program>],
        record: IterationRecord,
    ) -> Result<(), TrainError> {
        replace_dir_with_copy(&self.dir.work_generator(), &self.dir.generator())?;
        state.programs = programs
            .iter()
            .map(|p| p.as_ref().map(|p| p.to_string()))
            .collect();
        state.records.push(record);
        write_json_atomic(&self.dir.state(), state)?;
        report::write_metrics(&self.dir, &state.records)
    }

    /// The scenes validation losses are measured on: the held-out train
    /// scenes; for an older config without them, the dataset's val scenes
    /// (or its train scenes when it has none).
    fn validation_scenes(&self) -> &[placer_scene::Scene] {
        if !self.split.held_out.is_empty() {
            &self.split.held_out
        } else if !self.dataset.val.is_empty() {
            &self.dataset.val
        } else {
            &self.split.train
        }
    }

    /// Pair `i`'s context (only pairs with one are ever chosen).
    fn context(&self, i: usize) -> &ExecContext {
        self.contexts[i]
            .as_ref()
            .expect("chosen pairs have contexts")
    }

    /// The prediction task of pair `i`.
    fn task(&self, i: usize) -> PredictTask<'_> {
        let p = &self.pairs[i];
        PredictTask {
            scene: &p.partial,
            query: &p.query,
            ctx: self.context(i),
            categories: &self.dataset.categories,
            original: p.original,
        }
    }

    /// The generator's training items: every pair that has a program.
    fn generator_data(&self, programs: &[Option<Program>]) -> Vec<(SceneInput, ProgramTarget)> {
        self.pairs
            .iter()
            .zip(programs)
            .filter_map(|(p, prog)| {
                prog.as_ref().map(|prog| {
                    (
                        scene_input(&p.partial, &self.vocab, &p.query, None),
                        self.target(prog, &p.partial),
                    )
                })
            })
            .collect()
    }

    /// What the generator is taught for `program` on `partial`: the program
    /// as written, or its canonical form (`canonical_targets`).
    fn target(&self, program: &Program, partial: &placer_scene::Scene) -> ProgramTarget {
        if self.config.canonical_targets {
            program_target(&program.canonical(), partial, &self.vocab.grammar)
        } else {
            program_target(program, partial, &self.vocab.grammar)
        }
    }

    /// The generator on the evaluation sets, and the probe's figures for it
    /// and the current `programs`.
    fn evaluate(
        &self,
        generator: &Generator,
        sets: &EvalSets,
        programs: &[Option<Program>],
    ) -> Result<Evaluated, TrainError> {
        let extract: ExtractConfig = self.config.extract.into();
        let contexts = eval_contexts(sets.pairs, &self.dataset.categories, extract.validity)?;
        let (table, joined) = self.answered(generator, sets.pairs, &contexts)?;
        let loo = match sets.real {
            Some(real) => Some(leave_one_out(
                real,
                &ModelPredictor::new(generator, &self.vocab),
                &self.dataset.categories,
                &extract,
                self.config.eval_tolerance,
            )?),
            None => None,
        };
        let probe = match &self.probe {
            Some(p) => Some(p.record(self, generator, programs)?),
            None => None,
        };
        Ok(Evaluated {
            val: table.all().scores,
            val_joined: joined.map(|t| t.all().scores),
            loo,
            probe,
        })
    }

    /// `generator`'s greedy answers on `pairs` (executed in `contexts`),
    /// decoded once and scored as they are and, with the run's templates,
    /// joined as its model answers ([`join_answer`]).
    fn answered(
        &self,
        generator: &Generator,
        pairs: &[EvalPair],
        contexts: &[ExecContext],
    ) -> Result<(EvalTable, Option<EvalTable>), TrainError> {
        let tasks = eval_tasks(pairs, contexts, &self.dataset.categories);
        let answers = ModelPredictor::new(generator, &self.vocab).greedy_programs(&tasks)?;
        let tolerance = self.config.eval_tolerance;
        let joined = self.templates.as_ref().map(|t| {
            let joined: Vec<Option<Program>> = (tasks.par_iter().zip(&answers))
                .map(|(task, p)| join_answer(Some(t), task, p.clone()))
                .collect();
            targets_table(pairs, contexts, &joined, tolerance)
        });
        Ok((targets_table(pairs, contexts, &answers, tolerance), joined))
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

/// What [`Run::evaluate`] measures after an iteration.
struct Evaluated {
    val: Scores,
    /// `val` with the answers joined with the run's templates.
    val_joined: Option<Scores>,
    loo: Option<LooReport>,
    probe: Option<ProbeRecord>,
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, TrainError> {
    let text = placer_scene::read_document(path)?;
    serde_json::from_str(&text).map_err(|e| TrainError::Config(format!("{}: {e}", path.display())))
}
