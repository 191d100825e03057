//! Data for learning placement programs: dataset folders (and the small
//! sample embedded in the binary), training pairs in placement order, the
//! naive program extraction of the paper's appendix, and the
//! location-distribution metric of `shared/spec/evaluation.md` with its
//! evaluation and leave-one-out drivers.

mod dataset;
mod embedded;
mod error;
mod eval;
mod extract;
mod extract_all;
mod fit;
mod metric;
mod pairs;

pub use dataset::{BadLines, Dataset, EvalPair, load_dataset, load_pairs, read_scenes_jsonl};
pub use embedded::{embedded_dataset, embedded_pairs};
pub use error::DataError;
pub use eval::{
    CategoryRow, EvalRow, EvalTable, FreePredictor, LooReport, NaivePredictor, PairScores,
    PredictTask, Predictor, eval_contexts, eval_tasks, evaluate, leave_one_out,
};
pub use extract::{ExtractConfig, Extraction, has_major_collision, mask_hits, naive_program};
pub use extract_all::{Extracted, extract_all, pair_contexts};
pub use fit::{FitConfig, FitPair, FitReport, fit, fit_program};
pub use metric::{Scores, score};
pub use pairs::{MIN_HELD_OUT_SCENES, SceneSplit, TrainingPair, split_scenes, training_pairs};
