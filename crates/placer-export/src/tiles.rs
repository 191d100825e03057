//! A mask as floor tiles: each allowed cell of orientation k gets a small
//! triangle in the quarter of the cell on the side the query's front would
//! point to (N north, E east, ...), so the four orientations of one cell
//! never cover each other. One mesh per orientation, in the room's frame.

use placer_dsl::Mask;
use placer_scene::Grid;

use crate::mesh::MeshData;

/// Height of the tiles above the floor, metres (clear of the floor's
/// triangles so renderers do not flicker between the two).
pub const TILE_UP: f64 = 0.005;
/// Each triangle shrinks about its centroid by this factor, so that
/// neighbouring triangles stay apart.
const SHRINK: f64 = 0.85;
/// Most tiles an export draws (every tile is three vertices): beyond it
/// the file would run to hundreds of megabytes.
pub const MAX_TILES: usize = 1 << 20;

/// N, E, S, W: the unit vector of the side each orientation's triangle
/// touches, placer's frame.
const SIDES: [[f64; 2]; 4] = [[0.0, 1.0], [1.0, 0.0], [0.0, -1.0], [-1.0, 0.0]];

/// The triangle of orientation `k` in the cell centred at `c` of side `r`:
/// the centre and the two corners of its side, counter-clockwise.
pub fn tile(k: usize, c: [f64; 2], r: f64) -> [[f64; 2]; 3] {
    let [dx, dy] = SIDES[k];
    let (lx, ly) = (-dy, dx);
    let h = 0.5 * r;
    let tri = [
        c,
        [c[0] + h * (dx - lx), c[1] + h * (dy - ly)],
        [c[0] + h * (dx + lx), c[1] + h * (dy + ly)],
    ];
    let m = [
        (tri[0][0] + tri[1][0] + tri[2][0]) / 3.0,
        (tri[0][1] + tri[1][1] + tri[2][1]) / 3.0,
    ];
    tri.map(|p| [m[0] + SHRINK * (p[0] - m[0]), m[1] + SHRINK * (p[1] - m[1])])
}

/// The four orientations' meshes (an empty one where nothing is allowed).
pub fn tile_meshes(mask: &Mask, grid: &Grid) -> [MeshData; 4] {
    let mut out: [MeshData; 4] = Default::default();
    for (k, i, j) in mask.cells() {
        out[k].push_floor_triangle(tile(k, [grid.x(j), grid.y(i)], grid.resolution), TILE_UP);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_orientation_sits_on_its_own_side_of_the_cell() {
        let c = [1.0, 2.0];
        for (k, side) in SIDES.iter().enumerate() {
            let t = tile(k, c, 0.1);
            let twice = (t[1][0] - t[0][0]) * (t[2][1] - t[0][1])
                - (t[1][1] - t[0][1]) * (t[2][0] - t[0][0]);
            assert!(twice > 0.0, "counter-clockwise");
            for p in t {
                // On its side of the cell, within the cell.
                let towards = (p[0] - c[0]) * side[0] + (p[1] - c[1]) * side[1];
                assert!(towards > 0.0 && towards < 0.05);
                assert!((p[0] - c[0]).abs() < 0.05 && (p[1] - c[1]).abs() < 0.05);
            }
        }
    }

    #[test]
    fn one_triangle_per_allowed_cell_and_orientation() {
        let floor =
            placer_scene::Polygon::new(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.0, 0.5]])
                .unwrap();
        let grid = Grid::for_floor(&floor, 0.1).unwrap();
        let mut mask = Mask::empty(grid.width, grid.height);
        mask.set(0, 0, 0, true);
        mask.set(0, 4, 9, true);
        mask.set(3, 2, 5, true);
        let m = tile_meshes(&mask, &grid);
        assert_eq!(
            m.iter().map(|m| m.indices.len() / 3).collect::<Vec<_>>(),
            [2, 0, 0, 1]
        );
        // Row 0 is the southmost: cell (4, 9) is the north-east corner cell,
        // whose N triangle lies north of y = 0.45, i.e. at glTF z < -0.45.
        let (lo, hi) = m[0].bounds();
        assert!(hi[0] <= 1.0 && hi[0] > 0.95 && lo[2] >= -0.5 && lo[2] < -0.45);
        assert!(
            m[0].positions
                .iter()
                .all(|p| (f64::from(p[1]) - TILE_UP).abs() < 1e-7)
        );
    }
}
