//! The executor against plainer evaluations: whole masks per tree node,
//! and validity tested cell by cell as `docs/dsl.md` writes it.

use super::*;
use crate::parse_program;
use placer_scene::{Query, parse_scene};

fn bedroom() -> Scene {
    // 4 m x 3 m; a bed against the north wall (heading 180 = faces south),
    // a nightstand on the bed's left (its left is +x when it faces south).
    parse_scene(
        r#"{"format":"placer-scene/1","id":"b","room_type":"bedroom",
        "floor":[[0,0],[4,0],[4,3],[0,3]],
        "objects":[{"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0},
                   {"category":"double_bed","size":[1.6,2.0],"position":[2.0,2.0],"heading":180},
                   {"category":"nightstand","size":[0.5,0.4],"position":[3.1,2.8],"heading":180}]}"#,
        "bedroom",
    )
    .unwrap()
}

fn ctx(scene: &Scene) -> ExecContext {
    ExecContext::new(
        scene,
        &CategoryTable::embedded(),
        &Query::new("nightstand", [0.5, 0.4]),
        0.05,
        ValidityConfig::default(),
    )
    .unwrap()
}

fn run(ctx: &ExecContext, text: &str) -> Mask {
    ctx.execute(&parse_program(text).unwrap()).unwrap()
}

#[test]
fn nightstand_goes_beside_the_bed_against_the_wall() {
    let s = bedroom();
    let c = ctx(&s);
    // The bed faces south, so its right is -x (west side, x < 1.2).
    let m = run(
        &c,
        "and(and(attach(obj1,right),attach(wall2,up)),align(wall2))",
    );
    assert!(m.count() > 0);
    for (k, i, j) in m.cells() {
        assert_eq!(k, 2, "aligned with the north wall, facing south");
        let (x, y) = (c.grid().x(j), c.grid().y(i));
        assert!(x < 1.2 && x > 0.7, "x {x}");
        assert!(y > 2.6, "y {y}");
    }
    // The left side is taken by the existing nightstand at the wall.
    let left = run(
        &c,
        "and(and(attach(obj1,left),attach(wall2,up)),align(wall2))",
    );
    assert!(left.is_empty());
}

#[test]
fn validity_keeps_the_query_inside_and_clear() {
    let s = bedroom();
    let c = ctx(&s);
    let v = c.validity();
    for (k, i, j) in v.cells() {
        let (qx, qy) = half_extents([0.5, 0.4], k);
        let (x, y) = (c.grid().x(j), c.grid().y(i));
        assert!(x - qx >= -0.02 && x + qx <= 4.02 && y - qy >= -0.02 && y + qy <= 3.02);
        assert!(
            !(x > 1.2 + 0.1 && x < 2.8 - 0.1 && y > 1.0 + 0.1 && y < 3.0 - 0.1),
            "inside bed"
        );
    }
    assert!(v.count() > 0);
}

#[test]
fn face_points_the_query_at_the_reference() {
    let s = bedroom();
    let c = ctx(&s);
    let m = run(&c, "face(obj1)");
    // South of the bed, facing north: orientation 0 only below it.
    for (k, i, j) in m.cells() {
        let (x, y) = (c.grid().x(j), c.grid().y(i));
        match k {
            0 => assert!(y <= 1.0 && (1.2..=2.8).contains(&x)),
            1 => assert!(x <= 1.2),
            3 => assert!(x >= 2.8),
            _ => panic!("nothing north of the bed faces it: {x} {y}"),
        }
    }
    assert!(m.count_orientation(0) > 0);
}

#[test]
fn reachable_needs_a_human_holder_and_bounds_the_gap() {
    let s = bedroom();
    let c = ctx(&s);
    assert!(matches!(
        c.execute(&parse_program("reachable_by_arm(obj2,up)").unwrap()),
        Err(ExecError::NotHumanHolding { .. })
    ));
    assert!(matches!(
        c.execute(&parse_program("face(obj7)").unwrap()),
        Err(ExecError::MissingObject { index: 7, count: 3 })
    ));
    let m = run(&c, "reachable_by_arm(obj1,up)");
    for (k, i, _) in m.cells() {
        let (_, qy) = half_extents([0.5, 0.4], k);
        let gap = 1.0 - (c.grid().y(i) + qy);
        assert!((0.15 - 1e-9..=0.60 + 1e-9).contains(&gap), "gap {gap}");
    }
    assert!(m.count() > 0);
}

/// The bedroom's furniture in a room `length` metres long, so rows span
/// one to several chunks of words.
fn long_room(length: f64) -> Scene {
    let text = r#"{"floor":[[0,0],[L,0],[L,3],[0,3]],
        "objects":[{"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0},
                   {"category":"double_bed","size":[1.6,2.0],"position":[M,2.0],"heading":180},
                   {"category":"nightstand","size":[0.5,0.4],"position":[N,2.8],"heading":180}]}"#
        .replace('L', &length.to_string())
        .replace('M', &(length - 3.0).to_string())
        .replace('N', &(length - 1.9).to_string());
    parse_scene(&text, "long").unwrap()
}

