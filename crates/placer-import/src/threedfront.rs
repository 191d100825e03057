//! 3D-FRONT house JSON (`furniture[]`, `mesh[]`, `scene.room[]`), with
//! 3D-FUTURE's model tables ([`crate::models`]) for categories.
//!
//! Frame: y is up and the frame is right-handed, so (x, z) becomes placer's
//! (x, -z) (north is -z, as in real-v1's 3D-FRONT rooms). A piece's front
//! is its model's +z after the child's quaternion. A title-only piece's
//! `bbox` is `[width, depth, height]`: the same numbers as the ToolBox's
//! `boundingBox` `xLen, yLen, zLen` (/ 100) for its model, whose `zLen` is
//! the model mesh's extent along y, up (`Models.csv` min/max points). A
//! piece with a `category` field gives `[width, height, depth]`: its
//! mesh's extents along the model's x, y, z.

use std::collections::HashMap;

use crate::json::{List, Node, Num, from_value, parse};
pub use crate::models::{Model, ModelDb};
use crate::threedfront_house::{ChildRec, FurnitureRec, House, MeshRec};
pub use crate::threedfront_names::*;
use crate::threedfront_pieces::{Piece, read_piece};
use crate::{Budget, Door, Import, ImportError, Room, clean_floor, scene_id};

/// Mesh types whose triangles make a room's floor.
pub const FLOOR_MESHES: &[&str] = &["Floor", "CustomizedFloor"];
/// How far a door's centre may be from the room's outline, metres: half a
/// thick wall and some; doors go to every room with a wall parallel to
/// them this near.
pub const DOOR_REACH: f64 = 0.35;

/// `q * v * q⁻¹` for `q = [x, y, z, w]` (normalised).
pub(crate) fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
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

/// Where a room's child (a mesh or a piece) is: position, rotation and
/// scale in the house's frame.
pub(crate) struct Child {
    pub(crate) pos: [f64; 3],
    pub(crate) rot: [f64; 4],
    pub(crate) scale: [f64; 3],
}

/// Exactly `n` numbers of a list at `field`.
fn nums(list: &List<Num>, n: usize, origin: &str, field: &str) -> Result<Vec<f64>, ImportError> {
    if list.0.len() != n {
        return Err(ImportError::field(
            origin,
            field,
            format!("expected {n} numbers, got {}", list.0.len()),
        ));
    }
    Ok(list.0.iter().map(|x| x.0).collect())
}

/// A child's placement; `path` is the child's (`scene.room[0].children[3]`).
fn read_child(c: &ChildRec, origin: &str, path: &str) -> Result<Child, ImportError> {
    let pos = match &c.pos {
        Some(p) => nums(p, 3, origin, &format!("{path}.pos"))?,
        None => return Err(ImportError::field(origin, format!("{path}.pos"), "missing")),
    };
    let rot = match &c.rot {
        Some(r) => nums(r, 4, origin, &format!("{path}.rot"))?,
        None => vec![0.0, 0.0, 0.0, 1.0],
    };
    let norm = rot.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm < 1e-9 {
        return Err(ImportError::field(
            origin,
            format!("{path}.rot"),
            "a zero quaternion",
        ));
    }
    let scale = match &c.scale {
        Some(s) => nums(s, 3, origin, &format!("{path}.scale"))?,
        None => vec![1.0; 3],
    };
    Ok(Child {
        pos: [pos[0], pos[1], pos[2]],
        rot: [rot[0] / norm, rot[1] / norm, rot[2] / norm, rot[3] / norm],
        scale: [scale[0], scale[1], scale[2]],
    })
}

impl Child {
    /// A mesh vertex in placer's frame, and its height.
    fn place(&self, v: [f64; 3]) -> ([f64; 2], f64) {
        let s = [
            v[0] * self.scale[0],
            v[1] * self.scale[1],
            v[2] * self.scale[2],
        ];
        let r = rotate(self.rot, s);
        (
            [self.pos[0] + r[0], -(self.pos[2] + r[2])],
            self.pos[1] + r[1],
        )
    }
}

/// A mesh's vertices (placer frame), triangles, and lowest and highest
/// vertex heights.
struct Mesh {
    verts: Vec<[f64; 2]>,
    faces: Vec<[usize; 3]>,
    heights: (f64, f64),
}

/// Mesh types that line an opening in a wall: a door's where it reaches
/// the floor. Real files that give a door only as furniture, without a
/// `bbox`, still have its pockets.
pub const POCKET_MESHES: &[&str] = &["Pocket"];
/// A pocket reaching this near the floor (metres) and this high is a
/// door opening (a window's starts higher); French windows count, as
/// they are doors to walk through.
pub const POCKET_FLOOR: f64 = 0.1;
pub const POCKET_MIN_HEIGHT: f64 = 1.8;

