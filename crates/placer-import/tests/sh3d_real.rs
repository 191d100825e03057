//! `placer import sh3d` on what real Sweet Home 3D homes hold and the first
//! fixture did not: ceiling-only rooms (`floorVisible='false'`) over the
//! real ones, "open door" models whose wall lies at their back, chairs at
//! dining tables, TVs on their units, kitchen units, French windows, room
//! names as people type them, and homes with walls but no rooms. The
//! `Home.xml` texts are written here in Sweet Home 3D's own format (its
//! `HomeXMLHandler` attributes).

mod common;

use common::*;
use placer_import::sh3d;
use serde_json::Value;

fn run(body: &str) -> (Vec<Value>, Vec<String>) {
    let xml =
        format!("<?xml version='1.0'?>\n<home version='7200' wallHeight='250'>\n{body}\n</home>");
    let out = sh3d::import(&xml, "home.sh3d", "home").unwrap();
    (out.values(), out.notes)
}

fn room(id: &str, name: &str, extra: &str, x0: i32, y0: i32, x1: i32, y1: i32) -> String {
    format!(
        "<room id='{id}' name='{name}' {extra}><point x='{x0}' y='{y0}'/><point x='{x1}' y='{y0}'/>\
         <point x='{x1}' y='{y1}'/><point x='{x0}' y='{y1}'/></room>"
    )
}

fn piece(name: &str, x: i32, y: i32, w: i32, d: i32, extra: &str) -> String {
    format!(
        "<pieceOfFurniture name='{name}' x='{x}' y='{y}' width='{w}' depth='{d}' height='80' {extra}/>"
    )
}

fn cats(s: &Value) -> Vec<(String, String)> {
    s["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                o["orig"].as_str().unwrap().into(),
                o["category"].as_str().unwrap().into(),
            )
        })
        .collect()
}

