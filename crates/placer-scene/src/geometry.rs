//! Planar geometry of the DSL: snapped axis-aligned boxes, orientation
//! indices, and the simple-polygon floor with its exact crossing test.
//!
//! The float expressions here are the ones `docs/dsl.md` prescribes; the NumPy
//! reference evaluates the same ones, which is what makes masks bit-identical.

/// `k = floor(heading / 90 + 0.5) mod 4` (0 = N, 1 = E, 2 = S, 3 = W).
pub fn orientation_index(heading_deg: f64) -> usize {
    ((heading_deg / 90.0 + 0.5).floor() as i64).rem_euclid(4) as usize
}

/// Unit vector of world direction `d` (0 = +y, 1 = +x, 2 = -y, 3 = -x).
pub fn world_direction_vector(d: usize) -> (f64, f64) {
    match d % 4 {
        0 => (0.0, 1.0),
        1 => (1.0, 0.0),
        2 => (0.0, -1.0),
        _ => (-1.0, 0.0),
    }
}

/// A closed axis-aligned box `[x0, x1] × [y0, y1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisBox {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl AxisBox {
    /// The snapped footprint of an object: centre, `size = [w, d]`, orientation k.
    pub fn snapped(center: [f64; 2], size: [f64; 2], k: usize) -> AxisBox {
        let (ax, ay) = half_extents(size, k);
        AxisBox {
            x0: center[0] - ax,
            x1: center[0] + ax,
            y0: center[1] - ay,
            y1: center[1] + ay,
        }
    }

    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }

    /// Penetration of two boxes along x and y (negative when apart).
    pub fn overlap(&self, other: &AxisBox) -> (f64, f64) {
        (
            self.x1.min(other.x1) - self.x0.max(other.x0),
            self.y1.min(other.y1) - self.y0.max(other.y0),
        )
    }
}

/// The true footprint of an object whose heading is off the axes, for the
/// validity test of `docs/dsl.md` (leaves still use the snapped box). The
/// float expressions are the ones the document prescribes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedBox {
    pub center: [f64; 2],
    /// Cosine and sine of the heading (clockwise from north): the front is
    /// `(sin, cos)`, the width axis `(cos, -sin)`.
    pub cos: f64,
    pub sin: f64,
    /// Half the width (along the width axis) and half the depth (along the front).
    pub half_width: f64,
    pub half_depth: f64,
}

impl OrientedBox {
    /// `None` when the heading is an exact multiple of 90°: then the snapped
    /// box is the footprint, and masks stay what they were before rotated
    /// footprints existed.
    pub fn off_axis(center: [f64; 2], size: [f64; 2], heading_deg: f64) -> Option<OrientedBox> {
        if heading_deg % 90.0 == 0.0 {
            return None;
        }
        let a = heading_deg * (std::f64::consts::PI / 180.0);
        Some(OrientedBox {
            center,
            cos: a.cos(),
            sin: a.sin(),
            half_width: size[0] * 0.5,
            half_depth: size[1] * 0.5,
        })
    }

    /// The smallest axis-aligned box holding the footprint.
    pub fn bounds(&self) -> AxisBox {
        let (c, s) = (self.cos.abs(), self.sin.abs());
        let ex = self.half_width * c + self.half_depth * s;
        let ey = self.half_width * s + self.half_depth * c;
        let [ox, oy] = self.center;
        AxisBox {
            x0: ox - ex,
            x1: ox + ex,
            y0: oy - ey,
            y1: oy + ey,
        }
    }

