//! placer's frame in glTF's: x east, y north, heading clockwise from north
//! (`scene-format.md`) becomes glTF's right-handed, Y-up frame with
//! `X = x`, `Y = up`, `Z = -y` (north is -Z, south +Z). A piece's local frame
//! follows glTF's asset convention: its front faces local +Z, its left is
//! local +X, its height local +Y; a heading `h` is the rotation by
//! `180° - h` about +Y.

/// glTF coordinates of placer's floor point `(x, y)` at height `up`.
pub fn to_gltf(x: f64, y: f64, up: f64) -> [f64; 3] {
    [x, up, -y]
}

/// The unit quaternion `[x, y, z, w]` turning local +Z (a piece's front)
/// to the heading `heading_deg`.
pub fn heading_rotation(heading_deg: f64) -> [f64; 4] {
    let theta = std::f64::consts::PI - heading_deg.to_radians();
    let (s, c) = (0.5 * theta).sin_cos();
    [0.0, s, 0.0, c]
}

/// The heading (degrees in `[0, 360)`) a rotation about +Y made by
/// [`heading_rotation`] stands for.
pub fn heading_of_rotation(q: [f64; 4]) -> f64 {
    let theta = 2.0 * q[1].atan2(q[3]);
    (180.0 - theta.to_degrees()).rem_euclid(360.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rotates `v` by the unit quaternion `q`.
    fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
        let [x, y, z, w] = q;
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

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(p, q)| (p - q).abs() < 1e-12)
    }

    #[test]
    fn front_and_left_land_where_the_scene_spec_puts_them() {
        for h in [0.0, 90.0, 180.0, 270.0, 37.5, -120.0] {
            let q = heading_rotation(h);
            let (s, c) = f64::to_radians(h).sin_cos();
            // Spec: front (sin h, cos h), left (-cos h, sin h).
            assert!(close(rotate(q, [0.0, 0.0, 1.0]), to_gltf(s, c, 0.0)));
            assert!(close(rotate(q, [1.0, 0.0, 0.0]), to_gltf(-c, s, 0.0)));
            assert!(close(rotate(q, [0.0, 1.0, 0.0]), [0.0, 1.0, 0.0]));
            let back = heading_of_rotation(q);
            assert!((back - h.rem_euclid(360.0)).abs() < 1e-9, "{h} -> {back}");
        }
        // North is -Z, east +X.
        assert_eq!(to_gltf(0.0, 1.0, 0.0), [0.0, 0.0, -1.0]);
        assert_eq!(to_gltf(1.0, 0.0, 2.0), [1.0, 2.0, -0.0]);
    }
}
