//! Training on turned and mirrored scenes (`BootstrapConfig::augment`) is
//! sound only if a program means the same in every frame: turning a room
//! keeps its program, mirroring it swaps `left` and `right`. These tests
//! turn and mirror a real scene geometrically, run the executor on both and
//! compare the masks cell by cell, then check that the models' token-level
//! transform (`SceneInput::transformed`) equals encoding the turned scene.

use placer_dsl::{
    Constraint, ConstraintKind, Direction, ExecContext, Mask, Program, Reference, ValidityConfig,
};
use placer_infer::encode::{Vocabulary, program_target, scene_input};
use placer_model::{ProgramTarget, Symmetry};
use placer_scene::{CategoryTable, Placement, Polygon, Query, Scene, SceneObject};

const RESOLUTION: f64 = 0.05;

fn object(category: &str, size: [f64; 2], position: [f64; 2], heading: f64) -> SceneObject {
    SceneObject {
        category: category.into(),
        size,
        position,
        heading,
        holds_humans: None,
    }
}

/// An L-shaped bedroom whose extent is a whole number of cells, so the
/// turned grid's cell centres are the turned cell centres.
fn bedroom() -> Scene {
    let floor = Polygon::new(vec![
        [0.0, 0.0],
        [4.0, 0.0],
        [4.0, 3.0],
        [2.0, 3.0],
        [2.0, 2.0],
        [0.0, 2.0],
    ])
    .unwrap();
    let objects = vec![
        object("double_bed", [1.61, 2.03], [1.113, 1.017], 90.0),
        object("wardrobe", [1.02, 0.61], [3.493, 2.41], 270.0),
        object("door", [0.85, 0.12], [3.07, 0.061], 0.0),
    ];
    Scene::new("sym".into(), "bedroom".into(), floor, objects)
}

const CENTRE: [f64; 2] = [2.0, 1.5];

/// `s` on a scene point (about the floor's bounding-box centre, in f64).
fn point(s: Symmetry, [x, y]: [f64; 2]) -> [f64; 2] {
    let (mut dx, dy) = (x - CENTRE[0], y - CENTRE[1]);
    if s.mirror {
        dx = -dx;
    }
    let (dx, dy) = match s.quarter_turns % 4 {
        0 => (dx, dy),
        1 => (-dy, dx),
        2 => (-dx, -dy),
        _ => (dy, -dx),
    };
    [CENTRE[0] + dx, CENTRE[1] + dy]
}

/// `s` on a scene heading (degrees clockwise from north).
fn heading(s: Symmetry, h: f64) -> f64 {
    let h = if s.mirror { -h } else { h };
    (h - 90.0 * f64::from(s.quarter_turns)).rem_euclid(360.0)
}

fn orientation(s: Symmetry, k: usize) -> usize {
    let k = if s.mirror { (4 - k) % 4 } else { k };
    (k + 3 * usize::from(s.quarter_turns)) % 4
}

fn transformed_scene(scene: &Scene, s: Symmetry) -> Scene {
    let floor = Polygon::new(
        scene
            .floor()
            .vertices()
            .iter()
            .map(|&v| point(s, v))
            .collect(),
    )
    .unwrap();
    let objects = scene
        .objects
        .iter()
        .map(|o| SceneObject {
            position: point(s, o.position),
            heading: heading(s, o.heading),
            ..o.clone()
        })
        .collect();
    Scene::new("sym-t".into(), scene.room_type.clone(), floor, objects)
}

/// Wall `i` of `scene` in `turned` (a mirror reverses the floor's winding,
/// which renumbers the walls).
fn wall_image(scene: &Scene, turned: &Scene, s: Symmetry, i: usize) -> usize {
    let c = point(s, scene.walls()[i].center);
    turned
        .walls()
        .iter()
        .position(|w| (w.center[0] - c[0]).abs() < 1e-9 && (w.center[1] - c[1]).abs() < 1e-9)
        .expect("every wall has an image")
}

fn program_image(p: &Program, scene: &Scene, turned: &Scene, s: Symmetry) -> Program {
    match p {
        Program::Leaf(c) => {
            let reference = match c.reference {
                Reference::Wall(i) => Reference::Wall(wall_image(scene, turned, s, i)),
                r => r,
            };
            let direction = match c.direction {
                Direction::Left if s.mirror => Direction::Right,
                Direction::Right if s.mirror => Direction::Left,
                d => d,
            };
            Program::Leaf(Constraint::new(c.kind, reference, direction))
        }
        Program::And(a, b) => Program::and(
            program_image(a, scene, turned, s),
            program_image(b, scene, turned, s),
        ),
        Program::Or(a, b) => Program::or(
            program_image(a, scene, turned, s),
            program_image(b, scene, turned, s),
        ),
    }
}

fn context(scene: &Scene, query: [f64; 2]) -> ExecContext {
    ExecContext::new(
        scene,
        &CategoryTable::embedded(),
        &Query::new("nightstand", query),
        RESOLUTION,
        ValidityConfig::default(),
    )
    .unwrap()
}

