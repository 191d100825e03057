//! Templates read, bound and joined on a small bedroom.

use super::*;
use placer_dsl::ValidityConfig;
use placer_scene::{Query, parse_scene};

/// A 4 m x 3.5 m bedroom with a door and a double bed against the north
/// wall, for a nightstand.
fn bedroom() -> (Scene, ExecContext) {
    let scene = parse_scene(
        r#"{"floor":[[0,0],[4,0],[4,3.5],[0,3.5]],"objects":[
            {"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0},
            {"category":"double_bed","size":[1.6,2.0],"position":[2.0,2.5],"heading":180}]}"#,
        "t",
    )
    .unwrap();
    let ctx = nightstand_in(&scene);
    (scene, ctx)
}

/// The executor context of a nightstand in `scene`.
fn nightstand_in(scene: &Scene) -> ExecContext {
    ExecContext::new(
        scene,
        &CategoryTable::embedded(),
        &Query::new("nightstand", [0.45, 0.4]),
        0.05,
        ValidityConfig::default(),
    )
    .unwrap()
}

fn file(join: &str, templates: &str) -> String {
    format!(
        r#"{{"format":"placer-templates/1","categories":{{"nightstand":{{"join":"{join}","templates":[{templates}]}}}}}}"#
    )
}

const BED_SIDES: &str = r#"{"program":"and(and(attach({0},up),attach({1},left)),align({1}))","kinds":["wall","double_bed"],"pieces":9},
    {"program":"and(and(attach({0},up),attach({1},right)),align({1}))","kinds":["wall","double_bed"],"pieces":8}"#;

#[test]
fn a_template_binds_every_wall_and_object_of_its_kinds() {
    let (scene, ctx) = bedroom();
    let t = Templates::parse(&file("instead", BED_SIDES), &CategoryTable::embedded()).unwrap();
    let p = t.join("nightstand", &scene, &ctx, None).unwrap();
    // Two templates, four walls, one bed: eight bindings, of which only
    // the wall behind the bed holds cells; the others are left out.
    assert_eq!(p.num_leaves(), 6, "{p}");
    let by_hand = parse_program(
        "or(and(and(attach(wall2,up),attach(obj1,left)),align(obj1)),and(and(attach(wall2,up),attach(obj1,right)),align(obj1)))",
    )
    .unwrap();
    let (m, expected) = (ctx.execute(&p).unwrap(), ctx.execute(&by_hand).unwrap());
    assert!(m.count() > 0);
    assert_eq!(m, expected, "only the wall behind the bed holds its sides");
    // No bed in the room: nothing binds, the model's answer stands.
    let alone = Program::leaf(
        placer_dsl::ConstraintKind::Attach,
        Reference::Wall(0),
        placer_dsl::Direction::Up,
    );
    let empty = parse_scene(
        r#"{"floor":[[0,0],[4,0],[4,3.5],[0,3.5]],"objects":[]}"#,
        "e",
    )
    .unwrap();
    assert_eq!(
        t.join("nightstand", &empty, &ctx, Some(alone.clone())),
        Some(alone.clone())
    );
    // Another category: unchanged.
    assert_eq!(
        t.join("desk", &scene, &ctx, Some(alone.clone())),
        Some(alone)
    );
}

#[test]
fn two_variables_of_one_kind_take_two_entities() {
    let (scene, ctx) = bedroom();
    let two_walls =
        r#"{"program":"and(attach({0},up),attach({1},up))","kinds":["wall","wall"],"pieces":3}"#;
    let t = Templates::parse(&file("instead", two_walls), &CategoryTable::embedded()).unwrap();
    let p = t.join("nightstand", &scene, &ctx, None).unwrap();
    // Pairs of distinct walls that meet in a free corner (the door takes
    // the fourth), each once: (wall1, wall0) binds the term of (wall0,
    // wall1), so 3 of the 4 x 3 bindings are left.
    assert_eq!(p.num_leaves(), 6, "{p}");
    // Where no binding holds a cell, the answer is one of them: empty, not
    // the model's.
    let apart = r#"{"program":"and(attach({0},left),attach({0},right))","kinds":["double_bed"],"pieces":1}"#;
    let t = Templates::parse(&file("instead", apart), &CategoryTable::embedded()).unwrap();
    let model = parse_program("attach(wall2,up)").unwrap();
    let p = t.join("nightstand", &scene, &ctx, Some(model)).unwrap();
    assert!(ctx.execute(&p).unwrap().is_empty(), "{p}");
}

