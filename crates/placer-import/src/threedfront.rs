//! 3D-FRONT house JSON (`furniture[]`, `mesh[]`, `scene.room[]`), with
//! 3D-FUTURE's `model_info.json` for categories.
//!
//! Frame: y is up and the frame is right-handed, so (x, z) becomes placer's
//! (x, -z) (north is -z, as in real-v1's 3D-FRONT rooms). A piece's front
//! is its model's +z after the child's quaternion.

use std::collections::HashMap;

use crate::json::{Node, parse};
use crate::{Door, Import, ImportError, Object, Room, clean_floor, scene_id};

/// 3D-FUTURE category → placer category (matched ignoring case); any other
/// becomes `other`, except [`SKIPPED`] and doors.
pub const CATEGORIES: &[(&str, &str)] = &[
    ("Double Bed", "double_bed"),
    ("King-size Bed", "double_bed"),
    ("Bed Frame", "double_bed"),
    ("Single bed", "single_bed"),
    ("Kids Bed", "single_bed"),
    ("Bunk Bed", "single_bed"),
    ("Nightstand", "nightstand"),
    ("Wardrobe", "wardrobe"),
    ("Children Cabinet", "cabinet"),
    ("Drawer Chest / Corner cabinet", "cabinet"),
    ("Shoe Cabinet", "cabinet"),
    ("Sideboard / Side Cabinet / Console", "console_table"),
    ("Sideboard / Side Cabinet / Console Table", "console_table"),
    ("Bookcase / jewelry Armoire", "bookshelf"),
    ("Shelf", "bookshelf"),
    ("Wine Cabinet", "wine_cabinet"),
    ("Wine Cooler", "wine_cabinet"),
    ("TV Stand", "tv_stand"),
    ("Desk", "desk"),
    ("Dressing Table", "dressing_table"),
    ("Dining Table", "dining_table"),
    ("Dining Chair", "dining_chair"),
    ("Coffee Table", "coffee_table"),
    ("Tea Table", "coffee_table"),
    ("Corner/Side Table", "corner_side_table"),
    ("Round End Table", "corner_side_table"),
    ("Footstool / Sofastool / Bed End Stool / Stool", "stool"),
    ("Barstool", "stool"),
    ("Dressing Chair", "chair"),
    ("Classic Chinese Chair", "chair"),
    ("Folding chair", "chair"),
    ("Lounge Chair / Cafe Chair / Office Chair", "lounge_chair"),
    ("armchair", "armchair"),
    ("Lazy Sofa", "armchair"),
    ("Hanging Chair", "armchair"),
    ("Three-Seat / Multi-seat Sofa", "multi_seat_sofa"),
    ("Three-Seat / Multi-person sofa", "multi_seat_sofa"),
    ("Two-seat Sofa", "loveseat_sofa"),
    ("Loveseat Sofa", "loveseat_sofa"),
    ("Chaise Longue Sofa", "loveseat_sofa"),
    ("L-shaped Sofa", "l_shaped_sofa"),
    ("U-shaped Sofa", "l_shaped_sofa"),
];

/// Categories that are no floor obstacle (lights, windows): left out.
pub const SKIPPED: &[&str] = &[
    "Pendant Lamp",
    "Ceiling Lamp",
    "Wall Lamp",
    "Floor Lamp",
    "Window",
];

/// 3D-FRONT room type → placer room type; any other becomes its lowercase
/// name (`Kitchen` → `kitchen`).
pub const ROOM_TYPES: &[(&str, &str)] = &[
    ("Bedroom", "bedroom"),
    ("MasterBedroom", "bedroom"),
    ("SecondBedroom", "bedroom"),
    ("KidsRoom", "bedroom"),
    ("ElderlyRoom", "bedroom"),
    ("LivingRoom", "livingroom"),
    ("LivingDiningRoom", "livingroom"),
    ("DiningRoom", "diningroom"),
    ("Library", "library"),
];

/// Mesh types whose triangles make a room's floor.
pub const FLOOR_MESHES: &[&str] = &["Floor", "CustomizedFloor"];
/// How far a door's centre may be from the room's outline, metres.
pub const DOOR_REACH: f64 = 0.5;

/// What a 3D-FUTURE category (or a title) becomes: `Some("door")`,
/// `Some(category)` (`other` when unknown) or `None` (left out).
pub fn category(name: &str) -> Option<&'static str> {
    let name = name.trim();
    if name.to_ascii_lowercase().contains("door") {
        return Some("door");
    }
    if SKIPPED.iter().any(|s| s.eq_ignore_ascii_case(name)) {
        return None;
    }
    Some(
        CATEGORIES
            .iter()
            .find(|(s, _)| s.eq_ignore_ascii_case(name))
            .map(|&(_, c)| c)
            .unwrap_or("other"),
    )
}

pub fn room_type(t: &str) -> String {
    crate::room_type(ROOM_TYPES, t)
}

