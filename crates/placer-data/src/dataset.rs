//! Dataset folders (`scene-format.md`): `categories.json`,
//! `scenes/{train,val}.jsonl` and `pairs/val/ID.json` with `ID.npy`; or a
//! plain directory of scene files. A JSON line that does not parse either
//! stops the load or is skipped and counted, as [`BadLines`] says.

use std::path::{Path, PathBuf};

use placer_dsl::{Mask, read_mask_npy};
use placer_scene::{
    CategoryTable, Grid, Pair, Scene, parse_scene, read_categories, read_pair, read_scene,
};

use crate::error::DataError;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BadLines {
    Stop,
    Skip,
}

#[derive(Clone, Debug)]
pub struct Dataset {
    /// Where it came from, for messages.
    pub origin: String,
    pub categories: CategoryTable,
    pub train: Vec<Scene>,
    pub val: Vec<Scene>,
    pub pairs_dir: Option<PathBuf>,
    /// Lines skipped under [`BadLines::Skip`].
    pub skipped_lines: usize,
    /// The files it was read from (none for the embedded sample), so that
    /// no output is ever written over one of them.
    pub files: Vec<PathBuf>,
}

/// A pair with its ground-truth mask.
#[derive(Clone, Debug)]
pub struct EvalPair {
    pub pair: Pair,
    pub truth: Mask,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> DataError + '_ {
    move |error| DataError::Io(placer_scene::io_at(path)(error))
}

pub(crate) fn parse_scenes_jsonl(
    text: &str,
    origin: &str,
    bad: BadLines,
) -> Result<(Vec<Scene>, usize), DataError> {
    parse_scene_lines(text.as_bytes(), origin, bad)
}

/// One scene per line of `bytes`; a line that is not UTF-8 or not a valid
/// scene stops the read (naming its line) or is skipped and counted.
fn parse_scene_lines(
    bytes: &[u8],
    origin: &str,
    bad: BadLines,
) -> Result<(Vec<Scene>, usize), DataError> {
    let mut scenes = Vec::new();
    let mut skipped = 0;
    for (n, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let at = format!("{origin}:{}", n + 1);
        let parsed = match std::str::from_utf8(line) {
            Ok(text) if text.trim().is_empty() => continue,
            Ok(text) => parse_scene(text, &at).map_err(DataError::from),
            Err(e) => Err(DataError::BadLine {
                path: origin.to_string(),
                line: n + 1,
                message: format!("not UTF-8 text ({e})"),
            }),
        };
        match parsed {
            Ok(s) => scenes.push(s),
            Err(_) if bad == BadLines::Skip => skipped += 1,
            Err(e) => return Err(e),
        }
    }
    Ok((scenes, skipped))
}

/// Reads a JSON-lines scene file; returns the scenes and how many lines were skipped.
pub fn read_scenes_jsonl(path: &Path, bad: BadLines) -> Result<(Vec<Scene>, usize), DataError> {
    let bytes = placer_scene::read_limited(path, placer_scene::MAX_LINES_BYTES)?;
    let bytes = bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(&bytes);
    parse_scene_lines(bytes, &path.display().to_string(), bad)
}

fn require(path: PathBuf) -> Result<PathBuf, DataError> {
    if path.exists() {
        Ok(path)
    } else {
        Err(DataError::MissingFile {
            path: path.display().to_string(),
        })
    }
}

