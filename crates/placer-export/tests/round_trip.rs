//! Round trip: export scenes, read the `.glb` back with the `gltf` crate,
//! and find every object where the scene put it (position, heading, size and
//! the footprint's corners in the world), the floor's area, the walls and a
//! mask's tiles.

use std::path::PathBuf;

use placer_dsl::Mask;
use placer_export::frame::heading_of_rotation;
use placer_export::heights::height_of;
use placer_export::{DOOR_MARKER_UP, ExportError, MaskTiles, export_glb, room_offsets};
use placer_scene::{Grid, Scene, parse_scene, read_scene};

fn fixture_scenes() -> Vec<Scene> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 4,
        "fixtures/scenes holds {} scenes",
        files.len()
    );
    files.iter().map(|f| read_scene(f).unwrap()).collect()
}

/// A rotated (off-axis) piece in a plain room, next to axis-aligned ones.
fn rotated_scene() -> Scene {
    parse_scene(
        r#"{"format": "placer-scene/1", "id": "rotated", "room_type": "bedroom",
        "floor": [[0, 0], [5, 0], [5, 4], [0, 4]],
        "objects": [
          {"category": "door", "size": [0.9, 0.9], "position": [4.0, 3.55], "heading": 180},
          {"category": "desk", "size": [1.2, 0.6], "position": [2.0, 1.5], "heading": 37.0},
          {"category": "wardrobe", "size": [1.4, 0.6], "position": [0.3, 2.0], "heading": 90},
          {"category": "armchair", "size": [0.8, 0.8], "position": [3.5, 1.0], "heading": -135.5}
        ]}"#,
        "rotated",
    )
    .unwrap()
}

struct Read {
    doc: gltf::Document,
    blob: Vec<u8>,
}

fn read(glb: &[u8]) -> Read {
    let g = gltf::Gltf::from_slice(glb).expect("the export parses and validates");
    Read {
        blob: g.blob.clone().expect("a BIN chunk"),
        doc: g.document,
    }
}

impl Read {
    fn positions(&self, node: &gltf::Node) -> Vec<[f32; 3]> {
        let mesh = node.mesh().expect("a mesh");
        let mut out = Vec::new();
        for p in mesh.primitives() {
            let r = p.reader(|_| Some(&self.blob[..]));
            out.extend(r.read_positions().unwrap());
            let bounds = p.bounding_box();
            let lo = out
                .iter()
                .fold([f32::INFINITY; 3], |m, v| [0, 1, 2].map(|a| m[a].min(v[a])));
            assert_eq!(bounds.min, lo, "accessor min is the data's");
        }
        out
    }

    fn rooms(&self) -> Vec<gltf::Node<'_>> {
        self.doc.default_scene().unwrap().nodes().collect()
    }
}

fn rotate(q: [f32; 4], v: [f32; 3]) -> [f64; 3] {
    let [x, y, z, w] = q.map(f64::from);
    let v = v.map(f64::from);
    let t = [
        2.0 * (y * v[2] - z * v[1]),
        2.0 * (z * v[0] - x * v[2]),
        2.0 * (x * v[1] - y * v[0]),
    ];
    [
        v[0] + w * t[0] + (y * t[2] - z * t[1]),
        v[1] + w * t[1] + (z * t[0] - x * t[2]),
        v[2] + w * t[2] + (x * t[1] - y * t[0]),
    ]
}

fn extent(points: &[[f32; 3]], axis: usize) -> f64 {
    let lo = points.iter().map(|p| p[axis]).fold(f32::INFINITY, f32::min);
    let hi = points
        .iter()
        .map(|p| p[axis])
        .fold(f32::NEG_INFINITY, f32::max);
    f64::from(hi) - f64::from(lo)
}

fn near(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() < 1e-5, "{what}: {a} vs {b}");
}

/// Every object of `scene` is the node `objN category` under `room`, at its
/// position and heading, of its size, its footprint's corners where the
/// scene spec's frame puts them.
fn check_room(r: &Read, room: &gltf::Node, scene: &Scene) {
    assert_eq!(room.name(), Some(scene.id.as_str()));
    let children: Vec<gltf::Node> = room.children().collect();
    for (n, o) in scene.objects.iter().enumerate() {
        let name = format!("obj{n} {}", o.category);
        let node = children
            .iter()
            .find(|c| c.name() == Some(&name))
            .unwrap_or_else(|| panic!("{name}"));
        let (t, q, s) = node.transform().decomposed();
        assert_eq!(s, [1.0; 3]);
        near(f64::from(t[0]), o.position[0], "x");
        near(f64::from(t[1]), 0.0, "floor level");
        near(f64::from(-t[2]), o.position[1], "y is -Z");
        let heading = heading_of_rotation(q.map(f64::from));
        let turn = (heading - o.heading.rem_euclid(360.0)).rem_euclid(360.0);
        assert!(
            turn.min(360.0 - turn) < 1e-4,
            "{name}: heading {heading} vs {}",
            o.heading
        );
        let p = r.positions(node);
        near(extent(&p, 0), o.size[0], "width along local x");
        near(extent(&p, 2), o.size[1], "depth along local z");
        if o.is_door() {
            assert!(
                p.iter()
                    .all(|v| (f64::from(v[1]) - DOOR_MARKER_UP).abs() < 1e-6)
            );
        } else {
            near(extent(&p, 1), height_of(&o.category), "height");
        }
        // The footprint in the world: position ± right w/2 ± front d/2.
        let (sh, ch) = o.heading.to_radians().sin_cos();
        let (front, right) = ([sh, ch], [ch, -sh]);
        for v in p.iter().filter(|v| v[1] <= DOOR_MARKER_UP as f32) {
            let w = rotate(q, *v);
            let (x, y) = (w[0] + f64::from(t[0]), -(w[2] + f64::from(t[2])));
            let (dx, dy) = (x - o.position[0], y - o.position[1]);
            let a = dx * right[0] + dy * right[1];
            let b = dx * front[0] + dy * front[1];
            near(a.abs(), 0.5 * o.size[0], "corner along the right axis");
            near(b.abs(), 0.5 * o.size[1], "corner along the front axis");
        }
    }
    for (i, wall) in scene.walls().iter().enumerate() {
        let name = format!("wall{i}");
        let node = children.iter().find(|c| c.name() == Some(&name)).unwrap();
        let (t, _, _) = node.transform().decomposed();
        near(f64::from(t[0]), wall.center[0], "wall x");
        near(f64::from(-t[2]), wall.center[1], "wall y");
        assert!(extent(&r.positions(node), 0) >= wall.length - 1e-5);
    }
    let floor = children.iter().find(|c| c.name() == Some("floor")).unwrap();
    let p = r.positions(floor);
    let area: f64 = p
        .chunks(3)
        .map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|v| [f64::from(v[0]), -f64::from(v[2])]);
            0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
        })
        .sum();
    assert!(
        (area - scene.floor().area()).abs() < 1e-4,
        "floor area {area} vs {}",
        scene.floor().area()
    );
    assert_eq!(
        children.len(),
        scene.objects.len() + 1 + scene.walls().len()
    );
}

