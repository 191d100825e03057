//! `placer bench`: speed figures as one JSON line (or a short table).

use std::io::BufRead;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use placer_dsl::{ExecContext, Program, ValidityConfig, parse_program};
use placer_scene::{CategoryTable, scene_from_value};
use serde::Deserialize;

use crate::args::{BenchArgs, BenchWhat};

pub fn bench(args: BenchArgs) -> Result<()> {
    match args.what {
        BenchWhat::Exec { set, repeats, json } => bench_exec(&set, repeats, json),
        BenchWhat::Train { steps, json } => {
            let b = placer_model::bench::bench_train(steps.max(1))?;
            if json {
                println!("{}", serde_json::to_string(&b)?);
            } else {
                println!(
                    "generator (batch 64, {} parameters): {:.1} samples/s literal edge attention, {:.1} factored, {:.1} plain\n\
                     classifier (batch {}, {} parameters): {:.1} samples/s literal, {:.1} factored, {:.1} plain",
                    b.generator_params,
                    b.generator_literal,
                    b.generator_factored,
                    b.generator_plain,
                    b.classifier_batch,
                    b.classifier_params,
                    b.classifier_literal,
                    b.classifier_factored,
                    b.classifier_plain
                );
            }
            Ok(())
        }
        BenchWhat::Infer { programs, json } => {
            let b = placer_model::bench::bench_infer(programs.max(1))?;
            if json {
                println!("{}", serde_json::to_string(&b)?);
            } else {
                println!(
                    "greedy decoding: {:.2} ms per program at batch 1, {:.1} programs/s at batch 64",
                    b.greedy_ms_per_program_batch1, b.greedy_programs_per_sec_batch64
                );
            }
            Ok(())
        }
    }
}

#[derive(Deserialize)]
struct BenchScene {
    id: String,
    scene: serde_json::Value,
    object: String,
    size: [f64; 2],
}

#[derive(Deserialize)]
struct BenchProgram {
    scene: String,
    program: String,
}

fn read_lines<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<T>> {
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Vec::new();
    for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line?;
        if !line.trim().is_empty() {
            out.push(
                serde_json::from_str(&line)
                    .with_context(|| format!("{}:{}", path.display(), n + 1))?,
            );
        }
    }
    Ok(out)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn bench_exec(set: &Path, repeats: usize, json: bool) -> Result<()> {
    let table = CategoryTable::embedded();
    let scenes: Vec<BenchScene> = read_lines(&set.join("scenes.jsonl"))?;
    let programs: Vec<BenchProgram> = read_lines(&set.join("programs.jsonl"))?;
    let mut contexts = std::collections::HashMap::new();
    let mut context_us = Vec::new();
    for s in scenes {
        let scene = scene_from_value(s.scene, &s.id)?;
        let start = Instant::now();
        let ctx = ExecContext::new(&scene, &table, s.size, 0.05, ValidityConfig::default())?;
        context_us.push(start.elapsed().as_secs_f64() * 1e6);
        let _ = s.object;
        contexts.insert(s.id, ctx);
    }
    let mut jobs: Vec<(&ExecContext, Program)> = Vec::new();
    for p in &programs {
        let ctx = contexts
            .get(&p.scene)
            .with_context(|| format!("program names unknown scene {}", p.scene))?;
        let program = parse_program(&p.program)?;
        ctx.check(&program).with_context(|| p.program.clone())?;
        jobs.push((ctx, program));
    }
    let mut times = Vec::with_capacity(jobs.len() * repeats);
    let mut executors: std::collections::HashMap<*const ExecContext, placer_dsl::Executor> =
        std::collections::HashMap::new();
    let mut checksum = 0usize;
    let total = Instant::now();
    for _ in 0..repeats.max(1) {
        for (ctx, program) in &jobs {
            let key = *ctx as *const ExecContext;
            let executor = executors.entry(key).or_insert_with(|| ctx.executor());
            let start = Instant::now();
            let out = executor.run_reused(program);
            times.push(start.elapsed().as_secs_f64() * 1e6);
            checksum = checksum.wrapping_add(out.count());
        }
    }
    let seconds = total.elapsed().as_secs_f64();
    times.sort_by(f64::total_cmp);
    context_us.sort_by(f64::total_cmp);
    let run_seconds: f64 = times.iter().sum::<f64>() / 1e6;
    let line = serde_json::json!({
        "programs": times.len(),
        "programs_per_s": times.len() as f64 / run_seconds,
        "p50_us": percentile(&times, 0.5),
        "p99_us": percentile(&times, 0.99),
        "context_p50_us": percentile(&context_us, 0.5),
        "wall_seconds": seconds,
        "checksum_cells": checksum,
    });
    if json {
        println!("{line}");
    } else {
        println!(
            "{} program runs: {:.0} programs/s, p50 {:.2} µs, p99 {:.2} µs (validity per pair p50 {:.0} µs)",
            times.len(),
            times.len() as f64 / run_seconds,
            percentile(&times, 0.5),
            percentile(&times, 0.99),
            percentile(&context_us, 0.5)
        );
    }
    Ok(())
}
