//! `placer import 3dfront` on what real 3D-FRONT files hold and the
//! hand-written fixture did not: `bbox` as `[width, depth, height]` (also
//! nested), the ToolBox's model tables, titles and super-categories, sliver
//! triangles in floors, doors of three meshes, doors that are furniture
//! only. The real ToolBox tables are read when present (`README.md` of
//! `tests/fixtures/real/` says where to get them).

mod common;

use common::*;
use placer_import::threedfront::{self, ModelDb};
use serde_json::{Value, json};

fn rect_mesh(uid: &str, kind: &str, x0: f64, z0: f64, x1: f64, z1: f64) -> Value {
    json!({"uid": uid, "type": kind,
           "xyz": [x0, 0, z0, x1, 0, z0, x1, 0, z1, x0, 0, z1],
           "faces": [0, 1, 2, 0, 2, 3]})
}

fn child(r: &str, pos: [f64; 3], yaw_deg: f64) -> Value {
    let h = yaw_deg.to_radians() / 2.0;
    json!({"ref": r, "pos": pos, "rot": [0.0, h.sin(), 0.0, h.cos()], "scale": [1, 1, 1]})
}

/// Two rooms side by side: A is x 0..4, B is x 4.1..7 (a 0.1 m wall at
/// x = 4..4.1), both z 0..-3 (placer y 0..3).
fn house(furniture: Value, extra_meshes: Vec<Value>, a: Vec<Value>, b: Vec<Value>) -> Value {
    let mut mesh = vec![
        rect_mesh("floor-a", "Floor", 0.0, 0.0, 4.0, -3.0),
        rect_mesh("floor-b", "Floor", 4.1, 0.0, 7.0, -3.0),
    ];
    mesh.extend(extra_meshes);
    let mut ca = vec![child("floor-a", [0.0; 3], 0.0)];
    ca.extend(a);
    let mut cb = vec![child("floor-b", [0.0; 3], 0.0)];
    cb.extend(b);
    json!({"uid": "h", "furniture": furniture, "mesh": mesh,
           "scene": {"room": [
               {"type": "Bedroom", "instanceid": "A", "children": ca},
               {"type": "LivingRoom", "instanceid": "B", "children": cb}]}})
}

fn run(h: &Value, db: Option<&ModelDb>) -> (Vec<Value>, Vec<String>) {
    let out = threedfront::import(&h.to_string(), "house.json", "h", db).unwrap();
    (out.values(), out.notes)
}

/// The source names of a scene's objects.
fn origs(s: &Value) -> Vec<&str> {
    (s["objects"].as_array().unwrap().iter())
        .map(|o| o["orig"].as_str().unwrap())
        .collect()
}

/// The one door of each of rooms A and B, on their shared wall, `width`
/// wide and centred at y = `y`.
fn one_door_in_each_room(s: &[Value], width: f64, y: f64) -> Vec<&Value> {
    let mut out = Vec::new();
    for id in ["h-a", "h-b"] {
        let sc = scene(s, id);
        let d = doors(sc);
        assert_eq!(d.len(), 1, "{sc}");
        check_door(sc, d[0]);
        assert!(close(num(&d[0]["size"][0]), width), "{}", d[0]);
        assert!(close(num(&d[0]["position"][1]), y), "{}", d[0]);
        out.push(d[0]);
    }
    out
}

fn doors(s: &Value) -> Vec<&Value> {
    s["objects"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["category"] == "door")
        .collect()
}

#[test]
fn an_armoires_bbox_is_width_depth_height() {
    // Real numbers (a wardrobe model of 3D-FUTURE: 1.502 × 0.655 m, 2.361 m
    // high), its back against the west wall: 0.655 deep, not 2.361. A
    // title-only entry, as real files write one.
    let f = json!([{"uid": "w", "jid": "j", "title": "storage unit/armoire",
                    "bbox": [[1.502, 0.655, 2.361]]}]);
    let h = house(f, vec![], vec![child("w", [0.33, 0.0, -1.5], 90.0)], vec![]);
    let (s, _) = run(&h, None);
    let a = scene(&s, "h-a");
    let w = one(a, "storage unit/armoire");
    assert_eq!(pair(&w["size"]), [1.502, 0.655]);
    assert_eq!(w["category"], "wardrobe");
    // Turned 90°: its depth runs east–west, inside the room.
    let placed = placer_scene::parse_scene(&a.to_string(), "a").unwrap();
    assert!(placer_scene::point_in_polygon(&floor(a), 0.33 + 0.33, 1.5));
    assert_eq!(placed.objects.len(), 1);
}