    /// Whether an axis-aligned box centred at `(xc, yc)` with half-extents
    /// `(qx, qy)` penetrates the footprint by more than `t` along both of the
    /// footprint's own axes (the other two axes of the separating-axis test
    /// are the world's, which [`OrientedBox::bounds`] answers).
    pub fn overlaps_on_own_axes(&self, xc: f64, yc: f64, (qx, qy): (f64, f64), t: f64) -> bool {
        let (dx, dy) = (xc - self.center[0], yc - self.center[1]);
        let (c, s) = (self.cos.abs(), self.sin.abs());
        let pu = dx * self.cos - dy * self.sin;
        let qu = qx * c + qy * s;
        let pf = dx * self.sin + dy * self.cos;
        let qf = qx * s + qy * c;
        (pu + qu).min(self.half_width) - (pu - qu).max(-self.half_width) > t
            && (pf + qf).min(self.half_depth) - (pf - qf).max(-self.half_depth) > t
    }
}

/// World half-extents `(ax, ay)` of `size = [w, d]` in orientation k.
pub fn half_extents(size: [f64; 2], k: usize) -> (f64, f64) {
    if k.is_multiple_of(2) {
        (size[0] * 0.5, size[1] * 0.5)
    } else {
        (size[1] * 0.5, size[0] * 0.5)
    }
}

/// The crossing-number test of `docs/dsl.md`, exactly as written there.
pub fn point_in_polygon(vertices: &[[f64; 2]], px: f64, py: f64) -> bool {
    let n = vertices.len();
    let mut inside = false;
    for i in 0..n {
        let [xi, yi] = vertices[i];
        let [xj, yj] = vertices[(i + 1) % n];
        if (yi > py) != (yj > py) && px < (xj - xi) * (py - yi) / (yj - yi) + xi {
            inside = !inside;
        }
    }
    inside
}

/// A validated floor: simple, counter-clockwise, at least 3 vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    vertices: Vec<[f64; 2]>,
}

/// Why a vertex list is not a usable floor.
#[derive(Debug, PartialEq)]
pub enum PolygonProblem {
    TooFewVertices(usize),
    ZeroLengthEdge(usize),
    ZeroArea,
    SelfIntersecting(usize, usize),
}

impl std::fmt::Display for PolygonProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PolygonProblem::TooFewVertices(n) => write!(f, "needs at least 3 vertices, has {n}"),
            PolygonProblem::ZeroLengthEdge(i) => {
                write!(f, "edge {i} has zero length (repeated vertex)")
            }
            PolygonProblem::ZeroArea => write!(f, "polygon has zero area"),
            PolygonProblem::SelfIntersecting(a, b) => {
                write!(f, "polygon is not simple: edges {a} and {b} intersect")
            }
        }
    }
}

impl Polygon {
    /// Validates and stores a floor; a clockwise one is reversed to
    /// counter-clockwise keeping vertex 0 first, as `docs/dsl.md` says.
    pub fn new(mut vertices: Vec<[f64; 2]>) -> Result<Polygon, PolygonProblem> {
        let n = vertices.len();
        if n < 3 {
            return Err(PolygonProblem::TooFewVertices(n));
        }
        for i in 0..n {
            if vertices[i] == vertices[(i + 1) % n] {
                return Err(PolygonProblem::ZeroLengthEdge(i));
            }
        }
        for a in 0..n {
            for b in (a + 1)..n {
                let adjacent = b == a + 1 || (a == 0 && b == n - 1);
                let (p1, p2) = (vertices[a], vertices[(a + 1) % n]);
                let (q1, q2) = (vertices[b], vertices[(b + 1) % n]);
                let hit = if adjacent {
                    // Adjacent edges share one vertex; they must not fold back
                    // onto each other.
                    let shared = if b == a + 1 { p2 } else { p1 };
                    let (u, v) = if b == a + 1 { (p1, q2) } else { (p2, q1) };
                    collinear_overlap(shared, u, v)
                } else {
                    segments_intersect(p1, p2, q1, q2)
                };
                if hit {
                    return Err(PolygonProblem::SelfIntersecting(a, b));
                }
            }
        }
        let area = signed_area(&vertices);
        if area == 0.0 || !area.is_finite() {
            return Err(PolygonProblem::ZeroArea);
        }
        if area < 0.0 {
            vertices[1..].reverse();
        }
        Ok(Polygon { vertices })
    }

    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }

    pub fn area(&self) -> f64 {
        signed_area(&self.vertices)
    }

    /// `(xmin, ymin, xmax, ymax)` of the vertices.
    pub fn bounds(&self) -> (f64, f64, f64, f64) {
        let mut b = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for &[x, y] in &self.vertices {
            b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
        }
        b
    }

    pub fn contains(&self, x: f64, y: f64) -> bool {
        point_in_polygon(&self.vertices, x, y)
    }
}

