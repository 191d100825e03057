//! `placer import`: rooms of other formats as placer-scene/1 (the work is
//! in `crates/placer-import`; `docs/import.md`).

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use placer_import::{Format, import_file};
use placer_scene::{refuse_inputs_as_outputs, write_atomically};

use crate::args::{ImportArgs, ImportFormat};

pub fn import(args: ImportArgs) -> Result<()> {
    let format = match args.format {
        ImportFormat::Procthor => Format::Procthor,
        ImportFormat::ThreeDFront => Format::ThreeDFront,
        ImportFormat::Sh3d => Format::Sh3d,
    };
    if args.assets.is_some() && format != Format::Procthor {
        bail!("--assets: only for procthor (3dfront takes --models)");
    }
    if !args.models.is_empty() && format != Format::ThreeDFront {
        bail!("--models: only for 3dfront (procthor takes --assets)");
    }
    let mut inputs: Vec<&Path> = vec![&args.input];
    inputs.extend(args.assets.as_deref());
    inputs.extend(args.models.iter().map(PathBuf::as_path));
    refuse_inputs_as_outputs(&[&args.out], &inputs)?;
    let imported = import_file(
        format,
        &args.input,
        args.assets.as_deref(),
        &args.models.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
    )?;
    for note in &imported.notes {
        eprintln!("placer: note: {}", note.replace('\n', " "));
    }
    write_atomically(&args.out, imported.to_jsonl().as_bytes())?;
    println!(
        "{} rooms imported, {} notes: {}",
        imported.scenes.len(),
        imported.notes.len(),
        args.out.display()
    );
    Ok(())
}
