//! `placer exec` and `placer exec-batch`: run given programs on scenes.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use placer_dsl::{mask_to_npy_bytes, parse_program};
use placer_infer::request::{PlaceRequest, size_pair};
use placer_scene::{
    MAX_LINES_BYTES, Scene, StagedOutputs, bad_file_stem, read_limited, read_scene,
    refuse_inputs_as_outputs, scene_from_value,
};
use serde::Deserialize;

use crate::args::{ExecArgs, ExecBatchArgs};
use crate::inputs::{
    category_table, model_categories, place_request, program_arg, request_error, resolution,
    validity_config,
};
use crate::outputs::{mask_json, print_summary, refuse_overwriting_inputs, write_outputs};

pub fn exec(args: ExecArgs) -> Result<()> {
    let place = &args.place;
    let program_file: Vec<PathBuf> = args
        .program
        .strip_prefix('@')
        .map(PathBuf::from)
        .into_iter()
        .collect();
    refuse_overwriting_inputs(place, &program_file)?;
    let table = model_categories()?;
    let request = place_request(place)?;
    let program = program_arg(&args.program)?;
    let placed = placer_infer::request::exec(&table, &request, program)
        .map_err(|e| request_error(e, &place.scene))?;
    write_outputs(place, &request.scene, &placed.ctx, &placed.mask)?;
    if place.json {
        println!(
            "{}",
            mask_json(&placed.program, &placed.mask, serde_json::json!({}))
        );
    } else {
        print_summary(&placed.program, &placed.mask);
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

/// A job's scene, inline or read from a file (returned too: an input).
fn job_scene(
    value: serde_json::Value,
    base: &Path,
    origin: &str,
) -> Result<(Scene, Option<PathBuf>)> {
    Ok(match value {
        serde_json::Value::String(path) => {
            let file = base.join(&path);
            let scene = read_scene(&file).with_context(|| format!("{origin}: scene {path:?}"))?;
            (scene, Some(file))
        }
        v => (scene_from_value(v, origin)?, None),
    })
}

/// Every job is read, checked and executed before anything is put in
/// place; each mask is staged as soon as it is made (so one mask at a time
/// is held in memory), and all are put in place together or none.
pub fn exec_batch(args: ExecBatchArgs) -> Result<()> {
    let bytes = read_limited(&args.jobs, MAX_LINES_BYTES)?;
    if args.out_dir.exists() && !args.out_dir.is_dir() {
        bail!("--out-dir {}: not a folder", args.out_dir.display());
    }
    let made = !args.out_dir.exists();
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("cannot create {}", args.out_dir.display()))?;
    let written = run_jobs(&args, &bytes).and_then(|staged| {
        let n = staged.len();
        staged.commit()?;
        Ok(n)
    });
    match written {
        Ok(n) => {
            println!("{n} masks written to {}", args.out_dir.display());
            Ok(())
        }
        Err(e) => {
            if made {
                let _ = std::fs::remove_dir(&args.out_dir);
            }
            Err(e)
        }
    }
}

/// Runs every job of `bytes` (the jobs file), staging its mask; refuses a
/// target that names one of the batch's inputs.
fn run_jobs(args: &ExecBatchArgs, bytes: &[u8]) -> Result<StagedOutputs> {
    // `--categories` in place of the model's table, for every job alike.
    let table = match &args.grid.categories {
        Some(path) => category_table(Some(path))?,
        None => model_categories()?,
    };
    let config = validity_config(&args.grid)?;
    let res = resolution(&args.grid)?;
    let base = args.jobs.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut staged = StagedOutputs::new();
    let mut targets: Vec<PathBuf> = Vec::new();
    let mut lines_of: HashMap<String, usize> = HashMap::new();
    let mut inputs: Vec<PathBuf> = vec![args.jobs.clone()];
    inputs.extend(args.grid.categories.clone());
    for (n, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let origin = format!("{}:{}", args.jobs.display(), n + 1);
        let line = std::str::from_utf8(line)
            .map_err(|e| anyhow::anyhow!("{origin}: not UTF-8 text ({e})"))?;
        if line.trim().is_empty() {
            continue;
        }
        let job: Job =
            serde_json::from_str(line).with_context(|| format!("{origin}: malformed job"))?;
        if let Some(why) = bad_file_stem(&job.id) {
            bail!(
                "{origin}: id {:?} {why}; it must be a plain file name",
                job.id
            );
        }
        if let Some(first) = lines_of.insert(job.id.clone(), n + 1) {
            bail!("{origin}: id {:?} is used by line {first} too", job.id);
        }
        let (scene, file) = job_scene(job.scene, &base, &origin)?;
        inputs.extend(file);
        let size = size_pair(job.size.as_deref())
            .map_err(anyhow::Error::msg)
            .with_context(|| origin.clone())?;
        let program = parse_program(job.program.trim()).with_context(|| origin.clone())?;
        let request = PlaceRequest {
            size,
            resolution: res,
            validity: config,
            ..PlaceRequest::new(scene, job.object)
        };
        let mask = placer_infer::request::exec(&table, &request, program)
            .with_context(|| origin.clone())?
            .mask;
        let target = args.out_dir.join(format!("{}.npy", job.id));
        let input_refs: Vec<&Path> = inputs.iter().map(|p| p.as_path()).collect();
        refuse_inputs_as_outputs(&[&target], &input_refs)?;
        staged.add(&target, &mask_to_npy_bytes(&mask))?;
        targets.push(target);
    }
    // A later job's scene file may be an earlier job's target.
    let target_refs: Vec<&Path> = targets.iter().map(|p| p.as_path()).collect();
    let input_refs: Vec<&Path> = inputs.iter().map(|p| p.as_path()).collect();
    refuse_inputs_as_outputs(&target_refs, &input_refs)?;
    Ok(staged)
}
