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
    let candidates = split_candidates(&mut ex, &proposals, &config, Origin::Proposed);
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
        assert!(
            p.leaves()
                .iter()
                .any(|c| c.reference != placer_dsl::Reference::Wall(2))
        );
    }
    let none = SearchConfig::default();
    assert!(substitute(&proposals, &scene, &mut rng, &none).is_empty());
}
