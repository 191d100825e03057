//! Writing files so that a failure never leaves half of one behind: every
//! output goes to a short temporary sibling first and is renamed into place
//! only once it is complete. Also the one I/O error type of the project,
//! which names the path it failed on.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use thiserror::Error;

use crate::staged::StagedOutputs;

/// An I/O failure on a named path.
#[derive(Debug, Error)]
#[error("{path}: {error}")]
pub struct PathError {
    pub path: String,
    /// Not a `source` (the message holds it already, and the CLI prints an
    /// error's chain of sources).
    pub error: std::io::Error,
}

/// Longest name [`bad_file_stem`] accepts, in bytes (a file adds its
/// extension).
pub const MAX_FILE_STEM_BYTES: usize = 200;

/// Why `stem` (an id that will name `STEM.json`, `STEM.npy`) cannot name a
/// file inside the folder it is meant for, if it cannot: no separators, no
/// leading dot (so no `..`), no control characters.
pub fn bad_file_stem(stem: &str) -> Option<&'static str> {
    if stem.is_empty() {
        Some("is empty")
    } else if stem.len() > MAX_FILE_STEM_BYTES {
        Some("is longer than 200 bytes")
    } else if stem.starts_with('.') {
        Some("starts with a dot")
    } else if stem
        .chars()
        .any(|c| c == '/' || c == '\\' || c.is_control())
    {
        Some("holds a path separator or a control character")
    } else {
        None
    }
}

/// `map_err(io_at(path))`: turns an `std::io::Error` into a [`PathError`]
/// naming `path`.
pub fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> PathError + '_ {
    move |error| PathError {
        path: shown(path),
        error,
    }
}

/// `path` as an error line shows it: control characters (a NUL, a newline)
/// escaped, so the message stays one printable line.
fn shown(path: &Path) -> String {
    let text = path.display().to_string();
    if !text.chars().any(char::is_control) {
        return text;
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// Largest single-document input (a scene, pair, category table or
/// program file) read, in bytes.
pub const MAX_DOCUMENT_BYTES: u64 = 16 << 20;
/// Largest JSON-lines input (a dataset's scenes, real rooms, batch jobs).
pub const MAX_LINES_BYTES: u64 = 256 << 20;

/// Reads at most `limit` bytes of `path`; a longer input (or an endless
/// one such as `/dev/zero`) is an error naming the limit, found without
/// reading more than `limit + 1` bytes. A FIFO or socket is refused before
/// it is opened (opening one waits for a writer that may never come).
pub fn read_limited(path: &Path, limit: u64) -> Result<Vec<u8>, PathError> {
    use std::io::Read;
    refuse_special_input(path)?;
    let file = std::fs::File::open(path).map_err(io_at(path))?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(io_at(path))?;
    if bytes.len() as u64 > limit {
        return Err(refuse(
            path,
            &format!("larger than the limit of {} MiB", limit >> 20),
        ));
    }
    Ok(bytes)
}

/// Refuses an input that is a FIFO, a socket or a folder: only regular
/// files and character devices (`/dev/zero`, a terminal) are read. A path
/// that does not exist is left to `open` to name.
pub fn refuse_special_input(path: &Path) -> Result<(), PathError> {
    use std::os::unix::fs::FileTypeExt;
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(refuse(path, "is a folder, not a file")),
        Ok(m) if m.is_file() || m.file_type().is_char_device() => Ok(()),
        Ok(_) => Err(refuse(
            path,
            "not a regular file (a FIFO, socket or block device is not read)",
        )),
        Err(_) => Ok(()),
    }
}

/// [`read_limited`] to [`MAX_DOCUMENT_BYTES`], as UTF-8 text.
pub fn read_document(path: &Path) -> Result<String, PathError> {
    String::from_utf8(read_limited(path, MAX_DOCUMENT_BYTES)?)
        .map_err(|e| refuse(path, &format!("not UTF-8 text ({})", e.utf8_error())))
}

/// The folder `path` is in (`.` for a bare name).
pub(crate) fn dir_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// A name for a temporary sibling of `path`, for a writer that must create
/// the file itself (Burn's checkpoint saver): the same folder (so the
/// rename is atomic), a short name that does not grow with the final one,
/// and a random part, so that nobody can plant a link under it beforehand.
/// Writers that take bytes use [`write_all_or_nothing`], whose temporaries
/// are also created exclusively.
pub fn temp_sibling(path: &Path) -> PathBuf {
    use std::hash::{BuildHasher, Hasher};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(NEXT.fetch_add(1, Ordering::Relaxed));
    h.write_u32(std::process::id());
    dir_of(path).join(format!(".placer-{:016x}.tmp", h.finish()))
}

/// Creates a temporary file beside `path`: `O_CREAT|O_EXCL` under a random
/// short name (never through an existing name or link), removed when
/// dropped unless persisted.
pub(crate) fn create_temp(path: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    use std::os::unix::fs::PermissionsExt;
    tempfile::Builder::new()
        .prefix(".placer-")
        .suffix(".tmp")
        // The umask applies, as for any new file (tempfile's default is 0600).
        .permissions(std::fs::Permissions::from_mode(0o666))
        .tempfile_in(dir_of(path))
}

/// Writes `bytes` to `path` atomically (temporary sibling, flushed, renamed).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), PathError> {
    write_all_or_nothing(&[(path, bytes)])
}

