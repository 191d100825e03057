//! The key below a room picture: what the mask colours, outlines and door
//! marks mean, and a scale bar.

use crate::canvas::{Canvas, Rgb, mix};
use crate::room::{
    ARROW, DOOR, FLOOR, FURNITURE, LABEL_BG, ORIENTATION, TINT_ALPHA, WALL, edge_bar,
};
use crate::text::GLYPH_PX;

pub(crate) const BACKGROUND: Rgb = [248, 247, 243];
const TEXT: Rgb = [20, 20, 20];
const PAD_PX: usize = 8;
const ROW_PX: usize = 16;
const SWATCH_PX: i64 = 12;
/// Where the second column starts: past the longest first-column line,
/// a mask count of eight digits included.
const COLUMN_PX: usize = 320;
/// The longest scale bar, so that it fits its column.
const MAX_BAR_PX: f64 = 200.0;
/// Four rows of entries between paddings.
pub(crate) const LEGEND_BAND_PX: usize = 2 * PAD_PX + 4 * ROW_PX;
/// Narrow rooms are widened to this, so that both columns fit (second
/// column lines of at most 30 characters).
pub(crate) const LEGEND_MIN_WIDTH_PX: usize =
    PAD_PX + COLUMN_PX + SWATCH_PX as usize + 8 + 30 * GLYPH_PX + PAD_PX;

const NAMES: [&str; 4] = ["north", "east", "south", "west"];

/// Draws the band whose top edge is row `top`: the orientations (with their
/// allowed cells when a mask is drawn), furniture, doors, wall indices and
/// a scale bar for `px_per_m`.
pub(crate) fn draw(canvas: &mut Canvas, top: usize, counts: Option<[usize; 4]>, px_per_m: f64) {
    let row = |r: usize| (top + PAD_PX + r * ROW_PX) as i64;
    let x = PAD_PX as i64;
    let text_x = x + SWATCH_PX + 8;
    for k in 0..4 {
        orientation_swatch(canvas, x, row(k), k);
        let letter = ["N", "E", "S", "W"][k];
        let mut line = format!("{letter} front faces {}", NAMES[k]);
        if let Some(c) = counts {
            line += &format!(": {} cells", c[k]);
        }
        canvas.text(text_x, row(k) + 2, &line, 1, TEXT);
    }
    let x = (PAD_PX + COLUMN_PX) as i64;
    let text_x = x + SWATCH_PX + 8;
    furniture_swatch(canvas, x, row(0));
    canvas.text(text_x, row(0) + 2, "furniture, arrow to its front", 1, TEXT);
    door_swatch(canvas, x, row(1));
    canvas.text(text_x, row(1) + 2, "door: opening, leaf, swing", 1, TEXT);
    let centre = (
        x as f64 + SWATCH_PX as f64 / 2.0,
        (row(2) + SWATCH_PX / 2) as f64,
    );
    canvas.label(centre, "0", 1, WALL, Some(LABEL_BG));
    canvas.text(text_x, row(2) + 2, "wall index (floor edge)", 1, TEXT);
    scale_bar(canvas, x, row(3), px_per_m);
}

/// A floor square tinted like a mask cell, with the orientation's bar.
fn orientation_swatch(canvas: &mut Canvas, x: i64, y: i64, k: usize) {
    let s = SWATCH_PX;
    canvas.fill_rect(x, y, s, s, mix(FLOOR, ORIENTATION[k], TINT_ALPHA));
    edge_bar(canvas, k, x, y, s, 3);
}

fn furniture_swatch(canvas: &mut Canvas, x: i64, y: i64) {
    let (l, t, r, b) = (
        x as f64,
        y as f64,
        (x + SWATCH_PX - 2) as f64,
        (y + SWATCH_PX - 2) as f64,
    );
    canvas.fill_rect(x, y, SWATCH_PX, SWATCH_PX, FLOOR);
    for (p, q) in [
        ((l, t), (r, t)),
        ((r, t), (r, b)),
        ((r, b), (l, b)),
        ((l, b), (l, t)),
    ] {
        canvas.thick_line(p, q, FURNITURE);
    }
    let cx = (l + r) / 2.0;
    canvas.thick_line((cx, (t + b) / 2.0), (cx, t), ARROW);
}

fn door_swatch(canvas: &mut Canvas, x: i64, y: i64) {
    let s = SWATCH_PX as f64;
    let hinge = (x as f64, (y + SWATCH_PX) as f64 - 2.0);
    canvas.fill_rect(x, y, SWATCH_PX, SWATCH_PX, FLOOR);
    canvas.thick_line(hinge, (hinge.0 + s - 2.0, hinge.1), DOOR);
    canvas.thick_line(hinge, (hinge.0, hinge.1 - s + 2.0), DOOR);
    let quarter = std::f64::consts::FRAC_PI_2;
    canvas.arc(hinge, s - 2.0, -quarter, 0.0, DOOR);
}

/// The longest round length (1, 2 or 5 times a power of ten) that fits
/// [`MAX_BAR_PX`], with its name: 1 m at the usual 8 px per 5 cm cell.
fn bar_length(px_per_m: f64) -> (f64, String) {
    let mut best = 0.01;
    for exp in -2..=3 {
        for m in [1.0, 2.0, 5.0] {
            let metres = m * 10f64.powi(exp);
            if metres * px_per_m <= MAX_BAR_PX {
                best = metres;
            }
        }
    }
    let name = if best >= 1.0 {
        format!("{best} m")
    } else {
        format!("{} cm", (best * 100.0).round())
    };
    (best, name)
}

fn scale_bar(canvas: &mut Canvas, x: i64, y: i64, px_per_m: f64) {
    let (metres, name) = bar_length(px_per_m);
    let len = (metres * px_per_m).round().min(MAX_BAR_PX);
    let (l, mid) = (x as f64, (y + SWATCH_PX / 2) as f64);
    canvas.thick_line((l, mid), (l + len, mid), TEXT);
    for end in [l, l + len] {
        canvas.thick_line((end, mid - 4.0), (end, mid + 4.0), TEXT);
    }
    canvas.text(x + len as i64 + 10, y + 2, &name, 1, TEXT);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_bar_is_a_metre_at_the_usual_scale_and_round_elsewhere() {
        assert_eq!(bar_length(160.0), (1.0, "1 m".to_string()));
        assert_eq!(bar_length(1000.0), (0.2, "20 cm".to_string()));
        assert_eq!(bar_length(16.0), (10.0, "10 m".to_string()));
        assert_eq!(bar_length(1e9).0, 0.01);
    }
}