/// `--models`: 3D-FUTURE `model_info.json`, a list of `{"model_id",
/// "category", ...}`; model id → category.
#[derive(Clone, Debug, Default)]
pub struct ModelDb {
    pub categories: HashMap<String, String>,
}

impl ModelDb {
    pub fn parse(text: &str, origin: &str) -> Result<ModelDb, ImportError> {
        let v = parse(text, origin)?;
        let mut categories = HashMap::new();
        for m in Node::root(&v, origin).items()? {
            let id = m.str_field("model_id")?;
            if let Some(c) = m.opt_str("category")? {
                categories.insert(id.to_string(), c.to_string());
            }
        }
        Ok(ModelDb { categories })
    }
}

/// `q * v * q⁻¹` for `q = [x, y, z, w]` (normalised).
fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [x, y, z, w] = q;
    let u = [x, y, z];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v).map(|c| 2.0 * c);
    let ut = cross(u, t);
    [
        v[0] + w * t[0] + ut[0],
        v[1] + w * t[1] + ut[1],
        v[2] + w * t[2] + ut[2],
    ]
}

/// The heading (degrees clockwise from north) of a model's +z front after
/// `q`, or `None` when the front points straight up or down.
pub fn heading_of(q: [f64; 4]) -> Option<f64> {
    let f = rotate(q, [0.0, 0.0, 1.0]);
    let (px, py) = (f[0], -f[2]);
    (px.hypot(py) > 1e-6).then(|| px.atan2(py).to_degrees())
}

struct Child {
    pos: [f64; 3],
    rot: [f64; 4],
    scale: [f64; 3],
}

fn read_child(c: &Node) -> Result<Child, ImportError> {
    let pos = c.get("pos")?.nums(3)?;
    let rot = match c.opt("rot")? {
        Some(r) => r.nums(4)?,
        None => vec![0.0, 0.0, 0.0, 1.0],
    };
    let norm = rot.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm < 1e-9 {
        return Err(c.get("rot")?.err("a zero quaternion"));
    }
    let scale = match c.opt("scale")? {
        Some(s) => s.nums(3)?,
        None => vec![1.0; 3],
    };
    Ok(Child {
        pos: [pos[0], pos[1], pos[2]],
        rot: [rot[0] / norm, rot[1] / norm, rot[2] / norm, rot[3] / norm],
        scale: [scale[0], scale[1], scale[2]],
    })
}

impl Child {
    /// A mesh vertex in placer's frame.
    fn place(&self, v: [f64; 3]) -> [f64; 2] {
        let s = [
            v[0] * self.scale[0],
            v[1] * self.scale[1],
            v[2] * self.scale[2],
        ];
        let r = rotate(self.rot, s);
        [self.pos[0] + r[0], -(self.pos[2] + r[2])]
    }
}

/// A mesh's vertices (placer frame) and triangles.
type Mesh = (Vec<[f64; 2]>, Vec<[usize; 3]>);

fn read_mesh(m: &Node, child: &Child) -> Result<Mesh, ImportError> {
    let xyz = m.get("xyz")?;
    let coords = xyz
        .items()?
        .iter()
        .map(Node::num)
        .collect::<Result<Vec<_>, _>>()?;
    if coords.len() % 3 != 0 {
        return Err(xyz.err(format!("{} numbers, not a multiple of 3", coords.len())));
    }
    let verts: Vec<[f64; 2]> = coords
        .chunks(3)
        .map(|c| child.place([c[0], c[1], c[2]]))
        .collect();
    let faces = m.get("faces")?;
    let mut idx = Vec::new();
    for f in faces.items()? {
        match f.v.as_u64() {
            Some(i) if (i as usize) < verts.len() => idx.push(i as usize),
            _ => {
                return Err(f.err(format!(
                    "expected a vertex index below {}, got {}",
                    verts.len(),
                    f.v
                )));
            }
        }
    }
    if idx.len() % 3 != 0 {
        return Err(faces.err(format!("{} indices, not a multiple of 3", idx.len())));
    }
    Ok((verts, idx.chunks(3).map(|t| [t[0], t[1], t[2]]).collect()))
}