/// Writes every `(path, bytes)` or none. Every target is checked before
/// anything is written: no two the same file, each in an existing folder,
/// none a folder, each name short enough and free of NUL bytes. Then each
/// is staged and all are put in place together ([`StagedOutputs`]).
pub fn write_all_or_nothing(files: &[(&Path, &[u8])]) -> Result<(), PathError> {
    let targets: Vec<&Path> = files.iter().map(|(p, _)| *p).collect();
    check_targets(&targets)?;
    let mut staged = StagedOutputs::new();
    for (path, bytes) in files {
        staged.add(path, bytes)?;
    }
    staged.commit()
}

/// What an output path is now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Target {
    /// Absent, or a regular file: written beside and renamed over.
    File,
    /// A character device: written in place.
    Device,
}

pub(crate) fn refuse(path: &Path, why: &str) -> PathError {
    PathError {
        path: shown(path),
        error: std::io::Error::other(why.to_string()),
    }
}

/// Longest file name most file systems take (`NAME_MAX`), in bytes.
const MAX_NAME_BYTES: usize = 255;

/// The checks [`write_all_or_nothing`] makes before writing anything.
pub(crate) fn check_targets(targets: &[&Path]) -> Result<Vec<Target>, PathError> {
    use std::os::unix::fs::FileTypeExt;
    let mut kinds = Vec::with_capacity(targets.len());
    for (i, path) in targets.iter().enumerate() {
        use std::os::unix::ffi::OsStrExt;
        let Some(name) = path.file_name() else {
            return Err(refuse(path, "not a file name"));
        };
        if path.as_os_str().as_bytes().contains(&0) {
            return Err(refuse(path, "the name holds a NUL byte"));
        }
        if name.len() > MAX_NAME_BYTES {
            return Err(refuse(
                path,
                &format!("file name longer than {MAX_NAME_BYTES} bytes"),
            ));
        }
        if targets[..i].iter().any(|p| same_file(p, path)) {
            return Err(refuse(path, "named for two outputs"));
        }
        if !dir_of(path).is_dir() {
            return Err(refuse(path, "its folder does not exist"));
        }
        kinds.push(match std::fs::metadata(path) {
            Err(_) => Target::File,
            Ok(m) if m.is_file() => Target::File,
            Ok(m) if m.is_dir() => return Err(refuse(path, "is a folder")),
            Ok(m) if m.file_type().is_char_device() => Target::Device,
            Ok(_) => return Err(refuse(path, "not a regular file")),
        });
    }
    Ok(kinds)
}

/// Whether two paths name the same existing file (through links too), or
/// are the same path.
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if a == b {
        return true;
    }
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// Refuses an output that would overwrite one of the command's inputs.
pub fn refuse_inputs_as_outputs(outputs: &[&Path], inputs: &[&Path]) -> Result<(), PathError> {
    for out in outputs {
        if inputs.iter().any(|i| same_file(out, i)) {
            return Err(refuse(
                out,
                "is an input of this command; choose another output",
            ));
        }
    }
    Ok(())
}

