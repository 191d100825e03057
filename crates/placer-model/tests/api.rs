//! Public-API tests: parameter count, grammar-valid decoding, determinism, batching,
//! checkpoint save/load/resume and the errors for broken model files.

use placer_dsl::{ConstraintKind, Direction};
use placer_model::program::*;
use placer_model::toy::{
    TOY_NUM_CATEGORIES, nightstand_dataset, paper_direction, paper_kind, random_dataset,
};
use placer_model::*;

mod common;
use common::{device, serial, tiny, tiny_encoder};

#[test]
fn default_models_have_the_documented_sizes() {
    let _serial = serial();
    let g = Generator::new(GeneratorConfig::new(32), &device());
    let c = Classifier::new(ClassifierConfig::new(32), &device());
    // The paper's scale: about two million generator parameters.
    assert!(
        (1_700_000..2_400_000).contains(&g.num_params()),
        "{}",
        g.num_params()
    );
    assert!(
        (400_000..700_000).contains(&c.num_params()),
        "{}",
        c.num_params()
    );
    // Edge attention adds W_ek, W_ev per encoder layer (2 d² each) and the
    // edge embedding W_e per encoder; nothing else.
    let plain = Generator::new(
        GeneratorConfig::new(32).with_encoder(EncoderConfig::new().with_edge_attention(false)),
        &device(),
    );
    let d = 128;
    let edge_embed = (features::NUM_EDGE_FEATURES + 1) * d;
    assert_eq!(
        g.num_params() - plain.num_params(),
        2 * (3 * 2 * d * d + edge_embed)
    );
}

#[test]
fn untrained_sampling_is_always_grammar_valid_and_deterministic() {
    let _serial = serial();
    let data = random_dataset(24, 10, 4);
    let scenes: Vec<SceneInput> = data.into_iter().map(|x| x.0).collect();
    for edge_form in [EdgeForm::Factored, EdgeForm::Literal] {
        let config = tiny(10).with_encoder(tiny_encoder().with_edge_form(edge_form));
        let g = Generator::new(config, &device());
        let mode = DecodeMode::Sample {
            temperature: 2.0,
            seed: 8,
        };
        let a = g.generate(&scenes, mode).unwrap();
        let b = g.generate(&scenes, mode).unwrap();
        assert_eq!(a, b, "same seed, same programs");
        for (p, s) in a.iter().zip(&scenes) {
            let t = ProgramTarget {
                structure: p.structure.clone(),
                leaves: p.leaves.clone(),
            };
            t.validate(s, 15, &LeafGrammar::paper())
                .unwrap_or_else(|e| panic!("{e}: {p:?}"));
            assert!(p.log_prob <= 0.0);
        }
    }
}

#[test]
fn greedy_batched_equals_one_by_one() {
    let _serial = serial();
    let scenes: Vec<SceneInput> = random_dataset(6, 10, 5).into_iter().map(|x| x.0).collect();
    let g = Generator::new(tiny(10), &device());
    let batched = g.generate(&scenes, DecodeMode::Greedy).unwrap();
    for (s, p) in scenes.iter().zip(&batched) {
        let single = g
            .generate(std::slice::from_ref(s), DecodeMode::Greedy)
            .unwrap();
        assert_eq!(single[0].structure, p.structure);
        assert_eq!(single[0].leaves, p.leaves);
    }
}

#[test]
fn reachable_by_arm_only_points_at_holds_humans() {
    let _serial = serial();
    let scenes: Vec<SceneInput> = random_dataset(32, 10, 6).into_iter().map(|x| x.0).collect();
    let g = Generator::new(tiny(10), &device());
    let out = g
        .generate(
            &scenes,
            DecodeMode::Sample {
                temperature: 5.0,
                seed: 1,
            },
        )
        .unwrap();
    let mut seen = 0;
    for (p, s) in out.iter().zip(&scenes) {
        for l in &p.leaves {
            if l.kind == paper_kind(ConstraintKind::ReachableByArm) {
                seen += 1;
                assert!(s.holds_humans_ref[l.reference]);
                assert!(Direction::SIDES.map(paper_direction).contains(&l.direction));
            }
        }
    }
    assert!(
        seen > 0,
        "temperature 5 should sample some reachable_by_arm leaves"
    );
}