#[test]
fn a_categorised_pieces_bbox_is_width_height_depth() {
    // Real entries (3D-FRONT house 0a8d471a, 0a71be67): a piece with a
    // `category` gives its model's extents along x, y (up), z. Read as
    // width, depth, height, the sofa would be 0.86 deep and the bed 0.97.
    let f = json!([
        {"uid": "s", "jid": "j1", "category": "Two-seat Sofa", "bbox": [1.6, 0.8626, 0.95]},
        {"uid": "b", "jid": "j2", "title": "bed", "category": "Bed", "size": [1.9557, 0.9662, 2.2685],
         "bbox": [[1.9557, 0.9662, 2.2685]]}
    ]);
    let a = vec![child("b", [2.0, 0.0, -1.5], 0.0)];
    let b = vec![child("s", [5.5, 0.0, -1.0], 0.0)];
    let (s, _) = run(&house(f, vec![], a, b), None);
    let bed = one(scene(&s, "h-a"), "Bed");
    assert_eq!(bed["category"], "double_bed");
    assert_eq!(pair(&bed["size"]), [1.9557, 2.2685]);
    let sofa = one(scene(&s, "h-b"), "Two-seat Sofa");
    assert_eq!(pair(&sofa["size"]), [1.6, 0.95]);
}

#[test]
fn the_titles_of_real_files_map_to_their_pieces() {
    // Titles and categories as real 3D-FRONT houses write them.
    let entry = |uid: &str, title: &str| json!({"uid": uid, "jid": uid, "title": title, "bbox": [0.5, 0.4, 0.5]});
    let f = json!([
        entry("n", "table/night table"),
        entry("c", "chair/chair"),
        entry("t", "table/coffee table - round"),
        entry("one", "sofa/single seat sofa"),
        entry("two", "sofa/double seat sofa"),
        entry("o", "sofa/ottoman"),
        entry("k", "kitchen cabinet/cbnt door"),
        entry("p", "plants/plants - on top of others"),
        entry("cu", "curtain/curtain"),
        {"uid": "csd", "jid": "csd", "category": "Cabinet/Shelf/Desk", "bbox": [1.5, 0.8, 0.38]}
    ]);
    let at = |uid: &str, x: f64| child(uid, [x, 0.0, -1.5], 0.0);
    let a = vec![at("n", 0.5), at("c", 1.5), at("csd", 2.5)];
    let b = vec![
        at("c", 4.5),
        at("t", 5.0),
        at("one", 5.5),
        at("two", 6.0),
        at("o", 6.5),
        at("k", 4.5),
        at("p", 5.0),
        at("cu", 5.5),
    ];
    let (s, _) = run(&house(f, vec![], a, b), None);
    let cat = |room: &str, orig: &str| one(scene(&s, room), orig)["category"].clone();
    assert_eq!(cat("h-a", "table/night table"), "nightstand");
    // A chair is a desk chair in a bedroom and a dining chair elsewhere.
    assert_eq!(cat("h-a", "chair/chair"), "chair");
    assert_eq!(cat("h-b", "chair/chair"), "dining_chair");
    assert_eq!(cat("h-a", "Cabinet/Shelf/Desk"), "cabinet");
    assert_eq!(cat("h-b", "table/coffee table - round"), "coffee_table");
    assert_eq!(cat("h-b", "sofa/single seat sofa"), "armchair");
    assert_eq!(cat("h-b", "sofa/double seat sofa"), "loveseat_sofa");
    assert_eq!(cat("h-b", "sofa/ottoman"), "stool");
    // A cabinet's door is a piece, not a door; what stands on other
    // pieces, and curtains, are no floor obstacles.
    assert_eq!(cat("h-b", "kitchen cabinet/cbnt door"), "other");
    assert!(doors(scene(&s, "h-b")).is_empty());
    let kept = origs(scene(&s, "h-b"));
    assert_eq!(kept.len(), 6, "{kept:?}");
}

