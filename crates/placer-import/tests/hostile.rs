//! Files small on disk that ask for work out of all proportion (issue 27,
//! class 9): every door tested against every room, one mesh placed by
//! thousands of children, thousands of pieces in one room. Each is a
//! one-line error or a room left out with a note, quickly.

mod common;

use std::io::Write;
use std::time::{Duration, Instant};

use common::*;
use placer_import::{Format, MAX_ROOM_DOORS, import_file, procthor, sh3d, threedfront};
use serde_json::{Value, json};

/// Generous for the 2-core CI machine; the unbounded imports took minutes
/// or ran out of memory.
const QUICK: Duration = Duration::from_secs(20);

fn one_line(e: &str) {
    assert!(!e.contains('\n'), "{e}");
}

fn sh3d_room(i: usize) -> String {
    format!(
        "<room id='r{i}' name='Bedroom'><point x='0' y='0'/><point x='400' y='0'/>\
         <point x='400' y='300'/><point x='0' y='300'/></room>"
    )
}

/// A door in the middle of the rooms' south wall (y = 300 cm).
const SH3D_DOOR: &str =
    "<doorOrWindow name='Door' x='200' y='300' width='90' depth='10' height='210'/>";

#[test]
fn sh3d_every_door_against_every_room_is_bounded() {
    // 5,000 identical rooms and 200,000 doors in each of them: a zip of a
    // few hundred KB.
    let mut xml = String::from("<home>");
    for i in 0..5_000 {
        xml.push_str(&sh3d_room(i));
    }
    for _ in 0..200_000 {
        xml.push_str(SH3D_DOOR);
    }
    xml.push_str("</home>");
    let tmp = scratch();
    let dir = tmp.path();
    let path = dir.join("home.sh3d");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("Home.xml", options).unwrap();
    zip.write_all(xml.as_bytes()).unwrap();
    zip.finish().unwrap();
    assert!(std::fs::metadata(&path).unwrap().len() < 1 << 20);
    let start = Instant::now();
    let e = import_file(Format::Sh3d, &path, None, &[])
        .unwrap_err()
        .to_string();
    assert!(start.elapsed() < QUICK, "{:?}", start.elapsed());
    one_line(&e);
    assert!(e.contains("200000 doors and pieces"), "{e}");
    assert!(e.contains("the limit of 16777216 floor-edge tests"), "{e}");
}

#[test]
fn sh3d_a_room_with_too_many_doors_is_left_out() {
    let doors = SH3D_DOOR.repeat(MAX_ROOM_DOORS + 500);
    let xml = format!("<home>{}{}{doors}</home>", sh3d_room(0), sh3d_room(1));
    let e = sh3d::import(&xml, "home.sh3d", "home")
        .unwrap_err()
        .to_string();
    one_line(&e);
    assert!(e.contains("more than 1024 doors"), "{e}");
}

#[test]
fn sh3d_a_hundred_thousand_chairs_in_one_room_are_quick() {
    // Each chair looks for its nearest table among all the room's pieces.
    let chair =
        "<pieceOfFurniture name='Chair' x='100' y='100' width='45' depth='45' height='80'/>";
    let xml = format!(
        "<home>{}{}{}</home>",
        sh3d_room(0),
        "<pieceOfFurniture name='Table' x='200' y='150' width='120' depth='80' height='75'/>",
        chair.repeat(100_000)
    );
    let start = Instant::now();
    let e = sh3d::import(&xml, "home.sh3d", "home")
        .unwrap_err()
        .to_string();
    assert!(start.elapsed() < QUICK, "{:?}", start.elapsed());
    one_line(&e);
    assert!(e.contains("more than 256 pieces of furniture"), "{e}");
}

/// A square floor mesh of `side` × `side` quads (2 triangles each), 4 m
/// wide: many triangles, one outline.
fn grid_mesh(uid: &str, side: usize) -> Value {
    let step = 4.0 / side as f64;
    let mut xyz = Vec::new();
    for r in 0..=side {
        for c in 0..=side {
            xyz.extend([c as f64 * step, 0.0, -(r as f64) * step]);
        }
    }
    let mut faces = Vec::new();
    let at = |r: usize, c: usize| r * (side + 1) + c;
    for r in 0..side {
        for c in 0..side {
            faces.extend([at(r, c), at(r, c + 1), at(r + 1, c + 1)]);
            faces.extend([at(r, c), at(r + 1, c + 1), at(r + 1, c)]);
        }
    }
    json!({"uid": uid, "type": "Floor", "xyz": xyz, "faces": faces})
}

fn front_child(r: &str) -> Value {
    json!({"ref": r, "pos": [0, 0, 0], "rot": [0, 0, 0, 1], "scale": [1, 1, 1]})
}

#[test]
fn threedfront_one_mesh_placed_by_thousands_of_children_is_bounded() {
    // 22,000 triangles placed 3,000 times: 66 M triangles collected.
    let children: Vec<Value> = (0..3_000).map(|_| front_child("floor")).collect();
    let house = json!({"uid": "h", "furniture": [], "mesh": [grid_mesh("floor", 105)],
                       "scene": {"room": [{"type": "Bedroom", "instanceid": "A", "children": children}]}});
    let text = house.to_string();
    assert!(text.len() < 2 << 20, "{}", text.len());
    let start = Instant::now();
    let e = threedfront::import(&text, "house.json", "h", None)
        .unwrap_err()
        .to_string();
    assert!(start.elapsed() < QUICK, "{:?}", start.elapsed());
    one_line(&e);
    assert!(
        e.starts_with(
            "house.json: mesh[0]: the house takes more than the limit of 4194304 numbers"
        ),
        "{e}"
    );
}

