//! Outputs written one at a time, as a command makes them, and put in
//! place all together or not at all: so a command with many large outputs
//! (`exec-batch`'s masks) holds one in memory at a time and still replaces
//! nothing when a later one fails.

use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

use crate::files::{PathError, Target, check_targets, create_temp, io_at, refuse, same_file};

/// Outputs staged so far; dropped without [`StagedOutputs::commit`], every
/// temporary is removed and nothing was replaced.
#[derive(Default)]
pub struct StagedOutputs {
    staged: Vec<(PathBuf, Staged)>,
}

enum Staged {
    /// A temporary sibling of the target, renamed over it at commit.
    File(tempfile::NamedTempFile),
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
                Staged::File(f)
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

    /// Puts every output in place: devices are written first (so a failing
    /// one, `/dev/full`, replaces nothing), then the temporaries renamed.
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
        for (path, staged) in std::mem::take(&mut self.staged) {
            if let Staged::File(tmp) = staged {
                tmp.persist(&path).map_err(|e| io_at(&path)(e.error))?;
            }
        }
        Ok(())
    }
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
        let d = std::env::temp_dir().join(format!("placer-staged-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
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
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1, "nothing left");
        let mut s = StagedOutputs::new();
        s.add(&a, b"new a").unwrap();
        s.add(&b, b"new b").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read(&b).unwrap(), b"new b");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 2);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
