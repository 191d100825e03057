//! Top-down pictures (PNG) of a partial scene and a placement mask, north up.
//!
//! Each mask cell is drawn as up to four bars on the cell's edges, one per
//! orientation, on the side the query's front would point to (N top, E right,
//! S bottom, W left) in four colours, so orientations stay distinguishable
//! where they overlap. Objects are outlined at their true (unsnapped) heading
//! with a line from the centre to the middle of their front side.

use placer_dsl::Mask;
use placer_scene::{Grid, Scene};

/// Pixels per mask cell, at most: a large grid gets fewer (down to one) so
/// that its cells span at most [`MAX_GRID_PX`] pixels a side.
const CELL_PX: usize = 8;
const MARGIN_PX: usize = 16;
/// The most pixels the cells of a picture span on a side (the grid's own
/// limit of 4096 cells a side draws at one pixel a cell).
pub const MAX_GRID_PX: usize = 4096;
/// The longest side a picture gets: the cells and a margin either side.
pub const MAX_SIDE_PX: usize = MAX_GRID_PX + 2 * MARGIN_PX;

const OUTSIDE: [u8; 3] = [60, 60, 60];
const FLOOR: [u8; 3] = [235, 232, 225];
const WALL: [u8; 3] = [0, 0, 0];
const FURNITURE: [u8; 3] = [40, 70, 160];
const DOOR: [u8; 3] = [150, 90, 30];
const ARROW: [u8; 3] = [200, 30, 30];
/// N, E, S, W.
const ORIENTATION: [[u8; 3]; 4] = [[0, 150, 0], [0, 160, 200], [220, 120, 0], [160, 0, 160]];

struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let at = 3 * (y as usize * self.width + x as usize);
            self.pixels[at..at + 3].copy_from_slice(&c);
        }
    }

    fn line(&mut self, a: (f64, f64), b: (f64, f64), c: [u8; 3]) {
        // Only the part on the canvas is stepped along: an object far larger
        // than the room costs no more than one that fits.
        let Some(((x0, y0), (x1, y1))) = self.clip(a, b) else {
            return;
        };
        let steps = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            self.put(x.round() as i64, y.round() as i64, c);
            self.put(x.round() as i64 + 1, y.round() as i64, c);
        }
    }
}

impl Canvas {
    /// The segment `a`–`b` cut to the canvas (with a pixel of slack), or
    /// `None` when it misses it (Liang–Barsky).
    fn clip(&self, a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (w, h) = ((self.width + 1) as f64, (self.height + 1) as f64);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.0 + 1.0),
            (dx, w - a.0),
            (-dy, a.1 + 1.0),
            (dy, h - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        (t0 <= t1).then_some((
            (a.0 + t0 * dx, a.1 + t0 * dy),
            (a.0 + t1 * dx, a.1 + t1 * dy),
        ))
    }

    /// Fills the pixels inside the floor polygon, row by row between its
    /// edge crossings, and the rest with `outside`.
    fn fill_floor(&mut self, vertices: &[[f64; 2]], to_px: impl Fn(f64, f64) -> (f64, f64)) {
        let v: Vec<(f64, f64)> = vertices.iter().map(|p| to_px(p[0], p[1])).collect();
        let mut crossings = Vec::new();
        for py in 0..self.height {
            let y = py as f64 + 0.5;
            crossings.clear();
            for i in 0..v.len() {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                if (a.1 > y) != (b.1 > y) {
                    crossings.push(a.0 + (y - a.1) * (b.0 - a.0) / (b.1 - a.1));
                }
            }
            crossings.sort_by(f64::total_cmp);
            let row = &mut self.pixels[3 * py * self.width..3 * (py + 1) * self.width];
            for px in row.chunks_mut(3) {
                px.copy_from_slice(&OUTSIDE);
            }
            for pair in crossings.chunks(2) {
                let [x0, x1] = pair else { continue };
                let from = (x0 - 0.5).ceil().max(0.0) as usize;
                let to = ((x1 - 0.5).floor() + 1.0).clamp(0.0, self.width as f64) as usize;
                for px in from..to.max(from) {
                    row[3 * px..3 * px + 3].copy_from_slice(&FLOOR);
                }
            }
        }
    }
}

/// Pixels per cell for a grid: [`CELL_PX`], fewer for a large one.
fn cell_px(grid: &Grid) -> usize {
    let side = grid.width.max(grid.height).max(1);
    (MAX_GRID_PX / side).clamp(1, CELL_PX)
}

/// Draws the scene and (optionally) a mask on the grid, as PNG bytes.
pub fn render_png(scene: &Scene, grid: &Grid, mask: Option<&Mask>) -> Vec<u8> {
    let cell = cell_px(grid);
    let width = grid.width * cell + 2 * MARGIN_PX;
    let height = grid.height * cell + 2 * MARGIN_PX;
    let mut canvas = Canvas {
        width,
        height,
        pixels: vec![0; 3 * width * height],
    };
    let px_per_m = cell as f64 / grid.resolution;
    let to_px = |x: f64, y: f64| {
        (
            MARGIN_PX as f64 + (x - grid.xmin) * px_per_m,
            (height - MARGIN_PX) as f64 - (y - grid.ymin) * px_per_m,
        )
    };
    canvas.fill_floor(scene.floor().vertices(), to_px);
    if let Some(mask) = mask {
        for (k, i, j) in mask.cells() {
            let left = MARGIN_PX + j * cell;
            let top = height - MARGIN_PX - (i + 1) * cell;
            let bar = (cell / 4).max(1);
            for a in 0..cell {
                for b in 0..bar {
                    let (x, y) = match k {
                        0 => (left + a, top + b),
                        1 => (left + cell - 1 - b, top + a),
                        2 => (left + a, top + cell - 1 - b),
                        _ => (left + b, top + a),
                    };
                    canvas.put(x as i64, y as i64, ORIENTATION[k]);
                }
            }
        }
    }
    let v = scene.floor().vertices();
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        canvas.line(to_px(a[0], a[1]), to_px(b[0], b[1]), WALL);
    }
    for o in &scene.objects {
        let h = o.heading.to_radians();
        let front = (h.sin(), h.cos());
        let right = (h.cos(), -h.sin());
        let (hw, hd) = (o.size[0] * 0.5, o.size[1] * 0.5);
        let corner = |sr: f64, sf: f64| {
            to_px(
                o.position[0] + sr * hw * right.0 + sf * hd * front.0,
                o.position[1] + sr * hw * right.1 + sf * hd * front.1,
            )
        };
        let corners = [
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ];
        let colour = if o.is_door() { DOOR } else { FURNITURE };
        for c in 0..4 {
            canvas.line(corners[c], corners[(c + 1) % 4], colour);
        }
        let centre = to_px(o.position[0], o.position[1]);
        let tip = to_px(o.position[0] + hd * front.0, o.position[1] + hd * front.1);
        canvas.line(centre, tip, ARROW);
    }
    encode(&canvas)
}

