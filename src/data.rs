//! `placer extract` and `placer eval`.

use std::time::Instant;

use anyhow::{Result, bail};
use placer_data::{
    BadLines, ExtractConfig, FreePredictor, NaivePredictor, Predictor, evaluate, extract_all,
    leave_one_out, read_scenes_jsonl,
};
use placer_scene::{refuse_inputs_as_outputs, write_atomically};

use crate::args::{EvalArgs, ExtractArgs, FitArgs, PredictorArg};
use crate::inputs::{
    categories, category_table, dataset, eval_pairs, model, no_categories_flag, predict_options,
    resolution, tolerance, validity_config,
};

pub fn extract(args: ExtractArgs) -> Result<()> {
    let start = Instant::now();
    let d = dataset(&args.data)?;
    let inputs: Vec<&std::path::Path> = d.files.iter().map(|f| f.as_path()).collect();
    refuse_inputs_as_outputs(&[&args.out], &inputs)?;
    let ex = extract_all(
        &d,
        args.data.train_fraction.unwrap_or(1.0),
        args.seed,
        &ExtractConfig::default(),
        &args.grammar.grammar(),
    )?;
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
        std::fs::create_dir_all(dir).map_err(placer_scene::io_at(dir))?;
    }
    write_atomically(&args.out, lines.as_bytes())?;
    let n = ok.max(1) as f64;
    let skipped = ex.pairs.len() - ok;
    let seconds = start.elapsed().as_secs_f64();
    if args.json {
        let stats = serde_json::json!({
            "data": d.origin,
            "pairs": ex.pairs.len(),
            "extracted": ok,
            "skipped": skipped,
            "skipped_major_collision": ex.collision_skipped,
            "contains_original": contains as f64 / n,
            "mean_mask_cells": cells as f64 / n,
            "constraints_per_program": leaves as f64 / n,
            "seconds": seconds,
            "out": args.out.display().to_string(),
        });
        println!("{stats}");
    } else {
        println!(
            "{} pairs from {}: {ok} programs, {skipped} skipped ({} in scenes with major collisions)",
            ex.pairs.len(),
            d.origin,
            ex.collision_skipped,
        );
        println!(
            "original placement inside its mask: {:.2}%",
            100.0 * contains as f64 / n
        );
        println!("mean mask cells: {:.1}", cells as f64 / n);
        println!("constraints per program: {:.2}", leaves as f64 / n);
        println!("{seconds:.1} s; programs in {}", args.out.display());
    }
    Ok(())
}

pub fn eval(args: EvalArgs) -> Result<()> {
    if args.grid.resolution.is_some() && args.leave_one_out.is_none() {
        bail!(
            "--resolution: evaluation pairs carry their own resolution (each pair file's `resolution`); it applies to --leave-one-out only"
        );
    }
    let config = ExtractConfig {
        resolution: resolution(&args.grid)?,
        validity: validity_config(&args.grid)?,
        ..ExtractConfig::default()
    };
    tolerance(args.tolerance)?;
    if args.model.search && args.predictor != PredictorArg::Model {
        bail!("--search: only --predictor model searches");
    }
    let trained = match args.predictor {
        PredictorArg::Model => {
            no_categories_flag(&args.grid, "eval --predictor model")?;
            Some(model(args.model.model.as_deref())?)
        }
        _ => None,
    };
    let table = match &trained {
        Some(m) => m.vocab.table.clone(),
        None => categories(&args.grid)?,
    };
    let predictor: Box<dyn Predictor + '_> = match (&trained, args.predictor) {
        (Some(m), _) => Box::new(m.predictor(predict_options(&args.model)?)?),
        (None, PredictorArg::Free) => Box::new(FreePredictor),
        (None, _) => Box::new(NaivePredictor(config, args.grammar.grammar())),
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
            for (t, (n, hit, area)) in r.per_room_type.iter().chain(&r.per_category) {
                println!("  {t:<18} {n:>4} objects  hit {hit:.3}  area {area:.3}");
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

pub fn fit(args: FitArgs) -> Result<()> {
    tolerance(args.tolerance)?;
    let table = category_table(args.categories.as_deref())?;
    let pairs = eval_pairs(args.pairs.as_deref())?;
    for (flag, value, low, high) in [
        ("--starts", args.starts, 1, 64),
        ("--term-leaves", args.term_leaves, 1, 8),
        ("--max-terms", args.max_terms, 1, 8),
        ("--refine-passes", args.refine_passes, 0, 4),
    ] {
        if !(low..=high).contains(&value) {
            bail!("{flag}: must be {low} to {high}, got {value}");
        }
    }
    let config = placer_data::FitConfig {
        tolerance: args.tolerance,
        starts: args.starts,
        term_leaves: args.term_leaves,
        max_terms: args.max_terms,
        refine_passes: args.refine_passes,
    };
    let grammar = args.grammar.grammar();
    let report = placer_data::fit(&pairs, &table, &ExtractConfig::default(), &grammar, &config)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        let t = placer_data::EvalTable {
            predictor: "fit".into(),
            tolerance: config.tolerance,
            rows: report.rows.clone(),
            per_category: report.per_category.clone(),
            per_pair: Vec::new(),
        };
        print!(
            "best programs of the {} grammar on {} pairs (t = {} m), {:.1} s\n{}",
            report.grammar,
            pairs.len(),
            config.tolerance,
            report.seconds,
            t.render()
        );
    }
    Ok(())
}