fn signed_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    let mut twice = 0.0;
    for i in 0..n {
        let [x0, y0] = v[i];
        let [x1, y1] = v[(i + 1) % n];
        twice += x0 * y1 - x1 * y0;
    }
    twice * 0.5
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

fn on_segment(p: [f64; 2], q: [f64; 2], r: [f64; 2]) -> bool {
    q[0] >= p[0].min(r[0])
        && q[0] <= p[0].max(r[0])
        && q[1] >= p[1].min(r[1])
        && q[1] <= p[1].max(r[1])
}

/// Closed segments `p1p2` and `q1q2` share at least one point.
fn segments_intersect(p1: [f64; 2], p2: [f64; 2], q1: [f64; 2], q2: [f64; 2]) -> bool {
    let d1 = cross(q1, q2, p1);
    let d2 = cross(q1, q2, p2);
    let d3 = cross(p1, p2, q1);
    let d4 = cross(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(q1, p1, q2))
        || (d2 == 0.0 && on_segment(q1, p2, q2))
        || (d3 == 0.0 && on_segment(p1, q1, p2))
        || (d4 == 0.0 && on_segment(p1, q2, p2))
}

/// Two edges `shared→u` and `shared→v` fold back onto each other.
fn collinear_overlap(shared: [f64; 2], u: [f64; 2], v: [f64; 2]) -> bool {
    if cross(shared, u, v) != 0.0 {
        return false;
    }
    let du = [u[0] - shared[0], u[1] - shared[1]];
    let dv = [v[0] - shared[0], v[1] - shared[1]];
    du[0] * dv[0] + du[1] * dv[1] > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_snaps_to_nearest_quarter() {
        assert_eq!(orientation_index(0.0), 0);
        assert_eq!(orientation_index(44.9), 0);
        assert_eq!(orientation_index(45.0), 1);
        assert_eq!(orientation_index(90.0), 1);
        assert_eq!(orientation_index(-90.0), 3);
        assert_eq!(orientation_index(359.0), 0);
        assert_eq!(orientation_index(540.0), 2);
    }

    #[test]
    fn clockwise_floor_is_reversed_keeping_first_vertex() {
        let cw = vec![[0.0, 0.0], [0.0, 2.0], [3.0, 2.0], [3.0, 0.0]];
        let p = Polygon::new(cw).unwrap();
        assert_eq!(
            p.vertices(),
            &[[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]]
        );
        assert!(p.area() > 0.0);
    }

    #[test]
    fn bad_polygons_are_refused() {
        assert_eq!(
            Polygon::new(vec![[0.0, 0.0], [1.0, 0.0]]),
            Err(PolygonProblem::TooFewVertices(2))
        );
        assert!(Polygon::new(vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).is_err());
        let bowtie = vec![[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]];
        assert!(matches!(
            Polygon::new(bowtie),
            Err(PolygonProblem::SelfIntersecting(_, _))
        ));
        let repeated = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            Polygon::new(repeated),
            Err(PolygonProblem::ZeroLengthEdge(1))
        );
    }

    #[test]
    fn l_shape_is_simple_and_contains_points() {
        let l = vec![
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 2.0],
            [2.0, 2.0],
            [2.0, 4.0],
            [0.0, 4.0],
        ];
        let p = Polygon::new(l).unwrap();
        assert!(p.contains(1.0, 3.0));
        assert!(p.contains(3.0, 1.0));
        assert!(!p.contains(3.0, 3.0));
        assert_eq!(p.area(), 12.0);
    }
}
