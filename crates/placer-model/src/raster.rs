//! A top-down raster of a scene around its query (the paper's CNN
//! classifier input), made from the tokens alone. The frame is the query's
//! own: its centre is the raster's centre and its front points along
//! increasing rows, so the raster does not change when the whole room turns.
//!
//! Per cell: the category id of the token covering the cell's centre (0:
//! none, else id + 1), and three channels: the query's footprint, and the
//! cosine and sine of the covering token's heading relative to the query's.
//! A wall's heading is its inward normal, so the room's inside can be read
//! from its walls. Tokens thinner than a cell (walls) are drawn a cell
//! thick, after the others, so that a line under a piece stays visible.

use serde::{Deserialize, Serialize};

use crate::features::{ObjectToken, SceneInput};

/// Float channels per cell.
pub const RASTER_CHANNELS: usize = 3;

/// The raster's extent.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RasterGrid {
    /// Cells per side (a multiple of 16: the network halves it four times).
    pub cells: usize,
    /// Metres per cell.
    pub resolution: f32,
}

impl Default for RasterGrid {
    fn default() -> Self {
        RasterGrid {
            cells: 48,
            resolution: 0.125,
        }
    }
}

/// One scene's raster: `ids[row * cells + col]` and
/// `channels[(c * cells + row) * cells + col]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    pub ids: Vec<i64>,
    pub channels: Vec<f32>,
}

/// Front and right unit vectors of a heading (counter-clockwise from +x to
/// the front).
fn axes(heading: f32) -> ([f32; 2], [f32; 2]) {
    let (s, c) = heading.sin_cos();
    ([c, s], [s, -c])
}

impl RasterGrid {
    /// The raster of `scene` around its query token.
    pub fn draw(&self, scene: &SceneInput) -> Raster {
        let n = self.cells;
        let mut raster = Raster {
            ids: vec![0; n * n],
            channels: vec![0.0; RASTER_CHANNELS * n * n],
        };
        let q = &scene.tokens[scene.query];
        let thin = |t: &ObjectToken| t.size[1] < self.resolution;
        let others = (scene.tokens.iter().enumerate()).filter(|&(i, _)| i != scene.query);
        let (lines, pieces): (Vec<_>, Vec<_>) = others.partition(|(_, t)| thin(t));
        for (_, t) in pieces.into_iter().chain(lines) {
            let turn = t.heading_rad - q.heading_rad;
            for cell in self.covered(q, t) {
                raster.ids[cell] = i64::from(t.category) + 1;
                raster.channels[n * n + cell] = turn.cos();
                raster.channels[2 * n * n + cell] = turn.sin();
            }
        }
        for cell in self.covered(q, q) {
            raster.channels[cell] = 1.0;
        }
        raster
    }

