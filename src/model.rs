//! `placer suggest`, `placer train` and `placer bootstrap`, and finding the
//! model: `--model DIR`, else a `placer-model/` folder beside the binary,
//! else the model embedded at build time.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use placer_data::{EvalPair, PredictTask, Rng};
use placer_dsl::ExecContext;
use placer_model::Generator;
use placer_scene::{CategoryTable, Query, parse_categories, read_categories, read_scene};
use placer_train::bootstrap::{BootstrapConfig, EvalSets, bootstrap as run_bootstrap};
use placer_train::encode::Vocabulary;
use placer_train::predictor::ModelPredictor;

use crate::args::{BootstrapArgs, RunArgs, SuggestArgs, TrainArgs};
use crate::data::{dataset, eval_pairs};
use crate::exec::{counts, mask_summary, query_size, validity_config, write_outputs};
use crate::output::write_all_or_nothing;

pub struct EmbeddedModel {
    pub config: &'static [u8],
    pub weights: &'static [u8],
    pub categories: &'static str,
}

include!(concat!(env!("OUT_DIR"), "/embedded_model.rs"));

/// A loaded model: the generator and the category table it was trained with.
pub struct Model {
    pub generator: Generator,
    pub vocab: Vocabulary,
}

fn load_dir(dir: &Path) -> Result<Model> {
    if !dir.is_dir() {
        bail!("{}: model folder not found", dir.display());
    }
    let table = read_categories(&dir.join("categories.json"))
        .with_context(|| format!("model {}", dir.display()))?;
    let generator = Generator::load(dir.join("generator"))
        .with_context(|| format!("model {}", dir.display()))?;
    Ok(Model {
        generator,
        vocab: Vocabulary::new(table),
    })
}

pub fn load_model(path: Option<&Path>) -> Result<Model> {
    if let Some(p) = path {
        return load_dir(p);
    }
    if let Some(beside) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|d| d.join("placer-model")))
    {
        if beside.is_dir() {
            return load_dir(&beside);
        }
    }
    let Some(embedded) = EMBEDDED_MODEL else {
        bail!("this build ships no model: train one with `placer bootstrap` and pass --model DIR");
    };
    // The model loader reads folders; unpack the embedded files once per
    // content (the name carries a hash of the weights).
    let hash = embedded
        .weights
        .iter()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
            (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
        });
    let dir = std::env::temp_dir().join(format!("placer-model-{hash:016x}"));
    let gen_dir = dir.join("generator");
    if !gen_dir.join("model.bpk").exists() {
        std::fs::create_dir_all(&gen_dir)
            .with_context(|| format!("cannot unpack the shipped model into {}", dir.display()))?;
        placer_dsl::write_atomically(&gen_dir.join("config.json"), embedded.config)?;
        placer_dsl::write_atomically(&dir.join("categories.json"), embedded.categories.as_bytes())?;
        placer_dsl::write_atomically(&gen_dir.join("model.bpk"), embedded.weights)?;
    }
    let table = parse_categories(embedded.categories, "shipped model categories")?;
    Ok(Model {
        generator: Generator::load(&gen_dir).context("shipped model")?,
        vocab: Vocabulary::new(table),
    })
}

pub fn suggest(args: SuggestArgs) -> Result<()> {
    let place = &args.place;
    let model = load_model(args.model.as_deref())?;
    let table: &CategoryTable = &model.vocab.table;
    let scene = read_scene(&place.scene)?;
    let size = query_size(table, &place.object, place.size.as_deref())?;
    let query = Query {
        category: place.object.clone(),
        size,
        holds_humans: None,
    };
    let ctx = ExecContext::new(
        &scene,
        table,
        size,
        place.grid.resolution,
        validity_config(&place.grid)?,
    )
    .with_context(|| place.scene.display().to_string())?;
    let mut predictor = ModelPredictor::new(&model.generator, &model.vocab);
    predictor.vote_over_frames &= !args.single_frame;
    let task = PredictTask {
        scene: &scene,
        query: &query,
        ctx: &ctx,
        categories: table,
        original: placer_scene::Placement {
            position: [0.0, 0.0],
            heading: 0.0,
        },
    };
    let program = predictor
        .greedy_programs(std::slice::from_ref(&task))?
        .remove(0)
        .context("the model produced no executable program for this scene")?;
    let mask = ctx.executor().run(&program);
    write_outputs(place, &scene, &ctx, &mask)?;
    if place.json {
        let mut rng = Rng::new(args.seed);
        let cells: Vec<_> = mask.cells().collect();
        let samples: Vec<serde_json::Value> = (0..cells.len().min(5))
            .map(|_| {
                let (k, i, j) = cells[rng.below(cells.len())];
                serde_json::json!({"position": [ctx.grid().x(j), ctx.grid().y(i)], "heading": 90.0 * k as f64})
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "program": program.to_string(),
                "shape": [4, mask.height(), mask.width()],
                "counts": counts(&mask),
                "total": mask.count(),
                "placements": samples,
            })
        );
    } else {
        println!("program: {program}");
        println!("{}", mask_summary(&mask));
    }
    Ok(())
}

