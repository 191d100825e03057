//! An RGB pixel buffer with the few primitives the pictures need: lines
//! clipped to the canvas, filled rectangles and polygons, alpha blending,
//! PNG encoding. Text is in [`crate::text`].

pub(crate) type Rgb = [u8; 3];

/// `over` laid on `base` at opacity `alpha` (0 keeps `base`, 255 is `over`).
pub(crate) fn mix(base: Rgb, over: Rgb, alpha: u8) -> Rgb {
    let a = alpha as u32;
    let channel = |b: u8, o: u8| ((b as u32 * (255 - a) + o as u32 * a + 127) / 255) as u8;
    [
        channel(base[0], over[0]),
        channel(base[1], over[1]),
        channel(base[2], over[2]),
    ]
}

/// The mean of some colours (black for none).
pub(crate) fn mean(colours: impl Iterator<Item = Rgb>) -> Rgb {
    let (mut sum, mut n) = ([0u32; 3], 0u32);
    for c in colours {
        for (s, v) in sum.iter_mut().zip(c) {
            *s += v as u32;
        }
        n += 1;
    }
    sum.map(|s| (s / n.max(1)) as u8)
}

pub(crate) struct Canvas {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
}

impl Canvas {
    pub fn new(width: usize, height: usize, background: Rgb) -> Canvas {
        Canvas {
            width,
            height,
            pixels: background.repeat(width * height),
        }
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height)
            .then(|| 3 * (y as usize * self.width + x as usize))
    }

    #[cfg(test)]
    pub fn get(&self, x: i64, y: i64) -> Option<Rgb> {
        self.index(x, y)
            .map(|at| [self.pixels[at], self.pixels[at + 1], self.pixels[at + 2]])
    }

    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if let Some(at) = self.index(x, y) {
            self.pixels[at..at + 3].copy_from_slice(&c);
        }
    }

    pub fn blend(&mut self, x: i64, y: i64, c: Rgb, alpha: u8) {
        if let Some(at) = self.index(x, y) {
            let base = [self.pixels[at], self.pixels[at + 1], self.pixels[at + 2]];
            self.pixels[at..at + 3].copy_from_slice(&mix(base, c, alpha));
        }
    }

    /// Blends `c` over the rectangle at `(x, y)`, `w` × `h` pixels, cut to
    /// the canvas first so that its cost is bounded by the canvas.
    pub fn blend_rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb, alpha: u8) {
        let (x0, x1) = (x.max(0), (x + w).min(self.width as i64));
        let (y0, y1) = (y.max(0), (y + h).min(self.height as i64));
        for py in y0..y1 {
            for px in x0..x1 {
                self.blend(px, py, c, alpha);
            }
        }
    }

    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        self.blend_rect(x, y, w, h, c, 255);
    }

    /// A one-pixel line.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), c: Rgb) {
        self.stroke(a, b, c, 1);
    }

    /// A two-pixel line, for outlines that must stand out over the mask.
    pub fn thick_line(&mut self, a: (f64, f64), b: (f64, f64), c: Rgb) {
        self.stroke(a, b, c, 2);
    }

    fn stroke(&mut self, a: (f64, f64), b: (f64, f64), c: Rgb, width: i64) {
        // Only the part on the canvas is stepped along: an object far larger
        // than the room costs no more than one that fits.
        let Some(((x0, y0), (x1, y1))) = self.clip(a, b) else {
            return;
        };
        let steps = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            let (x, y) = (x.round() as i64, y.round() as i64);
            for dy in 0..width {
                for dx in 0..width {
                    self.put(x + dx, y + dy, c);
                }
            }
        }
    }

    /// The arc of radius `r` around `centre` from angle `from` to `to`
    /// (radians, in pixel axes), as a polyline of a bounded number of chords.
    pub fn arc(&mut self, centre: (f64, f64), r: f64, from: f64, to: f64, c: Rgb) {
        let chords = (r.abs() * (to - from).abs() / 3.0).clamp(4.0, 256.0) as usize;
        let at = |t: f64| (centre.0 + r * t.cos(), centre.1 + r * t.sin());
        for s in 0..chords {
            let t = |s: usize| from + (to - from) * s as f64 / chords as f64;
            self.line(at(t(s)), at(t(s + 1)), c);
        }
    }

    /// The segment `a`–`b` cut to the canvas (with a pixel of slack), or
    /// `None` when it misses it (Liang–Barsky).
    fn clip(&self, a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
        if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
            return None;
        }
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

    /// Paints the first `rows` rows: `inside` within the polygon `v` (pixel
    /// coordinates), row by row between its edge crossings, `outside` elsewhere.
    pub fn fill_polygon(&mut self, v: &[(f64, f64)], rows: usize, inside: Rgb, outside: Rgb) {
        let mut crossings = Vec::new();
        for py in 0..rows.min(self.height) {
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
                px.copy_from_slice(&outside);
            }
            for pair in crossings.chunks(2) {
                let [x0, x1] = pair else { continue };
                let from = (x0 - 0.5).ceil().clamp(0.0, self.width as f64) as usize;
                let to = ((x1 - 0.5).floor() + 1.0).clamp(0.0, self.width as f64) as usize;
                for px in from..to.max(from) {
                    row[3 * px..3 * px + 3].copy_from_slice(&inside);
                }
            }
        }
    }

    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder
            .write_header()
            .expect("writing to a Vec cannot fail");
        writer
            .write_image_data(&self.pixels)
            .expect("buffer matches the header");
        writer.finish().expect("writing to a Vec cannot fail");
        out
    }
}

/// Whether `p` lies inside the polygon `v` (even–odd rule).
pub(crate) fn inside(v: &[(f64, f64)], p: (f64, f64)) -> bool {
    let mut odd = false;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1) {
            odd = !odd;
        }
    }
    odd
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mix_keeps_the_ends_and_blends_between() {
        assert_eq!(mix([10, 20, 30], [200, 100, 0], 0), [10, 20, 30]);
        assert_eq!(mix([10, 20, 30], [200, 100, 0], 255), [200, 100, 0]);
        assert_eq!(mix([0, 0, 0], [255, 255, 255], 128), [128, 128, 128]);
    }

    #[test]
    fn lines_far_off_the_canvas_draw_nothing_and_cut_ones_draw_their_part() {
        let mut c = Canvas::new(10, 10, [0; 3]);
        c.line((-1e12, -5.0), (1e12, -5.0), [255; 3]);
        c.line((f64::NAN, 0.0), (5.0, 5.0), [255; 3]);
        assert!(c.pixels.iter().all(|&p| p == 0));
        c.line((-1e12, 4.0), (1e12, 4.0), [255; 3]);
        assert!((0..10).all(|x| c.get(x, 4) == Some([255; 3])));
        assert_eq!(c.get(0, 3), Some([0; 3]));
    }

    #[test]
    fn polygons_fill_inside_only() {
        let mut c = Canvas::new(10, 10, [0; 3]);
        let square = [(2.0, 2.0), (8.0, 2.0), (8.0, 8.0), (2.0, 8.0)];
        c.fill_polygon(&square, 10, [1; 3], [2; 3]);
        assert_eq!(c.get(5, 5), Some([1; 3]));
        assert_eq!(c.get(1, 5), Some([2; 3]));
        assert!(inside(&square, (5.0, 5.0)) && !inside(&square, (9.0, 5.0)));
    }
}
