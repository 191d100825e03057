//! Leave-one-out on rooms with nothing to place (only doors and `other`)
//! is an error, not a report of hit 0 and area -0.000.

use placer_data::{ExtractConfig, FreePredictor, embedded_dataset, leave_one_out};

#[test]
fn nothing_to_place_is_an_error() {
    let table = embedded_dataset().categories;
    let room = r#"{"format": "placer-scene/1", "id": "r", "room_type": "kitchen",
        "floor": [[0, 0], [3, 0], [3, 3], [0, 3]],
        "objects": [{"category": "door", "size": [0.9, 0.9], "position": [1.5, 0.45], "heading": 0},
                    {"category": "other", "size": [0.6, 0.6], "position": [2.5, 2.5], "heading": 180}]}"#;
    let scene = placer_scene::parse_scene(room, "room").unwrap();
    let e = leave_one_out(
        &[scene],
        &FreePredictor,
        &table,
        &ExtractConfig::default(),
        0.1,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("nothing to place"), "{e}");
}
