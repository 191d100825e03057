//! `placer import 3dfront`: floors from Floor meshes, (x, z) → (x, -z),
//! headings from quaternions, sizes from bbox × scale, categories from
//! model_info.json; malformed files name the field.

mod common;

use common::*;
use placer_import::threedfront::{self, ModelDb};
use serde_json::{Value, json};

fn models() -> ModelDb {
    ModelDb::parse(&fixture_text("3dfront-model-info.json"), "model_info.json").unwrap()
}

fn house() -> Value {
    fixture_json("3dfront-house.json")
}

fn run(h: &Value, db: Option<&ModelDb>) -> (Vec<Value>, Vec<String>) {
    let out = threedfront::import(&h.to_string(), "house.json", "house", db).unwrap();
    (out.values(), out.notes)
}

fn bedroom(h: &Value) -> Value {
    let (s, _) = run(h, Some(&models()));
    scene(&s, "house-masterbedroom-12").clone()
}

fn err(h: &str) -> String {
    threedfront::import(h, "house.json", "house", Some(&models()))
        .unwrap_err()
        .to_string()
}

fn child_mut<'a>(h: &'a mut Value, r: &str) -> &'a mut Value {
    h["scene"]["room"][0]["children"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|c| c["ref"] == r)
        .unwrap()
}

fn yaw(deg: f64) -> Value {
    let h = deg.to_radians() / 2.0;
    json!([0.0, h.sin(), 0.0, h.cos()])
}

#[test]
fn the_fixture_room_in_placers_frame() {
    let (scenes, notes) = run(&house(), Some(&models()));
    assert_eq!(scenes.len(), 1);
    assert!(
        notes
            .iter()
            .any(|n| n == "skipped house-kitchen-3: no Floor mesh outline"),
        "{notes:?}"
    );
    assert!(
        notes
            .iter()
            .any(|n| n.contains("f-nobox") && n.contains("no bbox")),
        "{notes:?}"
    );
    let s = &scenes[0];
    placer_scene::parse_scene(&s.to_string(), "again").unwrap();
    assert_eq!(s["room_type"], "bedroom");
    // Two Floor meshes sharing an edge: one rectangle, z = 0..-3 → y = 0..3.
    let mut f = floor(s);
    assert!(signed_area(&f) > 0.0);
    f.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(f, [[0.0, 0.0], [0.0, 3.0], [4.0, 0.0], [4.0, 3.0]]);
    let bed = one(s, "King-size Bed");
    assert_eq!(bed["category"], "double_bed");
    assert_eq!(pair(&bed["position"]), [2.0, 1.95]);
    assert_eq!(pair(&bed["size"]), [1.8, 2.1]);
    // Identity rotation: the model's +z front faces placer's -y.
    assert_eq!(num(&bed["heading"]), 180.0);
    assert_eq!(one(s, "Nightstand")["category"], "nightstand");
    let w = one(s, "Wardrobe");
    assert_eq!(w["category"], "wardrobe");
    // A piece with a `category` gives width, height, depth.
    assert_eq!(pair(&w["size"]), [1.2, 0.6]);
    assert!(close(num(&w["heading"]), 270.0));
    // A 30° yaw about +y: heading 180 - 30; scale multiplies the box.
    let plant = one(s, "plant pot");
    assert_eq!(plant["category"], "other");
    assert!(close(num(&plant["heading"]), 150.0));
    assert_eq!(pair(&plant["size"]), [0.6, 0.6]);
    assert!(by_orig(s, "Pendant Lamp").is_empty(), "lamps are left out");
    // The Door mesh: 0.9 m wide in the south wall.
    let d = one(s, "Door mesh");
    assert_eq!(check_door(s, d), 3);
    assert_eq!(pair(&d["position"]), [1.45, 0.45]);
    assert_eq!(pair(&d["size"]), [0.9, 0.9]);
    assert_eq!(num(&d["heading"]), 0.0);
}

