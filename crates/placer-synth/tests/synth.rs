//! Synthesis on the embedded sample: the size table, the next-category
//! items, the checks' figures, and furnishing with small untrained models
//! (what is tested here is the loop's contract, not the models' taste).

use placer_data::embedded_dataset;
use placer_infer::encode::Vocabulary;
use placer_infer::model::TrainedModel;
use placer_model::{Generator, GeneratorConfig, SceneModel, SceneModelConfig, backend};
use placer_scene::{CategoryTable, Polygon, Rng, Scene, SceneObject};
use placer_synth::{
    Choices, FurnishOptions, ROOM_TYPES, SizeTable, SynthModel, category_kl, collides, furnish,
    training_items,
};

fn piece(category: &str, size: [f64; 2], position: [f64; 2], heading: f64) -> SceneObject {
    SceneObject {
        category: category.into(),
        size,
        position,
        heading,
        holds_humans: None,
    }
}

fn room(w: f64, d: f64, objects: Vec<SceneObject>) -> Scene {
    let floor = Polygon::new(vec![[0.0, 0.0], [w, 0.0], [w, d], [0.0, d]]).unwrap();
    Scene::new("t".into(), "bedroom".into(), floor, objects)
}

#[test]
fn sizes_are_drawn_from_the_training_rooms_and_shared_as_there() {
    let d = embedded_dataset();
    let table = SizeTable::from_scenes(&d.train);
    assert!(
        table.shared > 0.5 && table.shared <= 1.0,
        "{}",
        table.shared
    );
    let mut rng = Rng::new(1);
    let empty = room(4.0, 4.0, vec![]);
    let known = &table.sizes["bedroom"]["nightstand"];
    for _ in 0..50 {
        let s = table.draw(&empty, "nightstand", &mut rng).unwrap();
        assert!(known.iter().any(|(k, _)| *k == s));
    }
    assert!(table.draw(&empty, "dining_table", &mut rng).is_none());
    assert!(table.allows(&empty, "nightstand") && !table.allows(&empty, "dining_table"));
    // No floor smaller than the smallest training room holding the category.
    let smallest = table.smallest_floor["bedroom"]["double_bed"];
    let side = (smallest * 0.9).sqrt();
    assert!(!table.allows(&room(side, side, vec![]), "double_bed"));
    assert!(table.allows(&room(side * 1.1, side * 1.1, vec![]), "double_bed"));
    // With `shared` at 1 a second piece takes the first's size.
    let always = SizeTable {
        shared: 1.0,
        ..table.clone()
    };
    let with_one = room(
        4.0,
        4.0,
        vec![piece("nightstand", [0.77, 0.55], [1.0, 1.0], 0.0)],
    );
    assert_eq!(
        always.draw(&with_one, "nightstand", &mut rng),
        Some([0.77, 0.55])
    );
    let text = serde_json::to_string(&table).unwrap();
    assert_eq!(SizeTable::parse(&text, "t").unwrap(), table);
    assert!(SizeTable::parse(&text.replace("placer-sizes/1", "x"), "t").is_err());
}

#[test]
fn next_category_items_follow_the_placement_order() {
    let d = embedded_dataset();
    let vocab = Vocabulary::new(d.categories.clone());
    let choices = Choices::new(&vocab.table);
    let scene = &d.train[0];
    let items = training_items(std::slice::from_ref(scene), &vocab, &choices);
    let furniture: Vec<&SceneObject> = scene.objects.iter().filter(|o| !o.is_door()).collect();
    let doors = scene.objects.len() - furniture.len();
    assert_eq!(items.len(), furniture.len() + 1);
    for (k, item) in items.iter().enumerate() {
        // walls, doors, the first k pieces, the slot
        assert_eq!(item.scene.tokens.len(), scene.walls().len() + doors + k + 1);
        let expected = furniture
            .get(k)
            .map_or(choices.stop(), |o| choices.class(&o.category).unwrap());
        assert_eq!(item.class, expected);
        assert_eq!(ROOM_TYPES[item.room_type], scene.room_type);
    }
}

#[test]
fn category_kl_is_zero_on_equal_rooms_and_grows_with_a_missing_category() {
    let a = room(
        4.0,
        4.0,
        vec![piece("double_bed", [1.6, 2.0], [2.0, 2.0], 0.0)],
    );
    let b = room(
        4.0,
        4.0,
        vec![piece("nightstand", [0.5, 0.4], [1.0, 3.7], 180.0)],
    );
    assert!(category_kl(&[&a], &[&a]).abs() < 1e-12);
    let kl = category_kl(&[&a, &b], &[&a]);
    // Half the reference mass on a category at the floor frequency.
    let expected = 0.5 * (0.5f64).ln() + 0.5 * (0.5 / placer_synth::KL_FLOOR).ln();
    assert!((kl - expected).abs() < 1e-9, "{kl} {expected}");
}

#[test]
fn collisions_follow_the_validity_rule() {
    let table = CategoryTable::embedded();
    let apart = room(
        4.0,
        4.0,
        vec![
            piece("wardrobe", [1.0, 0.6], [0.525, 3.675], 180.0),
            piece("desk", [1.2, 0.6], [3.375, 0.325], 0.0),
        ],
    );
    assert!(!collides(&apart, 0, &table).unwrap());
    assert!(!collides(&apart, 1, &table).unwrap());
    let mut overlapping = apart.clone();
    overlapping.objects[1].position = [0.825, 3.475];
    assert!(collides(&overlapping, 0, &table).unwrap());
    assert!(collides(&overlapping, 1, &table).unwrap());
}