    /// The cells whose centres lie in token `t`'s footprint (at least a
    /// cell wide and deep), in the frame of `q`.
    fn covered(&self, q: &ObjectToken, t: &ObjectToken) -> Vec<usize> {
        let n = self.cells as i64;
        let res = self.resolution;
        let (qf, qr) = axes(q.heading_rad);
        let (tf, tr) = axes(t.heading_rad);
        let half = [t.size[0].max(res) / 2.0, t.size[1].max(res) / 2.0];
        // The token's centre in raster coordinates (columns along the
        // query's right, rows along its front).
        let d = [t.position[0] - q.position[0], t.position[1] - q.position[1]];
        let col = (d[0] * qr[0] + d[1] * qr[1]) / res + n as f32 / 2.0;
        let row = (d[0] * qf[0] + d[1] * qf[1]) / res + n as f32 / 2.0;
        let reach = half[0].hypot(half[1]) / res + 1.0;
        let span = |c: f32| ((c - reach).floor() as i64).max(0)..((c + reach).ceil() as i64).min(n);
        let mut cells = Vec::new();
        for i in span(row) {
            for j in span(col) {
                // The cell centre relative to the token's centre, in metres.
                let a = (j as f32 + 0.5 - col) * res;
                let b = (i as f32 + 0.5 - row) * res;
                let p = [a * qr[0] + b * qf[0], a * qr[1] + b * qf[1]];
                let u = p[0] * tr[0] + p[1] * tr[1];
                let v = p[0] * tf[0] + p[1] * tf[1];
                if u.abs() <= half[0] && v.abs() <= half[1] {
                    cells.push((i * n + j) as usize);
                }
            }
        }
        cells
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;

    fn token(category: u32, size: [f32; 2], position: [f32; 2], heading_rad: f32) -> ObjectToken {
        ObjectToken {
            category,
            size,
            position,
            heading_rad,
            holds_humans: false,
        }
    }

    fn scene(tokens: Vec<ObjectToken>) -> SceneInput {
        let n = tokens.len();
        SceneInput {
            query: n - 1,
            referenceable: (0..n).map(|i| i + 1 < n).collect(),
            holds_humans_ref: vec![false; n],
            tokens,
        }
    }

    fn cells_of(r: &Raster, id: i64) -> Vec<(usize, usize)> {
        let n = (r.ids.len() as f64).sqrt() as usize;
        (0..r.ids.len())
            .filter(|&c| r.ids[c] == id)
            .map(|c| (c / n, c % n))
            .collect()
    }

    /// A piece 1 m in front of the query lands 8 rows above the centre; a
    /// wall 2 m to its right is one column of cells; the query's footprint
    /// is the centre's; relative headings are recorded.
    #[test]
    fn tokens_land_in_the_query_frame() {
        let g = RasterGrid::default();
        let q = token(1, [0.5, 0.5], [0.0, 0.0], FRAC_PI_2);
        let front = token(2, [0.25, 0.25], [0.0, 1.0], FRAC_PI_2);
        let wall = token(3, [2.0, 0.0], [2.0625, 0.0], std::f32::consts::PI);
        let r = g.draw(&scene(vec![wall, front, q]));
        assert_eq!(
            cells_of(&r, 3),
            vec![(31, 23), (31, 24), (32, 23), (32, 24)]
        );
        let wall_cells = cells_of(&r, 4);
        assert!(wall_cells.iter().all(|&(_, j)| j == 40), "{wall_cells:?}");
        assert_eq!(wall_cells.len(), 16);
        let n = g.cells;
        let query: Vec<usize> = (0..n * n).filter(|&c| r.channels[c] == 1.0).collect();
        assert_eq!(query.len(), 16);
        assert!(
            query
                .iter()
                .all(|&c| (22..26).contains(&(c / n)) && (22..26).contains(&(c % n)))
        );
        // The wall faces the query's left (its heading is the query's + 90°).
        let c = 24 * n + 40;
        assert!(
            r.channels[n * n + c].abs() < 1e-6 && (r.channels[2 * n * n + c] - 1.0).abs() < 1e-6
        );
    }

    /// Turning the whole room about any point leaves the raster unchanged.
    #[test]
    fn the_raster_turns_with_the_room() {
        let g = RasterGrid::default();
        let tokens = vec![
            token(5, [3.0, 0.0], [0.0, 1.5], -FRAC_PI_2),
            token(2, [1.6, 2.0], [0.3, 0.2], 0.4),
            token(1, [0.5, 0.4], [-1.0, -0.5], 1.1),
        ];
        let turn = |t: &ObjectToken, a: f32| {
            let (s, c) = a.sin_cos();
            let [x, y] = t.position;
            ObjectToken {
                position: [c * x - s * y + 0.7, s * x + c * y - 0.2],
                heading_rad: t.heading_rad + a,
                ..t.clone()
            }
        };
        let a = g.draw(&scene(tokens.clone()));
        let b = g.draw(&scene(tokens.iter().map(|t| turn(t, FRAC_PI_2)).collect()));
        let differ = (a.ids.iter().zip(&b.ids)).filter(|(x, y)| x != y).count();
        assert!(differ <= 8, "{differ} cells differ");
        assert!(cells_of(&a, 3).len() > 100 && cells_of(&a, 6).len() >= 10);
    }
}