#[test]
fn checkpoint_roundtrip_resume_and_errors() {
    let _serial = serial();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ckpt");
    let data = nightstand_dataset(64, 2);
    let (train, val) = data.split_at(48);
    let config = tiny(TOY_NUM_CATEGORIES);
    let tc = TrainConfig::new().with_epochs(2).with_batch_size(16);
    let (g, h) = Generator::train_on(
        &config,
        &tc,
        TrainData {
            train,
            val,
            checkpoint: Some(&dir),
            resume: false,
        },
        &device(),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(h.len(), 2);
    assert!(h[0].val_loss.is_some() && h[0].val_accuracy.is_some());
    for f in [CONFIG_FILE, MODEL_FILE, OPTIMIZER_FILE, PROGRESS_FILE] {
        assert!(dir.join(f).exists(), "{f} written");
    }
    // Loaded model decodes exactly like the trained one.
    let loaded = Generator::load_on(&dir, &device()).unwrap();
    let scenes: Vec<SceneInput> = val.iter().map(|x| x.0.clone()).collect();
    assert_eq!(
        loaded.generate(&scenes, DecodeMode::Greedy).unwrap(),
        g.generate(&scenes, DecodeMode::Greedy).unwrap()
    );
    assert!((loaded.loss(val).unwrap() - g.loss(val).unwrap()).abs() < 1e-4);
    // Resume continues at epoch 3 instead of starting over.
    let tc4 = tc.clone().with_epochs(4);
    let (_, h2) = Generator::train_on(
        &config,
        &tc4,
        TrainData {
            train,
            val,
            checkpoint: Some(&dir),
            resume: true,
        },
        &device(),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(
        h2.iter().map(|r| r.epoch).collect::<Vec<_>>(),
        vec![1, 2, 3, 4]
    );
    assert_eq!(h2[..2], h[..]);
    // Wrong kind.
    assert!(matches!(
        Classifier::load_on(&dir, &device()),
        Err(ModelError::WrongKind { .. })
    ));
    // Missing directory.
    assert!(matches!(
        Generator::load_on(dir.join("nope"), &device()),
        Err(ModelError::MissingFile { .. })
    ));
    // Truncated weights.
    let bytes = std::fs::read(dir.join(MODEL_FILE)).unwrap();
    std::fs::write(dir.join(MODEL_FILE), &bytes[..bytes.len() / 2]).unwrap();
    let err = Generator::load_on(&dir, &device()).unwrap_err();
    assert!(matches!(err, ModelError::Weights { .. }), "{err}");
    // Wrong version.
    let cfg = std::fs::read_to_string(dir.join(CONFIG_FILE)).unwrap();
    std::fs::write(
        dir.join(CONFIG_FILE),
        cfg.replace("\"format_version\": 1", "\"format_version\": 99"),
    )
    .unwrap();
    assert!(matches!(
        Generator::load_on(&dir, &device()),
        Err(ModelError::WrongVersion { found: 99, .. })
    ));
    // Garbage config.
    std::fs::write(dir.join(CONFIG_FILE), "{ not json").unwrap();
    assert!(matches!(
        Generator::load_on(&dir, &device()),
        Err(ModelError::BadConfig { .. })
    ));
}

#[test]
fn classifier_learns_a_simple_rule_and_roundtrips() {
    let _serial = serial();
    learns_the_toy_rule_and_roundtrips(None);
}

/// The raster branch trains beside the encoder, is saved in the config and
/// scores the same after loading; a raster the network cannot halve four
/// times is refused before training.
#[test]
fn classifier_with_a_raster_learns_it_too() {
    let _serial = serial();
    let raster = RasterConfig {
        width: 8,
        out: 32,
        ..RasterConfig::default()
    };
    learns_the_toy_rule_and_roundtrips(Some(raster.clone()));
    let mut config = ClassifierConfig::new(TOY_NUM_CATEGORIES);
    config.raster = Some(RasterConfig {
        grid: raster::RasterGrid {
            cells: 40,
            resolution: 0.1,
        },
        ..raster
    });
    let data: Vec<(SceneInput, bool)> = nightstand_dataset(4, 1)
        .into_iter()
        .map(|(s, _)| (s, true))
        .collect();
    let train = TrainData {
        train: &data,
        val: &data,
        checkpoint: None,
        resume: false,
    };
    let err = Classifier::train_on(&config, &TrainConfig::new(), train, &device(), &mut |_| {})
        .unwrap_err();
    assert!(err.to_string().contains("multiple of 16"), "{err}");
}

fn learns_the_toy_rule_and_roundtrips(raster: Option<RasterConfig>) {
    // "Real" iff the query nightstand sits near the bed (a geometric rule on the query token).
    let mut data = Vec::new();
    for (k, (mut s, _)) in nightstand_dataset(160, 3).into_iter().enumerate() {
        let real = k % 2 == 0;
        let q = s.query;
        s.tokens[q].position = if real {
            s.tokens[5].position
        } else {
            [-s.tokens[5].position[0], -s.tokens[5].position[1]]
        };
        data.push((s, real));
    }
    let (train, val) = data.split_at(128);
    let mut config = ClassifierConfig::new(TOY_NUM_CATEGORIES).with_encoder(
        EncoderConfig::new()
            .with_d_model(32)
            .with_d_ff(64)
            .with_encoder_layers(2)
            .with_category_dim(8),
    );
    config.raster = raster;
    let tc = TrainConfig::new()
        .with_epochs(15)
        .with_batch_size(32)
        .with_learning_rate(3e-3);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("cls");
    let (c, h) = Classifier::train_on(
        &config,
        &tc,
        TrainData {
            train,
            val,
            checkpoint: Some(&dir),
            resume: false,
        },
        &device(),
        &mut |r| stderr_progress(r),
    )
    .unwrap();
    assert!(
        h.last().unwrap().val_accuracy.unwrap() >= 0.9,
        "{:?}",
        h.last()
    );
    let scenes: Vec<SceneInput> = val.iter().map(|x| x.0.clone()).collect();
    let p = c.score(&scenes).unwrap();
    assert!(p.iter().all(|v| (0.0..=1.0).contains(v)));
    let loaded = Classifier::load_on(&dir, &device()).unwrap();
    assert_eq!(loaded.config(), &config);
    let q = loaded.score(&scenes).unwrap();
    assert!(p.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-5));
}

#[test]
fn invalid_inputs_are_errors_not_panics() {
    let _serial = serial();
    let g = Generator::new(tiny(3), &device());
    let (mut s, _) = nightstand_dataset(1, 1).pop().unwrap();
    s.tokens[0].category = 7;
    assert!(matches!(
        g.generate(&[s], DecodeMode::Greedy),
        Err(ModelError::InvalidInput(_))
    ));
    let (s, _) = nightstand_dataset(1, 1).pop().unwrap();
    assert!(
        g.generate(
            &[s],
            DecodeMode::Sample {
                temperature: 0.0,
                seed: 0
            }
        )
        .is_err()
    );
}

#[test]
fn early_stopping_keeps_the_best_epoch_and_resumes_to_the_same_end() {
    let _serial = serial();
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("early");
    // A small training set and a validation set it says nothing about:
    // fitting the first makes the second's loss rise after a while.
    let train = random_dataset(24, TOY_NUM_CATEGORIES, 3);
    let val = random_dataset(24, TOY_NUM_CATEGORIES, 4);
    let config = tiny(TOY_NUM_CATEGORIES);
    // One batch: validation then sees the whole set at once, as `loss` does.
    let tc = TrainConfig::new()
        .with_epochs(30)
        .with_batch_size(24)
        .with_learning_rate(1e-2)
        .with_patience(2);
    let fit = |dir: &std::path::Path, resume: bool, progress: &mut dyn FnMut(&TrainProgress)| {
        Generator::train_on(
            &config,
            &tc,
            TrainData {
                train: &train,
                val: &val,
                checkpoint: Some(dir),
                resume,
            },
            &device(),
            progress,
        )
    };
    let whole = root.join("whole");
    let (g, h) = fit(&whole, false, &mut |_| {}).unwrap();
    let losses: Vec<f32> = h.iter().map(|r| r.val_loss.unwrap()).collect();
    let best = losses
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .unwrap()
        .0;
    assert!(h.len() < 30, "stopped early: {losses:?}");
    assert_eq!(
        h.len(),
        best + 1 + 2,
        "two epochs past the best: {losses:?}"
    );
    // The returned and the saved model are the best epoch's.
    assert!((g.loss(&val).unwrap() - losses[best]).abs() < 1e-4);
    let saved = Generator::load_on(&whole, &device()).unwrap();
    assert!((saved.loss(&val).unwrap() - losses[best]).abs() < 1e-4);
    // Killed in the epoch after the best one, or in the one after that
    // (the best weights then come back from best.bpk), and resumed: the
    // same epochs and the same model.
    let figures = |h: &[EpochReport]| -> Vec<(usize, f32, Option<f32>)> {
        h.iter()
            .map(|r| (r.epoch, r.train_loss, r.val_loss))
            .collect()
    };
    for kill in [best + 2, best + 3] {
        let broken = root.join(format!("broken-{kill}"));
        let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            fit(&broken, false, &mut |p| {
                if let TrainProgress::Epoch(r) = p {
                    assert!(r.epoch < kill, "killed")
                }
            })
        }));
        assert!(killed.is_err());
        let (g2, h2) = fit(&broken, true, &mut |_| {}).unwrap();
        assert_eq!(figures(&h2), figures(&h), "killed in epoch {kill}");
        assert!((g2.loss(&val).unwrap() - losses[best]).abs() < 1e-4);
    }
}