#[test]
fn threedfront_the_same_mesh_placed_once_still_imports() {
    let house = json!({"uid": "h", "furniture": [], "mesh": [grid_mesh("floor", 105)],
                       "scene": {"room": [{"type": "Bedroom", "instanceid": "A",
                                           "children": [front_child("floor")]}]}});
    let out = threedfront::import(&house.to_string(), "house.json", "h", None).unwrap();
    assert_eq!(out.scenes.len(), 1, "{:?}", out.notes);
}

/// A 4 × 3 m floor mesh.
fn front_floor() -> Value {
    json!({"uid": "floor", "type": "Floor",
           "xyz": [0, 0, 0, 4, 0, 0, 4, 0, -3, 0, 0, -3], "faces": [0, 1, 2, 0, 2, 3]})
}

/// Room A with `children` and the floor, then 2,000 rooms of the same
/// floor: a house whose every door or stray piece is tested against them
/// all. The import's error, checked to be one line and quick.
fn front_error(furniture: Value, meshes: Vec<Value>, mut children: Vec<Value>) -> String {
    children.push(front_child("floor"));
    let mut rooms = vec![json!({"type": "Bedroom", "instanceid": "A", "children": children})];
    rooms.extend((0..2_000).map(|i| {
        json!({"type": "Bedroom", "instanceid": format!("r{i}"), "children": [front_child("floor")]})
    }));
    let house =
        json!({"uid": "h", "furniture": furniture, "mesh": meshes, "scene": {"room": rooms}});
    let start = Instant::now();
    let e = threedfront::import(&house.to_string(), "house.json", "h", None)
        .unwrap_err()
        .to_string();
    assert!(start.elapsed() < QUICK, "{:?}", start.elapsed());
    one_line(&e);
    e
}

#[test]
fn threedfront_every_door_against_every_room_is_bounded() {
    let door = json!({"uid": "door", "type": "Door",
                      "xyz": [1.5, 0, 0, 2.5, 0, 0, 2.5, 2, 0, 1.5, 2, 0], "faces": [0, 1, 2, 0, 2, 3]});
    let doors: Vec<Value> = (0..20_000).map(|_| front_child("door")).collect();
    let e = front_error(json!([]), vec![front_floor(), door], doors);
    assert!(
        e.contains("20000 doors, each tested against every room"),
        "{e}"
    );
}

#[test]
fn threedfront_every_piece_on_no_floor_against_every_room_is_bounded() {
    // Pieces standing on none of the floors are each tested against all
    // of them before they are left out.
    let piece = json!({"uid": "p", "title": "bed/king-size bed", "bbox": [1.6, 2.0, 1.0]});
    let pieces: Vec<Value> = (0..3_000)
        .map(|_| json!({"ref": "p", "pos": [50, 0, -50], "rot": [0, 0, 0, 1], "scale": [1, 1, 1]}))
        .collect();
    let e = front_error(json!([piece]), vec![front_floor()], pieces);
    assert!(
        e.contains("3000 pieces of room 0, each tested against the rooms' floors"),
        "{e}"
    );
}

#[test]
fn procthor_every_object_against_every_room_is_bounded() {
    let square = json!([{"x": 0, "y": 0, "z": 0}, {"x": 0, "y": 0, "z": 3},
                        {"x": 4, "y": 0, "z": 3}, {"x": 4, "y": 0, "z": 0}]);
    let far = json!([{"x": 100, "y": 0, "z": 0}, {"x": 100, "y": 0, "z": 3},
                     {"x": 104, "y": 0, "z": 3}, {"x": 104, "y": 0, "z": 0}]);
    // The objects stand in the last room: each is tested against them all.
    let mut rooms: Vec<Value> = (0..5_000)
        .map(|i| json!({"id": format!("room|{i}"), "roomType": "Bedroom", "floorPolygon": far}))
        .collect();
    rooms.push(json!({"id": "room|last", "roomType": "Bedroom", "floorPolygon": square}));
    let object = json!({"id": "Bed|1", "assetId": "Bed_1", "position": {"x": 2.0, "y": 0.3, "z": 1.5},
                        "rotation": {"x": 0, "y": 0, "z": 0},
                        "boundingBox": {"x": 1.4, "y": 0.6, "z": 2.0}});
    let objects = vec![object; 20_000];
    let house = json!({"rooms": rooms, "walls": [], "doors": [], "objects": objects});
    let start = Instant::now();
    let e = procthor::import(&house.to_string(), "house.json", "house", None)
        .unwrap_err()
        .to_string();
    assert!(start.elapsed() < QUICK, "{:?}", start.elapsed());
    one_line(&e);
    assert!(e.starts_with("house.json: objects["), "{e}");
    assert!(e.contains("floor-edge tests"), "{e}");
}
