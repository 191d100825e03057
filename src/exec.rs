//! `placer exec` and `placer exec-batch`: run given programs on scenes.

use std::io::BufRead;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use placer_dsl::{ExecContext, mask_to_npy_bytes, parse_program};
use placer_scene::{Scene, read_scene, scene_from_value, write_atomically};
use serde::Deserialize;

use crate::args::{ExecArgs, ExecBatchArgs};
use crate::inputs::{categories, program_arg, query, validity_config};
use crate::outputs::{mask_json, print_summary, write_outputs};

pub fn exec(args: ExecArgs) -> Result<()> {
    let place = &args.place;
    let table = categories(&place.grid)?;
    let scene = read_scene(&place.scene)?;
    let q = query(&table, &place.object, place.size.as_deref())?;
    let program = program_arg(&args.program)?;
    let ctx = ExecContext::new(
        &scene,
        &table,
        q.size,
        place.grid.resolution,
        validity_config(&place.grid)?,
    )
    .with_context(|| place.scene.display().to_string())?;
    let mask = ctx.execute(&program).with_context(|| program.to_string())?;
    write_outputs(place, &scene, &ctx, &mask)?;
    if place.json {
        println!("{}", mask_json(&program, &mask, serde_json::json!({})));
    } else {
        print_summary(&program, &mask);
    }
    Ok(())
}

#[derive(Deserialize)]
struct Job {
    id: String,
    scene: serde_json::Value,
    object: String,
    #[serde(default)]
    size: Option<Vec<f64>>,
    program: String,
}

fn job_scene(value: serde_json::Value, base: &Path, origin: &str) -> Result<Scene> {
    Ok(match value {
        serde_json::Value::String(path) => read_scene(&base.join(path))?,
        v => scene_from_value(v, origin)?,
    })
}

pub fn exec_batch(args: ExecBatchArgs) -> Result<()> {
    let table = categories(&args.grid)?;
    let config = validity_config(&args.grid)?;
    let file = std::fs::File::open(&args.jobs)
        .with_context(|| format!("cannot read {}", args.jobs.display()))?;
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("cannot create {}", args.out_dir.display()))?;
    let base = args.jobs.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut done = 0usize;
    for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
        let origin = format!("{}:{}", args.jobs.display(), n + 1);
        let line = line.with_context(|| origin.clone())?;
        if line.trim().is_empty() {
            continue;
        }
        let job: Job =
            serde_json::from_str(&line).with_context(|| format!("{origin}: malformed job"))?;
        if job.id.is_empty() || job.id.contains(['/', '\\']) || job.id.starts_with('.') {
            bail!("{origin}: id '{}' is not a plain file name", job.id);
        }
        let scene = job_scene(job.scene, &base, &origin)?;
        let q = query(&table, &job.object, job.size.as_deref()).with_context(|| origin.clone())?;
        let program = parse_program(job.program.trim()).with_context(|| origin.clone())?;
        let ctx = ExecContext::new(&scene, &table, q.size, args.grid.resolution, config)
            .with_context(|| origin.clone())?;
        let mask = ctx
            .execute(&program)
            .with_context(|| format!("{origin}: {program}"))?;
        let path: PathBuf = args.out_dir.join(format!("{}.npy", job.id));
        write_atomically(&path, &mask_to_npy_bytes(&mask))?;
        done += 1;
    }
    println!("{done} masks written to {}", args.out_dir.display());
    Ok(())
}
