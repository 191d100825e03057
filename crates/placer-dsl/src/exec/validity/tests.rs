//! Validity against `docs/dsl.md` evaluated one cell at a time: floor,
//! objects, rotated footprints and tucking.

use super::super::tests::{bedroom, long_room};
use super::super::*;
use placer_scene::{Query, parse_scene};

/// Validity as `docs/dsl.md` states it, one cell at a time.
pub(in crate::exec) fn validity_by_cells(
    c: &ExecContext,
    vertices: &[[f64; 2]],
    config: ValidityConfig,
) -> Mask {
    let mut valid = c.empty_mask();
    let t = config.overlap_tolerance;
    for k in 0..4 {
        let (qx, qy) = c.half[k];
        let (hx, hy) = (qx - config.floor_tolerance, qy - config.floor_tolerance);
        for (i, &yc) in c.ys.iter().enumerate() {
            for (j, &xc) in c.xs.iter().enumerate() {
                let corners = [(xc - hx, yc - hy), (xc + hx, yc - hy)]
                    .into_iter()
                    .chain([(xc - hx, yc + hy), (xc + hx, yc + hy)]);
                let mut ok = corners
                    .clone()
                    .all(|(px, py)| placer_scene::point_in_polygon(vertices, px, py));
                ok &= !vertices
                    .iter()
                    .any(|&[vx, vy]| xc - hx < vx && vx < xc + hx && yc - hy < vy && vy < yc + hy);
                ok &= !c.obstacles.iter().any(|o| {
                    let b = o.bbox;
                    let hits_box = (xc + qx).min(b.x1) - (xc - qx).max(b.x0) > t
                        && (yc + qy).min(b.y1) - (yc - qy).max(b.y0) > t;
                    let hits_own_axes = o.oriented.is_none_or(|f| {
                        let (dx, dy) = (xc - f.center[0], yc - f.center[1]);
                        let (cs, sn) = (f.cos.abs(), f.sin.abs());
                        let (pu, qu) = (dx * f.cos - dy * f.sin, qx * cs + qy * sn);
                        let (pf, qf) = (dx * f.sin + dy * f.cos, qx * sn + qy * cs);
                        (pu + qu).min(f.half_width) - (pu - qu).max(-f.half_width) > t
                            && (pf + qf).min(f.half_depth) - (pf - qf).max(-f.half_depth) > t
                    });
                    // The one that tucks (box `u`, facing `f`) and the other (`v`).
                    let query_box = AxisBox {
                        x0: xc - qx,
                        x1: xc + qx,
                        y0: yc - qy,
                        y1: yc + qy,
                    };
                    let tucked = o.tuck.is_some_and(|rule| {
                        let (u, v, f, depth) = match rule {
                            TuckRule::QueryUnder { depth } => (query_box, b, k, depth),
                            TuckRule::ObjectUnder { depth, facing } => {
                                (b, query_box, facing, depth)
                            }
                        };
                        match f {
                            0 => u.y0 <= v.y0 && u.y1 - v.y0 <= depth,
                            1 => u.x0 <= v.x0 && u.x1 - v.x0 <= depth,
                            2 => v.y1 <= u.y1 && v.y1 - u.y0 <= depth,
                            _ => v.x1 <= u.x1 && v.x1 - u.x0 <= depth,
                        }
                    });
                    hits_box && hits_own_axes && !tucked
                });
                valid.set(k, i, j, ok);
            }
        }
    }
    valid
}

