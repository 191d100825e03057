//! The model folder: what `placer train` / `placer bootstrap` write into
//! `--out`, and what `--model DIR` reads back. One type names every file in
//! it, so the writer and the readers cannot drift apart.
//!
//! ```text
//! DIR/
//!   generator/        the generator's checkpoint (config.json, model.bpk)
//!   classifier/       the classifier's checkpoint (bootstrap runs)
//!   judges/1/, …      further classifiers averaged with it ([`crate::judge`])
//!   vote.json         when there: generators voting ([`crate::vote`])
//!   voters/1/, …      the further generators that vote (like generator/)
//!   templates.json    when there: counted templates beside the answer ([`crate::templates`])
//!   next-category/    the next-category model of scene synthesis
//!   sizes.json        the sizes synthesis gives new furniture
//!   categories.json   the category table the models were trained with
//!   config.json       the run's BootstrapConfig (every count and threshold)
//!   state.json        iteration, every pair's program, the records
//!   metrics.jsonl     one IterationRecord per iteration
//!   metrics.png       precision, recall and F1 over the iterations
//!   work/generator/   the generator while it trains (resumable)
//!   work/next-category/  the next-category model while it trains
//!   work/next-category-held-out.txt  the train scenes it held out, by id
//!   .placer-run       the mark of a folder a run made (see [`ModelDir::claim`])
//! ```
//!
//! A folder that only predicts needs `generator/` and `categories.json`;
//! one that synthesizes rooms also `next-category/` and `sizes.json`.

use std::path::{Path, PathBuf};

use placer_scene::{CategoryTable, parse_categories, read_categories};

use crate::InferError;

/// Format tag of `categories.json`.
pub const CATEGORIES_FORMAT: &str = "placer-categories/1";

/// The file that marks a folder a `train` / `bootstrap` run made, and its
/// exact contents: only such a folder (or a new or empty one) is written
/// into, since a run replaces checkpoints and tables wholesale.
pub const MARKER_FILE: &str = ".placer-run";
const MARKER_TEXT: &str = "placer-run/1\n";

/// The folders `folder(1)`, `folder(2)`, … up to the first one missing.
fn numbered(folder: impl Fn(usize) -> PathBuf) -> Vec<PathBuf> {
    (1..).map(folder).take_while(|d| d.is_dir()).collect()
}

#[derive(Clone, Debug)]
pub struct ModelDir {
    root: PathBuf,
}

