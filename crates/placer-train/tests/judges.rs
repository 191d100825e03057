//! A run with further judges trains each classifier from its own seed into
//! `judges/N/`, and its model folder loads them all; a fresh run without
//! them leaves none behind.

use placer_infer::encode::{Vocabulary, scene_input};
use placer_infer::layout::ModelDir;
use placer_infer::model::TrainedModel;
use placer_model::Classifier;
use placer_train::bootstrap::bootstrap;

mod common;
use common::{four_pairs, tiny_config, tiny_dataset};

#[test]
fn further_judges_are_trained_apart_and_loaded_together() {
    let (d, pairs) = tiny_dataset();
    let sets = four_pairs(&pairs);
    let mut config = tiny_config(Vocabulary::new(d.categories.clone()).num_categories());
    config.judges = 2;
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let quiet = &mut |_: &placer_train::bootstrap::RunEvent| {};
    bootstrap(&config, &d, &sets, &out, 1, false, quiet).unwrap();
    let dir = ModelDir::new(&out);
    assert_eq!(dir.judges(), vec![dir.judge(1), dir.judge(2)]);
    // Scores of the pairs' own placements (a checkpoint's bytes hold random
    // parameter ids, so equal weights are told by what they compute).
    let vocab = Vocabulary::new(d.categories.clone());
    let inputs: Vec<_> = (pairs.iter())
        .map(|p| scene_input(&p.pair.scene, &vocab, &p.pair.query, Some(p.pair.original)))
        .collect();
    let scores = |d: std::path::PathBuf| Classifier::load(d).unwrap().score(&inputs).unwrap();
    let first = scores(dir.classifier());
    assert_ne!(first, scores(dir.judge(1)), "each judge from its own seed");
    assert_ne!(scores(dir.judge(1)), scores(dir.judge(2)));
    let model = TrainedModel::load(&dir).unwrap();
    assert_eq!(model.judge.as_ref().map(|j| j.count()), Some(3));
    // The same run again trains the same judges (seeded).
    let again = tmp.path().join("again");
    bootstrap(&config, &d, &sets, &again, 1, false, quiet).unwrap();
    let again = ModelDir::new(&again);
    assert_eq!(scores(again.classifier()), first);
    assert_eq!(scores(again.judge(2)), scores(dir.judge(2)));
    // A fresh run without judges into the same folder leaves none behind.
    config.judges = 0;
    bootstrap(&config, &d, &sets, &out, 1, false, quiet).unwrap();
    assert!(dir.judges().is_empty());
    assert!(!dir.judges_folder().exists());
    let model = TrainedModel::load(&dir).unwrap();
    assert_eq!(model.judge.as_ref().map(|j| j.count()), Some(1));
    // A judge without the classifier it is averaged with is refused.
    std::fs::remove_dir_all(dir.classifier()).unwrap();
    std::fs::create_dir_all(dir.judge(1)).unwrap();
    let e = TrainedModel::load(&dir).err().expect("refused").to_string();
    assert!(e.contains("judges/1") && e.contains("classifier/"), "{e}");
}