#[test]
fn pieces_go_to_the_visible_floor_that_holds_them() {
    // Ceiling outlines first in the file, over the living room, as real
    // homes have them; and an alcove room inside the living room.
    let body = [
        room(
            "ceil",
            "",
            "floorVisible='false' ceilingVisible='true'",
            0,
            0,
            600,
            400,
        ),
        room("living", "Living room", "", 0, 0, 600, 400),
        room("alcove", "Study", "", 450, 250, 600, 400),
        piece("Sofa", 200, 350, 200, 90, "angle='3.1415927'"),
        piece("Coffee table", 200, 220, 100, 60, ""),
        piece("Desk", 520, 330, 120, 60, ""),
    ]
    .join("\n");
    let (s, notes) = run(&body);
    let ids: Vec<&str> = s.iter().map(|s| s["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["home-living", "home-alcove"]);
    assert!(
        notes
            .iter()
            .any(|n| n.starts_with("skipped home-ceil: floorVisible='false'")),
        "{notes:?}"
    );
    let living = cats(scene(&s, "home-living"));
    assert_eq!(living.len(), 2, "{living:?}");
    assert_eq!(
        cats(scene(&s, "home-alcove")),
        [("Desk".to_string(), "desk".to_string())]
    );
}

#[test]
fn an_open_door_lies_at_its_wall_and_only_in_the_rooms_it_opens_into() {
    // Rooms A (x 0..400) and B (x 410..800) with a 10 cm wall between;
    // room C below A (y 410..700). An "open door" model 70 cm deep stands
    // in the A–B wall (angle π/2: its width runs north–south), its wall the
    // back 10 cm of its depth (wallThickness 1/7, wallDistance 0), so its
    // centre is 30 cm into B and 35 cm from C's top wall.
    let door = "<doorOrWindow name='Open door' catalogId='eTeks#openDoor' x='375' y='360' angle='1.5707964' \
                width='90' depth='70' height='210' wallThickness='0.142857' wallDistance='0'/>";
    let body = [
        room("a", "Bedroom", "", 0, 0, 400, 400),
        room("b", "Hall", "", 410, 0, 800, 400),
        room("c", "Bedrom #3", "", 0, 410, 400, 700),
        door.to_string(),
    ]
    .join("\n");
    let (s, _) = run(&body);
    for id in ["home-a", "home-b"] {
        let sc = scene(&s, id);
        let d = one(sc, "Open door");
        check_door(sc, d);
        assert!(close(num(&d["size"][0]), 0.9));
    }
    // The wall centre line is x = 4.05 m: A's door hugs x = 4.0.
    let d = one(scene(&s, "home-a"), "Open door");
    assert!(close(num(&d["position"][0]), 4.0 - 0.45), "{d}");
    let c = scene(&s, "home-c");
    assert!(
        by_orig(c, "Open door").is_empty(),
        "a phantom door in C: {c}"
    );
    assert_eq!(c["room_type"], "bedroom");
}

#[test]
fn chairs_at_a_dining_table_are_dining_chairs() {
    let body = [
        room("d", "Dining", "", 0, 0, 500, 400),
        room("o", "Office", "", 510, 0, 900, 400),
        piece("Table", 250, 200, 160, 90, ""),
        piece("Chair", 200, 130, 45, 50, ""),
        piece("Chair", 300, 270, 45, 50, "angle='3.1415927'"),
        piece("Chair", 450, 350, 45, 50, ""),
        piece("Table", 700, 60, 140, 70, ""),
        piece("Chair", 700, 125, 45, 50, "angle='3.1415927'"),
    ]
    .join("\n");
    let (s, _) = run(&body);
    let d = cats(scene(&s, "home-d"));
    let n = |c: &str| d.iter().filter(|(_, k)| k == c).count();
    assert_eq!(
        (n("dining_table"), n("dining_chair"), n("chair")),
        (1, 2, 1),
        "{d:?}"
    );
    let o = scene(&s, "home-o");
    assert_eq!(o["room_type"], "library");
    let o = cats(o);
    assert!(o.contains(&("Table".into(), "desk".into())), "{o:?}");
    assert!(o.contains(&("Chair".into(), "chair".into())), "{o:?}");
}

#[test]
fn tvs_kitchen_units_and_french_windows() {
    let body = [
        room("l", "Living", "", 0, 0, 500, 400),
        room("k", "Kitchen", "", 510, 0, 900, 400),
        piece("TV unit", 250, 25, 150, 45, ""),
        piece("TV", 250, 25, 120, 20, "elevation='50'"),
        piece("Kitchen cabinet", 700, 30, 60, 60, ""),
        piece("Basin unit", 800, 30, 60, 50, ""),
        "<doorOrWindow name='French window' x='250' y='400' width='140' depth='20' height='215'/>".into(),
        "<doorOrWindow name='Window' x='100' y='0' width='100' depth='20' height='120' elevation='90'/>".into(),
    ]
    .join("\n");
    let (s, _) = run(&body);
    let l = scene(&s, "home-l");
    let c = cats(l);
    assert_eq!(
        c.iter().filter(|(_, k)| k == "tv_stand").count(),
        1,
        "{c:?}"
    );
    assert!(by_orig(l, "TV").is_empty());
    assert_eq!(
        check_door(l, one(l, "French window")),
        0,
        "the south wall (plan y = 400)"
    );
    assert!(by_orig(l, "Window").is_empty());
    let k = cats(scene(&s, "home-k"));
    assert!(k.iter().all(|(_, c)| c == "other"), "{k:?}");
}

#[test]
fn walls_without_rooms_say_so() {
    let xml = "<home><wall id='w0' xStart='0' yStart='0' xEnd='400' yEnd='0' thickness='10'/>\
               <wall id='w1' xStart='400' yStart='0' xEnd='400' yEnd='300' thickness='10'/></home>";
    let e = sh3d::import(xml, "home.sh3d", "home")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("home.sh3d: no <room> in Home.xml (2 <wall> elements): placer needs rooms"),
        "{e}"
    );
}

#[test]
fn closet_sliding_doors_are_a_wardrobe_with_its_closet() {
    // Sliding doors 8 cm deep across a closet along the north wall (plan
    // y 0..60), their front facing south into the room (angle 0).
    let body = [
        room("b", "Bedroom", "", 0, 0, 400, 400),
        piece("Sliding doors", 200, 56, 180, 8, ""),
    ]
    .join("\n");
    let (s, _) = run(&body);
    let w = one(scene(&s, "home-b"), "Sliding doors");
    assert_eq!(w["category"], "wardrobe");
    assert_eq!(pair(&w["size"]), [1.8, 0.6]);
    // Moved back (north) by half of 0.6 - 0.08: y = -0.56 + 0.26.
    let [x, y] = pair(&w["position"]);
    assert!(close(x, 2.0) && close(y, -0.3), "{w}");
}