fn encode(canvas: &Canvas) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, canvas.width as u32, canvas.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder
            .write_header()
            .expect("writing to a Vec cannot fail");
        writer
            .write_image_data(&canvas.pixels)
            .expect("buffer matches the header");
    }
    out
}

/// Series colours of [`plot_iterations`]: precision, recall, F1.
pub const PLOT_COLOURS: [[u8; 3]; 3] = [[40, 90, 200], [230, 120, 20], [30, 150, 60]];

/// A line plot of precision, recall and F1 (values in [0, 1]) over
/// iterations, like the paper's figure: grid lines every 0.1 and every
/// iteration, one coloured line per series ([`PLOT_COLOURS`]), a dot per value.
pub fn plot_iterations(precision: &[f64], recall: &[f64], f1: &[f64]) -> Vec<u8> {
    let (width, height, margin) = (640usize, 400usize, 30usize);
    let mut canvas = Canvas {
        width,
        height,
        pixels: vec![255; 3 * width * height],
    };
    let n = precision.len().max(2);
    let x_of = |i: usize| margin as f64 + i as f64 * (width - 2 * margin) as f64 / (n - 1) as f64;
    let y_of = |v: f64| (height - margin) as f64 - v.clamp(0.0, 1.0) * (height - 2 * margin) as f64;
    for t in 0..=10 {
        let y = y_of(t as f64 / 10.0);
        let c = if t % 5 == 0 {
            [150, 150, 150]
        } else {
            [225, 225, 225]
        };
        canvas.line((margin as f64, y), ((width - margin) as f64, y), c);
    }
    for i in 0..n {
        canvas.line(
            (x_of(i), margin as f64),
            (x_of(i), (height - margin) as f64),
            [225, 225, 225],
        );
    }
    for (series, colour) in [precision, recall, f1].iter().zip(PLOT_COLOURS) {
        for i in 1..series.len() {
            canvas.line(
                (x_of(i - 1), y_of(series[i - 1])),
                (x_of(i), y_of(series[i])),
                colour,
            );
        }
        for (i, v) in series.iter().enumerate() {
            let (x, y) = (x_of(i).round() as i64, y_of(*v).round() as i64);
            for dx in -2..=2 {
                for dy in -2..=2 {
                    canvas.put(x + dx, y + dy, colour);
                }
            }
        }
    }
    encode(&canvas)
}

#[cfg(test)]
mod tests {
    use super::*;
    use placer_dsl::{ExecContext, ValidityConfig, parse_program};
    use placer_scene::{CategoryTable, Grid, parse_scene};

    #[test]
    fn renders_a_decodable_png_with_mask_colours() {
        let scene = parse_scene(
            r#"{"floor":[[0,0],[3,0],[3,2],[0,2]],"objects":[{"category":"desk","size":[1.2,0.6],"position":[1.5,1.7],"heading":180}]}"#,
            "t",
        )
        .unwrap();
        let ctx = ExecContext::new(
            &scene,
            &CategoryTable::embedded(),
            &placer_scene::Query::new("nightstand", [0.5, 0.5]),
            0.05,
            ValidityConfig::default(),
        )
        .unwrap();
        let mask = ctx.execute(&parse_program("face(obj0)").unwrap()).unwrap();
        let bytes = render_png(&scene, ctx.grid(), Some(&mask));
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.width as usize, 60 * CELL_PX + 2 * MARGIN_PX);
        // The desk faces south: chairs facing it stand south, orientation N (green).
        let has = |c: [u8; 3]| buf.chunks(3).any(|p| p == c);
        assert!(has(ORIENTATION[0]) && has(FURNITURE) && has(ARROW));
    }

    #[test]
    fn huge_objects_and_fine_grids_draw_in_bounded_time_and_size() {
        let scene = parse_scene(
            r#"{"floor":[[0,0],[4,0],[4,4],[0,4]],"objects":[{"category":"chair","size":[0.5,1000],"position":[2,2],"heading":30}]}"#,
            "t",
        )
        .unwrap();
        let grid = Grid::for_floor(scene.floor(), 0.001).unwrap();
        let start = std::time::Instant::now();
        let bytes = render_png(&scene, &grid, None);
        assert!(start.elapsed().as_secs_f64() < 5.0);
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let reader = decoder.read_info().unwrap();
        let info = reader.info();
        assert!(info.width as usize <= MAX_SIDE_PX && info.height as usize <= MAX_SIDE_PX);
        assert_eq!(info.width as usize, grid.width + 2 * MARGIN_PX);
    }
}
