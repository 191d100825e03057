//! [`plot_iterations`]: precision, recall and F1 over self-training
//! iterations, readable on its own (title, axes, ticks, legend).

use crate::canvas::{Canvas, Rgb};
use crate::text::{GLYPH_PX, text_width};

/// Series colours of [`plot_iterations`]: precision, recall, F1.
pub const PLOT_COLOURS: [Rgb; 3] = [[40, 90, 200], [230, 120, 20], [30, 150, 60]];
const NAMES: [&str; 3] = ["precision", "recall", "F1"];
const TITLE: &str = "Precision, recall and F1 on the evaluation pairs";

pub(crate) const WIDTH: usize = 840;
pub(crate) const HEIGHT: usize = 500;
/// The plot area; the right margin holds the final F1 value.
pub(crate) const LEFT: usize = 72;
pub(crate) const RIGHT: usize = WIDTH - 110;
pub(crate) const TOP: usize = 48;
pub(crate) const BOTTOM: usize = HEIGHT - 100;
/// Points keep this far from the axes, so that none sits on one.
const INSET_PX: f64 = 16.0;
const INK: Rgb = [20, 20, 20];
const GRID_MINOR: Rgb = [228, 228, 228];
const GRID_MAJOR: Rgb = [175, 175, 175];

/// Pixel x of iteration `i` of `n` (one iteration sits in the middle).
fn x_of(i: usize, n: usize) -> f64 {
    let (l, r) = (LEFT as f64 + INSET_PX, RIGHT as f64 - INSET_PX);
    if n <= 1 {
        (l + r) / 2.0
    } else {
        l + i as f64 * (r - l) / (n - 1) as f64
    }
}

pub(crate) fn y_of(v: f64) -> f64 {
    BOTTOM as f64 - v.clamp(0.0, 1.0) * (BOTTOM - TOP) as f64
}

/// A tick every 1, 2 or 5 times a power of ten iterations, so that the
/// numbers under the axis never run into each other.
fn x_step(n: usize) -> usize {
    let room = (RIGHT - LEFT) as f64 - 2.0 * INSET_PX;
    let label_px = text_width(&n.to_string(), 1) as f64 + 12.0;
    let fits = |step: usize| n.saturating_sub(1) as f64 / step as f64 * label_px <= room;
    let mut power = 1usize;
    loop {
        for m in [1, 2, 5] {
            let step = power.saturating_mul(m);
            if fits(step) {
                return step;
            }
        }
        power = power.saturating_mul(10);
    }
}

/// A line plot of precision, recall and F1 (values in [0, 1]) against the
/// self-training iteration (index i of each slice is iteration i): one
/// coloured line and dot per value ([`PLOT_COLOURS`]), the last F1 value
/// printed by its point. Empty or unequal series draw what they have;
/// values that are not finite are left out.
pub fn plot_iterations(precision: &[f64], recall: &[f64], f1: &[f64]) -> Vec<u8> {
    let mut canvas = Canvas::new(WIDTH, HEIGHT, [255; 3]);
    let n = precision.len().max(recall.len()).max(f1.len());
    draw_frame(&mut canvas, n);
    let series = [precision, recall, f1];
    for (values, colour) in series.iter().zip(PLOT_COLOURS) {
        let point = |i: usize| (x_of(i, n), y_of(values[i]));
        for i in 1..values.len() {
            if values[i - 1].is_finite() && values[i].is_finite() {
                canvas.thick_line(point(i - 1), point(i), colour);
            }
        }
        for i in (0..values.len()).filter(|&i| values[i].is_finite()) {
            let (x, y) = point(i);
            canvas.fill_rect(x.round() as i64 - 2, y.round() as i64 - 2, 6, 6, colour);
        }
    }
    if let Some(i) = f1.iter().rposition(|v| v.is_finite()) {
        let text = format!("F1 {:.3}", f1[i]);
        let (x, y) = (x_of(i, n) + 8.0, y_of(f1[i]));
        let centre = (x + text_width(&text, 1) as f64 / 2.0, y);
        canvas.label(centre, &text, 1, PLOT_COLOURS[2], Some([255; 3]));
    }
    legend(&mut canvas);
    canvas.encode()
}