#[test]
fn augmented_training_is_seeded_and_remembered_by_the_checkpoint() {
    let _serial = serial();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("aug");
    let data = nightstand_dataset(64, 3);
    let (train, val) = data.split_at(48);
    let config = tiny(TOY_NUM_CATEGORIES);
    let fit = |augment: bool, checkpoint: Option<&std::path::Path>| {
        let tc = TrainConfig::new()
            .with_epochs(2)
            .with_batch_size(16)
            .with_augment(augment);
        Generator::train_on(
            &config,
            &tc,
            TrainData {
                train,
                val,
                checkpoint,
                resume: false,
            },
            &device(),
            &mut |_| {},
        )
        .unwrap()
    };
    let (g, h) = fit(true, Some(&dir));
    let (_, again) = fit(true, None);
    let (plain, h_plain) = fit(false, None);
    let losses = |h: &[EpochReport]| h.iter().map(|r| r.train_loss).collect::<Vec<_>>();
    assert_eq!(losses(&h), losses(&again), "same seed, same symmetries");
    assert_ne!(
        losses(&h),
        losses(&h_plain),
        "augmentation changes what is trained on"
    );
    // Validation is never transformed: the same weights give the same figure.
    assert!((h.last().unwrap().val_loss.unwrap() - g.loss(val).unwrap()).abs() < 1e-4);
    assert!(g.trained_on_symmetries() && !plain.trained_on_symmetries());
    let loaded = Generator::load_on(&dir, &device()).unwrap();
    assert!(loaded.trained_on_symmetries());
    let resaved = dir.join("resaved");
    loaded.save(&resaved).unwrap();
    assert!(
        Generator::load_on(&resaved, &device())
            .unwrap()
            .trained_on_symmetries()
    );
    plain.save(&resaved).unwrap();
    assert!(
        !Generator::load_on(&resaved, &device())
            .unwrap()
            .trained_on_symmetries()
    );
}

