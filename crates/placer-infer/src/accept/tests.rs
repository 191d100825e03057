//! The accept rule and both combinations, on a small room: what a
//! candidate of each origin is judged on, the thresholds, and which
//! candidates end in the program.

use super::*;
use crate::search::tests::room;
use crate::search::{modes, split_candidates};
use placer_dsl::parse_program;

/// The east end of the north wall, facing south: where the wardrobe of
/// these tests stood.
const ORIGINAL: Placement = Placement {
    position: [3.2, 2.69],
    heading: 180.0,
};

/// A candidate of `origin` whose mask is rows `rows`, columns `cols` of
/// orientation `k` on the room's grid (the program only names it).
fn block(
    ctx: &ExecContext,
    program: &str,
    k: usize,
    rows: (usize, usize),
    cols: (usize, usize),
    origin: Origin,
) -> Candidate {
    let g = ctx.grid();
    let mut mask = Mask::empty(g.width, g.height);
    mask.fill_rect(k, rows.0, rows.1, cols.0, cols.1);
    Candidate {
        program: parse_program(program).unwrap(),
        orientation: k,
        cells: mask.count(),
        mask,
        origin,
    }
}

fn rule() -> AcceptRule {
    SearchConfig::default().accept
}

/// A carried mode (rows 40..=59, columns 0..=39 of orientation 2) and a
/// proposal growing it to column 79: it adds 20 rows of 40 cells.
fn base_and_growth(ctx: &ExecContext) -> (Candidate, Candidate) {
    let base = block(
        ctx,
        "attach(wall2,up)",
        2,
        (40, 59),
        (0, 39),
        Origin::Carried,
    );
    let grows = block(
        ctx,
        "attach(wall1,up)",
        2,
        (40, 59),
        (0, 79),
        Origin::Proposed,
    );
    (base, grows)
}

#[test]
fn a_proposal_is_judged_on_what_it_adds_to_the_mode_of_its_orientation() {
    let (_, ctx) = room();
    let (base, grows) = base_and_growth(&ctx);
    let judged = rule().judged_cells(&grows, &[&base]);
    assert_eq!(judged.count(), 20 * 40);
    assert!(judged.cells().all(|(k, i, j)| k == 2 && i >= 40 && j >= 40));
    // A mode of another orientation is not the one it grows.
    let other = block(
        &ctx,
        "attach(wall0,up)",
        0,
        (40, 59),
        (0, 79),
        Origin::Carried,
    );
    assert_eq!(rule().judged_cells(&grows, &[&other]), grows.mask);
    assert_eq!(rule().judged_cells(&grows, &[&other, &base]), judged);
    // One that adds nothing is judged on its whole mask, as is any with
    // the rule judging whole masks.
    let inside = block(
        &ctx,
        "attach(wall3,up)",
        2,
        (45, 50),
        (5, 10),
        Origin::Proposed,
    );
    assert_eq!(rule().judged_cells(&inside, &[&base]), inside.mask);
    let whole = AcceptRule {
        added_area_only: false,
        ..rule()
    };
    assert_eq!(whole.judged_cells(&grows, &[&base]), grows.mask);
    // The placements drawn for it lie in what it adds.
    let drawn = rule().placements(&grows, &[&base], &mut Rng::new(3));
    assert_eq!(drawn.len(), rule().samples);
    assert!(drawn.iter().all(|&(k, i, j)| judged.get(k, i, j)));
}

#[test]
fn each_origin_is_accepted_by_its_own_rule() {
    let (_, ctx) = room();
    let of = |origin| block(&ctx, "attach(wall2,up)", 2, (40, 59), (0, 39), origin);
    let (carried, greedy, proposed) = (
        of(Origin::Carried),
        of(Origin::Greedy),
        of(Origin::Proposed),
    );
    let plain = rule();
    let t = plain.threshold;
    let below = t - 1e-3;
    // At the threshold a candidate is kept, below it not; carried modes
    // always are.
    assert!(plain.accepts(&proposed, t, None) && !plain.accepts(&proposed, below, None));
    assert!(plain.accepts(&greedy, t, None) && !plain.accepts(&greedy, below, None));
    assert!(plain.accepts(&carried, 0.0, None));
    // A substitution answers to its own threshold where one is set.
    let substituted = of(Origin::Substituted);
    assert!(plain.accepts(&substituted, t, None) && !plain.accepts(&substituted, below, None));
    let strict = AcceptRule {
        substituted_threshold: Some(t + 0.1),
        ..plain
    };
    assert!(
        !strict.accepts(&substituted, t + 0.09, None)
            && strict.accepts(&substituted, t + 0.1, None)
    );
    assert!(strict.accepts(&proposed, t, None));
    // A proposal in an orientation with no carried mode (no base score)
    // answers to the new-orientation threshold; one growing a mode, and a
    // greedy mode, to their own.
    let new = AcceptRule {
        new_orientation_threshold: Some(t + 0.2),
        ..strict
    };
    for c in [&proposed, &substituted] {
        assert!(!new.accepts(c, t + 0.19, None) && new.accepts(c, t + 0.2, None));
    }
    assert!(new.accepts(&proposed, t, Some(1.0)));
    assert!(
        !new.accepts(&substituted, t, Some(1.0)) && new.accepts(&substituted, t + 0.1, Some(1.0))
    );
    assert!(new.accepts(&greedy, t, None));
    // Carried modes are drawn from only when the relative margin needs
    // their score; greedy modes always, on their whole mask.
    assert!(plain.placements(&carried, &[], &mut Rng::new(1)).is_empty());
    let drawn = plain.placements(&greedy, &[&carried], &mut Rng::new(1));
    assert_eq!(drawn.len(), plain.samples);
    assert!(drawn.iter().all(|&(k, i, j)| greedy.mask.get(k, i, j)));
    // With a margin a proposal must also come within it of its base; a
    // greedy mode grows nothing and answers to the threshold alone.
    let relative = AcceptRule {
        relative_margin: Some(0.25),
        ..plain
    };
    assert!(relative.accepts(&proposed, 0.75, Some(1.0)));
    assert!(!relative.accepts(&proposed, 0.74, Some(1.0)));
    assert!(relative.accepts(&proposed, 0.74, None));
    assert!(!relative.accepts(&proposed, below, None));
    assert!(relative.accepts(&greedy, 0.74, Some(1.0)));
    assert!(relative.accepts(&carried, 0.0, Some(1.0)));
    assert_eq!(
        relative.placements(&carried, &[], &mut Rng::new(1)).len(),
        plain.samples
    );
}

