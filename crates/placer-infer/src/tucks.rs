//! Tucking as the room does it. World-v1's rooms never tuck, so a model
//! trained on them sets a chair clear of its table, while real rooms stand
//! their chairs tucked under it. Where the scene shows its chairs tucked,
//! the answer follows it (validity's tucking, `docs/dsl.md`: facing the
//! table, back out, at most the category table's depth under it):
//!
//! - a query whose category tucks (a chair), in a room holding pieces of
//!   its category tucked under objects of some category (a dining table):
//!   the answer also holds the spots as deep under every object of that
//!   category, `gap(objN,lo,hi)` with the band of the tucked pieces' own
//!   gaps widened by [`TUCK_SLACK`] each way. A chair may stand pulled out
//!   or tucked, so these spots join the model's.
//! - a query that others tuck under (a table), in a room holding at least
//!   [`WAITING_SET`] such pieces free, under nothing: the answer is the
//!   spots that stand over two of them at once, `and(gap(objI,-D,-t),
//!   gap(objJ,-D,-t))` or-ed over the pairs, `t` validity's default
//!   overlap tolerance. A set of chairs waiting for a table says where it goes, so
//!   these spots replace the model's; one chair, or two, as at a desk or a
//!   dressing table, stand clear of theirs as often as under it and say
//!   nothing.
//!
//! Validity keeps, of the spots that overlap, only those that tuck.

use std::collections::BTreeSet;

use placer_dsl::{Constraint, ExecContext, GapBand, Program, Reference, ValidityConfig};
use placer_scene::{AxisBox, Query, Scene};

use crate::templates::MAX_BOUND_LEAVES;

/// How much deeper or shallower than the room's tucked pieces a tucked spot
/// may be, metres: half the metric's tolerance, so a spot within it of
/// every depth the room shows is held.
pub const TUCK_SLACK: f64 = 0.05;

/// The fewest free pieces that make a set waiting for a table.
pub const WAITING_SET: usize = 3;

/// The answer `program` for `query` in `scene` with the room's tucking
/// joined, as the module says; unchanged where the room shows none.
pub fn join(
    scene: &Scene,
    query: &Query,
    ctx: &ExecContext,
    program: Option<Program>,
) -> Option<Program> {
    if let Some(over) = spots_over_free_pieces(scene, ctx) {
        return Some(over);
    }
    match (program, tucked_spots(scene, query, ctx)) {
        (Some(p), Some(tucked)) => Some(Program::or(p, tucked)),
        (p, tucked) => p.or(tucked),
    }
}

/// The spots of `query` as deep under the objects its tucked siblings
/// stand under, or `None` where no piece of its category stands tucked (or
/// validity does not tuck).
fn tucked_spots(scene: &Scene, query: &Query, ctx: &ExecContext) -> Option<Program> {
    let unders: Vec<(usize, f64)> = (0..scene.objects.len())
        .filter_map(|i| ctx.query_tuck_depth(i).map(|d| (i, d)))
        .collect();
    let under = |i: usize| &scene.objects[i];
    let mut seen = BTreeSet::new();
    let (mut shallowest, mut deepest) = (f64::NEG_INFINITY, f64::INFINITY);
    for piece in scene
        .objects
        .iter()
        .filter(|o| o.category == query.category)
    {
        for &(i, _) in &unders {
            let (u, v) = (piece.snapped_box(), under(i).snapped_box());
            if let Some(gap) = tucked_gap(piece.orientation(), &u, &v) {
                seen.insert(under(i).category.as_str());
                shallowest = shallowest.max(gap);
                deepest = deepest.min(gap);
            }
        }
    }
    (unders.iter())
        .filter(|&&(i, _)| seen.contains(under(i).category.as_str()))
        .map(|&(i, depth)| {
            let lo = (deepest - TUCK_SLACK).max(-depth);
            gap_leaf(i, lo, shallowest + TUCK_SLACK)
        })
        .reduce(Program::or)
}

