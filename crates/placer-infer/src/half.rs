//! A model folder in half precision (`placer half-precision`): every
//! checkpoint's weights stored as 16-bit floats, the rest copied, so a
//! model that ships inside the binary takes about half the bytes. It loads
//! and predicts like the folder it came from (the models compute in single
//! precision; only the stored numbers are rounded).

use std::path::Path;

use placer_model::{CONFIG_FILE, MODEL_FILE, copy_in_half_precision};
use placer_scene::io_at;

use crate::InferError;
use crate::layout::{MARKER_FILE, ModelDir};
use crate::model::TrainedModel;

/// Writes the new folder `to` from the model folder `from`: each checkpoint
/// (a folder with `config.json` and `model.bpk`: `generator/`,
/// `classifier/`, `voters/N/`, `next-category/`) as `config.json` and
/// half-precision weights, every other file as it is; `work/` (what a run
/// resumes from), the run's mark and links are left out, as is what only resumes
/// training (optimizer state, best epoch). Written beside `to` and renamed
/// into place, and loaded back before that. Returns the checkpoints
/// written.
pub fn write_half_precision(from: &ModelDir, to: &Path) -> Result<usize, InferError> {
    TrainedModel::load(from)?;
    if to.exists() {
        return Err(InferError::Config(format!(
            "{}: already exists; name a new folder",
            to.display()
        )));
    }
    // A copy inside the folder it copies would copy itself; `to`'s nearest
    // existing folder tells (the folders below it are made by the copy).
    let existing = (to.ancestors().skip(1))
        .map(|a| {
            if a.as_os_str().is_empty() {
                Path::new(".")
            } else {
                a
            }
        })
        .find_map(|a| std::fs::canonicalize(a).ok());
    if let (Ok(root), Some(existing)) = (std::fs::canonicalize(from.root()), existing)
        && existing.starts_with(&root)
    {
        return Err(InferError::Config(format!(
            "{}: inside the model folder {}; name a folder outside it",
            to.display(),
            from.root().display()
        )));
    }
    let temp = placer_scene::temp_sibling(to);
    let written = copy_tree(from.root(), &temp, true).and_then(|n| {
        TrainedModel::load(&ModelDir::new(&temp))?;
        Ok(n)
    });
    let renamed = written.and_then(|n| {
        std::fs::rename(&temp, to).map_err(io_at(to))?;
        Ok(n)
    });
    if renamed.is_err() {
        let _ = std::fs::remove_dir_all(&temp);
    }
    renamed
}

fn copy_tree(from: &Path, to: &Path, top: bool) -> Result<usize, InferError> {
    if from.join(CONFIG_FILE).is_file() && from.join(MODEL_FILE).is_file() {
        copy_in_half_precision(from, to)?;
        return Ok(1);
    }
    std::fs::create_dir_all(to).map_err(io_at(to))?;
    let mut entries: Vec<_> = std::fs::read_dir(from)
        .map_err(io_at(from))?
        .collect::<Result<_, _>>()
        .map_err(io_at(from))?;
    entries.sort_by_key(|e| e.file_name());
    let mut written = 0;
    for e in entries {
        let (src, name) = (e.path(), e.file_name());
        let dst = to.join(&name);
        let kind = e.file_type().map_err(io_at(&src))?;
        if top && (name == "work" || name == MARKER_FILE) {
            continue;
        }
        if kind.is_dir() {
            written += copy_tree(&src, &dst, false)?;
        } else if kind.is_file() {
            std::fs::copy(&src, &dst).map_err(io_at(&src))?;
        }
    }
    Ok(written)
}