/// Loads a dataset folder, or a plain directory of `*.json` / `*.jsonl`
/// scene files (then the embedded category table is used and every scene
/// is a training scene).
pub fn load_dataset(dir: &Path, bad: BadLines) -> Result<Dataset, DataError> {
    if !dir.is_dir() {
        return Err(DataError::MissingFile {
            path: dir.display().to_string(),
        });
    }
    if dir.join("categories.json").exists() || dir.join("scenes").exists() {
        let files = ["categories.json", "scenes/train.jsonl", "scenes/val.jsonl"]
            .map(|f| require(dir.join(f)))
            .into_iter()
            .collect::<Result<Vec<_>, _>>()?;
        let categories = read_categories(&files[0])?;
        let (train, s1) = read_scenes_jsonl(&files[1], bad)?;
        let (val, s2) = read_scenes_jsonl(&files[2], bad)?;
        let pairs = dir.join("pairs/val");
        return Ok(Dataset {
            origin: dir.display().to_string(),
            categories,
            train,
            val,
            pairs_dir: pairs.is_dir().then_some(pairs),
            skipped_lines: s1 + s2,
            files,
        });
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("json" | "jsonl")
            )
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(DataError::MissingFile {
            path: dir.join("categories.json").display().to_string(),
        });
    }
    let mut train = Vec::new();
    let mut skipped = 0;
    for f in &files {
        if f.extension().is_some_and(|e| e == "jsonl") {
            let (s, k) = read_scenes_jsonl(f, bad)?;
            train.extend(s);
            skipped += k;
        } else {
            match read_scene(f) {
                Ok(s) => train.push(s),
                Err(_) if bad == BadLines::Skip => skipped += 1,
                Err(e) => return Err(e.into()),
            }
        }
    }
    Ok(Dataset {
        origin: dir.display().to_string(),
        categories: CategoryTable::embedded(),
        train,
        val: Vec::new(),
        pairs_dir: None,
        skipped_lines: skipped,
        files,
    })
}

pub(crate) fn check_mask_shape(pair: &Pair, mask: &Mask) -> Result<(), DataError> {
    let grid = Grid::for_floor(pair.scene.floor(), pair.resolution)?;
    if (mask.width(), mask.height()) != (grid.width, grid.height) {
        return Err(DataError::MaskShape {
            pair: pair.id.clone(),
            found: format!("[4, {}, {}]", mask.height(), mask.width()),
            expected: format!("[4, {}, {}]", grid.height, grid.width),
        });
    }
    Ok(())
}

/// Loads every `ID.json` pair of a folder with its mask, sorted by id.
pub fn load_pairs(dir: &Path) -> Result<Vec<EvalPair>, DataError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(DataError::Other(format!(
            "{}: no placer-pair/1 files (ID.json) found",
            dir.display()
        )));
    }
    files
        .iter()
        .map(|f| {
            let pair = read_pair(f)?;
            let truth = read_mask_npy(&pair.mask)?;
            check_mask_shape(&pair, &truth)?;
            Ok(EvalPair { pair, truth })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder removed when the test ends, failed or not, with `scenes/`.
    fn temp() -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(d.path().join("scenes")).unwrap();
        d
    }

    #[test]
    fn missing_files_and_bad_lines_are_reported() {
        let dir = temp();
        let d = dir.path();
        std::fs::write(
            d.join("categories.json"),
            include_str!("../../../data/default/categories.json"),
        )
        .unwrap();
        let e = load_dataset(d, BadLines::Stop).unwrap_err().to_string();
        assert!(e.contains("train.jsonl") && e.contains("missing"), "{e}");
        let good = include_str!("../../../data/default/scenes/val.jsonl")
            .lines()
            .next()
            .unwrap();
        std::fs::write(
            d.join("scenes/train.jsonl"),
            format!("{good}\n{{not json\n{good}\n"),
        )
        .unwrap();
        std::fs::write(d.join("scenes/val.jsonl"), format!("{good}\n")).unwrap();
        let e = load_dataset(d, BadLines::Stop).unwrap_err().to_string();
        assert!(e.contains("train.jsonl:2"), "{e}");
        let ds = load_dataset(d, BadLines::Skip).unwrap();
        assert_eq!((ds.train.len(), ds.skipped_lines), (2, 1));
    }

    #[test]
    fn mask_shape_mismatch_is_an_error() {
        let dir = temp();
        let d = dir.path();
        let pair = include_str!("../../../data/default/pairs/val/bedroom-val-0000.json");
        std::fs::write(d.join("p.json"), pair).unwrap();
        let mask_name: String = serde_json::from_str::<serde_json::Value>(pair).unwrap()["mask"]
            .as_str()
            .unwrap()
            .into();
        placer_dsl::write_mask_npy(&d.join(mask_name), &Mask::empty(3, 3)).unwrap();
        let e = load_pairs(d).unwrap_err().to_string();
        assert!(e.contains("mask is [4, 3, 3]"), "{e}");
    }
}
