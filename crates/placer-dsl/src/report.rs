//! What a program and its mask say as JSON: the fields `placer exec --json`
//! and `placer suggest --json` print and `placer serve` answers with, named
//! once here.

use placer_scene::{Grid, Rng};
use serde_json::{Value, json};

use crate::{Mask, Program};

/// The summary of a program's mask: `program`, `shape`, `counts` (cells
/// per orientation N, E, S, W) and `total`.
pub fn mask_summary(program: &Program, mask: &Mask) -> Value {
    json!({
        "program": program.to_string(),
        "shape": [4, mask.height(), mask.width()],
        "counts": mask.orientation_counts(),
        "total": mask.count(),
    })
}

/// Up to `n` placements drawn from the mask's cells (with replacement,
/// seeded by `rng`): `{"position": [x, y], "heading": degrees}` each.
pub fn example_placements(grid: &Grid, mask: &Mask, n: usize, rng: &mut Rng) -> Vec<Value> {
    let cells: Vec<_> = mask.cells().collect();
    (0..cells.len().min(n))
        .map(|_| {
            let (k, i, j) = cells[rng.below(cells.len())];
            json!({"position": [grid.x(j), grid.y(i)], "heading": 90.0 * k as f64})
        })
        .collect()
}

/// `summary` with the fields of `extra` (an object) added.
pub fn with_fields(mut summary: Value, extra: Value) -> Value {
    if let (Some(o), Value::Object(e)) = (summary.as_object_mut(), extra) {
        o.extend(e);
    }
    summary
}
