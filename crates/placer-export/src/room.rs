//! One room's nodes: a piece per object (`objN category`), the floor, a
//! wall per floor edge (`wallI`) and, with a mask, a tile mesh per
//! orientation (`mask N` ...). Positions are in the room's own frame;
//! the room node above them places the room in the file.

use gltf::json::{self, Index, scene::UnitQuaternion};
use placer_dsl::Mask;
use placer_scene::{Grid, Scene, SceneObject};
use serde_json::json;

use crate::document::Document;
use crate::frame::{heading_rotation, to_gltf};
use crate::heights::height_of;
use crate::mesh::MeshData;
use crate::tiles::tile_meshes;
use crate::triangulate::triangulate;
use crate::walls::{Opening, door_opening, wall_mesh};

/// Height of a door's floor marker (its swing clearance), metres.
pub const DOOR_MARKER_UP: f64 = 0.002;

const FLOOR: [u8; 3] = [235, 232, 225];
const WALL: [u8; 3] = [210, 210, 205];
const DOOR: [u8; 3] = [150, 90, 30];
/// The orientation colours of the PNG pictures (`placer-viz`): N, E, S, W.
const ORIENTATION: [[u8; 3]; 4] = [[0, 150, 0], [0, 160, 200], [220, 120, 0], [160, 0, 160]];
const ORIENTATION_NAMES: [&str; 4] = ["N", "E", "S", "W"];
/// Furniture colours; a category keeps its colour in every room and file.
const PALETTE: [[u8; 3]; 8] = [
    [70, 100, 170],
    [170, 80, 70],
    [80, 140, 90],
    [190, 150, 60],
    [120, 90, 150],
    [60, 140, 150],
    [150, 110, 80],
    [110, 110, 120],
];

/// FNV-1a of the name: a colour that depends on the category alone.
fn category_colour(category: &str) -> [u8; 3] {
    let h = category.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    PALETTE[(h % PALETTE.len() as u64) as usize]
}

fn f32s<const N: usize>(v: [f64; N]) -> [f32; N] {
    v.map(|c| c as f32)
}

fn extras(value: serde_json::Value) -> json::Extras {
    serde_json::value::to_raw_value(&value).ok()
}

/// A node at floor point `(x, y)` facing `heading`, drawing `mesh`.
fn placed(name: String, mesh: Index<json::Mesh>, at: [f64; 2], heading: f64) -> json::Node {
    json::Node {
        name: Some(name),
        mesh: Some(mesh),
        translation: Some(f32s(to_gltf(at[0], at[1], 0.0))),
        rotation: Some(UnitQuaternion(f32s(heading_rotation(heading)))),
        ..json::Node::default()
    }
}

/// Piece `n`: a box of its footprint and its category's height, or for a
/// door a flat marker of its swing clearance (the opening is in the wall).
fn piece(
    doc: &mut Document,
    n: usize,
    o: &SceneObject,
    opening: Option<Opening>,
) -> Index<json::Node> {
    let name = format!("obj{n} {}", o.category);
    let (hw, hd) = (0.5 * o.size[0], 0.5 * o.size[1]);
    let mut mesh = MeshData::default();
    let (material, height) = if o.is_door() {
        mesh.push_floor_triangle([[-hw, -hd], [hw, -hd], [hw, hd]], DOOR_MARKER_UP);
        mesh.push_floor_triangle([[-hw, -hd], [hw, hd], [-hw, hd]], DOOR_MARKER_UP);
        (doc.material("door", DOOR), 0.0)
    } else {
        let height = height_of(&o.category);
        mesh.push_box([-hw, 0.0, -hd], [hw, height, hd]);
        (
            doc.material(&o.category, category_colour(&o.category)),
            height,
        )
    };
    let m = doc.mesh(&name, &mesh, material);
    let mut node = placed(name, m, o.position, o.heading);
    let mut info = json!({
        "category": o.category,
        "size": o.size,
        "heading": o.heading,
        "height": height,
    });
    if o.is_door() {
        info["opens_wall"] = json!(opening.map(|w| w.wall));
    }
    node.extras = extras(info);
    doc.node(node)
}

/// The room's child nodes, and notes on doors that open no wall.
pub fn room_children(
    doc: &mut Document,
    scene: &Scene,
    mask: Option<(&Mask, &Grid)>,
) -> (Vec<Index<json::Node>>, Vec<String>) {
    let mut children = Vec::new();
    let mut notes = Vec::new();
    let mut openings = Vec::new();
    for (n, o) in scene.objects.iter().enumerate() {
        let opening = if o.is_door() {
            let found = door_opening(scene.walls(), o);
            match found {
                Some(w) => openings.push(w),
                None => notes.push(format!(
                    "{}: obj{n} door stands against no wall; it is drawn without an opening",
                    scene.id
                )),
            }
            found
        } else {
            None
        };
        children.push(piece(doc, n, o, opening));
    }
    let v = scene.floor().vertices();
    let mut floor = MeshData::default();
    for [a, b, c] in triangulate(v) {
        floor.push_floor_triangle([v[a], v[b], v[c]], 0.0);
    }
    let material = doc.material("floor", FLOOR);
    let m = doc.mesh("floor", &floor, material);
    children.push(doc.node(json::Node {
        name: Some("floor".into()),
        mesh: Some(m),
        ..json::Node::default()
    }));
    let material = doc.material("wall", WALL);
    for (i, wall) in scene.walls().iter().enumerate() {
        let mesh = wall_mesh(scene, i, &openings);
        let name = format!("wall{i}");
        let m = doc.mesh(&name, &mesh, material);
        children.push(doc.node(placed(name, m, wall.center, wall.heading)));
    }
    if let Some((mask, grid)) = mask {
        for (k, tiles) in tile_meshes(mask, grid).iter().enumerate() {
            // glTF has no empty meshes: an orientation without cells has no node.
            if tiles.is_empty() {
                continue;
            }
            let name = format!("mask {}", ORIENTATION_NAMES[k]);
            let material = doc.material(&name, ORIENTATION[k]);
            let m = doc.mesh(&name, tiles, material);
            children.push(doc.node(json::Node {
                name: Some(name),
                mesh: Some(m),
                ..json::Node::default()
            }));
        }
    }
    (children, notes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_category_keeps_its_colour() {
        assert_eq!(category_colour("double_bed"), category_colour("double_bed"));
        let distinct: std::collections::BTreeSet<_> =
            ["double_bed", "nightstand", "wardrobe", "desk", "chair"]
                .iter()
                .map(|c| category_colour(c))
                .collect();
        assert!(distinct.len() > 1);
    }
}