/// A template's `gap` band survives binding: bound to every wall, the
/// nightstand's "back to a wall, 1.0-1.5 m off it" is the same mask as
/// the four terms written out.
#[test]
fn a_band_of_gaps_binds_as_written() {
    let (scene, ctx) = bedroom();
    let band = r#"{"program":"and(gap({0},1.00,1.50),align({0}))","kinds":["wall"],"pieces":4}"#;
    let t = Templates::parse(&file("instead", band), &CategoryTable::embedded()).unwrap();
    let p = t.join("nightstand", &scene, &ctx, None).unwrap();
    let by_hand = (0..4)
        .map(|w| format!("and(gap(wall{w},1.00,1.50),align(wall{w}))"))
        .reduce(|a, b| format!("or({a},{b})"))
        .unwrap();
    let expected = ctx.execute(&parse_program(&by_hand).unwrap()).unwrap();
    assert!(expected.count() > 0);
    assert_eq!(ctx.execute(&p).unwrap(), expected, "{p}");
    assert!(p.to_string().contains("gap(wall0,1.00,1.50)"), "{p}");
}

#[test]
fn the_join_is_the_masks_and_or_or() {
    let (scene, ctx) = bedroom();
    let table = CategoryTable::embedded();
    let model = parse_program("attach(wall2,up)").unwrap();
    let wall = ctx.execute(&model).unwrap();
    let instead = Templates::parse(&file("instead", BED_SIDES), &table).unwrap();
    let sides = ctx
        .execute(
            &instead
                .join("nightstand", &scene, &ctx, Some(model.clone()))
                .unwrap(),
        )
        .unwrap();
    let (mut both, mut either) = (wall.clone(), wall.clone());
    both.and_assign(&sides);
    either.or_assign(&sides);
    assert!(both.count() > 0 && both != either);
    for (join, expected) in [
        ("both", both),
        ("either", either),
        ("instead", sides.clone()),
    ] {
        let t = Templates::parse(&file(join, BED_SIDES), &table).unwrap();
        let p = t
            .join("nightstand", &scene, &ctx, Some(model.clone()))
            .unwrap();
        assert_eq!(ctx.execute(&p).unwrap(), expected, "{join}");
    }
}

#[test]
fn only_templates_in_place_of_the_answer_or_anded_with_it_bound_a_region() {
    let (scene, ctx) = bedroom();
    let table = CategoryTable::embedded();
    let instead = Templates::parse(&file("instead", BED_SIDES), &table).unwrap();
    let sides = ctx
        .execute(&instead.join("nightstand", &scene, &ctx, None).unwrap())
        .unwrap();
    for join in ["instead", "both"] {
        let t = Templates::parse(&file(join, BED_SIDES), &table).unwrap();
        let region = t.bound_region("nightstand", &scene, &ctx).unwrap();
        assert_eq!(ctx.execute(&region).unwrap(), sides, "{join}");
        assert!(
            t.bound_region("desk", &scene, &ctx).is_none(),
            "no templates"
        );
    }
    let either = Templates::parse(&file("either", BED_SIDES), &table).unwrap();
    assert!(either.bound_region("nightstand", &scene, &ctx).is_none());
}

#[test]
fn bound_terms_stop_at_the_leaf_cap() {
    let (scene, ctx) = bedroom();
    // One template of 200 leaves (an and-chain on one wall): two bindings fit.
    fn balanced(n: usize) -> String {
        match n {
            1 => "attach({0},up)".to_string(),
            _ => format!("and({},{})", balanced(n / 2), balanced(n - n / 2)),
        }
    }
    let entry = format!(
        r#"{{"program":"{}","kinds":["wall"],"pieces":1}}"#,
        balanced(200)
    );
    let t = Templates::parse(&file("instead", &entry), &CategoryTable::embedded()).unwrap();
    let p = t.join("nightstand", &scene, &ctx, None).unwrap();
    assert_eq!(p.num_leaves(), 400);
    assert!(p.num_leaves() <= MAX_BOUND_LEAVES);
}