/// Title, grid lines, ticks and their numbers, axes and their titles.
fn draw_frame(canvas: &mut Canvas, n: usize) {
    let title_scale = if text_width(TITLE, 2) + 20 <= WIDTH {
        2
    } else {
        1
    };
    let title_x = (WIDTH - text_width(TITLE, title_scale)) / 2;
    canvas.text(title_x as i64, 14, TITLE, title_scale, INK);
    let (l, r, b) = (LEFT as f64, RIGHT as f64, BOTTOM as f64);
    for t in 0..=10 {
        let y = y_of(t as f64 / 10.0);
        let colour = if t % 5 == 0 { GRID_MAJOR } else { GRID_MINOR };
        canvas.line((l, y), (r, y), colour);
        canvas.line((l - 5.0, y), (l, y), INK);
        let number = format!("{:.1}", t as f64 / 10.0);
        let x = LEFT as i64 - 9 - text_width(&number, 1) as i64;
        canvas.text(x, y.round() as i64 - 3, &number, 1, INK);
    }
    if n == 0 {
        let note = "no iterations yet";
        let centre = ((LEFT + RIGHT) as f64 / 2.0, (TOP + BOTTOM) as f64 / 2.0);
        canvas.label(centre, note, 2, [120; 3], Some([255; 3]));
    }
    for i in (0..n).step_by(x_step(n)) {
        let x = x_of(i, n);
        canvas.line((x, TOP as f64), (x, b), GRID_MINOR);
        canvas.line((x, b), (x, b + 5.0), INK);
        let number = i.to_string();
        let left = (x - text_width(&number, 1) as f64 / 2.0).round() as i64;
        canvas.text(left, BOTTOM as i64 + 9, &number, 1, INK);
    }
    axes(canvas);
}

/// The axis lines over the grid, and their titles.
fn axes(canvas: &mut Canvas) {
    let (l, r, b) = (LEFT as f64, RIGHT as f64, BOTTOM as f64);
    canvas.thick_line((l, TOP as f64), (l, b), INK);
    canvas.thick_line((l, b), (r, b), INK);
    let x_title = "self-training iteration";
    let x = (LEFT + RIGHT - text_width(x_title, 1)) / 2;
    canvas.text(x as i64, BOTTOM as i64 + 26, x_title, 1, INK);
    let y_title = "score";
    let y = (TOP + BOTTOM + text_width(y_title, 1)) / 2;
    canvas.text_up(18, y as i64, y_title, 1, INK);
}

/// A boxed row under the axis title: a line and dot in each series colour
/// and its name.
fn legend(canvas: &mut Canvas) {
    let entry = |name: &str| 28 + text_width(name, 1) + 16;
    let width: usize = NAMES.iter().map(|s| entry(s)).sum::<usize>() + 8;
    let (mut x, top, height) = ((WIDTH - width) / 2, BOTTOM + 50, 2 * GLYPH_PX + 8);
    let (l, t) = (x as f64, top as f64);
    let (r, b) = ((x + width) as f64, (top + height) as f64);
    for (p, q) in [
        ((l, t), (r, t)),
        ((r, t), (r, b)),
        ((r, b), (l, b)),
        ((l, b), (l, t)),
    ] {
        canvas.line(p, q, GRID_MAJOR);
    }
    x += 12;
    let mid = (top + height / 2) as f64;
    for (name, colour) in NAMES.iter().zip(PLOT_COLOURS) {
        canvas.thick_line((x as f64, mid), (x as f64 + 20.0, mid), colour);
        canvas.fill_rect(x as i64 + 8, mid as i64 - 2, 6, 6, colour);
        canvas.text(x as i64 + 28, mid as i64 - 3, name, 1, INK);
        x += entry(name);
    }
}
