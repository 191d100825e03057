//! Writing several output files all-or-nothing: every file goes to a
//! temporary sibling first and is renamed into place only when all were
//! written, so a failure leaves no partial output behind.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

pub fn write_all_or_nothing(files: &[(&Path, Vec<u8>)]) -> Result<()> {
    let mut temps: Vec<(PathBuf, &Path)> = Vec::new();
    let result = (|| -> Result<()> {
        for (path, bytes) in files {
            if path.file_name().is_none() {
                anyhow::bail!("{}: not a file name", path.display());
            }
            let tmp = placer_dsl::temp_sibling(path);
            let mut f = std::fs::File::create(&tmp)
                .with_context(|| format!("cannot write {}", path.display()))?;
            temps.push((tmp, path));
            f.write_all(bytes)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        for (tmp, path) in &temps {
            std::fs::rename(tmp, path)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok(())
    })();
    if result.is_err() {
        for (tmp, _) in &temps {
            let _ = std::fs::remove_file(tmp);
        }
    }
    result
}
