//! `placer import sh3d`: Home.xml out of the zip (capped), cm → m, y → -y,
//! heading = 180° + angle; doors to every room they touch, windows left
//! out; malformed files name the field.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};

use common::*;
use placer_import::{Format, import_file, sh3d};
use serde_json::Value;

fn write_zip(path: &Path, entries: &[(&str, &[u8])]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in entries {
        zip.start_file(*name, options).unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
}

fn home_sh3d(dir: &Path, xml: &str) -> PathBuf {
    let p = dir.join("home.sh3d");
    write_zip(
        &p,
        &[("Home", b"java serialized"), ("Home.xml", xml.as_bytes())],
    );
    p
}

fn run(xml: &str) -> (Vec<Value>, Vec<String>) {
    let out = sh3d::import(xml, "home.sh3d", "home").unwrap();
    (out.values(), out.notes)
}

fn err(xml: &str) -> String {
    sh3d::import(xml, "home.sh3d", "home")
        .unwrap_err()
        .to_string()
}

fn xml() -> String {
    fixture_text("sh3d-home.xml")
}

#[test]
fn the_fixture_from_a_zip_in_placers_frame() {
    let tmp = scratch();
    let d = tmp.path();
    let path = home_sh3d(d, &xml());
    let out = import_file(Format::Sh3d, &path, None, &[]).unwrap();
    assert!(out.notes.is_empty(), "{:?}", out.notes);
    let scenes = out.values();
    assert_eq!(scenes.len(), 2);
    let bed = scene(&scenes, "home-room-bed");
    let living = scene(&scenes, "home-room-living");
    assert_eq!(bed["room_type"], "bedroom");
    assert_eq!(living["room_type"], "livingroom");
    for s in &scenes {
        placer_scene::parse_scene(&s.to_string(), "again").unwrap();
    }
    // Given clockwise once y is flipped: reoriented, in metres, y = -y/100.
    let mut f = floor(bed);
    assert!(signed_area(&f) > 0.0);
    f.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(f, [[0.0, -3.0], [0.0, 0.0], [4.0, -3.0], [4.0, 0.0]]);
    let b = one(bed, "Double bed");
    assert_eq!(b["category"], "double_bed");
    assert_eq!(pair(&b["position"]), [2.0, -1.0]);
    assert_eq!(pair(&b["size"]), [1.4, 1.9]);
    // angle 0: the front faces the plan's bottom, south.
    assert_eq!(num(&b["heading"]), 180.0);
    assert_eq!(one(bed, "Bedside table")["category"], "nightstand");
    // angle π/2 (clockwise on the plan): faces west.
    let w = one(bed, "Wardrobe");
    assert_eq!(w["category"], "wardrobe");
    assert!(close(num(&w["heading"]), 270.0));
    let plant = one(bed, "Plant");
    assert_eq!(plant["category"], "other");
    assert!(close(num(&plant["heading"]), 210.0), "{plant}");
    assert!(by_orig(bed, "Ceiling lamp").is_empty());
    assert!(by_orig(bed, "Shelf").is_empty(), "elevated: on a wall");
    assert!(by_orig(bed, "Window").is_empty());
    assert_eq!(one(living, "Sofa")["category"], "multi_seat_sofa");
    assert!(close(num(&one(living, "Sofa")["heading"]), 0.0));
    assert_eq!(one(living, "TV unit")["category"], "tv_stand");
    assert_eq!(one(living, "Coffee table")["category"], "coffee_table");
    // Inside a furniture group.
    assert_eq!(one(living, "Armchair")["category"], "armchair");
    // The door in the shared wall: one footprint per room, facing in.
    let d = one(bed, "Door");
    check_door(bed, d);
    // The wardrobe (y -2.7..-1.7) stands in the swing's south end, against
    // the wall: the footprint is made as shallow as the minimum, 0.2 m.
    assert_eq!(pair(&d["position"]), [3.9, -1.5]);
    assert_eq!(pair(&d["size"]), [0.915, 0.2]);
    assert_eq!(num(&d["heading"]), 270.0);
    let d = one(living, "Door");
    check_door(living, d);
    assert_eq!(num(&d["heading"]), 90.0);
}

#[test]
fn each_attribute_changes_the_output() {
    let base = xml();
    // angle: +0.5 rad turns the heading by +28.648°.
    let (s, _) = run(&base.replace("angle='0.5235988'", "angle='1.0235988'"));
    let h = num(&one(scene(&s, "home-room-bed"), "Plant")["heading"]);
    assert!((h - 210.0 - 0.5f64.to_degrees()).abs() < 1e-3, "{h}");
    // x, y, width, depth; a bed under 1.3 m wide is single.
    let (s, _) = run(&base.replace(
        "name='Double bed' x='200' y='100' angle='0' width='140' depth='190'",
        "name='Double bed' x='210' y='110' angle='0' width='90' depth='200'",
    ));
    let b = one(scene(&s, "home-room-bed"), "Double bed");
    assert_eq!(pair(&b["position"]), [2.1, -1.1]);
    assert_eq!(pair(&b["size"]), [0.9, 2.0]);
    assert_eq!(b["category"], "single_bed");
    // catalogId alone names the category; unknown words are `other`.
    let (s, _) = run(&base.replace("name='Wardrobe'", "name='Thing'"));
    assert_eq!(
        one(scene(&s, "home-room-bed"), "Thing")["category"],
        "wardrobe"
    );
    let (s, _) = run(&base.replace(
        "catalogId='eTeks#wardrobe' name='Wardrobe'",
        "catalogId='x#y' name='Thing'",
    ));
    assert_eq!(
        one(scene(&s, "home-room-bed"), "Thing")["category"],
        "other"
    );
    // elevation: lowered to the floor, the shelf is a bookshelf.
    let (s, _) = run(&base.replace("elevation='150'", "elevation='0'"));
    assert_eq!(
        one(scene(&s, "home-room-bed"), "Shelf")["category"],
        "bookshelf"
    );
    // A door is told from a window by its name or catalog id.
    let (s, _) = run(&base.replace(
        "catalogId='eTeks#window85x123' name='Window'",
        "catalogId='eTeks#frontDoor' name='Front'",
    ));
    let bed = scene(&s, "home-room-bed");
    let d = one(bed, "Front");
    assert_eq!(check_door(bed, d), 2, "the north wall (y = 0)");
    // A piece moved into the other room belongs to it; out of every room, a note.
    let (s, _) = run(&base.replace("name='Plant' x='40'", "name='Plant' x='440'"));
    assert_eq!(by_orig(scene(&s, "home-room-living"), "Plant").len(), 1);
    let (_, notes) = run(&base.replace("name='Plant' x='40'", "name='Plant' x='4000'"));
    assert!(
        notes
            .iter()
            .any(|n| n.contains("Plant") && n.contains("no room")),
        "{notes:?}"
    );
    // Room names give the type; levels keep pieces apart.
    let (s, _) = run(&base.replace("name='Living room'", "name='Kitchen'"));
    assert_eq!(scene(&s, "home-room-living")["room_type"], "kitchen");
    let (s, _) = run(&base.replace(
        "<room id='room-living' name='Living room'>",
        "<room id='room-living' name='Living room' level='l2'>",
    ));
    let living = scene(&s, "home-room-living");
    assert!(by_orig(living, "Sofa").is_empty() && by_orig(living, "Door").is_empty());
}

#[test]
fn malformed_files_are_one_line_errors() {
    let e = err(&xml().replace(
        "<point x='400' y='0'/>\n    <point x='400' y='300'/>\n    <point x='0' y='300'/>",
        "<point x='400' y='0'/>",
    ));
    assert_eq!(
        e,
        "home.sh3d: Home.xml: room[0].point: expected at least 3 points, got 2"
    );
    let e = err(&xml().replace("name='Sofa' x='600'", "name='Sofa' x='six'"));
    assert_eq!(
        e,
        "home.sh3d: Home.xml: pieceOfFurniture[6].x: expected a number, got \"six\""
    );
    let e = err(&xml().replace("<point x='800' y='0'/>", "<point y='0'/>"));
    assert_eq!(e, "home.sh3d: Home.xml: room[1].point[1].x: missing");
    let e = err("<home><room>");
    assert!(e.starts_with("home.sh3d: Home.xml: not valid XML"), "{e}");
    assert!(err("<plan/>").contains("expected <home>"));
    assert!(err("<home/>").starts_with("home.sh3d: no <room> in Home.xml (0 <wall> elements)"));
    let tmp = scratch();
    let d = tmp.path();
    let no_xml = d.join("old.sh3d");
    write_zip(&no_xml, &[("Home", b"java serialized")]);
    let e = import_file(Format::Sh3d, &no_xml, None, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!("{}: no Home.xml entry", no_xml.display())),
        "{e}"
    );
    let not_zip = d.join("text.sh3d");
    std::fs::write(&not_zip, "hello").unwrap();
    let e = import_file(Format::Sh3d, &not_zip, None, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("neither a .sh3d (zip) file nor a Home.xml"),
        "{e}"
    );
    // A bare Home.xml is read as it is (how Sweet Home 3D publishes its
    // example homes), and gives the rooms the same plan zipped gives.
    let studio = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/real/sh3d/Studio.xml");
    let bare = import_file(Format::Sh3d, &studio, None, &[]).unwrap();
    // The same name, so that only the container differs.
    std::fs::create_dir_all(d.join("zipped")).unwrap();
    let zipped = d.join("zipped/Studio.xml");
    write_zip(&zipped, &[("Home.xml", &std::fs::read(&studio).unwrap())]);
    let from_zip = import_file(Format::Sh3d, &zipped, None, &[]).unwrap();
    assert_eq!(bare.scenes.len(), 5);
    assert_eq!(bare.scenes, from_zip.scenes);
    let e = import_file(Format::Sh3d, &d.join("missing.sh3d"), None, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.sh3d"), "{e}");
}

#[test]
fn a_zip_bomb_stops_at_the_limit() {
    let tmp = scratch();
    let d = tmp.path();
    let bomb = d.join("bomb.sh3d");
    let big = vec![b' '; (placer_import::MAX_HOME_XML_BYTES + (1 << 20)) as usize];
    write_zip(&bomb, &[("Home.xml", &big)]);
    assert!(
        std::fs::metadata(&bomb).unwrap().len() < 1 << 20,
        "compresses well"
    );
    let e = import_file(Format::Sh3d, &bomb, None, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("larger than the limit of 64 MiB"), "{e}");
}