#[test]
fn row_runs_agree_with_full_mask_evaluation() {
    // 80 cells (two words a row), 150 (three), 300 (two chunks, the
    // second partial) and 520 (three chunks) wide.
    for s in [bedroom(), long_room(7.5), long_room(15.0), long_room(26.0)] {
        row_runs_agree_on(&s);
    }
}

fn row_runs_agree_on(s: &Scene) {
    let c = ctx(s);
    let mut seed = 12345u64;
    let mut next = move |n: usize| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 33) as usize % n
    };
    let mut executor = c.executor();
    let mut reused = c.executor();
    let mut kinds_seen = std::collections::BTreeSet::new();
    for _ in 0..500 {
        fn random(next: &mut impl FnMut(usize) -> usize, depth: usize) -> Program {
            if depth == 1 || next(3) == 0 {
                let kind = ConstraintKind::ALL[next(ConstraintKind::ALL.len())];
                let reference = if kind == ConstraintKind::ReachableByArm {
                    Reference::Object(1)
                } else if next(2) == 0 {
                    Reference::Wall(next(4))
                } else {
                    Reference::Object(next(3))
                };
                let direction = if kind.takes_side() {
                    Direction::SIDES[next(4)]
                } else {
                    Direction::Null
                };
                return Program::leaf(kind, reference, direction);
            }
            let (a, b) = (random(next, depth - 1), random(next, depth - 1));
            if next(2) == 0 {
                Program::and(a, b)
            } else {
                Program::or(a, b)
            }
        }
        let p = random(&mut next, 4);
        p.visit_leaves(&mut |l| {
            kinds_seen.insert(l.kind);
        });
        let mut expect = c.run_by_masks(&p);
        expect.and_assign(c.validity());
        assert_eq!(executor.run(&p), expect, "{p}");
        // The reused mask, cleared only where the previous program wrote.
        assert_eq!(reused.run_reused(&p), &expect, "{p}");
        let mut dirty = expect.clone();
        dirty.fill_orientation(next(4));
        executor.run_into(&p, &mut dirty);
        assert_eq!(dirty, expect, "{p}");
    }
    assert_eq!(
        kinds_seen.len(),
        ConstraintKind::ALL.len(),
        "every leaf kind drawn"
    );
}

#[test]
fn and_or_are_set_operations() {
    let s = bedroom();
    let c = ctx(&s);
    let a = run(&c, "attach(wall0,up)");
    let b = run(&c, "align(wall1)");
    let and = run(&c, "and(attach(wall0,up),align(wall1))");
    let or = run(&c, "or(attach(wall0,up),align(wall1))");
    let mut expect_and = a.clone();
    expect_and.and_assign(&b);
    let mut expect_or = a.clone();
    expect_or.or_assign(&b);
    assert_eq!(and, expect_and);
    assert_eq!(or, expect_or);
    assert!(and.count() < a.count() && or.count() > b.count());
}

/// Validity as `docs/dsl.md` states it, one cell at a time.
fn validity_by_cells(c: &ExecContext, vertices: &[[f64; 2]], config: ValidityConfig) -> Mask {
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

#[test]
fn a_chair_tucks_under_a_table_facing_it_and_no_deeper() {
    let s = scene_with_floor(
        "[[0,0],[4,0],[4,3],[0,3]]",
        r#"[{"category":"dining_table","size":[1.6,0.9],"position":[2.0,1.5],"heading":0}]"#,
    );
    let table = CategoryTable::embedded();
    let depth = table.tuck_depth("dining_chair", "dining_table").unwrap();
    let chair = Query::new("dining_chair", [0.45, 0.5]);
    let at = |config: ValidityConfig, k: usize, y: f64| {
        let c = ExecContext::new(&s, &table, &chair, 0.05, config).unwrap();
        let (i, j) = cell_at(c.grid(), 2.0, y);
        c.validity().get(k, i, j)
    };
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
        let q = Query::new("dining_table", [1.6, 0.9]);
        let c = ExecContext::new(&tucked, &table, &q, 0.05, config).unwrap();
        let (i, j) = cell_at(c.grid(), 2.0, 1.5);
        (0..4)
            .map(|k| c.validity().get(k, i, j))
            .collect::<Vec<_>>()
    };
    assert_eq!(table_at(no_tuck), [false; 4]);
    // Turned east or west, the table reaches down to y = 0.7: the chair's
    // front would stand 0.4 m under it.
    assert_eq!(table_at(tuck), [true, false, true, false]);
    // A nightstand never tucks.
    let c = ExecContext::new(
        &s,
        &table,
        &Query::new("nightstand", [0.45, 0.5]),
        0.05,
        tuck,
    )
    .unwrap();
    assert_eq!(
        c.validity(),
        ExecContext::new(
            &s,
            &table,
            &Query::new("nightstand", [0.45, 0.5]),
            0.05,
            no_tuck
        )
        .unwrap()
        .validity()
    );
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

/// Per scene: id, scene, query size; per program: its scene's id and itself.
type BenchSet = (Vec<(String, Scene, [f64; 2])>, Vec<(String, Program)>);

/// The benchmark set, where the repository has it.
fn bench_set() -> Option<BenchSet> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/bench");
    let scenes = std::fs::read_to_string(dir.join("scenes.jsonl")).ok()?;
    let programs = std::fs::read_to_string(dir.join("programs.jsonl")).ok()?;
    let scenes = scenes
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            let id = v["id"].as_str().unwrap().to_string();
            let size = [
                v["size"][0].as_f64().unwrap(),
                v["size"][1].as_f64().unwrap(),
            ];
            let scene = placer_scene::scene_from_value(v["scene"].clone(), &id).unwrap();
            (id, scene, size)
        })
        .collect();
    let programs = programs
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            let p = parse_program(v["program"].as_str().unwrap()).unwrap();
            (v["scene"].as_str().unwrap().to_string(), p)
        })
        .collect();
    Some((scenes, programs))
}

