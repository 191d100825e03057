//! Ear clipping of a floor: a simple counter-clockwise polygon, possibly
//! non-convex, into counter-clockwise triangles covering it exactly.

/// Twice the signed area of `(a, b, c)`: positive when counter-clockwise.
fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// `p` inside the counter-clockwise triangle `(a, b, c)` or on its edges.
fn in_triangle(p: [f64; 2], a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
}

/// Triangles of vertex indices into `v` (counter-clockwise, simple). A
/// vertex on a straight line between its neighbours is dropped first: it
/// would only make a triangle of no area.
pub fn triangulate(v: &[[f64; 2]]) -> Vec<[usize; 3]> {
    let mut ring: Vec<usize> = (0..v.len()).collect();
    let mut out = Vec::with_capacity(v.len().saturating_sub(2));
    while ring.len() > 3 {
        let n = ring.len();
        let around = |k: usize| (ring[(k + n - 1) % n], ring[k], ring[(k + 1) % n]);
        if let Some(k) = (0..n).find(|&k| {
            let (a, b, c) = around(k);
            cross(v[a], v[b], v[c]) == 0.0
        }) {
            ring.remove(k);
            continue;
        }
        let is_ear = |k: usize| {
            let (a, b, c) = around(k);
            cross(v[a], v[b], v[c]) > 0.0
                && ring.iter().all(|&o| {
                    o == a
                        || o == b
                        || o == c
                        || v[o] == v[a]
                        || v[o] == v[c]
                        || !in_triangle(v[o], v[a], v[b], v[c])
                })
        };
        // A simple polygon always has an ear; should rounding hide every
        // one, the most convex corner is cut so the loop still ends.
        let k = (0..n).find(|&k| is_ear(k)).unwrap_or_else(|| {
            (0..n)
                .max_by(|&i, &j| {
                    let (a, b, c) = around(i);
                    let (d, e, f) = around(j);
                    cross(v[a], v[b], v[c]).total_cmp(&cross(v[d], v[e], v[f]))
                })
                .unwrap_or(0)
        });
        let (a, b, c) = around(k);
        out.push([a, b, c]);
        ring.remove(k);
    }
    if ring.len() == 3 && cross(v[ring[0]], v[ring[1]], v[ring[2]]) > 0.0 {
        out.push([ring[0], ring[1], ring[2]]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(v: &[[f64; 2]]) -> f64 {
        let n = v.len();
        (0..n)
            .map(|i| v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1])
            .sum::<f64>()
            * 0.5
    }

    fn check(v: &[[f64; 2]]) {
        let floor = placer_scene::Polygon::new(v.to_vec()).unwrap();
        let t = triangulate(floor.vertices());
        let p = floor.vertices();
        let mut sum = 0.0;
        for &[a, b, c] in &t {
            let twice = cross(p[a], p[b], p[c]);
            assert!(
                twice > 0.0,
                "{v:?}: triangle {a} {b} {c} is not counter-clockwise"
            );
            sum += 0.5 * twice;
            let centroid = [
                (p[a][0] + p[b][0] + p[c][0]) / 3.0,
                (p[a][1] + p[b][1] + p[c][1]) / 3.0,
            ];
            assert!(floor.contains(centroid[0], centroid[1]), "{v:?}: outside");
        }
        assert!(
            (sum - area(p)).abs() < 1e-9 * area(p).max(1.0),
            "{sum} vs {}",
            area(p)
        );
    }

    #[test]
    fn non_convex_floors_are_covered_exactly() {
        // The L of fixtures/scenes/l-shaped-living.json.
        check(&[
            [-2.5, -2.0],
            [2.5, -2.0],
            [2.5, 0.5],
            [0.5, 0.5],
            [0.5, 2.0],
            [-2.5, 2.0],
        ]);
        // A comb with three teeth, a U and a rectangle with a collinear vertex.
        check(&[
            [0.0, 0.0],
            [5.0, 0.0],
            [5.0, 3.0],
            [4.0, 3.0],
            [4.0, 1.0],
            [3.0, 1.0],
            [3.0, 3.0],
            [2.0, 3.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ]);
        check(&[
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 3.0],
            [2.0, 3.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ]);
        check(&[[0.0, 0.0], [2.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]);
        // Clockwise input (the floor reverses it) and an off-axis pentagon.
        check(&[[0.0, 0.0], [0.0, 3.4], [3.8, 3.4], [3.8, 0.0]]);
        check(&[[0.0, 0.0], [4.0, 0.5], [5.0, 3.0], [2.0, 4.5], [-1.0, 2.5]]);
    }

    #[test]
    fn a_star_is_covered_exactly() {
        let v: Vec<[f64; 2]> = (0..14)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 14.0;
                let r = if i % 2 == 0 { 3.0 } else { 1.2 };
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        check(&v);
    }
}
