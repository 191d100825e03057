//! The probe scores the loop's own targets: probe pairs whose masks are the
//! masks of the training pairs' naive programs (iteration 0's targets) must
//! score F1 1 at iteration 0; pairs that are not training pairs of the run
//! are left out, and a probe with none is refused.

use std::sync::Mutex;

use placer_data::{
    Dataset, EvalPair, ExtractConfig, embedded_dataset, embedded_pairs, naive_program,
    pair_contexts, split_scenes, training_pairs,
};
use placer_infer::encode::Vocabulary;
use placer_scene::Pair;
use placer_train::bootstrap::{BootstrapConfig, EvalSets, bootstrap};

mod common;
use common::tiny_config;

/// The bootstrap tests of this file one at a time: the backend has one
/// random generator per process.
static SERIAL: Mutex<()> = Mutex::new(());

/// The embedded dataset cut small, its tiny run config, and six probe
/// pairs of its training pairs whose masks are their naive programs'.
fn small_run() -> (Dataset, BootstrapConfig, Vec<EvalPair>) {
    let mut d = embedded_dataset();
    d.train.truncate(12);
    d.val.truncate(4);
    let vocab = Vocabulary::new(d.categories.clone());
    let config = tiny_config(vocab.num_categories());
    let extract: ExtractConfig = config.extract.into();
    let split = split_scenes(&d.train, config.holdout_fraction, config.seed);
    let pairs = training_pairs(&split.train, config.train_fraction, config.seed);
    let contexts = pair_contexts(&split.train, &pairs, &d.categories, &extract);
    let probe: Vec<EvalPair> = pairs
        .iter()
        .zip(contexts)
        .filter_map(|(p, ctx)| {
            let ctx = ctx?.ok()?;
            let e = naive_program(&ctx, &p.partial, p.original, &extract, &vocab.grammar)?;
            let pair = Pair {
                id: p.id.clone(),
                scene: p.partial.clone(),
                query: p.query.clone(),
                original: p.original,
                resolution: extract.resolution,
                mask: "unused.npy".into(),
            };
            let truth = ctx.executor().run(&e.program);
            Some(EvalPair { pair, truth })
        })
        .take(6)
        .collect();
    assert_eq!(probe.len(), 6);
    (d, config, probe)
}

#[test]
fn iteration_zero_targets_score_one_against_their_own_masks() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (d, config, mut probe) = small_run();
    // A pair of a room the run does not train on is left out.
    let mut stranger = probe[0].clone();
    stranger.pair.scene.id = "not-a-train-room".into();
    probe.push(stranger);

    let eval = embedded_pairs().unwrap();
    let sets = EvalSets {
        pairs: &eval[..2],
        real: None,
        probe: Some(&probe),
        templates: None,
    };
    let tmp = tempfile::tempdir().unwrap();
    let quiet = &mut |_: &placer_train::bootstrap::RunEvent| {};
    let records = bootstrap(&config, &d, &sets, &tmp.path().join("a"), 1, false, quiet).unwrap();
    let first = records[0].probe.as_ref().expect("a probe record");
    assert_eq!(first.pairs, 6);
    assert_eq!(first.targets.f1, 1.0, "{first:?}");
    assert_eq!(first.targets.recall, 1.0);
    assert!(first.model.f1 <= 1.0);
    assert!(records[1].probe.is_some());
    assert!(first.joined.is_none() && records[0].val_joined.is_none());
    assert!(!first.f1_by_room_type.is_empty());
    assert!(
        first
            .f1_by_room_type
            .values()
            .all(|[t, m]| *t == 1.0 && *m <= 1.0)
    );
    let metrics = std::fs::read_to_string(tmp.path().join("a/metrics.jsonl")).unwrap();
    assert!(
        metrics.lines().all(|l| l.contains("\"probe\"")),
        "{metrics}"
    );

    let only_strangers = [probe[6].clone()];
    let sets = EvalSets {
        probe: Some(&only_strangers),
        ..sets
    };
    let e = bootstrap(&config, &d, &sets, &tmp.path().join("b"), 1, false, quiet).unwrap_err();
    assert!(e.to_string().contains("--probe"), "{e}");
}

#[test]
fn a_run_with_templates_scores_targets_and_answers_joined_with_them() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (d, config, probe) = small_run();
    let eval = embedded_pairs().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let quiet = &mut |_: &placer_train::bootstrap::RunEvent| {};
    // Against a wall with the centre 4 m from it holds no piece, so no
    // joined target may take that template's answer: the joined targets
    // are the targets.
    let far = every_category(&d, "instead", "and(attach({0},up),gap({0},4.00,inf))", 1);
    let with = |templates| sets(&eval[..2], &probe, templates);
    let c = tmp.path().join("c");
    let records = bootstrap(&config, &d, &with(Some(&far)), &c, 1, false, quiet).unwrap();
    let probed = records[0].probe.as_ref().unwrap();
    let joined = probed.joined.as_ref().expect("joined figures");
    assert_eq!(joined.targets, probed.targets);
    assert!(records.iter().all(|r| r.val_joined.is_some()));
    assert_eq!(
        std::fs::read_to_string(c.join("templates.json")).unwrap(),
        far
    );
    // Resumed with other templates, or a run started without them resumed
    // with some: refused.
    let against = every_category(&d, "either", "and(attach({0},up),align({0}))", 1);
    let e = bootstrap(&config, &d, &with(Some(&against)), &c, 2, true, quiet).unwrap_err();
    assert!(e.to_string().contains("--templates"), "{e}");
    let bare = tmp.path().join("bare");
    bootstrap(&config, &d, &with(None), &bare, 0, false, quiet).unwrap();
    let e = bootstrap(&config, &d, &with(Some(&far)), &bare, 1, true, quiet).unwrap_err();
    assert!(e.to_string().contains("--templates"), "{e}");
    // Or-ed with "against a wall, aligned with it" each joined target still
    // holds its piece and all of its mask, and more cells.
    let e = tmp.path().join("e");
    let records = bootstrap(&config, &d, &with(Some(&against)), &e, 1, false, quiet).unwrap();
    let joined = records[0].probe.as_ref().unwrap().joined.as_ref().unwrap();
    assert_eq!((joined.targets.hit, joined.targets.recall), (1.0, 1.0));
    assert!(joined.targets.precision < 1.0, "{joined:?}");
    // A fresh run into that folder without templates carries none.
    bootstrap(&config, &d, &with(None), &e, 0, false, quiet).unwrap();
    assert!(!e.join("templates.json").exists());
}

/// The sets of a run on `pairs`, probed on `probe`, with `templates`.
fn sets<'a>(
    pairs: &'a [EvalPair],
    probe: &'a [EvalPair],
    templates: Option<&'a str>,
) -> EvalSets<'a> {
    EvalSets {
        pairs,
        real: None,
        probe: Some(probe),
        templates,
    }
}

/// A templates.json giving every category of `d` one template, `join`ed.
fn every_category(d: &Dataset, join: &str, program: &str, walls: usize) -> String {
    let categories: serde_json::Map<String, serde_json::Value> = (d.categories.categories().iter())
        .map(|c| {
            let entry = serde_json::json!({
                "join": join,
                "templates": [{"program": program, "kinds": vec!["wall"; walls], "pieces": 1}],
            });
            (c.name.clone(), entry)
        })
        .collect();
    serde_json::json!({"format": "placer-templates/1", "categories": categories}).to_string()
}