#[test]
fn bench_set_agrees_with_plain_evaluation_across_threads() {
    fn shared<T: Send + Sync + Clone>(_: &T) {}
    let Some((scenes, programs)) = bench_set() else {
        return;
    };
    for (id, scene, size) in &scenes {
        let config = ValidityConfig::default();
        let c = ExecContext::new(
            scene,
            &CategoryTable::embedded(),
            &Query::new("nightstand", *size),
            0.05,
            config,
        )
        .unwrap();
        shared(&c);
        assert_eq!(
            c.validity(),
            &validity_by_cells(&c, scene.floor().vertices(), config),
            "{id}"
        );
        let mine: Vec<&Program> = programs
            .iter()
            .filter(|(s, _)| s == id)
            .map(|(_, p)| p)
            .collect();
        let expect: Vec<Mask> = mine
            .iter()
            .map(|p| {
                c.check(p).unwrap();
                let mut m = c.run_by_masks(p);
                m.and_assign(c.validity());
                m
            })
            .collect();
        // Two threads fill the leaf tables of one context at once, in
        // opposite orders.
        std::thread::scope(|scope| {
            for reverse in [false, true] {
                let (c, mine, expect) = (&c, &mine, &expect);
                scope.spawn(move || {
                    let mut executor = c.executor();
                    let mut order: Vec<usize> = (0..mine.len()).collect();
                    if reverse {
                        order.reverse();
                    }
                    for n in order {
                        assert_eq!(executor.run_reused(mine[n]), &expect[n], "{}", mine[n]);
                    }
                });
            }
        });
    }
}

#[test]
fn centred_keeps_the_query_on_the_reference_centre_line() {
    let s = bedroom();
    let c = ctx(&s);
    // The bed faces south: its centre line is x = 2.0, in every orientation.
    let m = run(&c, "centred(obj1)");
    assert!(!m.is_empty());
    for (_, _, j) in m.cells() {
        assert!((c.grid().x(j) - 2.0).abs() <= 0.10 + 1e-12);
    }
    assert_eq!(m.orientations(), vec![0, 1, 2, 3]);
    // The east wall (wall 1) faces west: its bisector is the line y = 1.5.
    let w = run(&c, "centred(wall1)");
    assert!(!w.is_empty());
    for (_, i, _) in w.cells() {
        assert!((c.grid().y(i) - 1.5).abs() <= 0.10 + 1e-12);
    }
}

#[test]
fn near_and_far_split_the_room_by_the_gap_to_the_reference() {
    let s = bedroom();
    let c = ctx(&s);
    // The nightstand: the room has space both near it and far from it.
    let (b, _) = c.reference_box(Reference::Object(2)).unwrap();
    let near = run(&c, "near(obj2)");
    let far = run(&c, "far(obj2)");
    assert!(!near.is_empty() && !far.is_empty());
    for k in 0..4 {
        let (qx, qy) = c.query_half_extents(k);
        for i in 0..c.grid().height {
            for j in 0..c.grid().width {
                let (x, y) = (c.grid().x(j), c.grid().y(i));
                // The L∞ gap between the footprint at (x, y) and the nightstand.
                let dx = ((b.x0 - qx) - x).max(x - (b.x1 + qx));
                let dy = ((b.y0 - qy) - y).max(y - (b.y1 + qy));
                let gap = dx.max(dy);
                let on_edge = [crate::NEAR_MIN, crate::NEAR_MAX]
                    .iter()
                    .any(|e| (gap - e).abs() < 1e-9);
                if !c.validity().get(k, i, j) || on_edge {
                    continue;
                }
                let want_near = gap > crate::NEAR_MIN && gap <= crate::NEAR_MAX;
                assert_eq!(
                    near.get(k, i, j),
                    want_near,
                    "near at {x} {y} k {k} gap {gap}"
                );
                assert_eq!(
                    far.get(k, i, j),
                    gap > crate::NEAR_MAX,
                    "far at {x} {y} gap {gap}"
                );
            }
        }
    }
}