/// The spots of the query that stand over two of the pieces the scene
/// holds free (overlapping nothing) and that may tuck under the query, or
/// `None` where fewer than [`WAITING_SET`] such pieces stand.
fn spots_over_free_pieces(scene: &Scene, ctx: &ExecContext) -> Option<Program> {
    let t = overlap_tolerance();
    let free = |i: usize| {
        let u = scene.objects[i].snapped_box();
        (scene.objects.iter().enumerate())
            .all(|(j, o)| j == i || o.is_door() || !collides(&u, &o.snapped_box()))
    };
    let free: Vec<(usize, Program)> = (0..scene.objects.len())
        .filter_map(|i| ctx.object_tuck_depth(i).map(|d| (i, d)))
        .filter(|&(i, _)| free(i))
        .map(|(i, depth)| (i, gap_leaf(i, -depth, -t)))
        .collect();
    if free.len() < WAITING_SET {
        return None;
    }
    // The closest pairs first, as many as the templates' bound answer may
    // hold leaves: a hall of free chairs must not make a program past the
    // parser's limit.
    let centre = |i: usize| scene.objects[i].position;
    let apart = |a: usize, b: usize| {
        let (p, q) = (centre(a), centre(b));
        (p[0] - q[0]).hypot(p[1] - q[1])
    };
    let mut pairs: Vec<(usize, usize)> = (0..free.len())
        .flat_map(|a| (a + 1..free.len()).map(move |b| (a, b)))
        .collect();
    pairs.sort_by(|&(a, b), &(c, d)| {
        apart(free[a].0, free[b].0).total_cmp(&apart(free[c].0, free[d].0))
    });
    pairs.truncate(MAX_BOUND_LEAVES / 2);
    pairs.sort_unstable();
    (pairs.into_iter())
        .map(|(a, b)| Program::and(free[a].1.clone(), free[b].1.clone()))
        .reduce(Program::or)
        .map(|p| p.balanced())
}

/// `gap(obj{index},lo,hi)`, the bounds rounded to whole centimetres.
fn gap_leaf(index: usize, lo: f64, hi: f64) -> Program {
    let cm = |m: f64| (m.clamp(-300.0, 300.0) * 100.0).round() as i16;
    let band = GapBand {
        lo_cm: cm(lo),
        hi_cm: Some(cm(hi).max(cm(lo) + 1)),
    };
    Program::Leaf(Constraint::gap(Reference::Object(index), band))
}

fn overlap_tolerance() -> f64 {
    ValidityConfig::default().overlap_tolerance
}

/// Validity's object test on two boxes: they overlap by more than its
/// default tolerance on both axes.
fn collides(u: &AxisBox, v: &AxisBox) -> bool {
    let (x, y) = u.overlap(v);
    let t = overlap_tolerance();
    x > t && y > t
}

/// The signed L∞ gap between two boxes, as `gap` leaves measure it:
/// negative where one sinks into the other.
fn box_gap(u: &AxisBox, v: &AxisBox) -> f64 {
    let gap_x = (v.x0 - u.x1).max(u.x0 - v.x1);
    let gap_y = (v.y0 - u.y1).max(u.y0 - v.y1);
    gap_x.max(gap_y)
}