/// The direction of `floor`'s edge nearest to `c` (east for no edge).
fn nearest_edge_dir(floor: &[[f64; 2]], c: [f64; 2]) -> [f64; 2] {
    let Some((_, i, _)) = crate::geometry::nearest_edge(floor, c) else {
        return [1.0, 0.0];
    };
    let (a, b) = (floor[i], floor[(i + 1) % floor.len()]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    [dx / len, dy / len]
}

/// Converts a 3D-FRONT house; `db` gives categories by model id (`jid`),
/// else a piece's own `category`, else its `title`.
pub fn import(
    text: &str,
    origin: &str,
    stem: &str,
    db: Option<&ModelDb>,
) -> Result<Import, ImportError> {
    let v = parse(text, origin)?;
    let root = Node::root(&v, origin);
    root.object()?;
    let mut furniture: HashMap<&str, Node> = HashMap::new();
    if let Some(fs) = root.opt("furniture")? {
        for f in fs.items()? {
            furniture.insert(f.str_field("uid")?, f);
        }
    }
    let mut meshes: HashMap<&str, Node> = HashMap::new();
    if let Some(ms) = root.opt("mesh")? {
        for m in ms.items()? {
            meshes.insert(m.str_field("uid")?, m);
        }
    }
    let uid = root.opt_str("uid")?.unwrap_or("");
    let mut out = Import::default();
    for (i, r) in root
        .get("scene")?
        .get("room")?
        .items()?
        .into_iter()
        .enumerate()
    {
        let kind = r.str_field("type")?;
        let instance = r.opt_str("instanceid")?.map(str::to_string);
        let instance = instance.unwrap_or_else(|| format!("room{i}"));
        let id = scene_id(stem, &instance);
        let mut triangles: Vec<[[f64; 2]; 3]> = Vec::new();
        let mut door_meshes: Vec<Vec<[f64; 2]>> = Vec::new();
        let mut pieces: Vec<(Child, Node)> = Vec::new();
        let children = match r.opt("children")? {
            Some(c) => c.items()?,
            None => Vec::new(),
        };
        for c in children {
            let reference = c.str_field("ref")?;
            if let Some(m) = meshes.get(reference) {
                let t = m.str_field("type")?;
                let is_floor = FLOOR_MESHES.iter().any(|f| f.eq_ignore_ascii_case(t));
                let is_door = t.to_ascii_lowercase().contains("door");
                if is_floor || is_door {
                    let child = read_child(&c)?;
                    let (verts, faces) = read_mesh(m, &child)?;
                    if is_floor {
                        triangles.extend(faces.iter().map(|f| f.map(|k| verts[k])));
                    } else {
                        door_meshes.push(verts);
                    }
                }
            } else if let Some(f) = furniture.get(reference) {
                pieces.push((
                    read_child(&c)?,
                    Node {
                        v: f.v,
                        origin,
                        path: f.path.clone(),
                    },
                ));
            }
        }
        let Some(raw_floor) = crate::outline(&triangles) else {
            out.notes
                .push(format!("skipped {id}: no Floor mesh outline"));
            continue;
        };
        let floor = match clean_floor(&raw_floor) {
            Ok(f) => f,
            Err(why) => {
                out.notes.push(format!("skipped {id}: {why}"));
                continue;
            }
        };
        let mut room = Room {
            id: id.clone(),
            room_type: room_type(kind),
            source: format!("3D-FRONT house {uid} room {instance} ({kind})"),
            floor: floor.clone(),
            ..Room::default()
        };
        for verts in door_meshes {
            if verts.is_empty() {
                continue;
            }
            let n = verts.len() as f64;
            let c = [
                verts.iter().map(|p| p[0]).sum::<f64>() / n,
                verts.iter().map(|p| p[1]).sum::<f64>() / n,
            ];
            let u = nearest_edge_dir(&floor, c);
            let along: Vec<f64> = verts.iter().map(|p| p[0] * u[0] + p[1] * u[1]).collect();
            let lo = along.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = along.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mid = 0.5 * (lo + hi) - (c[0] * u[0] + c[1] * u[1]);
            room.doors.push(Door {
                center: [c[0] + mid * u[0], c[1] + mid * u[1]],
                width: hi - lo,
                orig: "Door mesh".into(),
                reach: DOOR_REACH,
            });
        }
        for (child, f) in pieces {
            let name = f.str_field("uid")?;
            let jid = f.opt_str("jid")?;
            let own = f.opt_str("category")?;
            let title = f.opt_str("title")?;
            let source_name = jid
                .and_then(|j| db.and_then(|db| db.categories.get(j)).map(String::as_str))
                .or(own)
                .or(title)
                .unwrap_or("");
            let Some(cat) = category(source_name) else {
                continue;
            };
            let size = match f.opt("bbox")? {
                Some(b) => {
                    let s = b.nums(3)?;
                    if s.iter().any(|&v| v < 0.0) {
                        return Err(b.err(format!("sizes must not be negative, got {s:?}")));
                    }
                    [s[0] * child.scale[0].abs(), s[2] * child.scale[2].abs()]
                }
                None => {
                    out.notes
                        .push(format!("{id}: skipped {name} ({source_name}): no bbox"));
                    continue;
                }
            };
            let position = [child.pos[0], -child.pos[2]];
            if cat == "door" {
                room.doors.push(Door {
                    center: position,
                    width: size[0],
                    orig: source_name.to_string(),
                    reach: DOOR_REACH,
                });
                continue;
            }
            let Some(heading) = heading_of(child.rot) else {
                out.notes
                    .push(format!("{id}: skipped {name}: its front points up or down"));
                continue;
            };
            room.furniture.push(Object {
                category: cat.to_string(),
                size,
                position,
                heading,
                orig: source_name.to_string(),
            });
        }
        out.add(room);
    }
    out.done(origin)
}
