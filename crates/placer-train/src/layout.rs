//! The model folder: what `placer train` / `placer bootstrap` write into
//! `--out`, and what `--model DIR` reads back. One type names every file in
//! it, so the writer and the readers cannot drift apart.
//!
//! ```text
//! DIR/
//!   generator/        the generator's checkpoint (config.json, model.bpk)
//!   classifier/       the classifier's checkpoint (bootstrap runs)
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
//! ```
//!
//! A folder that only predicts needs `generator/` and `categories.json`;
//! one that synthesizes rooms also `next-category/` and `sizes.json`.

use std::path::{Path, PathBuf};

use placer_scene::{CategoryTable, parse_categories, read_categories};

use crate::TrainError;

/// Format tag of `categories.json`.
pub const CATEGORIES_FORMAT: &str = "placer-categories/1";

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

    pub fn write_categories(&self, table: &CategoryTable) -> Result<(), TrainError> {
        let json =
            serde_json::json!({"format": CATEGORIES_FORMAT, "categories": table.categories()});
        crate::write_json_atomic(&self.categories(), &json)
    }

    pub fn read_categories(&self) -> Result<CategoryTable, TrainError> {
        Ok(read_categories(&self.categories())?)
    }
}

/// The category table of an embedded model's `categories.json` text.
pub fn embedded_categories(text: &str) -> Result<CategoryTable, TrainError> {
    Ok(parse_categories(text, "shipped model categories")?)
}
