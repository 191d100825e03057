//! `placer train` and `placer bootstrap`: a self-training run into `--out`.

use anyhow::Result;
use placer_scene::write_atomically;
use placer_train::bootstrap::{BootstrapConfig, EvalSets, bootstrap, records_table};
use placer_train::layout::ModelDir;

use crate::args::{BootstrapArgs, RunArgs, TrainArgs};
use crate::inputs::{dataset, eval_pairs};

pub fn train(args: TrainArgs) -> Result<()> {
    run_iterations(&args.run, 0)
}

pub fn bootstrap_command(args: BootstrapArgs) -> Result<()> {
    run_iterations(&args.run, args.iters)
}

fn run_iterations(run: &RunArgs, iterations: usize) -> Result<()> {
    let d = dataset(&run.data)?;
    let mut config =
        BootstrapConfig::for_run(&d, run.seed, run.data.train_fraction, run.config.as_deref())?;
    if let Some(e) = run.epochs {
        config.generator_epochs = e;
    }
    if let Some(g) = run.grammar {
        config.generator.grammar = g.grammar();
    }
    let pairs = eval_pairs(run.pairs.as_deref().or(d.pairs_dir.as_deref()))?;
    let real = match &run.real {
        Some(p) => Some(placer_data::read_scenes_jsonl(p, placer_data::BadLines::Stop)?.0),
        None => None,
    };
    let sets = EvalSets {
        pairs: &pairs,
        real: real.as_deref(),
    };
    let start = std::time::Instant::now();
    let records = bootstrap(
        &config,
        &d,
        &sets,
        &run.out,
        iterations,
        run.resume,
        &mut |line: &str| eprintln!("{line}"),
    )?;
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
    Ok(())
}
