//! The embedded default dataset: a small world-v1 sample (`data/default/`,
//! written by `tools/make_default_sample.py`) compiled into the binary, so
//! every subcommand runs on a fresh clone with no other files.

use std::path::PathBuf;

use placer_scene::{CategoryTable, parse_pair};

use crate::dataset::{BadLines, Dataset, EvalPair, check_mask_shape, parse_scenes_jsonl};
use crate::error::DataError;

include!(concat!(env!("OUT_DIR"), "/embedded_pairs.rs"));

const TRAIN: &str = include_str!("../../../data/default/scenes/train.jsonl");
const VAL: &str = include_str!("../../../data/default/scenes/val.jsonl");

pub fn embedded_dataset() -> Dataset {
    let (train, _) = parse_scenes_jsonl(TRAIN, "embedded train.jsonl", BadLines::Stop)
        .expect("embedded scenes are valid (tested)");
    let (val, _) = parse_scenes_jsonl(VAL, "embedded val.jsonl", BadLines::Stop)
        .expect("embedded scenes are valid (tested)");
    Dataset {
        origin: "embedded default".to_string(),
        categories: CategoryTable::embedded(),
        train,
        val,
        pairs_dir: None,
        skipped_lines: 0,
        files: Vec::new(),
    }
}

pub fn embedded_pairs() -> Result<Vec<EvalPair>, DataError> {
    EMBEDDED_PAIRS
        .iter()
        .map(|(id, json, npy)| {
            let origin = format!("embedded pair {id}");
            let pair = parse_pair(json, &origin, &PathBuf::from("embedded"))?;
            let mask = placer_dsl::read_mask_npy_bytes(npy, &origin)?;
            check_mask_shape(&pair, &mask)?;
            Ok(EvalPair { pair, truth: mask })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_sample_loads() {
        let d = embedded_dataset();
        assert_eq!(d.train.len(), 400);
        assert_eq!(d.val.len(), 80);
        let pairs = embedded_pairs().unwrap();
        assert_eq!(pairs.len(), 40);
        assert!(pairs.iter().all(|p| !p.truth.is_empty()));
    }
}