#[test]
fn each_child_and_furniture_field_changes_the_output() {
    let base = bedroom(&house());
    let mut h = house();
    child_mut(&mut h, "f-plant")["rot"] = yaw(75.0);
    let s = bedroom(&h);
    let delta = heading_delta(
        num(&one(&base, "plant pot")["heading"]),
        num(&one(&s, "plant pot")["heading"]),
    );
    assert!(close(delta, 360.0 - 45.0), "{delta}");
    let mut h = house();
    child_mut(&mut h, "f-bed")["pos"] = json!([2.2, 0.0, -1.8]);
    child_mut(&mut h, "f-bed")["scale"] = json!([0.5, 1.0, 0.5]);
    let s = bedroom(&h);
    let bed = one(&s, "King-size Bed");
    assert_eq!(pair(&bed["position"]), [2.2, 1.8]);
    assert_eq!(pair(&bed["size"]), [0.9, 1.05]);
    // bbox is [width, depth, height]: the first two are read, also nested.
    let mut h = house();
    h["furniture"][1]["bbox"] = json!([0.6, 0.5, 0.7]);
    assert_eq!(pair(&one(&bedroom(&h), "Nightstand")["size"]), [0.6, 0.5]);
    h["furniture"][1]["bbox"] = json!([[0.7, 0.45, 0.7]]);
    assert_eq!(pair(&one(&bedroom(&h), "Nightstand")["size"]), [0.7, 0.45]);
    // Category: model_info, else the piece's own category, else its title
    // (the title "bed" is the super-category Bed: 1.8 m wide, double).
    let (s, _) = run(&house(), None);
    let s = &s[0];
    assert_eq!(one(s, "bed")["category"], "double_bed");
    assert_eq!(one(s, "night stand")["category"], "other");
    assert_eq!(one(s, "Wardrobe")["category"], "wardrobe");
    assert!(by_orig(s, "lamp").is_empty(), "a lamp is no floor obstacle");
    // A door among the furniture is a door footprint at its wall.
    let mut h = house();
    h["furniture"][4]["category"] = json!("Door");
    h["furniture"][4]["bbox"] = json!([0.8, 0.1, 2.0]);
    child_mut(&mut h, "f-plant")["pos"] = json!([4.0, 0.0, -2.4]);
    // In the east wall: its width (model x) along the wall, north–south.
    child_mut(&mut h, "f-plant")["rot"] = yaw(90.0);
    let s = bedroom(&h);
    let d = one(&s, "Door");
    check_door(&s, d);
    // 0.8 m × the child's scale 1.5: 1.2 m wide, 0.9 m deep.
    assert_eq!(pair(&d["size"]), [1.2, 0.9]);
    assert_eq!(pair(&d["position"]), [3.55, 2.4]);
    assert_eq!(num(&d["heading"]), 270.0);
    // The room type is read.
    let mut h = house();
    h["scene"]["room"][0]["type"] = json!("LivingDiningRoom");
    assert_eq!(bedroom(&h)["room_type"], "livingroom");
    let mut h = house();
    h["scene"]["room"][0]["type"] = json!("StorageRoom");
    assert_eq!(bedroom(&h)["room_type"], "storageroom");
}

#[test]
fn meshes_meeting_along_part_of_an_edge_make_one_outline() {
    // Floor mesh b moved north by 1 m (child pos): the two rectangles share
    // half an edge (T-junctions), and the outline is their union.
    let mut h = house();
    child_mut(&mut h, "m-floor-b")["pos"] = json!([0.0, 0.0, -1.0]);
    let s = bedroom(&h);
    let f = floor(&s);
    assert_eq!(f.len(), 8, "{f:?}");
    assert!(close(signed_area(&f), 12.0), "{f:?}");
}

#[test]
fn malformed_files_name_the_field() {
    let mut h = house();
    h["scene"].as_object_mut().unwrap().remove("room");
    assert_eq!(err(&h.to_string()), "house.json: scene.room: missing");
    let mut h = house();
    h["mesh"][0]["faces"][4] = json!(17);
    assert_eq!(
        err(&h.to_string()),
        "house.json: mesh[0].faces[4]: expected a vertex index below 4, got 17"
    );
    let mut h = house();
    h["mesh"][1]["xyz"] = json!([0, 0, 0, 1]);
    assert_eq!(
        err(&h.to_string()),
        "house.json: mesh[1].xyz: 4 numbers, not a multiple of 3"
    );
    let mut h = house();
    h["scene"]["room"][0]["children"][4]["rot"][1] = json!("x");
    assert_eq!(
        err(&h.to_string()),
        "house.json: scene.room[0].children[4].rot[1]: expected a number, got \"x\""
    );
    let mut h = house();
    h["furniture"][0]["bbox"] = json!([1, 2]);
    assert_eq!(
        err(&h.to_string()),
        "house.json: furniture[0].bbox: expected 3 numbers, got 2"
    );
    // Read into typed records (serde_path_to_error): nested boxes, wrong
    // kinds and absent fields by their paths.
    let mut h = house();
    h["furniture"][0]["bbox"] = json!([[1, 2]]);
    assert_eq!(
        err(&h.to_string()),
        "house.json: furniture[0].bbox[0]: expected 3 numbers, got 2"
    );
    let mut h = house();
    h["furniture"][0]["bbox"] = json!([[1, "w", 2]]);
    assert_eq!(
        err(&h.to_string()),
        "house.json: furniture[0].bbox[0][1]: expected a number, got \"w\""
    );
    let mut h = house();
    h["furniture"][1].as_object_mut().unwrap().remove("uid");
    assert_eq!(err(&h.to_string()), "house.json: furniture[1].uid: missing");
    let mut h = house();
    h["scene"]["room"][0]["children"][4]["ref"] = json!(5);
    assert_eq!(
        err(&h.to_string()),
        "house.json: scene.room[0].children[4].ref: expected a string, got 5"
    );
    let mut h = house();
    h["scene"]["room"][0]["children"][4]
        .as_object_mut()
        .unwrap()
        .remove("pos");
    assert_eq!(
        err(&h.to_string()),
        "house.json: scene.room[0].children[4].pos: missing"
    );
    // A wall mesh is not read: its child needs no placement.
    let mut h = house();
    h["scene"]["room"][0]["children"][3]
        .as_object_mut()
        .unwrap()
        .remove("pos");
    assert!(!run(&h, Some(&models())).0.is_empty());
    let e = ModelDb::parse(r#"[{"category": "Desk"}]"#, "model_info.json")
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "model_info.json: [0]: missing field `model_id` at line 1 column 21"
    );
    let e = err("{\"scene\": {\"room\": [");
    assert!(e.starts_with("house.json: not valid JSON: EOF"), "{e}");
}