#[test]
fn a_piece_goes_to_the_room_whose_floor_holds_it() {
    // Real files list some pieces under a room they do not stand in; one
    // that stands on no floor is left out with a note.
    let f = json!([
        {"uid": "bed", "jid": "j1", "title": "bed/king-size bed", "bbox": [1.6, 2.0, 1.0]},
        {"uid": "sofa", "jid": "j2", "title": "sofa/ multi seat sofa", "bbox": [2.0, 0.9, 0.8]}
    ]);
    let a = vec![
        child("bed", [2.0, 0.0, -1.5], 0.0),
        child("sofa", [5.5, 0.0, -1.5], 0.0),
        child("sofa", [20.0, 0.0, -1.5], 0.0),
    ];
    let (s, notes) = run(&house(f, vec![], a, vec![]), None);
    let count = |room: &str| scene(&s, room)["objects"].as_array().unwrap().len();
    assert_eq!(count("h-a"), 1);
    assert_eq!(
        one(scene(&s, "h-b"), "sofa/ multi seat sofa")["category"],
        "multi_seat_sofa"
    );
    assert_eq!(count("h-b"), 1);
    assert!(
        notes
            .iter()
            .any(|n| n.contains("sofa") && n.contains("no room's floor")),
        "{notes:?}"
    );
}

#[test]
fn titles_and_super_categories_map_without_models_and_lights_are_left_out() {
    let f = json!([
        {"uid": "bed", "jid": "j1", "title": "bed/king-size bed", "bbox": [2.0, 2.2, 1.0]},
        {"uid": "tab", "jid": "j2", "title": "table", "category": "Table", "bbox": [1.2, 0.6, 0.75]},
        {"uid": "pend", "jid": "j3", "title": "lighting/pendant lamp", "bbox": [0.5, 0.5, 0.8]},
        {"uid": "ceil", "jid": "j4", "title": "Ceiling Lamp", "bbox": [0.6, 0.6, 0.2]},
        {"uid": "chair", "jid": "j5", "title": "chair/lounge chair / cafe chair / office chair",
         "bbox": [0.6, 0.6, 0.9]}
    ]);
    let a = vec![
        child("bed", [2.0, 0.0, -1.5], 0.0),
        child("tab", [3.0, 0.0, -2.5], 0.0),
        child("pend", [2.0, 2.4, -1.5], 0.0),
        child("ceil", [1.0, 2.6, -1.0], 0.0),
        child("chair", [0.5, 0.0, -0.5], 0.0),
    ];
    let b = vec![child("tab", [5.5, 0.0, -1.5], 0.0)];
    let (s, _) = run(&house(f, vec![], a, b), None);
    let a = scene(&s, "h-a");
    assert_eq!(one(a, "bed/king-size bed")["category"], "double_bed");
    assert_eq!(
        one(a, "chair/lounge chair / cafe chair / office chair")["category"],
        "lounge_chair"
    );
    // The super-category Table: a desk in a bedroom, a dining table else.
    assert_eq!(one(a, "Table")["category"], "desk");
    assert_eq!(one(scene(&s, "h-b"), "Table")["category"], "dining_table");
    let cats = origs(a);
    assert_eq!(cats.len(), 3, "lights are no obstacles: {cats:?}");
}

#[test]
fn the_toolbox_tables_give_categories_and_boxes() {
    // The ToolBox's shapes: model_info.json an object of boxes in cm,
    // ModelCategoryMapping.csv the categories.
    let info = r#"{"m-bed": {"category_id": "c1", "boundingBox": {"xLen": 180.0, "yLen": 210.0, "zLen": 100.0}},
                   "m-lamp": {"category_id": "c2", "boundingBox": {"xLen": 50.0, "yLen": 50.0, "zLen": 80.0}}}"#;
    let csv = "index,model_id,category,super-category\n0,m-bed,King-size Bed,Bed\n1,m-lamp,Pendant Lamp,Lighting\n";
    let mut db = ModelDb::parse(info, "model_info.json").unwrap();
    db.merge(csv, "ModelCategoryMapping.csv").unwrap();
    // No bbox in the house: the box comes from model_info.json.
    let f = json!([{"uid": "bed", "jid": "m-bed", "title": "x"},
                   {"uid": "lamp", "jid": "m-lamp", "title": "y", "bbox": [0.5, 0.5, 0.8]}]);
    let a = vec![
        child("bed", [2.0, 0.0, -1.5], 0.0),
        child("lamp", [1.0, 2.5, -1.0], 0.0),
    ];
    let (s, notes) = run(&house(f, vec![], a, vec![]), Some(&db));
    let a = scene(&s, "h-a");
    let bed = one(a, "King-size Bed");
    assert_eq!(bed["category"], "double_bed");
    assert_eq!(pair(&bed["size"]), [1.8, 2.1]);
    assert_eq!(a["objects"].as_array().unwrap().len(), 1, "{a} {notes:?}");
}

