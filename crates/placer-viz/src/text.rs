//! ASCII text in the 8×8 font8x8 glyphs at an integer scale, optionally on
//! a light box so that a label stays readable over a drawing.

use font8x8::legacy::BASIC_LEGACY;

use crate::canvas::{Canvas, Rgb};

/// Glyph cell side at scale 1 (the glyphs leave their last column and row
/// blank, so characters set side by side keep a gap).
pub(crate) const GLYPH_PX: usize = 8;
/// Background box opacity: opaque enough to read, thin enough to see through.
const BOX_ALPHA: u8 = 215;
const BOX_PAD_PX: i64 = 2;

/// The width in pixels of `s` at `scale`.
pub(crate) fn text_width(s: &str, scale: usize) -> usize {
    s.chars().count() * GLYPH_PX * scale
}

/// The glyph rows of `c`, bit 0 the leftmost pixel; non-ASCII draws as `?`.
fn glyph(c: char) -> [u8; 8] {
    BASIC_LEGACY[if c.is_ascii() {
        c as usize
    } else {
        b'?' as usize
    }]
}

impl Canvas {
    /// Draws `s` with its top-left corner at `(x, y)`: cost per character,
    /// whatever lies off the canvas is skipped.
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: usize, colour: Rgb) {
        let k = scale as i64;
        for (n, c) in s.chars().enumerate() {
            let left = x + (n * GLYPH_PX * scale) as i64;
            for (row, bits) in glyph(c).iter().enumerate() {
                for col in 0..GLYPH_PX {
                    if bits >> col & 1 == 1 {
                        let (px, py) = (left + col as i64 * k, y + row as i64 * k);
                        self.fill_rect(px, py, k, k, colour);
                    }
                }
            }
        }
    }

    /// Draws `s` reading upwards, its baseline-left corner at `(x, y)`
    /// (for a vertical axis title).
    pub fn text_up(&mut self, x: i64, y: i64, s: &str, scale: usize, colour: Rgb) {
        let k = scale as i64;
        for (n, c) in s.chars().enumerate() {
            let bottom = y - (n * GLYPH_PX * scale) as i64;
            for (row, bits) in glyph(c).iter().enumerate() {
                for col in 0..GLYPH_PX {
                    if bits >> col & 1 == 1 {
                        let (px, py) = (x + row as i64 * k, bottom - (col as i64 + 1) * k);
                        self.fill_rect(px, py, k, k, colour);
                    }
                }
            }
        }
    }

    /// Draws `s` centred on `centre`, on a light `background` box when given;
    /// returns the box's top-left corner and size.
    pub fn label(
        &mut self,
        centre: (f64, f64),
        s: &str,
        scale: usize,
        colour: Rgb,
        background: Option<Rgb>,
    ) -> (i64, i64, i64, i64) {
        let (w, h) = (text_width(s, scale) as i64, (GLYPH_PX * scale) as i64);
        // The glyphs' blank last column would shift the ink left; centring
        // on the inked part looks centred (the last row holds `_` and `g`).
        let x = (centre.0 - (w - scale as i64) as f64 / 2.0).round() as i64;
        let y = (centre.1 - h as f64 / 2.0).round() as i64;
        let (bx, by) = (x - BOX_PAD_PX, y - BOX_PAD_PX);
        let (bw, bh) = (w - scale as i64 + 2 * BOX_PAD_PX, h + 2 * BOX_PAD_PX);
        if let Some(bg) = background {
            self.blend_rect(bx, by, bw, bh, bg, BOX_ALPHA);
        }
        self.text(x, y, s, scale, colour);
        (bx, by, bw, bh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_a_sets_exactly_its_glyph_pixels() {
        let mut c = Canvas::new(12, 12, [0; 3]);
        c.text(2, 3, "A", 1, [255; 3]);
        let rows = BASIC_LEGACY[b'A' as usize];
        for y in 0..12i64 {
            for x in 0..12i64 {
                let (gx, gy) = (x - 2, y - 3);
                let set = (0..8).contains(&gx)
                    && (0..8).contains(&gy)
                    && rows[gy as usize] >> gx & 1 == 1;
                let want = if set { [255; 3] } else { [0; 3] };
                assert_eq!(c.get(x, y), Some(want), "pixel ({x}, {y})");
            }
        }
        let ink = rows.iter().map(|r| r.count_ones()).sum::<u32>();
        assert!(ink > 10, "the glyph has ink");
    }

    #[test]
    fn scale_multiplies_the_ink_and_upward_text_keeps_it() {
        let count = |c: &Canvas| c.pixels.chunks(3).filter(|p| p[0] == 255).count();
        let mut one = Canvas::new(40, 40, [0; 3]);
        one.text(0, 0, "Hi", 1, [255; 3]);
        let mut three = Canvas::new(60, 60, [0; 3]);
        three.text(0, 0, "Hi", 3, [255; 3]);
        assert_eq!(count(&three), 9 * count(&one));
        let mut up = Canvas::new(40, 40, [0; 3]);
        up.text_up(0, 39, "Hi", 1, [255; 3]);
        assert_eq!(count(&up), count(&one));
    }

    #[test]
    fn labels_are_centred_on_a_box_and_text_off_the_canvas_is_skipped() {
        let mut c = Canvas::new(40, 20, [0; 3]);
        let (bx, by, bw, bh) = c.label((20.0, 10.0), "ab", 1, [255; 3], Some([200; 3]));
        assert_eq!((bx + bw / 2, by + bh / 2), (20, 10));
        assert_ne!(c.get(bx, by), Some([0; 3]));
        c.text(-1000, -1000, &"x".repeat(24), 4, [255; 3]);
        c.text(i64::MAX / 4, 0, "far", 1, [255; 3]);
    }
}