/// Every file under folder `dir`, its subfolders' too (a few levels; links
/// to folders are not followed): the inputs a command that reads a folder
/// (a model folder) must not write over. An unreadable entry is skipped: it
/// cannot be read as an input either.
pub fn files_under(dir: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let path = e.path();
            match e.file_type() {
                Ok(t) if t.is_dir() && depth < 4 => walk(&path, depth + 1, out),
                Ok(t) if !t.is_dir() => out.push(path),
                _ => {}
            }
            if out.len() >= 100_000 {
                return;
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, 0, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_nothing_and_replaces_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let a = d.join("a.txt");
        std::fs::write(&a, b"old").unwrap();
        let missing = d.join("no-such-folder").join("b.txt");
        let err = write_all_or_nothing(&[(&a, b"new"), (&missing, b"x")]).unwrap_err();
        assert!(err.to_string().contains("no-such-folder"), "{err}");
        assert_eq!(std::fs::read(&a).unwrap(), b"old");
        let left: Vec<_> = std::fs::read_dir(d).unwrap().collect();
        assert_eq!(left.len(), 1, "only a.txt remains");
        write_all_or_nothing(&[(&a, b"new")]).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), b"new");
    }

    #[test]
    fn a_name_at_the_length_limit_still_gets_a_temporary_name() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let long = d.join("n".repeat(250));
        write_atomically(&long, b"ok").unwrap();
        assert_eq!(std::fs::read(&long).unwrap(), b"ok");
        assert!(temp_sibling(&long).file_name().unwrap().len() < 64);
    }

    #[test]
    fn targets_are_all_checked_before_anything_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let (a, b) = (d.join("a.npy"), d.join("b.png"));
        let e = write_all_or_nothing(&[(&a, b"1"), (&a, b"2")]).unwrap_err();
        assert!(e.to_string().contains("two outputs"), "{e}");
        let folder = d.join("existing");
        std::fs::create_dir_all(&folder).unwrap();
        let e = write_all_or_nothing(&[(&a, b"1"), (&folder, b"2")]).unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
        assert!(!a.exists() && !b.exists());
        let left: Vec<_> = std::fs::read_dir(d).unwrap().collect();
        assert_eq!(left.len(), 1, "only the folder");
    }

    #[test]
    fn a_character_device_is_written_as_it_is() {
        let null = Path::new("/dev/null");
        write_all_or_nothing(&[(null, b"ignored")]).unwrap();
        let m = std::fs::metadata(null).unwrap();
        use std::os::unix::fs::FileTypeExt;
        assert!(m.file_type().is_char_device());
    }

    #[test]
    fn an_input_is_never_an_output() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let input = d.join("scene.json");
        std::fs::write(&input, b"{}").unwrap();
        let via_dot = d.join(".").join("scene.json");
        assert!(refuse_inputs_as_outputs(&[&via_dot], &[&input]).is_err());
        assert!(refuse_inputs_as_outputs(&[&d.join("out.npy")], &[&input]).is_ok());
    }

    #[test]
    fn endless_and_oversized_inputs_are_refused_after_the_limit() {
        let e = read_limited(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("limit of 1 MiB"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let f = d.join("x.json");
        std::fs::write(&f, b"{}").unwrap();
        assert_eq!(read_document(&f).unwrap(), "{}");
        std::fs::write(&f, b"\xff").unwrap();
        assert!(read_document(&f).unwrap_err().to_string().contains("UTF-8"));
    }

    #[test]
    fn a_link_planted_at_a_temporary_name_is_never_followed() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let victim = d.join("victim.txt");
        std::fs::write(&victim, b"precious").unwrap();
        // The names the writer once used: `.placer-PID-N.tmp`, N counting up.
        for n in 0..2000 {
            let name = d.join(format!(".placer-{}-{n}.tmp", std::process::id()));
            std::os::unix::fs::symlink(&victim, name).unwrap();
        }
        let out = d.join("out.txt");
        write_atomically(&out, b"new").unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert_eq!(std::fs::read(&out).unwrap(), b"new");
        let a = temp_sibling(&out);
        assert_ne!(a, temp_sibling(&out));
        assert!(a.file_name().unwrap().len() < 64);
    }

    #[test]
    fn a_new_file_is_readable_as_any_new_file() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let out = d.join("out.txt");
        write_atomically(&out, b"x").unwrap();
        let mode = std::fs::metadata(&out).unwrap().permissions().mode();
        let plain = d.join("plain.txt");
        std::fs::write(&plain, b"x").unwrap();
        let want = std::fs::metadata(&plain).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, want & 0o777);
    }

    #[test]
    fn a_failing_device_or_a_bad_name_replaces_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let a = d.join("m.npy");
        std::fs::write(&a, b"old").unwrap();
        let full = Path::new("/dev/full");
        assert!(write_all_or_nothing(&[(&a, b"new"), (full, b"x")]).is_err());
        let long = d.join("p".repeat(300));
        let e = write_all_or_nothing(&[(&a, b"new"), (&long, b"x")]).unwrap_err();
        assert!(e.to_string().contains("longer than 255"), "{e}");
        let nul = d.join("a\0b.png");
        let e = write_all_or_nothing(&[(&a, b"new"), (&nul, b"x")]).unwrap_err();
        assert!(e.to_string().contains("NUL"), "{e}");
        assert_eq!(std::fs::read(&a).unwrap(), b"old");
        let left: Vec<_> = std::fs::read_dir(d).unwrap().collect();
        assert_eq!(left.len(), 1, "only m.npy remains");
    }

    #[test]
    fn a_fifo_or_a_folder_is_not_read() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let fifo = d.join("scene.json");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let e = read_document(&fifo).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let e = read_document(d).unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
        assert!(read_limited(Path::new("/dev/null"), 10).unwrap().is_empty());
    }
}
