//! What `exec` and `suggest` print and write.

use std::path::{Path, PathBuf};

use anyhow::Result;
use placer_dsl::{ExecContext, Mask, Program, mask_to_npy_bytes, report};
use placer_scene::{Scene, refuse_inputs_as_outputs, write_all_or_nothing};

use crate::args::PlacementArgs;

/// Refuses `--out` / `--png` naming the scene, the category table or one of
/// `extra` (a program file, a model folder's files): checked before any
/// work is done.
pub fn refuse_overwriting_inputs(place: &PlacementArgs, extra: &[PathBuf]) -> Result<()> {
    let outputs: Vec<&Path> = place
        .out
        .iter()
        .chain(&place.png)
        .map(|p| p.as_path())
        .collect();
    let inputs: Vec<&Path> = std::iter::once(place.scene.as_path())
        .chain(place.grid.categories.as_deref())
        .chain(extra.iter().map(|p| p.as_path()))
        .collect();
    Ok(refuse_inputs_as_outputs(&outputs, &inputs)?)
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
    let refs: Vec<(&Path, &[u8])> = files.iter().map(|(p, b)| (*p, b.as_slice())).collect();
    Ok(write_all_or_nothing(&refs)?)
}

/// The `--json` object of a program and its mask; `extra` adds fields.
pub fn mask_json(program: &Program, mask: &Mask, extra: serde_json::Value) -> serde_json::Value {
    report::with_fields(report::mask_summary(program, mask), extra)
}

/// The two summary lines without `--json`.
pub fn print_summary(program: &Program, mask: &Mask) {
    let c = mask.orientation_counts();
    println!("program: {program}");
    println!(
        "cells: N={} E={} S={} W={} (total {}) on a {}x{} grid",
        c[0],
        c[1],
        c[2],
        c[3],
        mask.count(),
        mask.width(),
        mask.height()
    );
}