/// A mesh placed by `child`, its numbers spent from `budget` first (a
/// mesh is read again for every child that places it).
fn read_mesh(m: &Node, child: &Child, budget: &mut Budget) -> Result<Mesh, ImportError> {
    let xyz = m.get("xyz")?;
    let faces = m.get("faces")?;
    let len = |n: &Node| n.v.as_array().map_or(0, Vec::len);
    budget.spend(len(&xyz) + len(&faces), m.origin, || m.path.clone())?;
    let coords = xyz
        .items()?
        .iter()
        .map(Node::num)
        .collect::<Result<Vec<_>, _>>()?;
    if coords.len() % 3 != 0 {
        return Err(xyz.err(format!("{} numbers, not a multiple of 3", coords.len())));
    }
    let placed: Vec<([f64; 2], f64)> = coords
        .chunks(3)
        .map(|c| child.place([c[0], c[1], c[2]]))
        .collect();
    let verts: Vec<[f64; 2]> = placed.iter().map(|p| p.0).collect();
    let heights = placed
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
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
    Ok(Mesh {
        verts,
        faces: idx.chunks(3).map(|t| [t[0], t[1], t[2]]).collect(),
        heights,
    })
}

/// A door or pocket mesh of type `kind` (placed, placer frame) as a
/// door: the longer horizontal axis of its vertices is its width
/// direction; centre and width from their extent along it. `None` for no
/// vertex.
fn mesh_door(verts: &[[f64; 2]], kind: &str) -> Option<Door> {
    if verts.is_empty() {
        return None;
    }
    let n = verts.len() as f64;
    let c = [
        verts.iter().map(|p| p[0]).sum::<f64>() / n,
        verts.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in verts {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let u = [angle.cos(), angle.sin()];
    let extent = |d: [f64; 2]| {
        let along = verts.iter().map(|p| p[0] * d[0] + p[1] * d[1]);
        along.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
    };
    let (lo, hi) = extent(u);
    let (lo2, hi2) = extent([-u[1], u[0]]);
    let (m, m2) = (0.5 * (lo + hi), 0.5 * (lo2 + hi2));
    Some(Door {
        center: [m * u[0] - m2 * u[1], m * u[1] + m2 * u[0]],
        width: hi - lo,
        orig: format!("{kind} mesh"),
        reach: DOOR_REACH,
        axis: Some(u),
    })
}

/// One room as read: its type, floor triangles and furniture children.
struct RawRoom<'a> {
    id: String,
    instance: String,
    kind: &'a str,
    triangles: Vec<[[f64; 2]; 3]>,
    /// Each furniture child with its piece and the piece's index.
    pieces: Vec<(Child, &'a FurnitureRec, usize)>,
}

/// Converts a 3D-FRONT house; `db` gives categories (and boxes) by model
/// id (`jid`), else a piece's own `category`, else its `title`. Doors (Door
/// meshes and door furniture) are gathered from the whole house and go to
/// every room with a wall parallel to them within [`DOOR_REACH`].
pub fn import(
    text: &str,
    origin: &str,
    stem: &str,
    db: Option<&ModelDb>,
) -> Result<Import, ImportError> {
    let v = parse(text, origin)?;
    Node::root(&v, origin).object()?;
    let house: House = from_value(&v, origin, "")?;
    let mut furniture: HashMap<&str, (usize, &FurnitureRec)> = HashMap::new();
    for (k, f) in house
        .furniture
        .iter()
        .flat_map(|fs| fs.0.iter())
        .enumerate()
    {
        furniture.insert(f.uid.0.as_str(), (k, f));
    }
    let mut meshes: HashMap<&str, (usize, &MeshRec)> = HashMap::new();
    for (k, m) in house.mesh.iter().flat_map(|ms| ms.0.iter()).enumerate() {
        meshes.insert(m.uid.0.as_str(), (k, m));
    }
    let uid = house.uid.as_ref().map_or("", |u| u.0.as_str());
    let mut out = Import::default();
    let mut rooms: Vec<RawRoom> = Vec::new();
    let mut doors: Vec<Door> = Vec::new();
    let mut mesh_budget = Budget::meshes();
    for (i, r) in house.scene.room.0.iter().enumerate() {
        let kind = r.kind.0.as_str();
        let instance = r.instanceid.as_ref().map(|t| t.0.clone());
        let instance = instance.unwrap_or_else(|| format!("room{i}"));
        let mut raw = RawRoom {
            id: scene_id(stem, &instance),
            instance,
            kind,
            triangles: Vec::new(),
            pieces: Vec::new(),
        };
        for (j, c) in r.children.iter().flat_map(|cs| cs.0.iter()).enumerate() {
            let at = format!("scene.room[{i}].children[{j}]");
            let reference = c.reference.0.as_str();
            if let Some(&(k, m)) = meshes.get(reference) {
                let Some(t) = &m.kind else {
                    return Err(ImportError::field(
                        origin,
                        format!("mesh[{k}].type"),
                        "missing",
                    ));
                };
                let t = t.0.as_str();
                let is_floor = FLOOR_MESHES.iter().any(|f| f.eq_ignore_ascii_case(t));
                let door = t.to_ascii_lowercase().contains("door");
                let pocket = POCKET_MESHES.iter().any(|p| p.eq_ignore_ascii_case(t));
                if is_floor || door || pocket {
                    let node = Node {
                        v: &v["mesh"][k],
                        origin,
                        path: format!("mesh[{k}]"),
                    };
                    let child = read_child(c, origin, &at)?;
                    let mesh = read_mesh(&node, &child, &mut mesh_budget)?;
                    let (low, high) = mesh.heights;
                    if is_floor {
                        let verts = &mesh.verts;
                        raw.triangles
                            .extend(mesh.faces.iter().map(|f| f.map(|k| verts[k])));
                    } else if door || (low <= POCKET_FLOOR && high >= POCKET_MIN_HEIGHT) {
                        doors.extend(mesh_door(&mesh.verts, t));
                    }
                }
            } else if let Some(&(k, f)) = furniture.get(reference) {
                raw.pieces.push((read_child(c, origin, &at)?, f, k));
            }
        }
        rooms.push(raw);
    }
    // Floors first: a piece goes to the room whose floor holds its centre,
    // its own where that one does (some real files list a piece under a
    // room it does not stand in).
    let mut skipped = Vec::new();
    let mut placed: Vec<Option<Room>> = rooms
        .iter()
        .map(|raw| {
            let floor = match crate::outline(&raw.triangles) {
                None => Err("no Floor mesh outline".to_string()),
                Some(outline) => clean_floor(&outline),
            };
            match floor {
                Ok(floor) => Some(Room {
                    id: raw.id.clone(),
                    room_type: room_type(raw.kind),
                    source: format!("3D-FRONT house {uid} room {} ({})", raw.instance, raw.kind),
                    floor,
                    ..Room::default()
                }),
                Err(why) => {
                    skipped.push(format!("skipped {}: {why}", raw.id));
                    None
                }
            }
        })
        .collect();
    let mut tests = Budget::placement();
    place_pieces(
        &rooms,
        &mut placed,
        db,
        origin,
        &mut tests,
        &mut doors,
        &mut out.notes,
    )?;
    out.notes.extend(skipped);
    let placed: Vec<Room> = placed.into_iter().flatten().collect();
    // Every door is tested against every room: refused before any is kept
    // when that costs too much.
    let edges = placed.iter().map(|r| r.floor.len()).sum::<usize>();
    tests.spend(edges.saturating_mul(doors.len()), origin, || {
        format!(
            "{} doors, each tested against every room ({} rooms)",
            doors.len(),
            placed.len()
        )
    })?;
    for mut room in placed {
        if let Ok(floor) = clean_floor(&room.floor) {
            for d in &doors {
                if crate::door_span(&floor, d.center, d.width, d.reach, d.axis).is_some() {
                    room.add_door(d.clone());
                }
            }
        }
        out.add(room);
    }
    out.done(origin)
}

/// Gives each piece of `rooms` to the room of `placed` whose floor holds
/// its centre: its own where that one does (some real files list a piece
/// under a room it does not stand in), else the first that does; a piece
/// on no floor is noted and left out. Door pieces go to `doors`. Each
/// floor test is spent from `tests`.
fn place_pieces(
    rooms: &[RawRoom],
    placed: &mut [Option<Room>],
    db: Option<&ModelDb>,
    origin: &str,
    tests: &mut Budget,
    doors: &mut Vec<Door>,
    notes: &mut Vec<String>,
) -> Result<(), ImportError> {
    let all_edges: usize = placed.iter().flatten().map(|r| r.floor.len()).sum();
    for (r, raw) in rooms.iter().enumerate() {
        for (child, f, k) in &raw.pieces {
            let at = Piece {
                f,
                origin,
                index: *k,
            };
            let mut spend = |n: usize| {
                tests.spend(n, origin, || {
                    format!(
                        "{} pieces of room {r}, each tested against the rooms' floors",
                        raw.pieces.len()
                    )
                })
            };
            let centre = [child.pos[0], -child.pos[2]];
            let holds = |room: &Option<Room>| {
                room.as_ref().is_some_and(|room| {
                    placer_scene::point_in_polygon(&room.floor, centre[0], centre[1])
                })
            };
            spend(placed[r].as_ref().map_or(0, |room| room.floor.len()))?;
            let target = if holds(&placed[r]) {
                Some(r)
            } else {
                spend(all_edges)?;
                placed.iter().position(holds)
            };
            match target {
                Some(t) => {
                    let room = placed[t].as_mut().expect("a holding room is placed");
                    doors.extend(read_piece(child, &at, db, room, notes)?);
                }
                None => {
                    // Its room is still needed for the kind: a door
                    // outside every floor still opens into the rooms beside.
                    let mut scratch = Room {
                        id: raw.id.clone(),
                        room_type: room_type(raw.kind),
                        ..Room::default()
                    };
                    let door = read_piece(child, &at, db, &mut scratch, &mut Vec::new())?;
                    if door.is_none() && !scratch.furniture.is_empty() {
                        notes.push(format!(
                            "{}: skipped {}: it stands on no room's floor",
                            raw.id, f.uid.0
                        ));
                    }
                    doors.extend(door);
                }
            }
        }
    }
    Ok(())
}
