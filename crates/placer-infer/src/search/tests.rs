//! The search's proposal, split, accept and combine rules on a small room.

use super::*;
use placer_dsl::{ValidityConfig, parse_program};
use placer_scene::{CategoryTable, parse_scene};

fn room() -> (placer_scene::Scene, ExecContext) {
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
fn several_modes_of_one_orientation_are_or_ed_when_asked() {
    let (_, ctx) = room();
    // The two ends of the north wall, facing the same way.
    let ends = [
        "and(and(attach(wall2,up),align(wall2)),attach(wall1,up))",
        "and(and(attach(wall2,up),align(wall2)),attach(wall3,up))",
    ]
    .map(|p| parse_program(p).unwrap());
    let mut ex = ctx.executor();
    let candidates = split_candidates(&mut ex, &ends, &SearchConfig::default());
    assert_eq!(candidates.len(), 2);
    assert_eq!(candidates[0].orientation, candidates[1].orientation);
    let refs: Vec<&Candidate> = candidates.iter().collect();
    let original = Placement {
        position: [3.2, 2.69],
        heading: 180.0,
    };
    let one = combine(&ends[0], &refs, original, &ctx, &SearchConfig::default());
    let two = combine(
        &ends[0],
        &refs,
        original,
        &ctx,
        &SearchConfig {
            modes_per_orientation: 2,
            ..SearchConfig::default()
        },
    );
    let (m1, m2) = (ctx.execute(&one).unwrap(), ctx.execute(&two).unwrap());
    assert_eq!(m1.count(), candidates[0].cells.max(candidates[1].cells));
    assert_eq!(
        m2.count(),
        candidates[0].cells + candidates[1].cells,
        "{two}"
    );
}

/// The wall's east end (the current mode) and the whole north wall, a
/// relaxation that swallows it.
fn end_and_wall(ctx: &ExecContext) -> (Program, Vec<Candidate>) {
    let end = parse_program("and(and(attach(wall2,up),align(wall2)),attach(wall1,up))").unwrap();
    let wall = parse_program("and(attach(wall2,up),align(wall2))").unwrap();
    let mut ex = ctx.executor();
    let mut candidates = split_candidates(&mut ex, &[wall], &SearchConfig::default());
    candidates.extend(carried_modes(&mut ex, &end));
    assert_eq!(candidates.len(), 2);
    assert!(candidates[0].cells > candidates[1].cells && candidates[1].carried);
    (end, candidates)
}

#[test]
fn a_relaxation_must_earn_its_added_cells() {
    let (_, ctx) = room();
    let (_, c) = end_and_wall(&ctx);
    let (wall, end) = (&c[0], &c[1]);
    let plain = SearchConfig::default().accept;
    // Judged on what it adds: the wall less the end.
    let judged = plain.judged_cells(wall, &[end]);
    assert_eq!(judged.count(), wall.cells - end.cells);
    assert!(!judged.cells().any(|(k, i, j)| end.mask.get(k, i, j)));
    // Without the mode it grows, on its whole mask.
    assert_eq!(plain.judged_cells(wall, &[]).count(), wall.cells);
    assert!(plain.accepts(wall, 0.7, Some(0.95)) && !plain.accepts(wall, 0.69, None));
    assert!(plain.accepts(end, 0.0, None), "carried modes stay");
    assert!(plain.placements(end, &[end], &mut Rng::new(1)).is_empty());
    let relative = AcceptRule {
        relative_margin: Some(0.0),
        ..plain
    };
    // Its new cells must look as real as the ones it extends.
    assert!(!relative.accepts(wall, 0.9, Some(0.95)));
    assert!(relative.accepts(wall, 0.95, Some(0.95)));
    assert!(relative.accepts(wall, 0.9, None));
    assert!(!relative.accepts(wall, 0.6, None));
    // So the carried mode is scored too.
    let drawn = relative.placements(end, &[end], &mut Rng::new(1));
    assert_eq!(drawn.len(), plain.samples);
    assert!(drawn.iter().all(|&(k, i, j)| end.mask.get(k, i, j)));
}

#[test]
fn least_relaxed_first_keeps_the_current_mode_and_adds_what_is_new() {
    let (_, ctx) = room();
    let (end, c) = end_and_wall(&ctx);
    let refs: Vec<&Candidate> = c.iter().collect();
    let original = Placement {
        position: [3.2, 2.69],
        heading: 180.0,
    };
    let cells = |p: &Program| ctx.execute(p).unwrap().count();
    let largest = combine(&end, &refs, original, &ctx, &SearchConfig::default());
    assert_eq!(cells(&largest), c[0].cells, "the wall wins: {largest}");
    let least = SearchConfig {
        least_relaxed_first: true,
        ..SearchConfig::default()
    };
    let kept = combine(&end, &refs, original, &ctx, &least);
    assert_eq!(kept, end, "the end stays");
    // With room for a second mode the wall comes in as one, behind it.
    let two = combine(
        &end,
        &refs,
        original,
        &ctx,
        &SearchConfig {
            modes_per_orientation: 2,
            ..least
        },
    );
    assert_eq!(cells(&two), c[0].cells, "{two}");
    assert!(two.to_string().starts_with(&format!("or({end}")), "{two}");
}
