//! Outputs written one at a time, as a command makes them, and put in
//! place all together or not at all: so a command with many large outputs
//! (`exec-batch`'s masks) holds one in memory at a time and still replaces
//! nothing when a later one fails.

use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

use crate::files::{
    PathError, Target, check_targets, create_temp, io_at, refuse, same_file, temp_sibling,
};

/// Outputs staged so far; dropped without [`StagedOutputs::commit`], every
/// temporary is removed and nothing was replaced.
#[derive(Default)]
pub struct StagedOutputs {
    staged: Vec<(PathBuf, Staged)>,
}

enum Staged {
    /// A temporary sibling of the target, renamed over it at commit; closed
    /// once written, so a batch of many outputs holds no file open.
    File(tempfile::TempPath),
    /// A character device's bytes, parked in an unnamed temporary file and
    /// written to the device at commit.
    Device(std::fs::File),
}

impl StagedOutputs {
    pub fn new() -> StagedOutputs {
        StagedOutputs::default()
    }

    /// How many outputs are staged.
    pub fn len(&self) -> usize {
        self.staged.len()
    }

    pub fn is_empty(&self) -> bool {
        self.staged.is_empty()
    }

    /// Checks `path` (as [`crate::write_all_or_nothing`] does, and against
    /// the outputs staged before it) and writes `bytes` to its temporary.
    pub fn add(&mut self, path: &Path, bytes: &[u8]) -> Result<(), PathError> {
        let kind = check_targets(&[path])?[0];
        if self
            .staged
            .iter()
            .any(|(p, _)| same_file(p, path) || same_temp_target(p, path))
        {
            return Err(refuse(path, "named for two outputs"));
        }
        let staged = match kind {
            Target::File => {
                let mut f = create_temp(path).map_err(io_at(path))?;
                f.write_all(bytes).map_err(io_at(path))?;
                f.as_file().sync_all().map_err(io_at(path))?;
                Staged::File(f.into_temp_path())
            }
            Target::Device => {
                let mut f = tempfile::tempfile().map_err(io_at(path))?;
                f.write_all(bytes).map_err(io_at(path))?;
                Staged::Device(f)
            }
        };
        self.staged.push((path.to_path_buf(), staged));
        Ok(())
    }

    /// Puts every output in place. Devices are written first, so a failing
    /// one (`/dev/full`) replaces nothing; a device once written cannot be
    /// taken back when a file fails after it. Then every file target that
    /// exists is kept under a temporary name (a hard link, or a copy where
    /// the file system has none), the temporaries are renamed over the
    /// targets, and if a rename fails the targets already replaced get
    /// their old files back (a target that did not exist is removed)
    /// before the error is returned.
    pub fn commit(mut self) -> Result<(), PathError> {
        for (path, staged) in &mut self.staged {
            if let Staged::Device(parked) = staged {
                let mut device = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&*path)
                    .map_err(io_at(path))?;
                parked
                    .rewind()
                    .and_then(|()| std::io::copy(parked, &mut device))
                    .and_then(|_| device.flush())
                    .map_err(io_at(path))?;
            }
        }
        let files: Vec<(PathBuf, tempfile::TempPath)> = std::mem::take(&mut self.staged)
            .into_iter()
            .filter_map(|(path, staged)| match staged {
                Staged::File(tmp) => Some((path, tmp)),
                Staged::Device(_) => None,
            })
            .collect();
        let mut replaced: Vec<(PathBuf, Option<PathBuf>)> = Vec::with_capacity(files.len());
        let mut backups = Vec::with_capacity(files.len());
        for (path, _) in &files {
            match back_up(path) {
                Ok(backup) => backups.push(backup),
                Err(e) => {
                    backups.into_iter().flatten().for_each(remove_quietly);
                    return Err(e);
                }
            }
        }
        for ((path, tmp), backup) in files.into_iter().zip(backups) {
            if let Err(e) = tmp.persist(&path) {
                backup.into_iter().for_each(remove_quietly);
                put_back(replaced);
                return Err(io_at(&path)(e.error));
            }
            replaced.push((path, backup));
        }
        replaced
            .into_iter()
            .filter_map(|(_, backup)| backup)
            .for_each(remove_quietly);
        Ok(())
    }
}

