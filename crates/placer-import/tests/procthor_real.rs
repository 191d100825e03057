//! `placer import procthor` on a real ProcTHOR house (`house_100.json` of
//! github zhiyuan-gao/procthor, Apache-2.0) with an excerpt of the procthor
//! package's asset database: objects against the source numbers, the
//! wall-id fallback, a list of houses, `.jsonl` and `.jsonl.gz`, and no
//! `--assets`.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};

use common::*;
use placer_import::procthor::{self, AssetDb};
use placer_import::{Format, import_file};
use serde_json::Value;

fn real(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/real/procthor")
        .join(name)
}

fn house() -> Value {
    serde_json::from_str(&std::fs::read_to_string(real("house_100.json")).unwrap()).unwrap()
}

fn db() -> AssetDb {
    let text = std::fs::read_to_string(real("asset-database-excerpt.json")).unwrap();
    AssetDb::parse(&text, "asset-database.json").unwrap()
}

fn run(h: &Value) -> Vec<Value> {
    procthor::import(&h.to_string(), "house_100.json", "house_100", Some(&db()))
        .unwrap()
        .values()
}

#[test]
fn the_real_house_against_its_source_numbers() {
    let s = run(&house());
    let ids: Vec<&str> = s.iter().map(|s| s["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["house_100-room2", "house_100-room3"]);
    let bed_room = scene(&s, "house_100-room3");
    assert_eq!(bed_room["room_type"], "bedroom");
    // Bed|3|0: position (1.29, 0.969) in x–z, rotation.y 90; Bed_8's box
    // from the database, x × z.
    let bed = one(bed_room, "Bed_8");
    let [x, y] = pair(&bed["position"]);
    assert!((x - 1.29).abs() < 1e-3 && (y - 0.969).abs() < 1e-3, "{bed}");
    assert_eq!(num(&bed["heading"]), 90.0);
    let placed = placer_scene::parse_scene(&bed_room.to_string(), "r").unwrap();
    assert!(placed.objects.iter().any(|o| o.category == "door"));
    // Wall decor and the baseball bat are left out.
    assert!(by_orig(bed_room, "Wall_Decor_Photo_3").is_empty());
    assert!(by_orig(bed_room, "BaseballBat_1").is_empty());
}

fn doors(s: &[Value]) -> Vec<(String, [f64; 2])> {
    let mut out = Vec::new();
    for sc in s {
        for o in sc["objects"].as_array().unwrap() {
            if o["category"] == "door" {
                let [x, y] = pair(&o["position"]);
                out.push((sc["id"].as_str().unwrap().to_string(), [x, y]));
            }
        }
    }
    out
}

#[test]
fn the_wall_id_fallback_reads_min_max_and_the_floors_direction() {
    // wall1 of door|2|3 runs the other way from wall0 (its polygon starts
    // at the max corner): give the door on wall1, its hole measured from
    // wall1's start.
    let mut h = house();
    let with_walls = doors(&run(&h));
    let d = &mut h["doors"][0];
    assert_eq!(d["wall1"], "wall|2|0.00|3.80|3.80|3.80");
    let len = 3.797;
    let (x0, x1) = (
        num(&d["holePolygon"][0]["x"]),
        num(&d["holePolygon"][1]["x"]),
    );
    d["holePolygon"][0]["x"] = (len - x1).into();
    d["holePolygon"][1]["x"] = (len - x0).into();
    let w0 = d["wall0"].clone();
    d["wall0"] = d["wall1"].clone();
    d["wall1"] = w0;
    let swapped = doors(&run(&h));
    h.as_object_mut().unwrap().remove("walls");
    let from_ids = doors(&run(&h));
    assert_eq!(
        with_walls.len(),
        3,
        "door|2|3 in both rooms, door|1|2 from outside"
    );
    for ((a, p), ((b, q), (c, r))) in with_walls.iter().zip(swapped.iter().zip(&from_ids)) {
        assert_eq!((a, a), (b, c));
        for k in 0..2 {
            assert!((p[k] - q[k]).abs() < 1e-3, "{p:?} {q:?}");
            assert!((p[k] - r[k]).abs() < 1e-3, "walls[] gone: {p:?} {r:?}");
        }
    }
}

#[test]
fn a_list_of_houses_and_jsonl_and_gzip() {
    let one_house = run(&house()).len();
    let list = Value::Array(vec![house(), house()]);
    let out = procthor::import(&list.to_string(), "houses.json", "houses", Some(&db())).unwrap();
    let ids: Vec<String> = out
        .values()
        .iter()
        .map(|s| s["id"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(ids.len(), 2 * one_house);
    assert_eq!(ids[0], "houses-0-room2");
    assert_eq!(ids[one_house], "houses-1-room2");
    let tmp = scratch();
    let dir = tmp.path();
    let lines = format!("{}\n\n{}\n", house(), house());
    let jsonl = dir.join("train.jsonl");
    std::fs::write(&jsonl, &lines).unwrap();
    let gz = dir.join("train.jsonl.gz");
    let mut enc = flate2::write::GzEncoder::new(
        std::fs::File::create(&gz).unwrap(),
        flate2::Compression::fast(),
    );
    enc.write_all(lines.as_bytes()).unwrap();
    enc.finish().unwrap();
    let assets = real("asset-database-excerpt.json");
    for p in [&jsonl, &gz] {
        let out = import_file(Format::Procthor, p, Some(&assets), &[]).unwrap();
        let ids: Vec<String> = out
            .values()
            .iter()
            .map(|s| s["id"].as_str().unwrap().to_string())
            .collect();
        assert_eq!(ids.len(), 2 * one_house, "{p:?}");
        assert_eq!(ids[0], "train-0-room2");
        assert_eq!(ids[one_house], "train-2-room2", "the blank line counts");
    }
    std::fs::write(&jsonl, format!("{}\n{{\"rooms\": 3}}\n", house())).unwrap();
    let e = import_file(Format::Procthor, &jsonl, Some(&assets), &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.ends_with("train.jsonl: line 2: rooms: expected a list, got 3"),
        "{e}"
    );
}

#[test]
fn without_assets_it_is_an_error_that_asks_for_them() {
    let e = procthor::import(&house().to_string(), "house_100.json", "h", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("house_100.json: objects[0]: asset Dresser_224_1 has no boundingBox"),
        "{e}"
    );
    assert!(e.contains("pass --assets"), "{e}");
}

#[test]
fn no_door_footprint_covers_a_piece_of_the_real_house() {
    // The bedroom's dresser stands 0.17 m into the double doorway's 0.9 m
    // swing: the footprint is made shallower, so the dresser's own spot
    // stays free.
    for s in run(&house()) {
        let sc = placer_scene::parse_scene(&s.to_string(), "r").unwrap();
        let (doors, pieces): (Vec<_>, Vec<_>) = sc.objects.iter().partition(|o| o.is_door());
        for d in &doors {
            for p in &pieces {
                let (ox, oy) = d.snapped_box().overlap(&p.snapped_box());
                assert!(
                    ox.min(oy) <= 0.01,
                    "{} in door {}: {s}",
                    p.category,
                    d.category
                );
            }
        }
    }
}
