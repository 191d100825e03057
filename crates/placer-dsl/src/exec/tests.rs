//! The executor against plainer evaluations: whole masks per tree node,
//! and validity tested cell by cell as `docs/dsl.md` writes it.

use super::validity::tests::validity_by_cells;
use super::*;
use crate::parse_program;
use placer_scene::{Query, parse_scene};

pub(super) fn bedroom() -> Scene {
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

pub(super) fn ctx(scene: &Scene) -> ExecContext {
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
pub(super) fn long_room(length: f64) -> Scene {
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
                if kind.takes_band() {
                    let lo = next(200) as i16 - 50;
                    let hi = (next(3) > 0).then(|| lo + 1 + next(150) as i16);
                    let band = crate::GapBand {
                        lo_cm: lo,
                        hi_cm: hi,
                    };
                    return Program::Leaf(Constraint::gap(reference, band));
                }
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

/// Per scene: id, scene, query; per program: its scene's id and itself.
type BenchSet = (Vec<(String, Scene, Query)>, Vec<(String, Program)>);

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
            (id, scene, Query::new(v["object"].as_str().unwrap(), size))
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
    for (id, scene, query) in &scenes {
        let config = ValidityConfig::default();
        let c = ExecContext::new(scene, &CategoryTable::embedded(), query, 0.05, config).unwrap();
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
    let near = run(&c, "near(obj2)");
    let far = run(&c, "far(obj2)");
    assert!(!near.is_empty() && !far.is_empty());
    for (k, i, j, gap) in cell_gaps(&c, Reference::Object(2)) {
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
            "near at {k} {i} {j}: gap {gap}"
        );
        assert_eq!(
            far.get(k, i, j),
            gap > crate::NEAR_MAX,
            "far at {k} {i} {j}: gap {gap}"
        );
    }
}

/// `(k, i, j, gap)` for every cell: the signed L∞ gap between the query's
/// footprint there and the reference's box (negative inside it).
fn cell_gaps(c: &ExecContext, reference: Reference) -> Vec<(usize, usize, usize, f64)> {
    let (b, _) = c.reference_box(reference).unwrap();
    let mut out = Vec::new();
    for k in 0..4 {
        let (qx, qy) = c.query_half_extents(k);
        for i in 0..c.grid().height {
            for j in 0..c.grid().width {
                let (x, y) = (c.grid().x(j), c.grid().y(i));
                let dx = ((b.x0 - qx) - x).max(x - (b.x1 + qx));
                let dy = ((b.y0 - qy) - y).max(y - (b.y1 + qy));
                out.push((k, i, j, dx.max(dy)));
            }
        }
    }
    out
}

/// Every (kind, side, part) of every reference gets a slot of its own: two
/// leaves sharing one would read each other's cached rectangles and give
/// wrong masks without an error. (`gap` leaves have none; the executor
/// keeps them by the whole leaf.)
#[test]
fn every_leaf_has_a_cache_slot_of_its_own() {
    use crate::program::{Constraint, ConstraintKind, Direction, Reference};
    for (i, k) in ConstraintKind::ALL.into_iter().enumerate() {
        assert_eq!(k.index(), i, "ALL is in the enum's order");
    }
    let s = bedroom();
    let c = ctx(&s);
    let mut seen = std::collections::HashMap::new();
    let references: Vec<Reference> = (0..c.walls.len())
        .map(Reference::Wall)
        .chain((0..s.objects.len()).map(Reference::Object))
        .collect();
    for reference in references {
        for kind in ConstraintKind::ALL.into_iter().filter(|k| k.slots() > 0) {
            for direction in Direction::ALL.into_iter().filter(|d| kind.allows(*d)) {
                for part in 0..kind.parts() {
                    let leaf = Constraint::new(kind, reference, direction);
                    let slot = c.leaf_slot(&leaf, part);
                    assert!(slot < c.leaf_slots(), "{leaf:?} part {part}: slot {slot}");
                    if let Some(other) = seen.insert(slot, (leaf, part)) {
                        panic!("{leaf:?} part {part} and {other:?} share slot {slot}");
                    }
                }
            }
        }
    }
    assert_eq!(seen.len(), c.leaf_slots(), "every slot is some leaf's");
}

/// `near` and `far` are the gap bands `(0.15, 1.0]` and `(1.0, inf)`, and
/// bands that meet join without a seam, in one executor whose table holds
/// many bands of one reference at once.
#[test]
fn a_gap_leaf_is_the_band_it_names() {
    let s = bedroom();
    let c = ctx(&s);
    for r in ["wall0", "wall3", "obj1", "obj2"] {
        let same = |a: &str, b: &str| assert_eq!(run(&c, a), run(&c, b), "{a} vs {b}");
        same(&format!("near({r})"), &format!("gap({r},0.15,1.00)"));
        same(&format!("far({r})"), &format!("gap({r},1.00,inf)"));
        same(
            &format!("or(gap({r},0.20,0.55),gap({r},0.55,0.90))"),
            &format!("gap({r},0.20,0.90)"),
        );
        let mut e = c.executor();
        let wide = e.run(&parse_program(&format!("gap({r},0.10,2.00)")).unwrap());
        let narrow = e.run(&parse_program(&format!("gap({r},0.50,0.60)")).unwrap());
        assert!(!narrow.is_empty() && narrow != wide, "{r}");
        let mut both = wide.clone();
        both.and_assign(&narrow);
        assert_eq!(both, narrow, "{r}: a band inside another is a subset");
    }
}

/// A negative gap is an overlap: before validity, `gap(ref, lo, hi)` with
/// `lo < 0` holds where the footprint sinks into the reference by less than
/// `-lo` along the axis where it sinks least (the signed L∞ gap), so a band
/// reaching below the reference's half-extent takes its whole box.
#[test]
fn a_negative_gap_is_the_depth_of_an_overlap() {
    let s = bedroom();
    let c = ctx(&s);
    for (lo, hi) in [(-0.30, 0.05), (-0.60, -0.10), (-9.0, 0.0)] {
        let leaf = parse_program(&format!("gap(obj1,{lo:.2},{hi:.2})")).unwrap();
        let Program::Leaf(leaf) = leaf else {
            unreachable!()
        };
        let mut region = c.empty_mask();
        c.constraint_mask_into(&leaf, &mut region);
        assert!(!region.is_empty());
        for (k, i, j, gap) in cell_gaps(&c, Reference::Object(1)) {
            if [lo, hi].iter().any(|e| (gap - e).abs() < 1e-9) {
                continue;
            }
            let want = gap > lo && gap <= hi;
            assert_eq!(
                region.get(k, i, j),
                want,
                "({lo}, {hi}] at {k} {i} {j}: gap {gap}"
            );
        }
    }
}

#[test]
fn a_program_and_its_canonical_form_run_to_the_same_mask() {
    let s = bedroom();
    let c = ctx(&s);
    for text in [
        "and(align(wall2),and(attach(wall2,up),attach(obj1,right)))",
        "or(and(attach(obj1,left),attach(wall2,up)),or(attach(obj1,right),and(attach(wall0,up),attach(obj1,left))))",
        "and(or(face(obj1),attach(wall3,up)),and(reachable_by_arm(obj1,up),or(attach(wall3,up),face(obj1))))",
    ] {
        let p = parse_program(text).unwrap();
        let canonical = p.canonical();
        assert_ne!(
            canonical.to_string(),
            text,
            "a form that is not already canonical"
        );
        assert!(canonical.num_leaves() <= p.num_leaves());
        assert_eq!(
            c.execute(&canonical).unwrap(),
            c.execute(&p).unwrap(),
            "{text}"
        );
    }
}

#[test]
fn at_least_is_the_vote_of_the_programs_masks() {
    let s = bedroom();
    let c = ctx(&s);
    let texts = [
        "attach(wall2,up)",
        "and(attach(obj1,left),align(obj1))",
        "reachable_by_arm(obj1,left)",
        "attach(wall1,up)",
    ];
    let programs: Vec<Program> = texts.iter().map(|t| parse_program(t).unwrap()).collect();
    let masks: Vec<Mask> = texts.iter().map(|t| run(&c, t)).collect();
    let (w, h) = (c.grid().width, c.grid().height);
    for need in 1..=4 {
        let voted = c
            .execute(&Program::at_least(need, &programs).unwrap())
            .unwrap();
        let mut want = Mask::empty(w, h);
        for k in 0..4 {
            for i in 0..h {
                for j in 0..w {
                    if masks.iter().filter(|m| m.get(k, i, j)).count() >= need {
                        want.set(k, i, j, true);
                    }
                }
            }
        }
        assert_eq!(voted, want, "at least {need}");
    }
    assert!(masks.iter().all(|m| !m.is_empty()));
    assert_eq!(Program::at_least(0, &programs), None);
    assert_eq!(Program::at_least(5, &programs), None);
    // Programs that agree are kept once.
    let same = [programs[0].clone(), programs[0].clone()];
    assert_eq!(
        Program::at_least(1, &same),
        Some(programs[0].canonical().balanced())
    );
}

#[test]
fn a_balanced_program_runs_to_the_same_mask_and_nests_shallow() {
    let s = bedroom();
    let c = ctx(&s);
    let leaves = [
        "attach(wall0,up)",
        "attach(wall1,up)",
        "attach(wall2,up)",
        "attach(wall3,up)",
    ];
    // An `or` chain of 200 terms, each an `and` chain of three leaves,
    // folded from the left: far deeper than the parser's 64 levels.
    let term = |i: usize| {
        (1..3).fold(parse_program(leaves[i % 4]).unwrap(), |p, k| {
            Program::and(p, parse_program(leaves[(i + k) % 4]).unwrap())
        })
    };
    let deep = Program::any_of((0..200).map(term)).unwrap();
    assert!(deep.depth() > 64);
    let shallow = deep.balanced();
    assert!(shallow.depth() <= 12, "{}", shallow.depth());
    assert_eq!(shallow.num_leaves(), deep.num_leaves());
    assert_eq!(parse_program(&shallow.to_string()).unwrap(), shallow);
    assert_eq!(c.execute(&shallow).unwrap(), c.execute(&deep).unwrap());
}