/// The Flex device has one random generator per process: tests that seed
/// it and then initialise models hold this lock, so that parallel tests do
/// not interleave their draws.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Small untrained models, seeded: enough for the loop's contract.
fn untrained_model() -> SynthModel {
    let _serial = serial();
    let d = embedded_dataset();
    let vocab = Vocabulary::new(d.categories.clone());
    let choices = Choices::new(&vocab.table);
    let device = backend::inference_device();
    device.seed(3);
    let mut g = GeneratorConfig::new(vocab.num_categories());
    g.encoder.d_model = 32;
    g.encoder.d_ff = 64;
    g.encoder.encoder_layers = 1;
    g.decoder_layers = 1;
    let mut n = SceneModelConfig::new(vocab.num_categories(), ROOM_TYPES.len(), choices.len());
    n.encoder.d_model = 32;
    n.encoder.d_ff = 64;
    n.encoder.encoder_layers = 1;
    SynthModel {
        placement: TrainedModel {
            generator: Generator::new(g, &device),
            voters: Vec::new(),
            need: 1,
            judge: None,
            templates: None,
            vocab,
        },
        next: SceneModel::new(n, &device),
        choices,
        sizes: SizeTable::from_scenes(&d.train),
    }
}

#[test]
fn furnishing_is_seeded_keeps_the_floor_and_never_collides() {
    let model = untrained_model();
    let d = embedded_dataset();
    let floor = d.val.iter().find(|s| s.room_type == "bedroom").unwrap();
    let options = FurnishOptions {
        count: 3,
        seed: 7,
        max_objects: 6,
        ..FurnishOptions::default()
    };
    let a = furnish(floor, None, &model, &options).unwrap();
    let b = furnish(floor, None, &model, &options).unwrap();
    assert_eq!(a.len(), 3);
    let table = &model.placement.vocab.table;
    let mut placed = 0;
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x.scene.id, format!("{}-synth-{k}", floor.id));
        assert_eq!(
            serde_json::to_string(&placer_scene::scene_to_json(&x.scene)).unwrap(),
            serde_json::to_string(&placer_scene::scene_to_json(&y.scene)).unwrap()
        );
        assert_eq!(x.scene.objects[..floor.objects.len()], floor.objects[..]);
        for i in floor.objects.len()..x.scene.objects.len() {
            assert!(
                !collides(&x.scene, i, table).unwrap(),
                "{}: piece {i}",
                x.scene.id
            );
            placed += 1;
        }
        assert!(x.scene.objects.len() <= floor.objects.len() + 6);
    }
    assert!(
        placed > 0,
        "an untrained model still places something in three rooms"
    );
}

#[test]
fn a_floor_too_small_for_anything_is_left_empty_with_a_note() {
    let model = untrained_model();
    let closet = room(0.3, 0.3, vec![]);
    let rooms = furnish(&closet, None, &model, &FurnishOptions::default()).unwrap();
    assert_eq!(rooms.len(), 1);
    assert!(rooms[0].scene.objects.is_empty());
    assert!(
        rooms[0].notes.iter().any(|n| n.contains("nothing fits")),
        "{:?}",
        rooms[0].notes
    );
    // Large enough by area, too narrow for any piece: every category is
    // tried and none finds room.
    let corridor = room(30.0, 0.3, vec![]);
    let rooms = furnish(&corridor, None, &model, &FurnishOptions::default()).unwrap();
    assert!(rooms[0].scene.objects.is_empty());
    assert!(
        rooms[0]
            .notes
            .iter()
            .any(|n| n.contains("nothing fits on this floor (tried")),
        "{:?}",
        rooms[0].notes
    );
}

#[test]
fn an_unknown_room_type_is_refused() {
    let model = untrained_model();
    let floor = room(4.0, 4.0, vec![]);
    let e = furnish(&floor, Some("garage"), &model, &FurnishOptions::default()).unwrap_err();
    assert!(e.to_string().contains("garage"), "{e}");
}

#[test]
fn the_checks_tell_rooms_of_stools_from_real_rooms() {
    let _serial = serial();
    let d = embedded_dataset();
    let real: Vec<Scene> = d.val.clone();
    let fake: Vec<Scene> = real
        .iter()
        .map(|r| {
            let mut s = r.clone();
            s.id = format!("{}-synth-0", r.id);
            for o in s.objects.iter_mut().filter(|o| !o.is_door()) {
                o.category = "stool".into();
            }
            s
        })
        .collect();
    let checks = placer_synth::check(&real, &fake, &d.categories, 0, &mut |_| {}).unwrap();
    assert!(checks.all.category_kl > 1.0, "{}", checks.all.category_kl);
    let classifier = checks.scene_classifier.expect("enough floors");
    assert!(classifier.accuracy > 0.8, "{classifier:?}");
    // Real rooms against themselves: nothing to tell apart.
    let same = placer_synth::check(&real, &real, &d.categories, 0, &mut |_| {}).unwrap();
    assert!(same.all.category_kl.abs() < 1e-12);
}
