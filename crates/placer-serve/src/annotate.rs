//! `/api/annotations`: drawn masks saved as evaluation pairs (placer-pair/1
//! with its `.npy` beside it) in the `--annotations` folder, which `placer
//! eval --pairs DIR` reads; listed and read back for the page to reopen.

use std::path::{Path, PathBuf};

use placer_dsl::{mask_to_npy_bytes, read_mask_npy};
use placer_scene::{
    bad_file_stem, io_at, parse_pair, read_pair, scene_to_json, write_all_or_nothing,
};
use serde_json::{Value, json};

use crate::api::Refusal;
use crate::app::App;
use crate::place::{Placing, body_mask, original};
use crate::wire::{self, PlaceBody};

fn folder(app: &App) -> Result<&Path, Refusal> {
    app.annotations.as_deref().ok_or_else(|| {
        Refusal::new(
            403,
            "annotations are off: start `placer serve` with --annotations DIR",
        )
    })
}

/// The files of pair `id` in `dir`, once `id` is known to be a plain name.
fn files(dir: &Path, id: &str) -> Result<(PathBuf, PathBuf), Refusal> {
    if let Some(why) = bad_file_stem(id) {
        return Err(Refusal::bad(format!(
            "id {id:?} {why}; it must be a plain file name"
        )));
    }
    Ok((
        dir.join(format!("{id}.json")),
        dir.join(format!("{id}.npy")),
    ))
}

pub fn save(app: &App, body: &[u8]) -> Result<Value, Refusal> {
    let dir = folder(app)?;
    let b: PlaceBody = wire::parse_body(body)?;
    let id =
        b.id.clone()
            .ok_or_else(|| Refusal::bad("id: missing (names the pair's files)"))?;
    let (json_path, npy_path) = files(dir, &id)?;
    let p = Placing::read(app, &b)?;
    let mask = body_mask(&b, &p)?;
    if mask.is_empty() {
        return Err(Refusal::bad("mask: no cell is annotated"));
    }
    let original = original(&b, &p, &mask)?;
    let table = &app.model.placement().vocab.table;
    let holds_humans = p
        .query
        .holds_humans
        .or_else(|| table.get(&p.query.category).map(|c| c.holds_humans))
        .unwrap_or(false);
    let pair = json!({
        "format": "placer-pair/1",
        "id": id,
        "scene": scene_to_json(&p.scene),
        "query": {"category": p.query.category, "size": p.query.size, "holds_humans": holds_humans},
        "original": {"position": original.position, "heading": original.heading},
        "resolution": p.resolution,
        "mask": format!("{id}.npy"),
    });
    let text = format!("{pair:#}\n");
    // What is written must read back as a pair, or nothing is written.
    parse_pair(&text, &json_path.display().to_string(), dir)
        .map_err(|e| Refusal::new(500, format!("the pair would not read back: {e}")))?;
    std::fs::create_dir_all(dir)
        .map_err(io_at(dir))
        .map_err(|e| Refusal::new(500, e.to_string()))?;
    let npy = mask_to_npy_bytes(&mask);
    write_all_or_nothing(&[(&json_path, text.as_bytes()), (&npy_path, &npy)])
        .map_err(|e| Refusal::new(500, e.to_string()))?;
    Ok(json!({
        "id": id,
        "pair": json_path.display().to_string(),
        "mask": npy_path.display().to_string(),
        "cells": mask.count(),
        "counts": mask.orientation_counts(),
    }))
}

/// The ids of the pairs in the folder, sorted.
pub fn list(app: &App) -> Result<Value, Refusal> {
    let dir = folder(app)?;
    let mut ids: Vec<String> = match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                let name = e.file_name().into_string().ok()?;
                name.strip_suffix(".json").map(str::to_string)
            })
            .collect(),
        // Nothing saved yet.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(Refusal::new(500, io_at(dir)(e).to_string())),
    };
    ids.sort();
    Ok(json!({ "annotations": ids }))
}

/// A saved pair with its mask, in the bodies' own format.
pub fn read(app: &App, id: &str) -> Result<Value, Refusal> {
    let dir = folder(app)?;
    let (json_path, _) = files(dir, id)?;
    if !json_path.is_file() {
        return Err(Refusal::not_found(format!(
            "annotation {id:?}: no such pair"
        )));
    }
    let pair = read_pair(&json_path).map_err(|e| Refusal::bad(e.to_string()))?;
    let mask = read_mask_npy(&pair.mask).map_err(|e| Refusal::bad(e.to_string()))?;
    Ok(json!({
        "id": pair.id,
        "scene": scene_to_json(&pair.scene),
        "object": pair.query.category,
        "size": pair.query.size,
        "resolution": pair.resolution,
        "original": {"position": pair.original.position, "heading": pair.original.heading},
        "mask": wire::mask_json(&mask),
    }))
}
