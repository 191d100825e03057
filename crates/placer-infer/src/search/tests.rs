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
    let (scene, ctx) = room();
    let config = SearchConfig::default();
    // A wardrobe against the north wall, facing south.
    let current =
        parse_program("and(and(attach(wall2,up),align(wall2)),attach(wall1,up))").unwrap();
    let sample = parse_program("and(attach(wall3,up),align(wall3))").unwrap();
    let mut rng = Rng::new(1);
    let proposals = propose(
        &current,
        std::slice::from_ref(&sample),
        &scene,
        &mut rng,
        &config,
    );
    assert!(proposals.contains(&current) && proposals.contains(&sample));
    assert!(proposals.len() > 2);
    let mut ex = ctx.executor();
    let candidates = split_candidates(&mut ex, &proposals, &config);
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
fn substitutions_add_proposals_and_none_change_nothing() {
    let (scene, _) = room();
    let current = parse_program("and(attach(wall2,up),align(wall2))").unwrap();
    let plain = SearchConfig::default();
    let proposals =
        |config: &SearchConfig| propose(&current, &[], &scene, &mut Rng::new(1), config);
    let before = proposals(&plain);
    let more = proposals(&SearchConfig {
        substitutions: 2,
        ..plain
    });
    assert_eq!(more[..before.len()], before[..]);
    assert!(more.len() > before.len());
    // Another wall is the only substitution a wall-only program has.
    assert!(more[before.len()..].iter().all(|p| {
        p.leaves()
            .iter()
            .any(|c| c.reference != placer_dsl::Reference::Wall(2))
    }));
}
