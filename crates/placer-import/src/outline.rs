//! The outline of a floor given as triangles (3D-FRONT's Floor meshes):
//! the sides only one triangle has, chained into a loop. Points are keyed
//! on a 0.1 mm grid so that meshes meeting at a vertex or along part of an
//! edge join up.

use std::collections::{HashMap, HashSet};

type Key = (i64, i64);

fn key(p: [f64; 2]) -> Key {
    ((p[0] * 1e4).round() as i64, (p[1] * 1e4).round() as i64)
}

fn loop_area(l: &[Key]) -> f64 {
    let n = l.len();
    (0..n)
        .map(|i| {
            let (a, b) = (l[i], l[(i + 1) % n]);
            a.0 as f64 * b.1 as f64 - b.0 as f64 * a.1 as f64
        })
        .sum::<f64>()
        .abs()
}

/// Whether a triangle (on the key grid) has no area: a corner repeated, or
/// one within a key unit (0.1 mm) of the line through the other two. Such
/// slivers would cancel real sides of the outline.
fn degenerate(k: [Key; 3]) -> bool {
    let d = |a: Key, b: Key| ((b.0 - a.0) as i128, (b.1 - a.1) as i128);
    let (u, v) = (d(k[0], k[1]), d(k[0], k[2]));
    let cross = u.0 * v.1 - u.1 * v.0;
    let longest = [u, v, d(k[1], k[2])]
        .iter()
        .map(|w| w.0 * w.0 + w.1 * w.1)
        .max()
        .unwrap_or(0);
    longest == 0 || cross * cross <= longest
}

/// The outline of a set of triangles: the edges only one triangle uses,
/// chained into loops; the loop of the largest area.
pub fn outline(triangles: &[[[f64; 2]; 3]]) -> Option<Vec<[f64; 2]>> {
    let best = largest_loop(&boundary_edges(triangles))?;
    Some(
        best.into_iter()
            .map(|(x, y)| [x as f64 / 1e4, y as f64 / 1e4])
            .collect(),
    )
}

/// The sides of the distinct triangles (on the 0.1 mm key grid), each
/// split where another triangle's vertex lies on it, kept where exactly
/// one triangle has it; sorted.
fn boundary_edges(triangles: &[[[f64; 2]; 3]]) -> Vec<(Key, Key)> {
    let mut seen: HashSet<[Key; 3]> = HashSet::new();
    let mut sides: Vec<(Key, Key)> = Vec::new();
    for t in triangles {
        let k = t.map(key);
        if degenerate(k) {
            continue;
        }
        let mut sorted = k;
        sorted.sort();
        if !seen.insert(sorted) {
            continue;
        }
        for i in 0..3 {
            sides.push((k[i], k[(i + 1) % 3]));
        }
    }
    // Meshes that meet along part of an edge (T-junctions): split every
    // side at the vertices lying on it, so shared pieces pair up.
    let mut points: Vec<Key> = sides.iter().map(|s| s.0).collect();
    points.sort();
    points.dedup();
    let split = points.len().saturating_mul(sides.len()) <= 20_000_000;
    let mut edges: HashMap<(Key, Key), usize> = HashMap::new();
    for &(a, b) in &sides {
        let mut on: Vec<(i128, Key)> = vec![(0, a)];
        let (dx, dy) = ((b.0 - a.0) as i128, (b.1 - a.1) as i128);
        let len2 = dx * dx + dy * dy;
        if split {
            for &p in &points {
                let (px, py) = ((p.0 - a.0) as i128, (p.1 - a.1) as i128);
                let cross = px * dy - py * dx;
                let along = px * dx + py * dy;
                // Within 0.1 mm (one key unit) of the line, strictly inside.
                if along > 0 && along < len2 && cross * cross <= len2 {
                    on.push((along, p));
                }
            }
        }
        on.push((len2, b));
        on.sort();
        for w in on.windows(2) {
            let (p, q) = (w[0].1, w[1].1);
            if p != q {
                *edges.entry((p.min(q), p.max(q))).or_default() += 1;
            }
        }
    }
    let mut boundary: Vec<(Key, Key)> = edges
        .into_iter()
        .filter(|&(_, n)| n == 1)
        .map(|(e, _)| e)
        .collect();
    boundary.sort();
    boundary
}

/// The boundary edges chained into loops, walking each unused edge on; the
/// closed loop of the largest area (a chain that does not come back to its
/// start is no outline).
fn largest_loop(boundary: &[(Key, Key)]) -> Option<Vec<Key>> {
    let mut adjacent: HashMap<Key, Vec<Key>> = HashMap::new();
    for &(a, b) in boundary {
        adjacent.entry(a).or_default().push(b);
        adjacent.entry(b).or_default().push(a);
    }
    let mut used: HashSet<(Key, Key)> = HashSet::new();
    let mut best: Option<Vec<Key>> = None;
    for &(a, b) in boundary {
        if used.contains(&(a, b)) {
            continue;
        }
        used.insert((a, b));
        let mut ring = vec![a];
        let (mut prev, mut cur) = (a, b);
        let mut closed = true;
        while cur != a {
            ring.push(cur);
            let next = adjacent[&cur]
                .iter()
                .copied()
                .find(|&n| n != prev && !used.contains(&(cur.min(n), cur.max(n))))
                .or_else(|| {
                    adjacent[&cur]
                        .iter()
                        .copied()
                        .find(|&n| !used.contains(&(cur.min(n), cur.max(n))))
                });
            let Some(n) = next else {
                closed = false;
                break;
            };
            used.insert((cur.min(n), cur.max(n)));
            (prev, cur) = (cur, n);
        }
        if closed
            && ring.len() >= 3
            && best
                .as_ref()
                .is_none_or(|b| loop_area(&ring) > loop_area(b))
        {
            best = Some(ring);
        }
    }
    best
}