/// The gap of box `u`, facing `f` (0 north, 1 east, 2 south, 3 west), to
/// box `v` where it stands partly under it as validity's tucking has it:
/// the boxes collide, and `u`'s back stays out of `v`.
fn tucked_gap(f: usize, u: &AxisBox, v: &AxisBox) -> Option<f64> {
    let back_out = match f {
        0 => u.y0 <= v.y0,
        1 => u.x0 <= v.x0,
        2 => v.y1 <= u.y1,
        _ => v.x1 <= u.x1,
    };
    (collides(u, v) && back_out).then(|| box_gap(u, v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use placer_dsl::parse_program;
    use placer_scene::{CategoryTable, parse_scene};

    const TABLE: &str =
        r#"{"category":"dining_table","size":[1.6,0.9],"position":[2.0,1.5],"heading":0}"#;

    fn scene(objects: &[&str]) -> Scene {
        let text = format!(
            r#"{{"floor":[[0,0],[5,0],[5,4],[0,4]],"objects":[{}]}}"#,
            objects.join(",")
        );
        parse_scene(&text, "test").unwrap()
    }

    fn joined(s: &Scene, category: &str, size: [f64; 2], tuck: bool) -> Option<String> {
        let table = CategoryTable::embedded();
        let q = Query::new(category, size);
        let config = ValidityConfig {
            tuck,
            ..ValidityConfig::default()
        };
        let ctx = ExecContext::new(s, &table, &q, 0.05, config).unwrap();
        let model = parse_program("attach(wall0,up)").unwrap();
        join(s, &q, &ctx, Some(model)).map(|p| p.to_string())
    }

    #[test]
    fn a_chair_tucks_as_deep_as_the_rooms_chairs_do() {
        // The table's south face is at y = 1.05; the chair, facing north,
        // reaches 0.20 m under it (its gap is -0.20).
        let tucked =
            r#"{"category":"dining_chair","size":[0.45,0.5],"position":[2.0,1.0],"heading":0}"#;
        let chair = ("dining_chair", [0.45, 0.5]);
        assert_eq!(
            joined(&scene(&[TABLE, tucked]), chair.0, chair.1, true).as_deref(),
            Some("or(attach(wall0,up),gap(obj0,-0.25,-0.15))")
        );
        // Pulled out, or tucking off, or a query that never tucks: the
        // model's answer alone.
        let clear =
            r#"{"category":"dining_chair","size":[0.45,0.5],"position":[2.0,0.75],"heading":0}"#;
        let model = Some("attach(wall0,up)");
        assert_eq!(
            joined(&scene(&[TABLE, clear]), chair.0, chair.1, true).as_deref(),
            model
        );
        assert_eq!(
            joined(&scene(&[TABLE, tucked]), chair.0, chair.1, false).as_deref(),
            model
        );
        assert_eq!(
            joined(&scene(&[TABLE, tucked]), "nightstand", [0.45, 0.4], true).as_deref(),
            model
        );
        // Facing away, its back under the table: not tucked.
        let turned =
            r#"{"category":"dining_chair","size":[0.45,0.5],"position":[2.0,1.0],"heading":180}"#;
        assert_eq!(
            joined(&scene(&[TABLE, turned]), chair.0, chair.1, true).as_deref(),
            model
        );
    }

    #[test]
    fn chairs_waiting_for_a_table_say_where_it_goes() {
        // Three chairs around where a table stood, two facing north from
        // the south, one facing south from the north.
        let chair = |x: f64, y: f64, heading: f64| {
            format!(
                r#"{{"category":"dining_chair","size":[0.45,0.5],"position":[{x},{y}],"heading":{heading}}}"#
            )
        };
        let set = [
            chair(1.6, 1.0, 0.0),
            chair(2.4, 1.0, 0.0),
            chair(2.0, 2.0, 180.0),
        ];
        let set: Vec<&str> = set.iter().map(String::as_str).collect();
        let table = ("dining_table", [1.6, 0.9]);
        let pairs = "or(or(and(gap(obj0,-0.35,-0.02),gap(obj1,-0.35,-0.02)),\
            and(gap(obj0,-0.35,-0.02),gap(obj2,-0.35,-0.02))),\
            and(gap(obj1,-0.35,-0.02),gap(obj2,-0.35,-0.02)))";
        let s = scene(&set);
        assert_eq!(
            joined(&s, table.0, table.1, true).as_deref(),
            Some(pairs.replace(' ', "").as_str())
        );
        // Two chairs, or three of which one stands under a table already,
        // wait for none: the model's answer.
        let model = Some("attach(wall0,up)");
        assert_eq!(
            joined(&scene(&set[..2]), table.0, table.1, true).as_deref(),
            model
        );
        let placed = [TABLE, set[0], set[1], set[2]];
        let under = scene(&placed);
        assert!(
            tucked_gap(
                0,
                &under.objects[1].snapped_box(),
                &under.objects[0].snapped_box()
            )
            .is_some()
        );
        assert_eq!(joined(&under, table.0, table.1, true).as_deref(), model);
        // The spots: the table where it stood tucks all three.
        let categories = CategoryTable::embedded();
        let q = Query::new(table.0, table.1);
        let ctx = ExecContext::new(&s, &categories, &q, 0.05, ValidityConfig::default()).unwrap();
        let mask = ctx.executor().run(&parse_program(pairs).unwrap());
        let cell = |x: f64, y: f64| {
            let g = ctx.grid();
            let (j, i) = (
                ((x - g.xmin) / g.resolution) as usize,
                ((y - g.ymin) / g.resolution) as usize,
            );
            mask.get(0, i, j)
        };
        assert!(cell(2.0, 1.5), "where the table stood");
        assert!(!cell(2.0, 0.4), "over the chairs' backs");
        // A hall of free chairs: the closest pairs, within the leaf bound.
        let hall: Vec<String> = (0..60)
            .map(|n| chair(0.3 + 0.6 * (n % 8) as f64, 0.3 + 0.5 * (n / 8) as f64, 0.0))
            .collect();
        let hall = scene(&hall.iter().map(String::as_str).collect::<Vec<_>>());
        let ctx =
            ExecContext::new(&hall, &categories, &q, 0.05, ValidityConfig::default()).unwrap();
        let p = join(&hall, &q, &ctx, None).unwrap();
        assert_eq!(p.num_leaves(), MAX_BOUND_LEAVES);
        assert!(parse_program(&p.to_string()).is_ok());
    }
}