#[test]
fn every_fixture_scene_comes_back_where_it_was() {
    let mut scenes = fixture_scenes();
    scenes.push(rotated_scene());
    for scene in &scenes {
        let out = export_glb(std::slice::from_ref(scene), None).unwrap();
        assert!(out.notes.is_empty(), "{:?}", out.notes);
        let r = read(&out.glb);
        let rooms = r.rooms();
        assert_eq!(rooms.len(), 1);
        assert_eq!(rooms[0].transform().decomposed().0, [0.0; 3]);
        check_room(&r, &rooms[0], scene);
    }
}

#[test]
fn several_scenes_are_rooms_side_by_side() {
    let scenes = fixture_scenes();
    let out = export_glb(&scenes, None).unwrap();
    let r = read(&out.glb);
    let rooms = r.rooms();
    assert_eq!(rooms.len(), scenes.len());
    let offsets = room_offsets(&scenes);
    let mut right_edge = f64::NEG_INFINITY;
    for ((room, scene), offset) in rooms.iter().zip(&scenes).zip(offsets) {
        let (t, _, _) = room.transform().decomposed();
        near(f64::from(t[0]), offset, "room offset");
        let (xmin, _, xmax, _) = scene.floor().bounds();
        assert!(xmin + offset > right_edge, "rooms do not overlap");
        right_edge = xmax + offset;
        check_room(&r, room, scene);
    }
}

#[test]
fn a_mask_becomes_tiles_per_orientation_and_a_wrong_shape_is_refused() {
    let scene = fixture_scenes().remove(3);
    assert_eq!(scene.id, "fixture-rect-bedroom");
    let grid = Grid::for_floor(scene.floor(), 0.1).unwrap();
    let mut mask = Mask::empty(grid.width, grid.height);
    for j in 0..5 {
        mask.set(0, 0, j, true);
    }
    mask.set(2, grid.height - 1, grid.width - 1, true);
    let tiles = MaskTiles::new(&scene, &mask, 0.1).unwrap();
    let r = read(
        &export_glb(std::slice::from_ref(&scene), Some(&tiles))
            .unwrap()
            .glb,
    );
    let room = &r.rooms()[0];
    let names: Vec<String> = room
        .children()
        .filter_map(|c| c.name().map(String::from))
        .collect();
    assert!(names.contains(&"mask N".to_string()) && names.contains(&"mask S".to_string()));
    assert!(
        !names.iter().any(|n| n == "mask E" || n == "mask W"),
        "no node for an empty orientation"
    );
    let north = room
        .children()
        .find(|c| c.name() == Some("mask N"))
        .unwrap();
    let p = r.positions(&north);
    assert_eq!(p.len(), 5 * 3);
    // Row 0 is the southmost: the tiles lie within y in [0, 0.1] (glTF z in [-0.1, 0]).
    assert!(
        p.iter()
            .all(|v| v[2] <= 0.0 && v[2] >= -0.1 && v[0] >= 0.0 && v[0] <= 0.5)
    );
    let coarse = Mask::empty(grid.width, grid.height);
    let wrong = MaskTiles::new(&scene, &coarse, 0.05).err().unwrap();
    assert!(matches!(wrong, ExportError::MaskShape { .. }), "{wrong}");
    assert!(wrong.to_string().contains("does not match"));
    let two = fixture_scenes();
    let refused = export_glb(&two, Some(&tiles)).unwrap_err();
    assert!(matches!(refused, ExportError::MaskForSeveralScenes(4)));
}

#[test]
fn same_scenes_same_bytes() {
    let scenes = fixture_scenes();
    assert_eq!(
        export_glb(&scenes, None).unwrap().glb,
        export_glb(&scenes, None).unwrap().glb
    );
    assert!(matches!(export_glb(&[], None), Err(ExportError::NoScenes)));
}
