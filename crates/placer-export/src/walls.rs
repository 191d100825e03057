//! Walls as thin boxes outside the floor's edges, and the openings doors cut
//! in them. Wall i has the frame of the scene spec's wall object: centre at
//! the edge midpoint, heading its inward normal; in that frame (`frame.rs`)
//! local +Z points into the room, so a wall spans `z` in
//! `[-WALL_THICKNESS, 0]` and runs along local x.

use placer_scene::{Scene, SceneObject, Wall};

use crate::heights::{DOOR_HEIGHT, WALL_HEIGHT, WALL_THICKNESS};
use crate::mesh::MeshData;

/// Farthest a door's back edge may be off its wall's line, metres.
const DOOR_REACH: f64 = 0.15;
/// A door faces into the room within 45° of its wall's inward normal.
const MIN_FACING_COS: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// Shorter pieces of wall are left out (they would be slivers).
const MIN_PIECE: f64 = 1e-6;

/// `(front, left)` unit vectors of a heading, placer's frame.
fn axes(heading_deg: f64) -> ([f64; 2], [f64; 2]) {
    let (s, c) = heading_deg.to_radians().sin_cos();
    ([s, c], [-c, s])
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn minus(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Where a door opens a wall: the wall's index and the door's span along
/// the wall's local x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opening {
    pub wall: usize,
    pub lo: f64,
    pub hi: f64,
}

/// The wall `door` stands against: its back edge on (within
/// [`DOOR_REACH`] of) the wall's line with its middle on the wall, facing
/// into the room; the nearest such wall. `None` for a door in the open.
pub fn door_opening(walls: &[Wall], door: &SceneObject) -> Option<Opening> {
    let (front, left) = axes(door.heading);
    let half = [0.5 * door.size[0], 0.5 * door.size[1]];
    let back = [
        door.position[0] - half[1] * front[0],
        door.position[1] - half[1] * front[1],
    ];
    let mut best: Option<(f64, Opening)> = None;
    for (i, wall) in walls.iter().enumerate() {
        let (inward, along) = axes(wall.heading);
        let off = dot(minus(back, wall.center), inward).abs();
        let u = dot(minus(back, wall.center), along);
        let facing = dot(front, inward);
        if off > DOOR_REACH || u.abs() > 0.5 * wall.length || facing < MIN_FACING_COS {
            continue;
        }
        let spread = half[0] * dot(left, along).abs();
        let lo = (u - spread).max(-0.5 * wall.length);
        let hi = (u + spread).min(0.5 * wall.length);
        if best.is_none_or(|(d, _)| off < d) {
            best = Some((off, Opening { wall: i, lo, hi }));
        }
    }
    best.map(|(_, o)| o)
}

/// Is floor vertex `i` convex (a left turn, the floor being
/// counter-clockwise)?
fn convex(v: &[[f64; 2]], i: usize) -> bool {
    let n = v.len();
    let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
    (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) > 0.0
}

/// Wall `i`'s boxes in its local frame: full height where solid, a lintel
/// above each opening. At a convex corner the wall runs on by its
/// thickness, so the outside corner is closed; at a reflex one it stops at
/// the vertex (running on would cut into the room).
pub fn wall_mesh(scene: &Scene, i: usize, openings: &[Opening]) -> MeshData {
    let v = scene.floor().vertices();
    let wall = &scene.walls()[i];
    let (_, along) = axes(wall.heading);
    let n = v.len();
    let u_start = dot(minus(wall.start, wall.center), along);
    let u_end = dot(minus(wall.end, wall.center), along);
    let run_on = |vertex: usize| {
        if convex(v, vertex) {
            WALL_THICKNESS
        } else {
            0.0
        }
    };
    // Local x grows from the end vertex towards the start vertex.
    let lo = u_end.min(u_start) - run_on((i + 1) % n);
    let hi = u_start.max(u_end) + run_on(i);
    let mut gaps: Vec<(f64, f64)> = openings
        .iter()
        .filter(|o| o.wall == i && o.hi - o.lo > MIN_PIECE)
        .map(|o| (o.lo, o.hi))
        .collect();
    gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Vec<(f64, f64)> = Vec::new();
    for g in gaps {
        match merged.last_mut() {
            Some(last) if g.0 <= last.1 => last.1 = last.1.max(g.1),
            _ => merged.push(g),
        }
    }
    let mut mesh = MeshData::default();
    let mut solid_from = lo;
    let mut piece = |x0: f64, x1: f64, y0: f64| {
        if x1 - x0 > MIN_PIECE {
            mesh.push_box([x0, y0, -WALL_THICKNESS], [x1, WALL_HEIGHT, 0.0]);
        }
    };
    for &(a, b) in &merged {
        piece(solid_from, a, 0.0);
        piece(a, b, DOOR_HEIGHT);
        solid_from = b;
    }
    piece(solid_from, hi, 0.0);
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use placer_scene::parse_scene;

    fn scene(text: &str) -> Scene {
        parse_scene(text, "test").unwrap()
    }

    const ROOM: &str = r#"{"format": "placer-scene/1", "id": "t", "room_type": "bedroom",
        "floor": [[0, 0], [4, 0], [4, 3], [0, 3]],
        "objects": [{"category": "door", "size": [0.9, 0.9], "position": [1.0, 0.45], "heading": 0},
                    {"category": "door", "size": [0.8, 0.8], "position": [3.6, 1.5], "heading": 270},
                    {"category": "door", "size": [0.8, 0.8], "position": [2.0, 1.5], "heading": 0}]}"#;

    #[test]
    fn doors_open_the_wall_they_stand_against() {
        let s = scene(ROOM);
        let walls = s.walls();
        // Wall 0 runs (0,0) -> (4,0); its local x grows towards (0,0).
        let o = door_opening(walls, &s.objects[0]).unwrap();
        assert_eq!(o.wall, 0);
        assert!(
            (o.lo - 0.55).abs() < 1e-9 && (o.hi - 1.45).abs() < 1e-9,
            "{o:?}"
        );
        let o = door_opening(walls, &s.objects[1]).unwrap();
        assert_eq!(o.wall, 1);
        assert!((o.hi - o.lo - 0.8).abs() < 1e-9);
        // In the middle of the room: no wall.
        assert_eq!(door_opening(walls, &s.objects[2]), None);
    }

    #[test]
    fn an_opening_leaves_a_gap_below_a_lintel() {
        let s = scene(ROOM);
        let o = door_opening(s.walls(), &s.objects[0]).unwrap();
        let m = wall_mesh(&s, 0, &[o]);
        // Two solid pieces and a lintel, 24 vertices each.
        assert_eq!(m.positions.len(), 3 * 24);
        let (lo, hi) = m.bounds();
        // Convex corners at both ends: the wall runs on by its thickness.
        assert!((lo[0] + 2.1).abs() < 1e-6 && (hi[0] - 2.1).abs() < 1e-6);
        assert!((lo[2] + WALL_THICKNESS as f32).abs() < 1e-6 && hi[2] == 0.0);
        // Nothing of the wall below the lintel inside the opening.
        let inside = |p: &[f32; 3]| f64::from(p[0]) > o.lo + 1e-6 && f64::from(p[0]) < o.hi - 1e-6;
        assert!(
            m.positions
                .iter()
                .filter(|p| inside(p))
                .all(|p| f64::from(p[1]) >= DOOR_HEIGHT - 1e-6)
        );
        let plain = wall_mesh(&s, 2, &[o]);
        assert_eq!(plain.positions.len(), 24);
    }

    #[test]
    fn reflex_corners_do_not_run_into_the_room() {
        let s = scene(
            r#"{"format": "placer-scene/1", "id": "l", "room_type": "livingroom",
            "floor": [[-2.5, -2.0], [2.5, -2.0], [2.5, 0.5], [0.5, 0.5], [0.5, 2.0], [-2.5, 2.0]],
            "objects": []}"#,
        );
        // Wall 2 runs (2.5,0.5) -> (0.5,0.5): convex at its start, reflex at its end.
        let (lo, hi) = wall_mesh(&s, 2, &[]).bounds();
        assert!(
            (hi[0] - 1.1).abs() < 1e-6 && (lo[0] + 1.0).abs() < 1e-6,
            "{lo:?} {hi:?}"
        );
    }
}