/// Keeps the file now at `path` (if any) under a new temporary name beside
/// it, for [`put_back`].
fn back_up(path: &Path) -> Result<Option<PathBuf>, PathError> {
    if std::fs::symlink_metadata(path).is_err() {
        return Ok(None);
    }
    let linked = temp_sibling(path);
    if std::fs::hard_link(path, &linked).is_ok() {
        return Ok(Some(linked));
    }
    let mut copy = create_temp(path).map_err(io_at(path))?;
    let mut old = std::fs::File::open(path).map_err(io_at(path))?;
    std::io::copy(&mut old, &mut copy).map_err(io_at(path))?;
    let kept = copy
        .into_temp_path()
        .keep()
        .map_err(|e| io_at(path)(e.error))?;
    Ok(Some(kept))
}

/// Undoes the renames of a commit that failed part-way, newest first:
/// each target gets its backup back, or is removed if it had none. Best
/// effort: the error worth reporting is the one that stopped the commit.
fn put_back(replaced: Vec<(PathBuf, Option<PathBuf>)>) {
    for (path, backup) in replaced.into_iter().rev() {
        match backup {
            Some(backup) => {
                let _ = std::fs::rename(backup, &path);
            }
            None => remove_quietly(path),
        }
    }
}

fn remove_quietly(path: PathBuf) {
    let _ = std::fs::remove_file(path);
}

/// Whether two targets not yet existing are still one name (`a/./x`, `a/x`).
fn same_temp_target(a: &Path, b: &Path) -> bool {
    let norm = |p: &Path| -> PathBuf { p.components().collect() };
    norm(a) == norm(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn staged_outputs_are_all_put_in_place_or_none() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let (a, b) = (d.join("a.npy"), d.join("b.npy"));
        std::fs::write(&a, b"old").unwrap();
        let mut s = StagedOutputs::new();
        s.add(&a, b"new a").unwrap();
        assert!(s.add(&d.join(".").join("a.npy"), b"again").is_err());
        s.add(Path::new("/dev/full"), b"x").unwrap();
        assert!(s.commit().is_err());
        assert_eq!(std::fs::read(&a).unwrap(), b"old");
        let mut s = StagedOutputs::new();
        s.add(&a, b"new a").unwrap();
        s.add(&b, b"new b").unwrap();
        s.add(Path::new("/dev/null"), b"x").unwrap();
        drop(s);
        assert_eq!(std::fs::read(&a).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(d).unwrap().count(), 1, "nothing left");
        let mut s = StagedOutputs::new();
        s.add(&a, b"new a").unwrap();
        s.add(&b, b"new b").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read(&b).unwrap(), b"new b");
        assert_eq!(std::fs::read_dir(d).unwrap().count(), 2);
    }

    #[test]
    fn a_rename_that_fails_puts_back_the_files_already_replaced() {
        let d = tempfile::tempdir().unwrap();
        let (a, b, c) = (d.path().join("a"), d.path().join("b"), d.path().join("c"));
        std::fs::write(&a, b"old a").unwrap();
        let mut s = StagedOutputs::new();
        s.add(&a, b"new a").unwrap();
        s.add(&b, b"new b").unwrap();
        s.add(&c, b"new c").unwrap();
        // After the checks, `c` becomes a folder: renaming a file over it fails.
        std::fs::create_dir(&c).unwrap();
        std::fs::write(c.join("inside"), b"x").unwrap();
        let e = s.commit().unwrap_err();
        assert!(e.to_string().starts_with(&c.display().to_string()), "{e}");
        assert_eq!(std::fs::read(&a).unwrap(), b"old a");
        assert!(!b.exists(), "a target that did not exist is removed again");
        let mut left: Vec<_> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        left.sort();
        assert_eq!(left, ["a", "c"], "no temporary or backup is left");
    }
}
