//! Replacing a folder whole (a run's generator by the one just trained) so
//! that a process killed at any point leaves either the old folder or the
//! new one under its name, never neither: the old one is renamed aside,
//! the new one renamed in, and only then is the old one deleted. A folder
//! left aside by a killed run is put back by [`recover_replaced_dir`].

use std::path::{Path, PathBuf};

use crate::files::{PathError, dir_of, io_at};

/// Where [`replace_dir_with_copy`] keeps the old `to` while the new one is
/// renamed in: a fixed hidden sibling, so that a later run can find it.
pub fn set_aside_name(to: &Path) -> PathBuf {
    let name = to.file_name().map(|n| n.to_string_lossy().into_owned());
    dir_of(to).join(format!(".{}.placer-old", name.unwrap_or_default()))
}

/// Finishes a [`replace_dir_with_copy`] that was killed half-way: when `to`
/// is missing and its old folder lies aside, the old one is put back (the
/// new copy never arrived, so the old one is what the run last recorded);
/// when both exist, the new one had arrived and the old one is deleted.
pub fn recover_replaced_dir(to: &Path) -> Result<(), PathError> {
    let aside = set_aside_name(to);
    if std::fs::symlink_metadata(&aside).is_err() {
        return Ok(());
    }
    if std::fs::symlink_metadata(to).is_ok() {
        remove(&aside)
    } else {
        std::fs::rename(&aside, to).map_err(io_at(to))
    }
}

/// Removes a folder, or a file or link in its place.
fn remove(path: &Path) -> Result<(), PathError> {
    let is_dir = std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir());
    if is_dir {
        std::fs::remove_dir_all(path).map_err(io_at(path))
    } else {
        std::fs::remove_file(path).map_err(io_at(path))
    }
}

/// Replaces folder `to` with a copy of the files in folder `from` (not
/// recursive): the copy is made beside `to`, the old `to` renamed aside
/// ([`set_aside_name`]), the copy renamed in, and the old one deleted.
pub fn replace_dir_with_copy(from: &Path, to: &Path) -> Result<(), PathError> {
    use std::os::unix::fs::PermissionsExt;
    recover_replaced_dir(to)?;
    // Created exclusively under a random name; removed when dropped.
    let tmp = tempfile::Builder::new()
        .prefix(".placer-")
        .suffix(".tmp")
        .permissions(std::fs::Permissions::from_mode(0o777))
        .tempdir_in(dir_of(to))
        .map_err(io_at(to))?;
    for e in std::fs::read_dir(from).map_err(io_at(from))? {
        let e = e.map_err(io_at(from))?;
        let mut src = std::fs::File::open(e.path()).map_err(io_at(&e.path()))?;
        let dst = tmp.path().join(e.file_name());
        let mut out = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&dst)
            .map_err(io_at(&dst))?;
        std::io::copy(&mut src, &mut out).map_err(io_at(&e.path()))?;
    }
    let aside = set_aside_name(to);
    let had_old = std::fs::symlink_metadata(to).is_ok();
    if had_old {
        std::fs::rename(to, &aside).map_err(io_at(to))?;
    }
    if let Err(e) = std::fs::rename(tmp.path(), to) {
        if had_old {
            // Best effort: the error below is the one worth reporting.
            let _ = std::fs::rename(&aside, to);
        }
        return Err(io_at(to)(e));
    }
    // Renamed: nothing is left to clean up.
    let _ = tmp.keep();
    if had_old {
        remove(&aside)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder_with(path: &Path, name: &str, bytes: &[u8]) {
        std::fs::create_dir_all(path).unwrap();
        std::fs::write(path.join(name), bytes).unwrap();
    }

    #[test]
    fn a_folder_is_replaced_by_a_copy() {
        let d = tempfile::tempdir().unwrap();
        let (from, to) = (d.path().join("from"), d.path().join("to"));
        folder_with(&from, "x", b"1");
        folder_with(&to, "stale", b"0");
        replace_dir_with_copy(&from, &to).unwrap();
        assert_eq!(std::fs::read(to.join("x")).unwrap(), b"1");
        assert!(!to.join("stale").exists());
        // Nothing is left beside it: no copy, no old folder.
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 2);
        let missing = d.path().join("new");
        replace_dir_with_copy(&from, &missing).unwrap();
        assert_eq!(std::fs::read(missing.join("x")).unwrap(), b"1");
    }

    #[test]
    fn a_replace_killed_between_its_renames_is_recovered() {
        let d = tempfile::tempdir().unwrap();
        let to = d.path().join("generator");
        // Killed after the old folder was renamed aside: the old one is back.
        folder_with(&set_aside_name(&to), "model", b"old");
        recover_replaced_dir(&to).unwrap();
        assert_eq!(std::fs::read(to.join("model")).unwrap(), b"old");
        assert!(!set_aside_name(&to).exists());
        // Killed after the new one was renamed in: the old one is deleted.
        folder_with(&set_aside_name(&to), "model", b"older");
        recover_replaced_dir(&to).unwrap();
        assert_eq!(std::fs::read(to.join("model")).unwrap(), b"old");
        assert!(!set_aside_name(&to).exists());
        // Nothing to recover: nothing changes.
        recover_replaced_dir(&to).unwrap();
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_replace_after_a_killed_one_puts_the_new_copy_in() {
        let d = tempfile::tempdir().unwrap();
        let (from, to) = (d.path().join("from"), d.path().join("to"));
        folder_with(&from, "x", b"new");
        folder_with(&set_aside_name(&to), "x", b"old");
        replace_dir_with_copy(&from, &to).unwrap();
        assert_eq!(std::fs::read(to.join("x")).unwrap(), b"new");
        assert!(!set_aside_name(&to).exists());
    }
}
