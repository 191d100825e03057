//! Votes at the cell level, measured offline: every generator of the
//! given model folders writes programs for each pair (its frame-voted
//! greedy program, or with `--frames` its greedy program in each of the
//! eight frames, and `--samples N` draws at `--temperature T`), and for
//! each `need` the cells at least `need` programs set are scored against
//! the pairs' masks. Which decoding rule to try before any is built into
//! a model folder (docs/results.md, "Decoding rules, offline").
//!
//!     cargo run --release --locked -p placer-infer --example cell_vote -- \
//!         --pairs ../shared/data/world-v1/pairs/dev --models models/default [--frames] [--samples 8 --temperature 1]

use std::collections::BTreeMap;
use std::path::Path;

use placer_data::{
    EvalPair, ExtractConfig, PredictTask, eval_contexts, eval_tasks, load_pairs, score,
};
use placer_dsl::{Mask, Program};
use placer_infer::layout::ModelDir;
use placer_infer::model::TrainedModel;
use placer_infer::predictor::ModelPredictor;
use placer_model::{DecodeMode, Generator, Symmetry};

/// The categories each row shows besides the room types.
const SHOWN: [&str; 5] = [
    "nightstand",
    "tv_stand",
    "corner_side_table",
    "desk",
    "multi_seat_sofa",
];

struct Args {
    pairs: String,
    models: Vec<String>,
    frames: bool,
    samples: usize,
    temperature: f32,
}

fn args() -> Result<Args, String> {
    let mut a = Args {
        pairs: String::new(),
        models: Vec::new(),
        frames: false,
        samples: 0,
        temperature: 1.0,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag}: a value is missing"));
        match flag.as_str() {
            "--pairs" => a.pairs = value()?,
            "--models" => a.models = value()?.split(',').map(String::from).collect(),
            "--frames" => a.frames = true,
            "--samples" => a.samples = value()?.parse().map_err(|e| format!("--samples: {e}"))?,
            "--temperature" => {
                a.temperature = value()?
                    .parse()
                    .map_err(|e| format!("--temperature: {e}"))?
            }
            _ => return Err(format!("unknown argument {flag}")),
        }
    }
    if a.pairs.is_empty() || a.models.is_empty() {
        return Err("--pairs DIR and --models A,B,... are needed".into());
    }
    Ok(a)
}

/// Per pair, one count per cell `(k, i, j)` of the programs that set it.
struct Counts(Vec<Vec<u16>>);

impl Counts {
    fn add(&mut self, tasks: &[PredictTask], programs: Vec<Option<Program>>) {
        for ((c, t), p) in self.0.iter_mut().zip(tasks).zip(programs) {
            let Some(p) = p else { continue };
            let m = t.ctx.executor().run(&p);
            let (w, h) = (m.width(), m.height());
            for (k, i, j) in m.cells() {
                c[(k * h + i) * w + j] += 1;
            }
        }
    }
}

/// The programs of one generator, each added to `counts`; returns how many.
fn vote_of(
    g: &Generator,
    m: &TrainedModel,
    tasks: &[PredictTask],
    a: &Args,
    counts: &mut Counts,
) -> usize {
    let p = ModelPredictor::new(g, &m.vocab);
    let mut n = 0;
    if a.frames {
        let frames: Vec<Symmetry> = (0..8).map(Symmetry::from_index).collect();
        let per_task = p
            .frame_programs(tasks, DecodeMode::Greedy, &frames)
            .unwrap_or_else(|e| fail(e));
        for f in 0..frames.len() {
            counts.add(
                tasks,
                per_task
                    .iter()
                    .map(|fs| fs[f].clone().map(|x| x.0))
                    .collect(),
            );
            n += 1;
        }
    } else {
        counts.add(tasks, p.greedy_programs(tasks).unwrap_or_else(|e| fail(e)));
        n += 1;
    }
    for s in 0..a.samples {
        let mode = DecodeMode::Sample {
            temperature: a.temperature,
            seed: 1000 + s as u64,
        };
        counts.add(tasks, p.programs(tasks, mode).unwrap_or_else(|e| fail(e)));
        n += 1;
    }
    n
}

/// One row: mean F1, P, R over the pairs, per room type and for [`SHOWN`].
fn row(counts: &Counts, tasks: &[PredictTask], pairs: &[EvalPair], need: usize) -> String {
    let mut all = [0.0f64; 3];
    let mut per: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    for ((c, t), p) in counts.0.iter().zip(tasks).zip(pairs) {
        let (w, h) = (t.ctx.grid().width, t.ctx.grid().height);
        let mut m = Mask::empty(w, h);
        for (x, &n) in c.iter().enumerate() {
            if n as usize >= need {
                m.set(x / (w * h), x / w % h, x % w, true);
            }
        }
        let s = score(&m, &p.truth, t.ctx.grid(), &p.pair.original, 0.1);
        for (a, v) in all.iter_mut().zip([s.f1, s.precision, s.recall]) {
            *a += v;
        }
        for key in [&p.pair.scene.room_type, &p.pair.query.category] {
            let e = per.entry(key.clone()).or_default();
            e.0 += s.f1;
            e.1 += 1;
        }
    }
    let n = pairs.len() as f64;
    let mean = |k: &str| per.get(k).map_or(0.0, |e| e.0 / e.1 as f64);
    let rooms =
        ["bedroom", "diningroom", "library", "livingroom"].map(|r| format!("{:.3}", mean(r)));
    let cats = SHOWN.map(|c| format!("{:.3}", mean(c)));
    format!(
        "need {need:>3}: F1 {:.3} P {:.3} R {:.3} | rooms {} | {}",
        all[0] / n,
        all[1] / n,
        all[2] / n,
        rooms.join(" "),
        cats.join(" ")
    )
}

/// One line on stderr and exit 2, as the binary does.
fn fail(e: impl std::fmt::Display) -> ! {
    eprintln!("cell_vote: {e}");
    std::process::exit(2)
}

fn main() {
    let a = args().unwrap_or_else(|e| fail(e));
    let pairs = load_pairs(Path::new(&a.pairs)).unwrap_or_else(|e| fail(e));
    let models: Vec<TrainedModel> = (a.models.iter())
        .map(|d| TrainedModel::load(&ModelDir::new(d)).unwrap_or_else(|e| fail(e)))
        .collect();
    let table = models[0].vocab.table.clone();
    let contexts = eval_contexts(&pairs, &table, ExtractConfig::default().validity)
        .unwrap_or_else(|e| fail(e));
    let tasks = eval_tasks(&pairs, &contexts, &table);
    let mut counts = Counts(
        (tasks.iter())
            .map(|t| vec![0; 4 * t.ctx.grid().width * t.ctx.grid().height])
            .collect(),
    );
    let mut sources = 0;
    for m in &models {
        for g in std::iter::once(&m.generator).chain(&m.voters) {
            sources += vote_of(g, m, &tasks, &a, &mut counts);
        }
    }
    println!(
        "{} pairs, {sources} programs each; rooms: bedroom dining library living; {}",
        pairs.len(),
        SHOWN.join(" ")
    );
    for need in 1..=sources {
        println!("{}", row(&counts, &tasks, &pairs, need));
    }
}
