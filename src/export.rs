//! `placer export`: scenes (and a mask) as one binary glTF file (the work
//! is in `crates/placer-export`; `docs/export.md`).

use std::path::Path;

use anyhow::{Context, Result, bail};
use placer_data::{BadLines, read_scenes_jsonl};
use placer_dsl::read_mask_npy;
use placer_export::{ExportError, MaskTiles, export_glb};
use placer_scene::{
    DEFAULT_RESOLUTION, Scene, read_scene, refuse_inputs_as_outputs, write_atomically,
};

use crate::args::ExportArgs;

/// A `.jsonl` file's scenes, else the one scene of a `.json` file.
fn read_scenes(path: &Path) -> Result<Vec<Scene>> {
    if path.extension().is_some_and(|e| e == "jsonl") {
        Ok(read_scenes_jsonl(path, BadLines::Stop)?.0)
    } else {
        Ok(vec![read_scene(path)?])
    }
}

pub fn export(args: ExportArgs) -> Result<()> {
    let mut inputs: Vec<&Path> = vec![&args.scenes];
    inputs.extend(args.mask.as_deref());
    refuse_inputs_as_outputs(&[&args.gltf], &inputs)?;
    let resolution = match (args.resolution, &args.mask) {
        (Some(_), None) => bail!("--resolution: only with --mask (it is the mask's grid)"),
        (None, _) => DEFAULT_RESOLUTION,
        (Some(r), Some(_)) if r.is_finite() && r > 0.0 => r,
        (Some(r), Some(_)) => bail!("--resolution: must be a positive number of metres, got {r}"),
    };
    let scenes = read_scenes(&args.scenes)?;
    if scenes.is_empty() {
        bail!("{}: {}", args.scenes.display(), ExportError::NoScenes);
    }
    let mask = match &args.mask {
        None => None,
        Some(path) => {
            let what = || format!("--mask {}", path.display());
            if scenes.len() != 1 {
                return Err(ExportError::MaskForSeveralScenes(scenes.len())).with_context(what);
            }
            Some((read_mask_npy(path)?, what))
        }
    };
    let tiles = match &mask {
        None => None,
        Some((m, what)) => Some(MaskTiles::new(&scenes[0], m, resolution).with_context(what)?),
    };
    let exported = export_glb(&scenes, tiles.as_ref())?;
    for note in &exported.notes {
        eprintln!("placer: note: {}", note.replace('\n', " "));
    }
    write_atomically(&args.gltf, &exported.glb)?;
    println!(
        "{} room{} exported: {}",
        scenes.len(),
        if scenes.len() == 1 { "" } else { "s" },
        args.gltf.display()
    );
    Ok(())
}