#[test]
fn a_sliver_triangle_does_not_cut_the_floor() {
    // Zero-area triangles along the south and east sides (as real floor
    // meshes hold): before, they cancelled those sides and an open chain
    // of the other two became a 6 m² triangle.
    let mut sliver = rect_mesh("sliver", "Floor", 0.0, 0.0, 4.0, 0.0);
    sliver["xyz"] = json!([0, 0, 0, 2, 0, 0, 4, 0, 0, 4, 0, 0, 4, 0, -1.5, 4, 0, -3]);
    sliver["faces"] = json!([0, 1, 2, 3, 4, 5]);
    let h = house(
        json!([]),
        vec![sliver],
        vec![child("sliver", [0.0; 3], 0.0)],
        vec![],
    );
    let (s, _) = run(&h, None);
    let f = floor(scene(&s, "h-a"));
    assert!(close(signed_area(&f), 12.0), "{f:?}");
}

#[test]
fn a_door_of_three_meshes_is_one_door_in_both_rooms() {
    // Frame, leaf and handle plate in the wall at x = 4..4.1, z -1..-2.
    let part = |uid: &str, z0: f64, z1: f64| {
        let mut m = rect_mesh(uid, "Door", 4.0, z0, 4.1, z1);
        m["faces"] = json!([0, 1, 2]);
        m
    };
    let meshes = vec![
        part("frame", -1.0, -2.0),
        part("leaf", -1.05, -1.95),
        part("plate", -1.1, -1.3),
    ];
    let a = vec![
        child("frame", [0.0; 3], 0.0),
        child("leaf", [0.0; 3], 0.0),
        child("plate", [0.0; 3], 0.0),
    ];
    let (s, _) = run(&house(json!([]), meshes, a, vec![]), None);
    one_door_in_each_room(&s, 1.0, 1.5);
}

#[test]
fn a_pocket_reaching_the_floor_is_a_door_and_a_windows_is_not() {
    // Real files (house 0a71be67) give doors only as furniture without a
    // bbox; the openings' pockets line the wall: one at x = 4..4.1, z -1
    // .. -1.9, from the floor to 2.1 m; a window's in the west wall of A
    // from 0.9 m up.
    let pocket = |uid: &str, x0: f64, x1: f64, y0: f64, y1: f64| {
        json!({"uid": uid, "type": "Pocket",
               "xyz": [x0, y0, -1.0, x1, y0, -1.0, x1, y1, -1.9, x0, y1, -1.9],
               "faces": [0, 1, 2, 0, 2, 3]})
    };
    let f = json!([{"uid": "d", "jid": "jd", "title": "door/single swing door"}]);
    let meshes = vec![
        pocket("door-pocket", 4.0, 4.1, 0.0, 2.1),
        pocket("window-pocket", -0.1, 0.0, 0.9, 2.2),
    ];
    let a = vec![
        child("door-pocket", [0.0; 3], 0.0),
        child("window-pocket", [0.0; 3], 0.0),
        child("d", [4.05, 0.0, -1.45], 90.0),
    ];
    let b = vec![child("door-pocket", [0.0; 3], 0.0)];
    let (s, _) = run(&house(f, meshes, a, b), None);
    for d in one_door_in_each_room(&s, 0.9, 1.45) {
        assert_eq!(d["orig"], "Pocket mesh");
    }
}

#[test]
fn a_door_only_as_furniture_in_a_room_without_floor_reaches_its_neighbour() {
    // The door piece is a child of a hallway with no Floor mesh; it stands
    // in room A's east wall, width along z (yaw 90°).
    let f = json!([{"uid": "d", "jid": "jd", "title": "door/single swing door", "bbox": [0.9, 0.1, 2.1]}]);
    let mut h = house(f, vec![], vec![], vec![]);
    h["scene"]["room"].as_array_mut().unwrap().push(json!(
        {"type": "Hallway", "instanceid": "H", "children": [child("d", [4.05, 0.0, -1.5], 90.0)]}));
    let (s, notes) = run(&h, None);
    assert!(
        notes
            .iter()
            .any(|n| n == "skipped h-h: no Floor mesh outline"),
        "{notes:?}"
    );
    for id in ["h-a", "h-b"] {
        let sc = scene(&s, id);
        let d = doors(sc);
        assert_eq!(d.len(), 1, "{sc}");
        check_door(sc, d[0]);
        assert!(close(num(&d[0]["size"][0]), 0.9));
    }
}