#[test]
fn a_checkpoint_in_a_grammar_this_build_does_not_execute_is_refused() {
    let _serial = serial();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("grammar");
    let g = Generator::new(tiny(10), &device());
    g.save(&dir).unwrap();
    assert_eq!(
        Generator::load(&dir).unwrap().config().grammar,
        LeafGrammar::paper()
    );
    let path = dir.join(CONFIG_FILE);
    let mut config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    // A checkpoint written before grammars (and frames) were recorded reads
    // as the paper's grammar in the room's frame.
    config["model"].as_object_mut().unwrap().remove("grammar");
    config["model"].as_object_mut().unwrap().remove("frame");
    std::fs::write(&path, config.to_string()).unwrap();
    let old = Generator::load(&dir).unwrap();
    assert_eq!(old.config().grammar, LeafGrammar::paper());
    assert_eq!(old.config().encoder.frame, Frame::Room);
    let mut v2 = serde_json::to_value(LeafGrammar::paper()).unwrap();
    v2["kinds"][0]["name"] = "hover".into();
    config["model"]["grammar"] = v2;
    std::fs::write(&path, config.to_string()).unwrap();
    let e = Generator::load(&dir).unwrap_err().to_string();
    assert!(
        e.contains("hover") && e.contains("unknown to this build"),
        "{e}"
    );
}