#[test]
fn combine_holds_the_original_and_keeps_the_largest_mode_elsewhere() {
    let (_, ctx) = room();
    let config = SearchConfig::default();
    let p = Origin::Proposed;
    // Orientation 2 (the original's): a small mode around it and a larger
    // one away from it; orientation 0: two sizes; orientation 1: one.
    let holds = block(&ctx, "attach(wall1,up)", 2, (50, 55), (60, 70), p);
    let away = block(&ctx, "attach(wall2,up)", 2, (0, 30), (0, 40), p);
    let small0 = block(&ctx, "attach(wall0,up)", 0, (0, 10), (0, 10), p);
    let large0 = block(
        &ctx,
        "and(attach(wall0,up),align(wall0))",
        0,
        (0, 20),
        (0, 20),
        p,
    );
    let one1 = block(&ctx, "attach(wall3,up)", 1, (0, 4), (0, 4), p);
    let current = parse_program("attach(wall1,up)").unwrap();
    let all = [&holds, &away, &small0, &large0, &one1];
    let combined =
        |config: &SearchConfig| combine(&current, &all, ORIGINAL, &ctx, config).to_string();
    assert_eq!(
        combined(&config),
        "or(or(attach(wall1,up),and(attach(wall0,up),align(wall0))),attach(wall3,up))"
    );
    // Past `max_leaves` a mode that does not fit is left out.
    assert_eq!(
        combined(&SearchConfig {
            max_leaves: 3,
            ..config
        }),
        "or(attach(wall1,up),and(attach(wall0,up),align(wall0)))"
    );
    assert_eq!(
        combined(&SearchConfig {
            max_leaves: 2,
            ..config
        }),
        "or(attach(wall1,up),attach(wall3,up))"
    );
}

#[test]
fn combine_falls_back_to_the_current_mode_that_holds_the_original() {
    let (_, ctx) = room();
    let end = "and(and(attach(wall2,up),align(wall2)),attach(wall1,up))";
    let current = parse_program(&format!("or(and(attach(wall0,up),align(wall0)),{end})")).unwrap();
    let away = block(
        &ctx,
        "attach(wall2,up)",
        2,
        (0, 30),
        (0, 40),
        Origin::Proposed,
    );
    let combined = combine(&current, &[&away], ORIGINAL, &ctx, &SearchConfig::default());
    assert_eq!(combined.to_string(), end);
}

#[test]
fn the_fallback_is_never_a_child_of_an_and() {
    let (_, ctx) = room();
    // Against the north wall, facing south or north: no or-part of it has
    // one orientation. Its `align(wall2)` leaf alone holds the original,
    // and the whole room facing south.
    let current = parse_program("and(attach(wall2,up),or(align(wall2),align(wall0)))").unwrap();
    let mut ex = ctx.executor();
    let whole = ex.run(&current);
    let combined = combine(&current, &[], ORIGINAL, &ctx, &SearchConfig::default());
    let mut outside = ex.run(&combined);
    outside.and_not_assign(&whole);
    assert!(
        outside.is_empty(),
        "{combined} holds cells {current} does not"
    );
    assert_eq!(combined, current);
}

