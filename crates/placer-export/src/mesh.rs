//! Triangle meshes in a node's local glTF frame: boxes with a flat normal
//! per face, and floor-level triangles facing up. Every triangle winds
//! counter-clockwise seen from the side its normal points to (glTF's front
//! face).

/// One primitive's vertices (positions and normals) and triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

/// The six faces of a box: the normal axis and sign, and two tangent axes
/// `u`, `v` with `u × v` the normal.
const FACES: [(usize, f64, usize, usize); 6] = [
    (0, 1.0, 1, 2),
    (0, -1.0, 2, 1),
    (1, 1.0, 2, 0),
    (1, -1.0, 0, 2),
    (2, 1.0, 0, 1),
    (2, -1.0, 1, 0),
];

impl MeshData {
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    fn vertex(&mut self, p: [f64; 3], n: [f64; 3]) -> u32 {
        let i = self.positions.len() as u32;
        self.positions.push(p.map(|c| c as f32));
        self.normals.push(n.map(|c| c as f32));
        i
    }

    /// The box from `lo` to `hi` (local coordinates), outward normals.
    pub fn push_box(&mut self, lo: [f64; 3], hi: [f64; 3]) {
        for (axis, sign, u, v) in FACES {
            let mut normal = [0.0; 3];
            normal[axis] = sign;
            let corner = |a: bool, b: bool| {
                let mut p = [0.0; 3];
                p[axis] = if sign > 0.0 { hi[axis] } else { lo[axis] };
                p[u] = if a { hi[u] } else { lo[u] };
                p[v] = if b { hi[v] } else { lo[v] };
                p
            };
            let first = self.vertex(corner(false, false), normal);
            self.vertex(corner(true, false), normal);
            self.vertex(corner(true, true), normal);
            self.vertex(corner(false, true), normal);
            self.quad_indices(first);
        }
    }

    fn quad_indices(&mut self, first: u32) {
        self.indices
            .extend([0, 1, 2, 0, 2, 3].into_iter().map(|k| first + k));
    }

    /// A triangle at height `up` of the points `(x, y)` of placer's plane,
    /// counter-clockwise there, so it faces up (+Y).
    pub fn push_floor_triangle(&mut self, points: [[f64; 2]; 3], up: f64) {
        let first = self.positions.len() as u32;
        for [x, y] in points {
            self.vertex(crate::frame::to_gltf(x, y, up), [0.0, 1.0, 0.0]);
        }
        self.indices.extend([first, first + 1, first + 2]);
    }

    /// `(min, max)` of the positions per axis, as glTF's accessor bounds
    /// want them (of the stored `f32` values).
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in &self.positions {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }

    fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }

    /// Every triangle's winding agrees with its stored normal and points
    /// away from the box's centre.
    #[test]
    fn box_faces_wind_outwards() {
        let mut m = MeshData::default();
        m.push_box([-1.0, 0.0, -0.5], [1.0, 0.7, 0.5]);
        assert_eq!((m.positions.len(), m.indices.len()), (24, 36));
        let centre = [0.0, 0.35, 0.0];
        for t in m.indices.chunks(3) {
            let [a, b, c] = [0, 1, 2].map(|k| m.positions[t[k] as usize]);
            let n = cross(sub(b, a), sub(c, a));
            let stored = m.normals[t[0] as usize];
            let dot: f32 = (0..3).map(|k| n[k] * stored[k]).sum();
            let out: f32 = (0..3).map(|k| (a[k] - centre[k]) * stored[k]).sum();
            assert!(dot > 0.0 && out > 0.0);
        }
        assert_eq!(m.bounds(), ([-1.0, 0.0, -0.5], [1.0, 0.7, 0.5]));
    }

    #[test]
    fn floor_triangles_face_up() {
        let mut m = MeshData::default();
        m.push_floor_triangle([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 0.0);
        let [a, b, c] = [0, 1, 2].map(|k| m.positions[k]);
        let n = cross(sub(b, a), sub(c, a));
        assert!(n[1] > 0.0 && n[0] == 0.0 && n[2] == 0.0);
    }
}