#[test]
fn a_relative_frame_model_does_not_see_a_quarter_turn() {
    let _serial = serial();
    // The generator's query waits at the centre facing +x.
    let scenes: Vec<SceneInput> = random_dataset(6, 10, 11)
        .into_iter()
        .map(|(mut s, _)| {
            let q = s.query;
            s.tokens[q].position = [0.0, 0.0];
            s.tokens[q].heading_rad = 0.0;
            s
        })
        .collect();
    let turned: Vec<SceneInput> = scenes
        .iter()
        .map(|s| s.transformed(Symmetry::from_index(1), false))
        .collect();
    let relative = Generator::new(
        tiny(10).with_encoder(tiny_encoder().with_frame(Frame::Relative)),
        &device(),
    );
    let a = relative.generate(&scenes, DecodeMode::Greedy).unwrap();
    let b = relative.generate(&turned, DecodeMode::Greedy).unwrap();
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((&x.structure, &x.leaves), (&y.structure, &y.leaves));
        assert!((x.log_prob - y.log_prob).abs() < 1e-3, "{x:?} {y:?}");
    }
    let c = Classifier::new(
        ClassifierConfig::new(10).with_encoder(tiny_encoder().with_frame(Frame::Relative)),
        &device(),
    );
    // The classifier's query is placed, so it turns with the room.
    let placed: Vec<SceneInput> = scenes
        .iter()
        .map(|s| s.transformed(Symmetry::from_index(3), true))
        .collect();
    for (p, q) in c
        .score(&scenes)
        .unwrap()
        .iter()
        .zip(c.score(&placed).unwrap())
    {
        assert!((p - q).abs() < 1e-4, "{p} vs {q}");
    }
    // The room frame sees the turn: some log-probability moves.
    let room = Generator::new(tiny(10), &device());
    let a = room.generate(&scenes, DecodeMode::Greedy).unwrap();
    let b = room.generate(&turned, DecodeMode::Greedy).unwrap();
    assert!(
        a.iter()
            .zip(&b)
            .any(|(x, y)| (x.log_prob - y.log_prob).abs() > 1e-3)
    );
}

#[test]
fn half_precision_weights_take_half_the_bytes_and_load_to_nearly_the_same_model() {
    let _serial = serial();
    let tmp = tempfile::tempdir().unwrap();
    let data = nightstand_dataset(48, 5);
    let g = Generator::new(GeneratorConfig::new(TOY_NUM_CATEGORIES), &device());
    let (full, half) = (tmp.path().join("full"), tmp.path().join("half"));
    g.save(&full).unwrap();
    copy_in_half_precision(&full, &half).unwrap();
    assert_eq!(
        std::fs::read(full.join(CONFIG_FILE)).unwrap(),
        std::fs::read(half.join(CONFIG_FILE)).unwrap()
    );
    let bytes = |d: &std::path::Path| std::fs::metadata(d.join(MODEL_FILE)).unwrap().len();
    let ratio = bytes(&half) as f64 / bytes(&full) as f64;
    assert!((0.45..0.55).contains(&ratio), "half / full = {ratio}");
    let (a, b) = (
        Generator::load_on(&full, &device()).unwrap(),
        Generator::load_on(&half, &device()).unwrap(),
    );
    let (la, lb) = (a.loss(&data).unwrap(), b.loss(&data).unwrap());
    assert!(
        la == g.loss(&data).unwrap(),
        "single precision loads exactly"
    );
    assert!(
        (la - lb).abs() < 1e-3 * la.abs().max(1.0),
        "{la} against {lb}"
    );
    assert!(la != lb, "the half-precision file holds other numbers");
    // The bytes a binary embeds load the same way.
    let embedded = Generator::from_bytes(
        &std::fs::read(half.join(CONFIG_FILE)).unwrap(),
        &std::fs::read(half.join(MODEL_FILE)).unwrap(),
        &half,
    )
    .unwrap();
    assert_eq!(embedded.loss(&data).unwrap(), lb);
    // A classifier's checkpoint the same way; a folder without one is refused.
    let c = tmp.path().join("classifier");
    Classifier::new(ClassifierConfig::new(TOY_NUM_CATEGORIES), &device())
        .save(&c)
        .unwrap();
    copy_in_half_precision(&c, &tmp.path().join("c-half")).unwrap();
    Classifier::load_on(tmp.path().join("c-half"), &device()).unwrap();
    let e = copy_in_half_precision(tmp.path(), &tmp.path().join("none")).unwrap_err();
    assert!(e.to_string().contains(CONFIG_FILE), "{e}");
}