fn scene_with_floor(floor: &str, objects: &str) -> Scene {
    parse_scene(
        &format!(r#"{{"floor":{floor},"objects":{objects}}}"#),
        "test",
    )
    .unwrap()
}

#[test]
fn validity_by_spans_agrees_with_cell_by_cell() {
    let furniture = r#"[{"category":"double_bed","size":[1.6,2.0],"position":[2.0,2.0],"heading":180},
        {"category":"nightstand","size":[0.5,0.4],"position":[3.1,2.8],"heading":97},
        {"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0}]"#;
    let scenes = [
        bedroom(),
        long_room(15.0),
        long_room(26.0),
        // L-shaped, clockwise (reversed on load), vertices off the grid lines.
        scene_with_floor(
            "[[0,0],[0,3.013],[2.21,3.013],[2.21,1.5],[4.07,1.5],[4.07,0]]",
            furniture,
        ),
        // Oblique edges, so crossings fall between cell centres.
        scene_with_floor("[[0,0],[4,0.7],[4.6,3.1],[1.3,3.4],[-0.4,1.9]]", furniture),
        // A vertex pointing into the room.
        scene_with_floor("[[0,0],[4,0],[4,3],[2.03,1.52],[0,3]]", furniture),
    ];
    let configs = [
        ValidityConfig::default(),
        ValidityConfig {
            overlap_tolerance: 0.0,
            floor_tolerance: 0.0,
            tuck: false,
        },
        ValidityConfig {
            overlap_tolerance: 0.15,
            floor_tolerance: 0.3,
            tuck: false,
        },
        ValidityConfig {
            overlap_tolerance: -0.01,
            floor_tolerance: 0.01,
            tuck: false,
        },
    ];
    // The smallest query makes 2 * qx close to the tolerance and hx < 0.
    let sizes = [
        [0.5, 0.4],
        [0.04, 0.02],
        [0.019, 0.021],
        [1.2, 0.3],
        [9.0, 9.0],
    ];
    for s in &scenes {
        for config in configs {
            for size in sizes {
                let c = ExecContext::new(
                    s,
                    &CategoryTable::embedded(),
                    &Query::new("nightstand", size),
                    0.05,
                    config,
                )
                .unwrap();
                let expect = validity_by_cells(&c, s.floor().vertices(), config);
                assert_eq!(c.validity(), &expect, "{size:?} {config:?}");
            }
        }
    }
}

#[test]
fn tucking_and_rotated_footprints_agree_with_cell_by_cell() {
    // A table and a desk, one straight and one turned, and a turned chair:
    // every rule of the object test meets a chair query facing each way.
    let objects = r#"[{"category":"dining_table","size":[1.6,0.9],"position":[2.0,1.5],"heading":0},
        {"category":"desk","size":[1.2,0.6],"position":[4.4,2.3],"heading":7.5},
        {"category":"dining_chair","size":[0.45,0.5],"position":[1.1,0.4],"heading":-33.0}]"#;
    let s = scene_with_floor("[[0,0],[5.3,0],[5.3,3.1],[0,3.1]]", objects);
    let table = CategoryTable::embedded();
    for tuck in [false, true] {
        let config = ValidityConfig {
            tuck,
            ..ValidityConfig::default()
        };
        for (size, r) in [
            ([0.45, 0.5], 0.05),
            ([0.5, 0.45], 0.025),
            ([0.3, 0.9], 0.05),
        ] {
            let c =
                ExecContext::new(&s, &table, &Query::new("dining_chair", size), r, config).unwrap();
            assert_eq!(c.obstacles.iter().any(|o| o.tuck.is_some()), tuck);
            let expect = validity_by_cells(&c, s.floor().vertices(), config);
            assert_eq!(c.validity(), &expect, "{size:?} {config:?} {r}");
        }
    }
}

/// The (row, column) of the cell holding a point.
fn cell_at(g: &Grid, x: f64, y: f64) -> (usize, usize) {
    (
        ((y - g.ymin) / g.resolution) as usize,
        ((x - g.xmin) / g.resolution) as usize,
    )
}

/// Validity at the cell holding (x, y), per orientation.
fn valid_at(s: &Scene, q: &Query, config: ValidityConfig, x: f64, y: f64) -> [bool; 4] {
    let c = ExecContext::new(s, &CategoryTable::embedded(), q, 0.05, config).unwrap();
    let (i, j) = cell_at(c.grid(), x, y);
    [0, 1, 2, 3].map(|k| c.validity().get(k, i, j))
}

#[test]
fn a_chair_tucks_under_a_table_facing_it_and_no_deeper() {
    let s = scene_with_floor(
        "[[0,0],[4,0],[4,3],[0,3]]",
        r#"[{"category":"dining_table","size":[1.6,0.9],"position":[2.0,1.5],"heading":0}]"#,
    );
    let table = CategoryTable::embedded();
    let depth = table.tuck_depth("dining_chair", "dining_table").unwrap();
    let chair = Query::new("dining_chair", [0.45, 0.5]);
    let at = |config: ValidityConfig, k: usize, y: f64| valid_at(&s, &chair, config, 2.0, y)[k];
    let tuck = ValidityConfig::default();
    let no_tuck = ValidityConfig {
        tuck: false,
        ..tuck
    };
    // South of the table (its south face at y = 1.05), facing north: the
    // chair's front (y + 0.25) reaches 0.20 m under it.
    assert!(!at(no_tuck, 0, 1.0));
    assert!(at(tuck, 0, 1.0));
    // Facing away, or deeper than the relation allows, it still collides.
    assert!(!at(tuck, 2, 1.0));
    assert!(!at(tuck, 0, 1.05 - 0.25 + depth + 0.05));
    // The other way round: a table placed over a chair tucked under it.
    let tucked = scene_with_floor(
        "[[0,0],[4,0],[4,3],[0,3]]",
        r#"[{"category":"dining_chair","size":[0.45,0.5],"position":[2.0,0.85],"heading":0}]"#,
    );
    let table_at = |config: ValidityConfig| {
        valid_at(
            &tucked,
            &Query::new("dining_table", [1.6, 0.9]),
            config,
            2.0,
            1.5,
        )
    };
    assert_eq!(table_at(no_tuck), [false; 4]);
    // Turned east or west, the table reaches down to y = 0.7: the chair's
    // front would stand 0.4 m under it.
    assert_eq!(table_at(tuck), [true, false, true, false]);
    // A nightstand never tucks.
    let nightstand = |config: ValidityConfig| {
        let q = Query::new("nightstand", [0.45, 0.5]);
        ExecContext::new(&s, &table, &q, 0.05, config)
            .unwrap()
            .validity()
            .clone()
    };
    assert_eq!(nightstand(tuck), nightstand(no_tuck));
}

#[test]
fn a_rotated_object_blocks_its_footprint_not_its_snapped_box() {
    // A long bench turned 45° (its length runs north-west to south-east):
    // its snapped box (heading 90, so 0.4 m x 2 m) covers (2.0, 2.3), which
    // its true footprint leaves free; its centre is blocked either way.
    let s = scene_with_floor(
        "[[0,0],[4,0],[4,3],[0,3]]",
        r#"[{"category":"stool","size":[2.0,0.4],"position":[2.0,1.5],"heading":45}]"#,
    );
    let table = CategoryTable::embedded();
    let c = ExecContext::new(
        &s,
        &table,
        &Query::new("stool", [0.2, 0.2]),
        0.05,
        ValidityConfig::default(),
    )
    .unwrap();
    let cell = |x: f64, y: f64| cell_at(c.grid(), x, y);
    let (i, j) = cell(2.0, 2.3);
    assert!(c.validity().get(0, i, j));
    let (i, j) = cell(2.0, 1.5);
    assert!(!c.validity().get(0, i, j));
    // Along the bench's length, 0.7 m out to the south-east: blocked.
    let (i, j) = cell(2.0 + 0.7 * 0.5f64.sqrt(), 1.5 - 0.7 * 0.5f64.sqrt());
    assert!(!c.validity().get(0, i, j));
}

#[test]
fn validity_by_spans_agrees_on_exact_ties() {
    // Binary fractions throughout, so corners, vertices and object faces
    // meet exactly: every `<` against `<=` choice is exercised.
    let objects = r#"[{"category":"stool","size":[0.5,0.75],"position":[2.625,0.875],"heading":0},
        {"category":"stool","size":[0.25,0.5],"position":[0.5,2.25],"heading":90}]"#;
    let scenes = [
        scene_with_floor(
            "[[0,0],[4,0],[4,1.625],[1.625,1.625],[1.625,3],[0,3]]",
            objects,
        ),
        // The vertices (2, 1.5) and (1.5, 1.5) point into the room: a
        // footprint whose edge runs through one can have every corner inside.
        scene_with_floor("[[0,0],[4,0],[4,3],[2,1.5],[0,3]]", objects),
        scene_with_floor("[[0,0],[4,0],[4,3],[0,3],[0,2],[1.5,1.5],[0,1]]", objects),
    ];
    for s in &scenes {
        for t in [0.0, 0.125, 0.25] {
            let config = ValidityConfig {
                overlap_tolerance: t,
                floor_tolerance: t,
                tuck: false,
            };
            for size in [[0.5, 0.5], [0.5, 0.25], [0.75, 0.25], [0.25, 1.0]] {
                for r in [0.25, 0.125] {
                    let c = ExecContext::new(
                        s,
                        &CategoryTable::embedded(),
                        &Query::new("nightstand", size),
                        r,
                        config,
                    )
                    .unwrap();
                    let expect = validity_by_cells(&c, s.floor().vertices(), config);
                    assert_eq!(c.validity(), &expect, "{size:?} {config:?} {r}");
                }
            }
        }
    }
}

