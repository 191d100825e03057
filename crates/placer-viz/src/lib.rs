//! Top-down pictures (PNG) of a partial scene and a placement mask, north up.
//!
//! Each mask cell is drawn as up to four bars on the cell's edges, one per
//! orientation, on the side the query's front would point to (N top, E right,
//! S bottom, W left) in four colours, so orientations stay distinguishable
//! where they overlap. Objects are outlined at their true (unsnapped) heading
//! with a line from the centre to the middle of their front side.

use placer_dsl::Mask;
use placer_scene::{Grid, Scene};

/// Pixels per mask cell.
const CELL_PX: usize = 8;
const MARGIN_PX: usize = 16;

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

    fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: [u8; 3]) {
        let steps = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            self.put(x.round() as i64, y.round() as i64, c);
            self.put(x.round() as i64 + 1, y.round() as i64, c);
        }
    }
}

/// Draws the scene and (optionally) a mask on the grid, as PNG bytes.
pub fn render_png(scene: &Scene, grid: &Grid, mask: Option<&Mask>) -> Vec<u8> {
    let width = grid.width * CELL_PX + 2 * MARGIN_PX;
    let height = grid.height * CELL_PX + 2 * MARGIN_PX;
    let mut canvas = Canvas {
        width,
        height,
        pixels: vec![0; 3 * width * height],
    };
    let px_per_m = CELL_PX as f64 / grid.resolution;
    let to_px = |x: f64, y: f64| {
        (
            MARGIN_PX as f64 + (x - grid.xmin) * px_per_m,
            (height - MARGIN_PX) as f64 - (y - grid.ymin) * px_per_m,
        )
    };
    for py in 0..height {
        for px in 0..width {
            let x = grid.xmin + (px as f64 + 0.5 - MARGIN_PX as f64) / px_per_m;
            let y = grid.ymin + ((height - MARGIN_PX) as f64 - py as f64 - 0.5) / px_per_m;
            let c = if scene.floor().contains(x, y) {
                FLOOR
            } else {
                OUTSIDE
            };
            canvas.put(px as i64, py as i64, c);
        }
    }
    if let Some(mask) = mask {
        for (k, i, j) in mask.cells() {
            let left = MARGIN_PX + j * CELL_PX;
            let top = height - MARGIN_PX - (i + 1) * CELL_PX;
            let bar = CELL_PX / 4;
            for a in 0..CELL_PX {
                for b in 0..bar {
                    let (x, y) = match k {
                        0 => (left + a, top + b),
                        1 => (left + CELL_PX - 1 - b, top + a),
                        2 => (left + a, top + CELL_PX - 1 - b),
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
    use placer_scene::{CategoryTable, parse_scene};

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
            [0.5, 0.5],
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
}
