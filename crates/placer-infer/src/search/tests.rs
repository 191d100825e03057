//! The search's proposal and split on a small room, combined as training
//! combines (the accept rule's own tests: `accept/tests.rs`).

use super::*;
use crate::accept::combine;
use placer_data::mask_hits;
use placer_dsl::{ValidityConfig, parse_program};
use placer_scene::{CategoryTable, parse_scene};

/// A 4 m x 3 m room with a door, for a wardrobe.
pub(crate) fn room() -> (Scene, ExecContext) {
    let scene = parse_scene(
        r#"{"floor":[[0,0],[4,0],[4,3],[0,3]],"objects":[{"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0}]}"#,
        "t",
    )
    .unwrap();
    let ctx = ExecContext::new(
        &scene,
        &CategoryTable::embedded(),
        &placer_scene::Query::new("wardrobe", [1.4, 0.6]),
        0.05,
        ValidityConfig::default(),
    )
    .unwrap();
    (scene, ctx)
}

#[test]
fn relaxations_split_and_combine_into_more_modes() {
    let (_, ctx) = room();
    let config = SearchConfig::default();
    // A wardrobe against the north wall, facing south.
    let current =
        parse_program("and(and(attach(wall2,up),align(wall2)),attach(wall1,up))").unwrap();
    let sample = parse_program("and(attach(wall3,up),align(wall3))").unwrap();
    let mut rng = Rng::new(1);
    let proposals = propose(&current, std::slice::from_ref(&sample), &mut rng, &config);
    assert!(proposals.contains(&current) && proposals.contains(&sample));
    assert!(proposals.len() > 2);
    let mut ex = ctx.executor();
    let candidates = split_candidates(&mut ex, &proposals, &config, Origin::Proposed, None);
    assert!(
        candidates
            .iter()
            .all(|c| c.mask.orientations() == [c.orientation])
    );
    let original = Placement {
        position: [3.2, 2.69],
        heading: 180.0,
    };
    let refs: Vec<&Candidate> = candidates.iter().collect();
    let combined = combine(&current, &refs, original, &ctx, &config);
    let m = ctx.execute(&combined).unwrap();
    assert!(
        mask_hits(&m, ctx.grid(), original.position, 0.1, Some(2)),
        "{combined}"
    );
    assert!(m.orientations().len() >= 2, "{combined}");
    assert!(m.count() > ctx.execute(&current).unwrap().count());
    assert!(combined.num_leaves() <= config.max_leaves);
}

#[test]
fn substitutions_are_new_programs_of_other_walls() {
    let (scene, _) = room();
    let current = parse_program("and(attach(wall2,up),align(wall2))").unwrap();
    let config = SearchConfig {
        substitutions: 2,
        ..SearchConfig::default()
    };
    let mut rng = Rng::new(1);
    let proposals = propose(&current, &[], &mut rng, &config);
    let substituted = substitute(&proposals, &scene, &mut rng, &config);
    assert!(!substituted.is_empty());
    let mut seen = HashSet::new();
    for p in &substituted {
        assert!(!proposals.contains(p) && seen.insert(p), "{p}");
        // Another wall is the only substitution a wall-only program has.
        assert!(p.leaves().iter().any(|c| c.reference != Reference::Wall(2)));
    }
    let none = SearchConfig::default();
    assert!(substitute(&proposals, &scene, &mut rng, &none).is_empty());
}

#[test]
fn a_wall_in_every_orientation_is_sliced_per_orientation_only_when_asked() {
    let (_, ctx) = room();
    // The align of a back-to-the-wall program deleted: the north wall in
    // every orientation, no single-orientation subtree.
    let relaxed = parse_program("attach(wall2,up)").unwrap();
    let whole = ctx.execute(&relaxed).unwrap();
    assert!(whole.orientations().len() > 1);
    let mut ex = ctx.executor();
    let config = SearchConfig::default();
    let split = |ex: &mut Executor, slices| {
        split_candidates(
            ex,
            std::slice::from_ref(&relaxed),
            &config,
            Origin::Proposed,
            slices,
        )
    };
    assert!(split(&mut ex, None).is_empty());
    let slices = split(&mut ex, Some(&[]));
    let ks: Vec<usize> = slices.iter().map(|c| c.orientation).collect();
    assert_eq!(
        ks,
        whole.orientations(),
        "one slice per orientation the wall holds"
    );
    for c in &slices {
        // Each slice is the wall's cells of its orientation, as a program.
        assert_eq!(
            c.mask,
            whole.only_orientation(c.orientation),
            "{}",
            c.program
        );
        assert_eq!(ctx.execute(&c.program).unwrap(), c.mask);
    }
    // None longer than the generator writes.
    let short = SearchConfig {
        max_leaves: 1,
        ..config
    };
    let one_leaf = split_candidates(
        &mut ex,
        std::slice::from_ref(&relaxed),
        &short,
        Origin::Proposed,
        Some(&[]),
    );
    assert!(one_leaf.is_empty());
    // Not in an orientation the current program holds (facing south).
    let besides = split(&mut ex, Some(&[2]));
    assert_eq!(besides.len(), slices.len() - 1);
    assert!(besides.iter().all(|c| c.orientation != 2));
}

#[test]
fn a_program_ties_the_query_to_an_object_by_any_leaf_but_align() {
    let ties = |s: &str| ties_to_an_object(&parse_program(s).unwrap());
    assert!(ties("and(attach(wall0,up),attach(obj1,left))"));
    assert!(ties("or(attach(wall0,up),face(obj2))"));
    assert!(ties("reachable_by_arm(obj0,up)"));
    assert!(!ties("and(attach(wall0,up),align(obj1))"));
    assert!(!ties("and(attach(wall0,up),face(wall2))"));
    let objects = |s: &str| tied_objects(&parse_program(s).unwrap());
    assert_eq!(
        objects("or(and(attach(obj3,left),align(obj1)),face(obj2))"),
        [3, 2]
    );
}

#[test]
fn a_share_rule_needs_enough_pairs_and_enough_of_them() {
    let rule = ShareRule {
        min_share: 0.75,
        min_pairs: 4,
    };
    assert!(rule.holds(3, 4) && rule.holds(4, 4));
    assert!(!rule.holds(2, 4));
    assert!(!rule.holds(3, 3), "too few pairs");
    let any = ShareRule {
        min_share: 0.0,
        min_pairs: 0,
    };
    assert!(any.holds(0, 1) && !any.holds(0, 0));
}

#[test]
fn a_mode_holds_no_cell_its_program_does_not() {
    let (_, ctx) = room();
    // The second term asks for the north and the south wall at once: it
    // is empty, and its `align(wall1)` alone is the whole room turned
    // east. A mode taken from inside an `and` would carry that.
    let north = "and(attach(wall2,up),align(wall2))";
    let empty = "and(and(attach(wall0,up),attach(wall2,up)),align(wall1))";
    let west = "and(attach(wall3,up),align(wall3))";
    let program = parse_program(&format!("or(or({north},{empty}),{west})")).unwrap();
    let mut ex = ctx.executor();
    assert!(ex.run(&parse_program(empty).unwrap()).is_empty());
    let whole = ex.run(&program);
    let carried = modes(&mut ex, &program, Origin::Carried);
    let mut got: Vec<String> = carried.iter().map(|c| c.program.to_string()).collect();
    got.sort();
    assert_eq!(got, [west.to_string(), format!("or({north},{empty})")]);
    for c in &carried {
        let mut outside = c.mask.clone();
        outside.and_not_assign(&whole);
        assert!(
            outside.is_empty(),
            "{} holds cells its program does not",
            c.program
        );
    }
}