#[test]
fn many_rotated_footprints_agree_with_cell_by_cell() {
    // Headings near the axes (the per-cell path), steep and shallow ones,
    // thin and wide boxes, on a coarse and a fine grid.
    let headings = [45.0, 0.03, 89.99, 12.5, -71.0, 135.0, 200.2, 1.0, 30.0];
    let objects: Vec<String> = headings
        .iter()
        .enumerate()
        .map(|(n, h)| {
            let (w, d) = if n % 2 == 0 { (0.1, 2.4) } else { (0.9, 0.35) };
            let (x, y) = (0.8 + 0.55 * n as f64, 0.9 + 0.27 * (n % 4) as f64);
            format!(r#"{{"category":"chair","size":[{w},{d}],"position":[{x},{y}],"heading":{h}}}"#)
        })
        .collect();
    let s = scene_with_floor(
        "[[0,0],[6,0],[6,2.8],[0,2.8]]",
        &format!("[{}]", objects.join(",")),
    );
    let table = CategoryTable::embedded();
    for tolerance in [0.0, 0.02, 0.3] {
        let config = ValidityConfig {
            overlap_tolerance: tolerance,
            ..ValidityConfig::default()
        };
        for (size, r) in [
            ([0.45, 0.5], 0.05),
            ([0.05, 0.9], 0.01),
            ([0.4, 0.4], 0.013),
        ] {
            let c =
                ExecContext::new(&s, &table, &Query::new("nightstand", size), r, config).unwrap();
            let expect = validity_by_cells(&c, s.floor().vertices(), config);
            assert_eq!(c.validity(), &expect, "{size:?} {tolerance} {r}");
        }
    }
}