impl ModelDir {
    pub fn new(root: impl Into<PathBuf>) -> ModelDir {
        ModelDir { root: root.into() }
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    pub fn generator(&self) -> PathBuf {
        self.root.join("generator")
    }

    pub fn classifier(&self) -> PathBuf {
        self.root.join("classifier")
    }

    /// The folder of the further classifiers judged with `classifier/`.
    pub fn judges_folder(&self) -> PathBuf {
        self.root.join("judges")
    }

    /// The `i`-th further classifier judged with `classifier/` (from 1).
    pub fn judge(&self, i: usize) -> PathBuf {
        self.judges_folder().join(i.to_string())
    }

    /// The further classifiers present: `judges/1/`, `judges/2/`, … up to
    /// the first one missing.
    pub fn judges(&self) -> Vec<PathBuf> {
        numbered(|i| self.judge(i))
    }

    /// How many generators must agree ([`crate::vote`]); absent: the
    /// generator alone.
    pub fn vote(&self) -> PathBuf {
        self.root.join("vote.json")
    }

    /// Counted templates joined with the answer ([`crate::templates`]);
    /// absent: the model's answer alone.
    pub fn templates(&self) -> PathBuf {
        self.root.join("templates.json")
    }

    /// The `i`-th further generator that votes (from 1; `generator/` is the
    /// first voter).
    pub fn voter(&self, i: usize) -> PathBuf {
        self.root.join("voters").join(i.to_string())
    }

    /// The further voters present: `voters/1/`, `voters/2/`, … up to the
    /// first one missing.
    pub fn voters(&self) -> Vec<PathBuf> {
        numbered(|i| self.voter(i))
    }

    pub fn next_category(&self) -> PathBuf {
        self.root.join("next-category")
    }

    pub fn sizes(&self) -> PathBuf {
        self.root.join("sizes.json")
    }

    /// The next-category model while it trains; copied to
    /// [`Self::next_category`] when it has finished.
    pub fn work_next_category(&self) -> PathBuf {
        self.root.join("work").join("next-category")
    }

    /// The ids of the train scenes the next-category model held out, one
    /// a line: floors to choose synthesis settings on.
    pub fn next_category_held_out(&self) -> PathBuf {
        self.root.join("work").join("next-category-held-out.txt")
    }

    pub fn categories(&self) -> PathBuf {
        self.root.join("categories.json")
    }

    pub fn config(&self) -> PathBuf {
        self.root.join("config.json")
    }

    pub fn state(&self) -> PathBuf {
        self.root.join("state.json")
    }

    pub fn metrics(&self) -> PathBuf {
        self.root.join("metrics.jsonl")
    }

    pub fn plot(&self) -> PathBuf {
        self.root.join("metrics.png")
    }

    /// The generator's checkpoint while an iteration trains it; copied to
    /// [`Self::generator`] when the iteration has finished.
    pub fn work_generator(&self) -> PathBuf {
        self.root.join("work").join("generator")
    }

    pub fn marker(&self) -> PathBuf {
        self.root.join(MARKER_FILE)
    }

    /// Whether the folder holds the mark of a run (the exact file, not a
    /// link or a look-alike).
    pub fn is_marked(&self) -> bool {
        let m = self.marker();
        std::fs::symlink_metadata(&m).is_ok_and(|md| md.is_file() && md.len() < 64)
            && std::fs::read(&m).is_ok_and(|b| b == MARKER_TEXT.as_bytes())
    }

    /// Makes the folder one a run may write into, before anything else is
    /// written: a new or empty folder is created and marked; a marked one is
    /// taken as it is; anything else (a user's folder, a dataset) is refused,
    /// as is `resume` on a folder without the mark.
    pub fn claim(&self, resume: bool) -> Result<(), InferError> {
        let root = &self.root;
        let shown = root.display();
        if let Ok(m) = std::fs::symlink_metadata(root)
            && !m.is_dir()
        {
            return Err(InferError::Config(format!(
                "{shown}: not a folder; a run writes into a new or empty folder"
            )));
        }
        if self.is_marked() {
            return Ok(());
        }
        if resume {
            return Err(InferError::Config(format!(
                "{shown}: --resume needs a run folder placer made (it has no {MARKER_FILE} mark)"
            )));
        }
        let empty = match std::fs::read_dir(root) {
            Ok(mut entries) => entries.next().is_none(),
            Err(_) => {
                std::fs::create_dir_all(root).map_err(placer_scene::io_at(root))?;
                true
            }
        };
        if !empty {
            return Err(InferError::Config(format!(
                "{shown}: not empty and not a run folder placer made (it has no {MARKER_FILE} mark); choose a new or empty folder"
            )));
        }
        Ok(placer_scene::write_atomically(
            &self.marker(),
            MARKER_TEXT.as_bytes(),
        )?)
    }

    pub fn write_categories(&self, table: &CategoryTable) -> Result<(), InferError> {
        let json =
            serde_json::json!({"format": CATEGORIES_FORMAT, "categories": table.categories()});
        crate::write_json_atomic(&self.categories(), &json)
    }

    pub fn read_categories(&self) -> Result<CategoryTable, InferError> {
        Ok(read_categories(&self.categories())?)
    }
}

/// The category table of an embedded model's `categories.json` text.
pub fn embedded_categories(text: &str) -> Result<CategoryTable, InferError> {
    Ok(parse_categories(text, "shipped model categories")?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_new_empty_or_marked_folders_are_claimed() {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().to_path_buf();
        let new = ModelDir::new(root.join("new"));
        assert!(new.claim(true).is_err(), "--resume needs the mark");
        assert!(!new.root().exists());
        new.claim(false).unwrap();
        assert!(new.is_marked());
        new.claim(true).unwrap();
        let empty = ModelDir::new(root.join("empty"));
        std::fs::create_dir_all(empty.root()).unwrap();
        empty.claim(false).unwrap();
        let user = ModelDir::new(root.join("user"));
        std::fs::create_dir_all(user.root()).unwrap();
        std::fs::write(user.categories(), "mine").unwrap();
        let e = user.claim(false).unwrap_err().to_string();
        assert!(e.contains("user") && e.contains("not empty"), "{e}");
        // A look-alike mark is not the mark.
        std::fs::write(user.marker(), "something else").unwrap();
        assert!(user.claim(false).is_err());
        let linked = ModelDir::new(root.join("linked"));
        std::fs::create_dir_all(linked.root()).unwrap();
        std::fs::write(linked.config(), "{}").unwrap();
        std::os::unix::fs::symlink(new.marker(), linked.marker()).unwrap();
        assert!(linked.claim(false).is_err());
        let file = ModelDir::new(user.categories());
        assert!(
            file.claim(false)
                .unwrap_err()
                .to_string()
                .contains("not a folder")
        );
    }
}
