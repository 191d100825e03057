//! `placer exec` and `placer exec-batch`: run given programs on scenes.

use std::io::BufRead;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use placer_dsl::{ExecContext, Mask, Program, ValidityConfig, mask_to_npy_bytes, parse_program};
use placer_scene::{CategoryTable, Scene, read_categories, read_scene, scene_from_value};
use serde::Deserialize;

use crate::args::{ExecArgs, ExecBatchArgs, GridArgs, PlacementArgs};
use crate::output::write_all_or_nothing;

pub fn categories(grid: &GridArgs) -> Result<CategoryTable> {
    Ok(match &grid.categories {
        Some(path) => read_categories(path)?,
        None => CategoryTable::embedded(),
    })
}

pub fn validity_config(grid: &GridArgs) -> Result<ValidityConfig> {
    let t = grid.overlap_tolerance;
    if !(t.is_finite() && t >= 0.0) {
        bail!("--overlap-tolerance: must be a non-negative number, got {t}");
    }
    Ok(ValidityConfig {
        overlap_tolerance: t,
        ..ValidityConfig::default()
    })
}

/// The query's size: `--size W D` when given (checked), else the category mean.
pub fn query_size(table: &CategoryTable, category: &str, size: Option<&[f64]>) -> Result<[f64; 2]> {
    if category == "door" {
        bail!("--object: doors are architecture, never the object to place");
    }
    let known = table.require(category).with_context(|| "--object")?;
    match size {
        None => Ok(known.mean_size),
        Some(&[w, d]) if w.is_finite() && d.is_finite() && w > 0.0 && d > 0.0 => Ok([w, d]),
        Some(s) => bail!("--size: width and depth must be positive numbers, got {s:?}"),
    }
}

/// Program text, or the contents of `@FILE`.
pub fn program_arg(arg: &str) -> Result<Program> {
    let (text, origin) = match arg.strip_prefix('@') {
        Some(path) => (
            std::fs::read_to_string(path)
                .with_context(|| format!("cannot read program file {path}"))?,
            path.to_string(),
        ),
        None => (arg.to_string(), "--program".to_string()),
    };
    parse_program(text.trim()).with_context(|| origin)
}

pub fn mask_summary(mask: &Mask) -> String {
    let c: Vec<usize> = (0..4).map(|k| mask.count_orientation(k)).collect();
    format!(
        "cells: N={} E={} S={} W={} (total {}) on a {}x{} grid",
        c[0],
        c[1],
        c[2],
        c[3],
        mask.count(),
        mask.width(),
        mask.height()
    )
}

/// Writes the mask (`--out`) and picture (`--png`) together, all or nothing.
pub fn write_outputs(
    place: &PlacementArgs,
    scene: &Scene,
    ctx: &ExecContext,
    mask: &Mask,
) -> Result<()> {
    let mut files: Vec<(&Path, Vec<u8>)> = Vec::new();
    if let Some(out) = &place.out {
        files.push((out, mask_to_npy_bytes(mask)));
    }
    if let Some(png) = &place.png {
        files.push((png, placer_viz::render_png(scene, ctx.grid(), Some(mask))));
    }
    write_all_or_nothing(&files)
}

/// Cells per orientation, for `--json`.
pub fn counts(mask: &Mask) -> Vec<usize> {
    (0..4).map(|k| mask.count_orientation(k)).collect()
}

pub fn exec(args: ExecArgs) -> Result<()> {
    let place = &args.place;
    let table = categories(&place.grid)?;
    let scene = read_scene(&place.scene)?;
    let size = query_size(&table, &place.object, place.size.as_deref())?;
    let program = program_arg(&args.program)?;
    let ctx = ExecContext::new(
        &scene,
        &table,
        size,
        place.grid.resolution,
        validity_config(&place.grid)?,
    )
    .with_context(|| place.scene.display().to_string())?;
    let mask = ctx.execute(&program).with_context(|| program.to_string())?;
    write_outputs(place, &scene, &ctx, &mask)?;
    if place.json {
        let out = serde_json::json!({
            "program": program.to_string(),
            "shape": [4, mask.height(), mask.width()],
            "counts": counts(&mask),
            "total": mask.count(),
        });
        println!("{out}");
    } else {
        println!("program: {program}");
        println!("{}", mask_summary(&mask));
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
        let size =
            query_size(&table, &job.object, job.size.as_deref()).with_context(|| origin.clone())?;
        let program = parse_program(job.program.trim()).with_context(|| origin.clone())?;
        let ctx = ExecContext::new(&scene, &table, size, args.grid.resolution, config)
            .with_context(|| origin.clone())?;
        let mask = ctx
            .execute(&program)
            .with_context(|| format!("{origin}: {program}"))?;
        let path: PathBuf = args.out_dir.join(format!("{}.npy", job.id));
        write_all_or_nothing(&[(&path, mask_to_npy_bytes(&mask))])?;
        done += 1;
    }
    println!("{done} masks written to {}", args.out_dir.display());
    Ok(())
}
