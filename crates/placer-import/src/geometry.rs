//! The two geometric steps every format shares: cleaning a floor outline
//! into placer's form, and laying a door's swing footprint against the wall
//! it stands in.

use crate::{DOOR_DEPTH, round};

fn signed_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

/// Whether `b` lies on the segment from `a` to `c`, between them, within
/// 1 mm of the line.
fn redundant(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    let (ux, uy) = (c[0] - a[0], c[1] - a[1]);
    let len = ux.hypot(uy);
    if len == 0.0 {
        return false;
    }
    let cross = (b[0] - a[0]) * uy - (b[1] - a[1]) * ux;
    let along = (b[0] - a[0]) * ux + (b[1] - a[1]) * uy;
    (cross / len).abs() < 1e-3 && along > 0.0 && along < len * len
}

/// A floor outline in placer's form: coordinates to 0.1 mm, no repeated
/// consecutive vertex (nor the first repeated at the end), no vertex in the
/// middle of a straight wall, counter-clockwise.
pub fn clean_floor(raw: &[[f64; 2]]) -> Result<Vec<[f64; 2]>, String> {
    if let Some(p) = raw.iter().find(|p| !(p[0].is_finite() && p[1].is_finite())) {
        return Err(format!("floor vertex {p:?} is not finite"));
    }
    let mut v: Vec<[f64; 2]> = Vec::with_capacity(raw.len());
    for p in raw {
        let p = [round(p[0], 4), round(p[1], 4)];
        if v.last() != Some(&p) {
            v.push(p);
        }
    }
    while v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    let mut changed = true;
    while changed && v.len() > 3 {
        changed = false;
        let n = v.len();
        for i in 0..n {
            let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
            if redundant(a, b, c) {
                v.remove(i);
                changed = true;
                break;
            }
        }
    }
    if v.len() < 3 {
        return Err(format!(
            "the floor has {} distinct corners, fewer than 3",
            v.len()
        ));
    }
    let area = signed_area(&v);
    if area.abs() < 1e-6 {
        return Err("the floor has no area".into());
    }
    if area < 0.0 {
        v.reverse();
    }
    Ok(v)
}

/// The floor edge nearest to `c`: `(distance, edge index, t)`, with `t` in
/// [0, 1] where along the edge (from vertex i to i + 1) the nearest point
/// lies; `None` for an empty floor.
pub fn nearest_edge(floor: &[[f64; 2]], c: [f64; 2]) -> Option<(f64, usize, f64)> {
    let n = floor.len();
    let mut best: Option<(f64, usize, f64)> = None;
    for i in 0..n {
        let (a, b) = (floor[i], floor[(i + 1) % n]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        if len2 <= 0.0 {
            continue;
        }
        let t = (((c[0] - a[0]) * dx + (c[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
        let d = (c[0] - a[0] - t * dx).hypot(c[1] - a[1] - t * dy);
        if best.is_none_or(|(bd, _, _)| d < bd) {
            best = Some((d, i, t));
        }
    }
    best
}

/// The swing footprint of a door of `width` whose centre is `center`,
/// against the nearest wall (edge) of the counter-clockwise `floor`:
/// `(position, [width, min(width, 0.9)], heading)`, the square's centre just
/// inside the wall and the heading the wall's inward normal. The door slides
/// along its wall to fit on it. `None` when no wall is within `reach` metres
/// of `center` (or `width` is not positive).
pub fn door_against_wall(
    floor: &[[f64; 2]],
    center: [f64; 2],
    width: f64,
    reach: f64,
) -> Option<([f64; 2], [f64; 2], f64)> {
    if !(width > 0.0 && width.is_finite()) {
        return None;
    }
    let n = floor.len();
    let (dist, i, t) = nearest_edge(floor, center)?;
    if dist > reach {
        return None;
    }
    let (a, b) = (floor[i], floor[(i + 1) % n]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    let half = 0.5 * width / len;
    let t = if half <= 0.5 {
        t.clamp(half, 1.0 - half)
    } else {
        0.5
    };
    let (nx, ny) = (-dy / len, dx / len);
    let depth = width.min(DOOR_DEPTH);
    let position = [
        a[0] + t * dx + nx * depth * 0.5,
        a[1] + t * dy + ny * depth * 0.5,
    ];
    let heading = nx.atan2(ny).to_degrees().rem_euclid(360.0);
    Some((position, [width, depth], heading))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clockwise_repeated_and_collinear_vertices_are_cleaned() {
        let raw = [
            [0.0, 0.0],
            [0.0, 3.0],
            [0.0, 3.0],
            [2.0, 3.0],
            [4.0, 3.0],
            [4.0, 0.0],
            [0.0, 0.0],
        ];
        let v = clean_floor(&raw).unwrap();
        assert_eq!(v.len(), 4, "{v:?}");
        assert!(signed_area(&v) > 0.0);
        assert!(clean_floor(&[[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]).is_err());
    }

    #[test]
    fn a_door_lies_inside_against_its_wall() {
        let floor = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]];
        let (p, s, h) = door_against_wall(&floor, [1.0, -0.05], 0.8, 0.3).unwrap();
        assert_eq!(s, [0.8, 0.8]);
        assert!(
            (p[0] - 1.0).abs() < 1e-9 && (p[1] - 0.4).abs() < 1e-9,
            "{p:?}"
        );
        assert!(h.abs() < 1e-9);
        let (p, _, h) = door_against_wall(&floor, [4.0, 2.9], 1.2, 0.3).unwrap();
        assert!((h - 270.0).abs() < 1e-9, "{h}");
        assert!(
            (p[0] - 3.55).abs() < 1e-9 && (p[1] - 2.4).abs() < 1e-9,
            "{p:?}"
        );
        assert!(door_against_wall(&floor, [2.0, 1.5], 0.8, 0.3).is_none());
    }
}