#[test]
fn a_multi_orientation_current_part_is_kept_alone_and_modes_are_not_repeated() {
    let (_, ctx) = room();
    // The north-east corner in any orientation (attach leaves do not fix
    // one) holds the original; the south wall is a mode of its own.
    let corner = "and(attach(wall2,up),attach(wall1,up))";
    let south = "and(attach(wall0,up),align(wall0))";
    let current = parse_program(&format!("or({corner},{south})")).unwrap();
    let mut ex = ctx.executor();
    assert!(ex.run(&parse_program(corner).unwrap()).orientations().len() > 1);
    let carried = modes(&mut ex, &current, Origin::Carried);
    assert!(carried.iter().any(|c| c.program.to_string() == south));
    // A proposal inside the corner, in another orientation than the
    // original's: it adds nothing.
    let inside = split_candidates(
        &mut ex,
        &[parse_program(&format!("and({corner},align(wall1))")).unwrap()],
        &SearchConfig::default(),
        Origin::Proposed,
        None,
    );
    assert_eq!(inside.len(), 1);
    assert_ne!(inside[0].orientation, ORIGINAL.orientation());
    let accepted: Vec<&Candidate> = carried.iter().chain(&inside).collect();
    let combined = combine(
        &current,
        &accepted,
        ORIGINAL,
        &ctx,
        &SearchConfig::default(),
    );
    assert_eq!(combined.to_string(), format!("or({corner},{south})"));
    assert_eq!(ex.run(&combined), ex.run(&current));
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
    let candidates = split_candidates(
        &mut ex,
        &ends,
        &SearchConfig::default(),
        Origin::Proposed,
        None,
    );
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
    let mut candidates = split_candidates(
        &mut ex,
        &[wall],
        &SearchConfig::default(),
        Origin::Proposed,
        None,
    );
    candidates.extend(modes(&mut ex, &end, Origin::Carried));
    assert_eq!(candidates.len(), 2);
    assert!(candidates[0].cells > candidates[1].cells && candidates[1].origin == Origin::Carried);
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

fn candidate(program: &str, orientation: usize, cells: usize, origin: Origin) -> Candidate {
    Candidate {
        program: parse_program(program).unwrap(),
        orientation,
        mask: Mask::empty(4, 4),
        cells,
        origin,
    }
}

fn chosen(candidates: &[Candidate], scores: &[f32]) -> Option<String> {
    let rule = AcceptRule {
        samples: 8,
        threshold: 0.5,
        added_area_only: true,
        relative_margin: None,
        substituted_threshold: None,
        new_orientation_threshold: None,
    };
    choose(candidates, scores, &rule, 8).map(|p| p.to_string())
}

#[test]
fn accepted_greedy_modes_stay_and_rejected_ones_give_way() {
    let (g, p) = (Origin::Greedy, Origin::Proposed);
    let c = [
        candidate("attach(wall0,up)", 0, 10, g),
        candidate("attach(wall1,up)", 1, 30, g),
        candidate("and(attach(wall1,up),align(wall1))", 1, 5, p),
        candidate("and(attach(wall1,up),face(wall3))", 1, 8, p),
        candidate("attach(wall2,up)", 2, 50, p),
    ];
    // Greedy 0 accepted; greedy 1 rejected, replaced by its best
    // accepted candidate (not the largest); orientation 2 added.
    assert_eq!(
        chosen(&c, &[0.9, 0.2, 0.8, 0.6, 0.7]).as_deref(),
        Some("or(or(attach(wall2,up),attach(wall0,up)),and(attach(wall1,up),align(wall1)))")
    );
    // An accepted greedy mode is kept even when a candidate scores higher.
    assert_eq!(
        chosen(&c, &[0.9, 0.6, 0.95, 0.1, 0.1]).as_deref(),
        Some("or(attach(wall1,up),attach(wall0,up))")
    );
    // At the threshold a candidate is accepted; nothing accepted: nothing.
    assert_eq!(
        chosen(&c, &[0.1, 0.1, 0.1, 0.1, 0.5]).as_deref(),
        Some("attach(wall2,up)")
    );
    assert_eq!(chosen(&c, &[0.1; 5]), None);
}

#[test]
fn a_proposal_held_to_a_region_passes_at_exactly_its_share_and_a_carried_mode_is_not_held() {
    let (_, ctx) = room();
    let g = ctx.grid();
    let (base, grows) = base_and_growth(&ctx);
    let mut region = Mask::empty(g.width, g.height);
    // 32 of the 40 added columns (0.8 of the judged cells), the base's
    // cells besides, which do not count.
    region.fill_rect(2, 40, 59, 0, 71);
    let r = rule();
    assert!(
        r.lies_inside(&grows, &[&base], &region, 0.8),
        "exactly 0.8 passes"
    );
    assert!(!r.lies_inside(&grows, &[&base], &region, 0.81));
    // Judged on its whole mask without a base: 72 of 80 columns.
    assert!(r.lies_inside(&grows, &[], &region, 0.9) && !r.lies_inside(&grows, &[], &region, 0.91));
    let empty = Mask::empty(g.width, g.height);
    assert!(r.lies_inside(&base, &[], &empty, 1.0), "carried modes stay");
    assert!(!r.lies_inside(&grows, &[&base], &empty, 0.01));
}
