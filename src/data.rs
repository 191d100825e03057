//! `placer extract` and `placer eval`.

use std::time::Instant;

use anyhow::{Context, Result, bail};
use placer_data::{
    BadLines, Dataset, EvalPair, ExtractConfig, FreePredictor, NaivePredictor, Predictor,
    TrainingPair, embedded_dataset, embedded_pairs, evaluate, has_major_collision, leave_one_out,
    load_dataset, load_pairs, naive_program, read_scenes_jsonl, training_pairs,
};
use placer_dsl::ExecContext;
use rayon::prelude::*;

use crate::args::{BadLinesArg, DataArgs, EvalArgs, ExtractArgs, PredictorArg};
use crate::exec::{categories, validity_config};
use crate::output::write_all_or_nothing;

pub fn bad_lines(arg: BadLinesArg) -> BadLines {
    match arg {
        BadLinesArg::Stop => BadLines::Stop,
        BadLinesArg::Skip => BadLines::Skip,
    }
}

pub fn dataset(args: &DataArgs) -> Result<Dataset> {
    let f = args.train_fraction;
    if !(f > 0.0 && f <= 1.0) {
        bail!("--train-fraction: must be in (0, 1], got {f}");
    }
    let d = match &args.data {
        Some(dir) => load_dataset(dir, bad_lines(args.bad_lines))?,
        None => embedded_dataset(),
    };
    if d.skipped_lines > 0 {
        eprintln!(
            "placer: skipped {} malformed lines in {}",
            d.skipped_lines, d.origin
        );
    }
    Ok(d)
}

/// Naive programs of training pairs, in pair order; `None` where extraction
/// failed or the scene was skipped for a major collision.
pub struct Extracted {
    pub pairs: Vec<TrainingPair>,
    pub programs: Vec<Option<placer_data::Extraction>>,
    pub collision_skipped: usize,
}

pub fn extract_all(
    d: &Dataset,
    fraction: f64,
    seed: u64,
    config: &ExtractConfig,
) -> Result<Extracted> {
    let pairs = training_pairs(&d.train, fraction, seed);
    let collided: Vec<bool> = d
        .train
        .iter()
        .map(|s| has_major_collision(s, config.major_collision))
        .collect();
    let programs: Vec<Option<placer_data::Extraction>> = pairs
        .par_iter()
        .map(|p| {
            if collided[p.scene] {
                return Ok(None);
            }
            let ctx = ExecContext::new(
                &p.partial,
                &d.categories,
                p.query.size,
                config.resolution,
                config.validity,
            )
            .with_context(|| p.id.clone())?;
            Ok(naive_program(&ctx, &p.partial, p.original, config))
        })
        .collect::<Result<_>>()?;
    let collision_skipped = pairs.iter().filter(|p| collided[p.scene]).count();
    Ok(Extracted {
        pairs,
        programs,
        collision_skipped,
    })
}

pub fn extract(args: ExtractArgs) -> Result<()> {
    let start = Instant::now();
    let d = dataset(&args.data)?;
    let config = ExtractConfig::default();
    let ex = extract_all(&d, args.data.train_fraction, args.seed, &config)?;
    let mut lines = String::new();
    let (mut ok, mut contains, mut cells, mut leaves) = (0usize, 0usize, 0usize, 0usize);
    for (p, e) in ex.pairs.iter().zip(&ex.programs) {
        if let Some(e) = e {
            ok += 1;
            contains += e.contains_original as usize;
            cells += e.mask.count();
            leaves += e.program.num_leaves();
            let line = serde_json::json!({"pair": p.id, "scene": d.train[p.scene].id, "object": p.object, "program": e.program.to_string()});
            lines += &format!("{line}\n");
        }
    }
    if let Some(dir) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    write_all_or_nothing(&[(&args.out, lines.into_bytes())])?;
    let n = ok.max(1) as f64;
    let stats = serde_json::json!({
        "data": d.origin,
        "pairs": ex.pairs.len(),
        "extracted": ok,
        "skipped": ex.pairs.len() - ok,
        "skipped_major_collision": ex.collision_skipped,
        "contains_original": contains as f64 / n,
        "mean_mask_cells": cells as f64 / n,
        "constraints_per_program": leaves as f64 / n,
        "seconds": start.elapsed().as_secs_f64(),
        "out": args.out.display().to_string(),
    });
    if args.json {
        println!("{stats}");
    } else {
        println!(
            "{} pairs from {}: {} programs, {} skipped ({} in scenes with major collisions)\n\
             original placement inside its mask: {:.2}%\nmean mask cells: {:.1}\nconstraints per program: {:.2}\n{:.1} s; programs in {}",
            ex.pairs.len(),
            d.origin,
            ok,
            ex.pairs.len() - ok,
            ex.collision_skipped,
            100.0 * contains as f64 / n,
            cells as f64 / n,
            leaves as f64 / n,
            start.elapsed().as_secs_f64(),
            args.out.display()
        );
    }
    Ok(())
}

pub fn eval_pairs(dir: Option<&std::path::Path>) -> Result<Vec<EvalPair>> {
    Ok(match dir {
        Some(d) => load_pairs(d)?,
        None => embedded_pairs()?,
    })
}

pub fn eval(args: EvalArgs) -> Result<()> {
    let table = categories(&args.grid)?;
    let config = ExtractConfig {
        resolution: args.grid.resolution,
        validity: validity_config(&args.grid)?,
        ..ExtractConfig::default()
    };
    if !(args.tolerance.is_finite() && args.tolerance >= 0.0) {
        bail!(
            "--tolerance: must be a non-negative number, got {}",
            args.tolerance
        );
    }
    let model = match args.predictor {
        PredictorArg::Model => Some(crate::model::load_model(args.model.as_deref())?),
        _ => None,
    };
    let table = match &model {
        Some(m) => m.vocab.table.clone(),
        None => table,
    };
    let predictor: Box<dyn Predictor + '_> = match (&model, args.predictor) {
        (Some(m), _) => {
            let mut p = placer_train::predictor::ModelPredictor::new(&m.generator, &m.vocab);
            p.vote_over_frames &= !args.single_frame;
            Box::new(p)
        }
        (None, PredictorArg::Free) => Box::new(FreePredictor),
        (None, _) => Box::new(NaivePredictor(config)),
    };
    if let Some(path) = &args.leave_one_out {
        let (scenes, _) = read_scenes_jsonl(path, BadLines::Stop)?;
        let r = leave_one_out(&scenes, predictor.as_ref(), &table, &config, args.tolerance)?;
        if args.json {
            println!("{}", serde_json::to_string(&r)?);
        } else {
            println!(
                "leave-one-out on {} ({} rooms, {} objects), predictor {}:\nhit {:.3}, predicted area {:.3} of the collision-free floor",
                path.display(),
                r.scenes,
                r.objects,
                r.predictor,
                r.hit,
                r.area_fraction
            );
            for (t, (n, hit, area)) in &r.per_room_type {
                println!("  {t:<12} {n:>4} objects  hit {hit:.3}  area {area:.3}");
            }
        }
        return Ok(());
    }
    let pairs = eval_pairs(args.pairs.as_deref())?;
    let t = evaluate(&pairs, predictor.as_ref(), &table, &config, args.tolerance)?;
    if args.json {
        println!("{}", serde_json::to_string(&t)?);
    } else {
        print!(
            "predictor {} on {} pairs (t = {} m)\n{}",
            t.predictor,
            pairs.len(),
            t.tolerance,
            t.render()
        );
    }
    Ok(())
}