fn run_setup(
    run: &RunArgs,
) -> Result<(
    placer_data::Dataset,
    BootstrapConfig,
    Vec<EvalPair>,
    Option<Vec<placer_scene::Scene>>,
)> {
    let d = dataset(&run.data)?;
    let vocab = Vocabulary::new(d.categories.clone());
    let mut config = match &run.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            serde_json::from_str(&text)
                .with_context(|| format!("{}: not a bootstrap config", path.display()))?
        }
        None => {
            let pairs = placer_data::training_pairs(&d.train, run.data.train_fraction, run.seed);
            let scenes: std::collections::BTreeSet<usize> = pairs.iter().map(|p| p.scene).collect();
            BootstrapConfig::new(vocab.num_categories(), run.seed, run.data.train_fraction)
                .scaled_for(pairs.len(), scenes.len())
        }
    };
    config.seed = run.seed;
    config.train_fraction = run.data.train_fraction;
    if let Some(e) = run.epochs {
        config.generator_epochs = e;
    }
    let pairs_dir: Option<PathBuf> = run.pairs.clone().or_else(|| d.pairs_dir.clone());
    let pairs = eval_pairs(pairs_dir.as_deref())?;
    let real = match &run.real {
        Some(p) => Some(placer_data::read_scenes_jsonl(p, placer_data::BadLines::Stop)?.0),
        None => None,
    };
    Ok((d, config, pairs, real))
}

fn run_iterations(run: &RunArgs, iterations: usize) -> Result<()> {
    let (d, config, pairs, real) = run_setup(run)?;
    let sets = EvalSets {
        pairs: &pairs,
        real: real.as_deref(),
    };
    let start = std::time::Instant::now();
    let records = run_bootstrap(
        &config,
        &d,
        &sets,
        &run.out,
        iterations,
        run.resume,
        &mut |line: &str| eprintln!("{line}"),
    )?;
    let precision: Vec<f64> = records.iter().map(|r| r.val.precision).collect();
    let recall: Vec<f64> = records.iter().map(|r| r.val.recall).collect();
    let f1: Vec<f64> = records.iter().map(|r| r.val.f1).collect();
    let plot = run.out.join("metrics.png");
    write_all_or_nothing(&[(&plot, placer_viz::plot_iterations(&precision, &recall, &f1))])?;
    println!("iteration  precision  recall     F1    hit  loo hit  loo area  changed  seconds");
    for r in &records {
        let opt = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
        println!(
            "{:>9}  {:>9.3}  {:>6.3}  {:>5.3}  {:>5.3}  {:>7}  {:>8}  {:>7}  {:>7.0}",
            r.iteration,
            r.val.precision,
            r.val.recall,
            r.val.f1,
            r.val.hit,
            opt(r.loo_hit),
            opt(r.loo_area),
            r.programs_changed,
            r.seconds.total
        );
    }
    println!(
        "model in {} (plot {}); {:.0} s this run",
        run.out.display(),
        plot.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

pub fn train(args: TrainArgs) -> Result<()> {
    run_iterations(&args.run, 0)
}

pub fn bootstrap(args: BootstrapArgs) -> Result<()> {
    run_iterations(&args.run, args.iters)
}
