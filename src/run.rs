//! `placer train` and `placer bootstrap`: a self-training run into `--out`.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use placer_data::Dataset;
use placer_infer::layout::ModelDir;
use placer_model::stderr_progress;
use placer_scene::{files_under, refuse_inputs_as_outputs, write_atomically};
use placer_synth::SynthTraining;
use placer_train::bootstrap::{BootstrapConfig, EvalSets, RunEvent, bootstrap, records_table};

use crate::args::{BootstrapArgs, RunArgs, TrainArgs};
use crate::inputs::{dataset, eval_pairs};
use crate::watch::Watch;

/// Most `--iters` of `bootstrap` (each iteration trains for minutes).
const MAX_ITERS: usize = 100;
/// Most `--epochs` of iteration 0's generator.
const MAX_EPOCHS: usize = 10_000;

pub fn train(args: TrainArgs) -> Result<()> {
    run_iterations(&args.run, 0).map(|_| ())
}

/// The self-training iterations, then what synthesis adds to the folder
/// (skipped on `--resume` when it is there).
pub fn bootstrap_command(args: BootstrapArgs) -> Result<()> {
    if args.iters > MAX_ITERS {
        bail!("--iters: at most {MAX_ITERS}, got {}", args.iters);
    }
    let (d, seed) = run_iterations(&args.run, args.iters)?;
    let dir = ModelDir::new(&args.run.out);
    if args.run.resume && dir.next_category().is_dir() && dir.sizes().exists() {
        return Ok(());
    }
    let options = SynthTraining {
        seed,
        ..SynthTraining::default()
    };
    let start = std::time::Instant::now();
    placer_synth::train_synth(
        &d.train,
        &dir,
        &options,
        args.run.resume,
        &mut stderr_progress,
    )?;
    println!(
        "next-category model and sizes in {} ({:.0} s)",
        args.run.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Refuses a fresh run whose `--out` already holds one of its inputs (the
/// dataset's files, the pairs, `--config`, `--real`): the run replaces
/// the folder's files.
fn refuse_inputs_in_run_folder(run: &RunArgs, d: &Dataset, pairs: Option<&Path>) -> Result<()> {
    let mut inputs: Vec<PathBuf> = d.files.clone();
    inputs.extend(pairs.map(files_under).unwrap_or_default());
    inputs.extend(run.probe.as_deref().map(files_under).unwrap_or_default());
    inputs.extend(
        run.config
            .iter()
            .chain(&run.real)
            .chain(&run.templates)
            .cloned(),
    );
    let inputs: Vec<&Path> = inputs.iter().map(|p| p.as_path()).collect();
    let outputs = files_under(&run.out);
    let outputs: Vec<&Path> = outputs.iter().map(|p| p.as_path()).collect();
    Ok(refuse_inputs_as_outputs(&outputs, &inputs)?)
}

/// The run's iterations; returns the dataset they trained on and the
/// run's seed.
fn run_iterations(run: &RunArgs, iterations: usize) -> Result<(Dataset, u64)> {
    let d = dataset(&run.data)?;
    let mut config = BootstrapConfig::for_run(
        &d,
        run.seed,
        run.data.train_fraction,
        run.grammar.map(|g| g.grammar()),
        run.config.as_deref(),
    )?;
    if let Some(e) = run.epochs {
        if !(1..=MAX_EPOCHS).contains(&e) {
            bail!("--epochs: must be 1 to {MAX_EPOCHS}, got {e}");
        }
        config.generator_epochs = e;
    }
    let pairs_dir = run.pairs.as_deref().or(d.pairs_dir.as_deref());
    if !run.resume {
        refuse_inputs_in_run_folder(run, &d, pairs_dir)?;
    }
    let pairs = eval_pairs(pairs_dir)?;
    let real = match &run.real {
        Some(p) => Some(placer_data::read_scenes_jsonl(p, placer_data::BadLines::Stop)?.0),
        None => None,
    };
    let probe = match &run.probe {
        Some(dir) => Some(eval_pairs(Some(dir))?),
        None => None,
    };
    let templates = match &run.templates {
        Some(p) => {
            let text = placer_scene::read_document(p)?;
            if let Err(e) = placer_infer::templates::Templates::parse(&text, &d.categories) {
                bail!("--templates {}: {e}", p.display());
            }
            Some(text)
        }
        None => None,
    };
    let sets = EvalSets {
        pairs: &pairs,
        real: real.as_deref(),
        probe: probe.as_deref(),
        templates: templates.as_deref(),
    };
    let start = std::time::Instant::now();
    let mut watch = Watch::for_stderr();
    let records = bootstrap(
        &config,
        &d,
        &sets,
        &run.out,
        iterations,
        run.resume,
        &mut |event: &RunEvent| watch.show(event),
    )?;
    drop(watch);
    let series = |f: fn(&placer_data::Scores) -> f64| -> Vec<f64> {
        records.iter().map(|r| f(&r.val)).collect()
    };
    let plot = ModelDir::new(&run.out).plot();
    let png = placer_viz::plot_iterations(
        &series(|s| s.precision),
        &series(|s| s.recall),
        &series(|s| s.f1),
    );
    write_atomically(&plot, &png)?;
    print!("{}", records_table(&records));
    println!(
        "model in {} (plot {}); {:.0} s this run",
        run.out.display(),
        plot.display(),
        start.elapsed().as_secs_f64()
    );
    Ok((d, config.seed))
}
