//! What `exec` and `suggest` print and write.

use anyhow::Result;
use placer_dsl::{ExecContext, Mask, Program, mask_to_npy_bytes};
use placer_scene::{Scene, write_all_or_nothing};

use crate::args::PlacementArgs;

/// Writes the mask (`--out`) and picture (`--png`) together, all or nothing.
pub fn write_outputs(
    place: &PlacementArgs,
    scene: &Scene,
    ctx: &ExecContext,
    mask: &Mask,
) -> Result<()> {
    let mut files: Vec<(&std::path::Path, Vec<u8>)> = Vec::new();
    if let Some(out) = &place.out {
        files.push((out, mask_to_npy_bytes(mask)));
    }
    if let Some(png) = &place.png {
        files.push((png, placer_viz::render_png(scene, ctx.grid(), Some(mask))));
    }
    let refs: Vec<(&std::path::Path, &[u8])> =
        files.iter().map(|(p, b)| (*p, b.as_slice())).collect();
    Ok(write_all_or_nothing(&refs)?)
}

/// The `--json` object of a program and its mask; `extra` adds fields.
pub fn mask_json(program: &Program, mask: &Mask, extra: serde_json::Value) -> serde_json::Value {
    let mut out = serde_json::json!({
        "program": program.to_string(),
        "shape": [4, mask.height(), mask.width()],
        "counts": mask.orientation_counts(),
        "total": mask.count(),
    });
    if let (Some(o), serde_json::Value::Object(e)) = (out.as_object_mut(), extra) {
        o.extend(e);
    }
    out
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