/// The number of cells where `turned` differs from the image of `mask`.
fn mismatches(
    mask: &Mask,
    ctx: &ExecContext,
    turned: &Mask,
    tctx: &ExecContext,
    s: Symmetry,
) -> usize {
    let (g, tg) = (ctx.grid(), tctx.grid());
    let mut wrong = 0;
    for k in 0..4 {
        for i in 0..g.height {
            for j in 0..g.width {
                let [x, y] = point(s, [g.x(j), g.y(i)]);
                let (ti, tj) = tg
                    .cell_of(x, y)
                    .expect("the turned cell is on the turned grid");
                if mask.get(k, i, j) != turned.get(orientation(s, k), ti, tj) {
                    wrong += 1;
                }
            }
        }
    }
    wrong
}

fn single_leaf_programs(scene: &Scene) -> Vec<Program> {
    let refs = (0..scene.walls().len())
        .map(Reference::Wall)
        .chain((0..scene.objects.len()).map(Reference::Object));
    refs.flat_map(|r| {
        ConstraintKind::ALL.into_iter().flat_map(move |kind| {
            Direction::SIDES
                .into_iter()
                .chain([Direction::Null])
                .map(move |d| Constraint::new(kind, r, d))
        })
    })
    .filter(|c| c.kind.allows(c.direction))
    .map(Program::Leaf)
    .collect()
}

#[test]
fn programs_mean_the_same_in_turned_and_mirrored_rooms() {
    let scene = bedroom();
    let query = [0.47, 0.41];
    let ctx = context(&scene, query);
    let mut programs: Vec<Program> = single_leaf_programs(&scene)
        .into_iter()
        .filter(|p| ctx.check(p).is_ok())
        .collect();
    assert!(programs.len() > 40, "{} programs", programs.len());
    programs.push(
        placer_dsl::parse_program(
            "or(and(attach(obj0,left),face(obj0,null)),and(attach(wall1,up),reachable_by_arm(obj0,right)))",
        )
        .unwrap(),
    );
    let mut nonempty = 0;
    for index in 1..8 {
        let s = Symmetry::from_index(index);
        let turned = transformed_scene(&scene, s);
        let tctx = context(&turned, query);
        for p in &programs {
            let mask = ctx.execute(p).unwrap();
            let image = program_image(p, &scene, &turned, s);
            let tmask = tctx.execute(&image).unwrap();
            nonempty += usize::from(mask.count() > 0);
            assert_eq!(
                mismatches(&mask, &ctx, &tmask, &tctx, s),
                0,
                "{p} under {s:?} (as {image})"
            );
        }
    }
    assert!(nonempty > 7 * 20, "only {nonempty} non-empty masks");
}

#[test]
fn token_transform_is_the_encoding_of_the_turned_scene() {
    let scene = bedroom();
    let vocab = Vocabulary::new(CategoryTable::embedded());
    let query = Query {
        category: "nightstand".into(),
        size: [0.47, 0.41],
        holds_humans: None,
    };
    let at = Placement {
        position: [0.2, 1.7],
        heading: 90.0,
    };
    let program = placer_dsl::parse_program("and(attach(obj0,left),attach(wall5,up))").unwrap();
    let target: ProgramTarget = program_target(&program, &scene, &vocab.grammar);
    for index in 0..8 {
        let s = Symmetry::from_index(index);
        let turned = transformed_scene(&scene, s);
        let t_at = Placement {
            position: point(s, at.position),
            heading: heading(s, at.heading),
        };
        for placed in [false, true] {
            let input =
                scene_input(&scene, &vocab, &query, placed.then_some(at)).transformed(s, placed);
            let expected = scene_input(&turned, &vocab, &query, placed.then_some(t_at));
            assert_eq!(input.tokens.len(), expected.tokens.len());
            assert_eq!(input.query, expected.query);
            // Tokens match one to one up to the walls' renumbering.
            for (i, t) in input.tokens.iter().enumerate() {
                let e = if i < scene.walls().len() {
                    &expected.tokens[wall_image(&scene, &turned, s, i)]
                } else {
                    &expected.tokens[i]
                };
                assert_eq!(
                    (t.category, t.size, t.holds_humans),
                    (e.category, e.size, e.holds_humans)
                );
                for a in 0..2 {
                    assert!(
                        (t.position[a] - e.position[a]).abs() < 1e-5,
                        "{s:?} token {i}"
                    );
                }
                let dh = t.heading_rad - e.heading_rad;
                assert!(
                    dh.sin().abs() < 1e-5 && dh.cos() > 0.0,
                    "{s:?} token {i}: {dh}"
                );
            }
        }
        // The target: same structure, sides swapped by a mirror, walls renumbered.
        let expected = program_target(
            &program_image(&program, &scene, &turned, s),
            &turned,
            &vocab.grammar,
        );
        let got = if s.mirror {
            target.mirrored(&vocab.grammar)
        } else {
            target.clone()
        };
        assert_eq!(got.structure, expected.structure);
        for (g, e) in got.leaves.iter().zip(&expected.leaves) {
            assert_eq!((g.kind, g.direction), (e.kind, e.direction), "{s:?}");
            let reference = if g.reference < scene.walls().len() {
                wall_image(&scene, &turned, s, g.reference)
            } else {
                g.reference
            };
            assert_eq!(reference, e.reference, "{s:?}");
        }
    }
}