#[test]
fn a_term_is_bound_once_and_many_terms_nest_balanced() {
    let (scene, ctx) = bedroom();
    // A term bound before is not bound again, by another template either.
    let one = r#"{"program":"attach({0},up)","kinds":["wall"],"pieces":1}"#;
    let t = Templates::parse(
        &file("instead", &[one; 3].join(",")),
        &CategoryTable::embedded(),
    )
    .unwrap();
    assert_eq!(
        t.join("nightstand", &scene, &ctx, None)
            .unwrap()
            .num_leaves(),
        4
    );
    // Many terms are or-ed as a balanced tree: in a staircase room of 81
    // walls, the printed answer parses.
    let mut floor = vec![[0.0, 0.0]];
    for i in (1..=40).rev() {
        let (x, y) = (i as f64 * 0.6, (40 - i) as f64 * 0.6);
        floor.extend([[x, y], [x, y + 0.6]]);
    }
    let floor: Vec<String> = floor
        .iter()
        .map(|[x, y]| format!("[{x:.1},{y:.1}]"))
        .collect();
    let stairs = parse_scene(
        &format!(r#"{{"floor":[{}],"objects":[]}}"#, floor.join(",")),
        "stairs",
    )
    .unwrap();
    let t = Templates::parse(&file("instead", one), &CategoryTable::embedded()).unwrap();
    let p = t
        .join("nightstand", &stairs, &nightstand_in(&stairs), None)
        .unwrap();
    assert!(p.num_leaves() > 64, "{p}");
    assert_eq!(parse_program(&p.to_string()).unwrap(), p);
}

#[test]
fn a_templates_file_names_its_format_categories_kinds_and_variables() {
    let table = CategoryTable::embedded();
    let one = r#"{"program":"attach({0},up)","kinds":["wall"],"pieces":1}"#;
    assert!(Templates::parse(&file("both", one), &table).is_ok());
    for (text, needle) in [
        (file("both", one).replace("/1", "/2"), "format"),
        (
            file("both", one).replace("nightstand", "spaceship"),
            "unknown category",
        ),
        (
            file("both", one).replace(r#"["wall"]"#, r#"["moon"]"#),
            "unknown kind",
        ),
        (file("both", one).replace("{0}", "{1}"), "past its 1 kinds"),
        (
            file("both", one).replace("{0}", "wall0"),
            "names a wall or an object",
        ),
        (
            file("both", one).replace("{0}", "obj1"),
            "names a wall or an object",
        ),
        (
            file("both", one).replace(r#"["wall"]"#, r#"["wall","wall"]"#),
            "does not use variable 1",
        ),
        (file("both", one).replace("attach", "hug"), "template 0"),
        (file("sometimes", one), "unknown variant"),
        ("[".to_string(), "templates.json"),
    ] {
        let e = Templates::parse(&text, &table).unwrap_err().to_string();
        assert!(e.contains(needle), "{text}: {e}");
        assert!(e.starts_with("templates.json"), "{e}");
    }
}

#[test]
fn a_room_of_many_walls_visits_a_bounded_number_of_bindings() {
    // A 240-gon: a template of three wall variables has 240 x 239 x 238
    // bindings; none passes the check (no wall holds humans).
    let floor: Vec<String> = (0..240)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 240.0;
            format!("[{:.4},{:.4}]", 4.0 * a.cos(), 4.0 * a.sin())
        })
        .collect();
    let scene = parse_scene(
        &format!(r#"{{"floor":[{}],"objects":[]}}"#, floor.join(",")),
        "round",
    )
    .unwrap();
    let ctx = nightstand_in(&scene);
    let never = r#"{"program":"and(and(reachable_by_arm({0},up),attach({1},up)),attach({2},up))","kinds":["wall","wall","wall"],"pieces":1}"#;
    let t = Templates::parse(&file("both", never), &CategoryTable::embedded()).unwrap();
    let model = parse_program("attach(wall0,up)").unwrap();
    let start = std::time::Instant::now();
    assert_eq!(
        t.join("nightstand", &scene, &ctx, Some(model.clone())),
        Some(model)
    );
    assert!(start.elapsed().as_secs_f64() < 5.0, "{:?}", start.elapsed());
    let mut visited = 0;
    let walls: Vec<Reference> = (0..240).map(Reference::Wall).collect();
    each_binding(&[walls.clone(), walls.clone(), walls], |_| {
        visited += 1;
        true
    });
    // Those that name a wall twice are visited but not handed on.
    assert!(visited < MAX_BINDINGS_VISITED && visited > MAX_BINDINGS_VISITED / 2);
}

#[test]
fn with_specific_a_binding_gives_way_to_a_narrower_one_the_room_meets() {
    let (scene, ctx) = bedroom();
    let side = r#"{"program":"attach({0},left)","kinds":["double_bed"],"pieces":9},
        {"program":"and(attach({0},up),attach({1},left))","kinds":["wall","double_bed"],"pieces":8}"#;
    let specific = file("instead", side).replace(
        r#""join":"instead","#,
        r#""join":"instead","specific":true,"#,
    );
    let table = CategoryTable::embedded();
    let answer = |text: &str| {
        let t = Templates::parse(text, &table).unwrap();
        t.join("nightstand", &scene, &ctx, None)
            .unwrap()
            .to_string()
    };
    // The bed stands against the north wall (wall2): "at its left and
    // against that wall" narrows "at its left".
    assert_eq!(
        answer(&file("instead", side)),
        "or(attach(obj1,left),and(attach(wall2,up),attach(obj1,left)))"
    );
    assert_eq!(answer(&specific), "and(attach(wall2,up),attach(obj1,left))");
    // Where the narrower binding holds no cell, the wider one stays.
    let free = parse_scene(
        r#"{"floor":[[0,0],[4,0],[4,3.5],[0,3.5]],"objects":[
            {"category":"double_bed","size":[1.6,2.0],"position":[2.0,1.75],"heading":180}]}"#,
        "t",
    )
    .unwrap();
    let ctx = nightstand_in(&free);
    let t = Templates::parse(&specific, &table).unwrap();
    assert_eq!(
        t.join("nightstand", &free, &ctx, None).unwrap().to_string(),
        "attach(obj0,left)"
    );
}