/// The ToolBox's own files, when present (not committed: the repository
/// carries no licence).
fn toolbox_file(name: &str) -> Option<std::path::PathBuf> {
    let dir = std::env::var_os("PLACER_REAL_DATA")?;
    let p = std::path::Path::new(&dir)
        .join("3D-FRONT-ToolBox")
        .join(name);
    p.exists().then_some(p)
}

#[test]
fn the_real_toolbox_tables_parse_and_give_the_bbox_convention() {
    let (Some(info), Some(map)) = (
        toolbox_file("config/model_info.json"),
        toolbox_file("scripts/scene_synthesis/deep_synth/data/ModelCategoryMapping.csv"),
    ) else {
        eprintln!("skipped: set PLACER_REAL_DATA (tests/fixtures/real/README.md)");
        return;
    };
    let mut db =
        ModelDb::parse(&std::fs::read_to_string(&info).unwrap(), "model_info.json").unwrap();
    db.merge(
        &std::fs::read_to_string(&map).unwrap(),
        "ModelCategoryMapping.csv",
    )
    .unwrap();
    assert!(db.models.len() > 9000);
    // A wardrobe whose house bbox reads [1.502, 0.655, 2.361].
    let w = &db.models["70f3d11d-a240-43cc-afe6-8b641a6d9823"];
    assert_eq!(w.category, "Wardrobe");
    let s = w.size.unwrap();
    assert!(
        (s[0] - 1.502).abs() < 1e-3 && (s[1] - 0.655).abs() < 1e-3 && (s[2] - 2.361).abs() < 1e-3
    );
    let lights = db
        .models
        .values()
        .filter(|m| m.super_category == "Lighting")
        .count();
    assert!(lights > 1000, "{lights}");
}

/// Real 3D-FRONT houses, when present: github
/// `pramishp/3d-front-script-representation`, `3D-FRONT-test/*.json`
/// (commit 27f31d3; not committed here, the repository carries no licence).
fn real_houses() -> Option<Vec<std::path::PathBuf>> {
    let dir = std::path::Path::new(&std::env::var_os("PLACER_REAL_DATA")?)
        .join("3d-front-script-representation/3D-FRONT-test");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .ok()?
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .filter(|p| std::fs::metadata(p).is_ok_and(|m| m.len() > 0))
        .collect();
    files.sort();
    Some(files)
}

#[test]
fn real_houses_import_with_their_pieces_inside_their_floors() {
    let Some(files) = real_houses() else {
        eprintln!("skipped: set PLACER_REAL_DATA (tests/fixtures/real/README.md)");
        return;
    };
    assert!(files.len() >= 8, "{files:?}");
    let (mut pieces, mut through) = (0, Vec::new());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let stem = f.file_stem().unwrap().to_str().unwrap();
        let out = threedfront::import(&text, stem, stem, None).unwrap();
        assert!(!out.values().is_empty(), "{stem}: no room");
        for s in out.values() {
            let scene = placer_scene::parse_scene(&s.to_string(), stem).unwrap();
            for o in scene
                .objects
                .iter()
                .filter(|o| !o.is_door() && o.category != "other")
            {
                pieces += 1;
                // Each corner of the footprint shrunk by 0.15 m on every
                // side lies on the floor: no piece goes through a wall
                // further than real files' own slack.
                let (s, c) = o.heading.to_radians().sin_cos();
                let (front, right) = ([s, c], [c, -s]);
                let inside = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
                    .iter()
                    .all(|&(a, b)| {
                        let (hw, hd) = (
                            (o.size[0] / 2.0 - 0.15).max(0.0),
                            (o.size[1] / 2.0 - 0.15).max(0.0),
                        );
                        let x = o.position[0] + a * hw * right[0] + b * hd * front[0];
                        let y = o.position[1] + a * hw * right[1] + b * hd * front[1];
                        placer_scene::point_in_polygon(scene.floor().vertices(), x, y)
                    });
                if !inside {
                    through.push(format!("{}: {} {:?}", scene.id, o.category, o.size));
                }
            }
        }
    }
    assert!(pieces >= 150, "{pieces}");
    assert!(
        through.len() * 50 <= pieces,
        "{} of {pieces}: {through:?}",
        through.len()
    );
}
