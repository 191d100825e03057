//! Naive program extraction (the paper's appendix "Initial Program
//! Extraction"): every constraint that holds at the original placement,
//! and-ed together; when that mask misses the placement, the largest subtree
//! that holds it; then every constraint whose removal leaves the mask
//! unchanged is dropped.
//!
//! Choices the appendix leaves open, made here: doors are never references
//! (a swing clearance is not something furniture stands against); `align`
//! and `face` are considered for references the query touches (attach) or
//! reaches; `face` is also added for furniture at any distance when the two
//! face each other head-on (a sofa and its TV stand); a query touching
//! nothing faces the wall it looks at.
//!
//! In a grammar with the v2 leaves: `centred` on a reference the query
//! touches, reaches or faces; `near` a piece of furniture it does not
//! touch; and, for a query that touches nothing, `far` from every wall it
//! is far from (a dining table in the middle of the room). `far` from
//! furniture, or `near` a wall, would hold at almost every placement and
//! say little.

use placer_dsl::{
    Constraint, ConstraintKind, Direction, ExecContext, LeafGrammar, Mask, Program, Reference,
    ValidityConfig,
};
use placer_scene::{Grid, Placement, Scene};

#[derive(Clone, Copy, Debug)]
pub struct ExtractConfig {
    pub resolution: f64,
    pub validity: ValidityConfig,
    /// The mask "contains" a placement with a cell centre this close, in its orientation.
    pub hit_tolerance: f64,
    /// Scenes with two boxes penetrating deeper than this on both axes are skipped.
    pub major_collision: f64,
}

impl Default for ExtractConfig {
    fn default() -> Self {
        ExtractConfig {
            resolution: placer_scene::DEFAULT_RESOLUTION,
            validity: ValidityConfig::default(),
            hit_tolerance: 0.10,
            major_collision: 0.05,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Extraction {
    pub program: Program,
    pub mask: Mask,
    /// Whether the final mask holds the original placement (within the tolerance).
    pub contains_original: bool,
}

/// Whether some set cell of `mask` (orientation `k`, or any when `None`)
/// has its centre within `tolerance` of the placement.
pub fn mask_hits(
    mask: &Mask,
    grid: &Grid,
    position: [f64; 2],
    tolerance: f64,
    k: Option<usize>,
) -> bool {
    let r = grid.resolution;
    let j_lo = ((position[0] - tolerance - grid.xmin) / r - 0.5)
        .floor()
        .max(0.0) as usize;
    let i_lo = ((position[1] - tolerance - grid.ymin) / r - 0.5)
        .floor()
        .max(0.0) as usize;
    let j_hi = (((position[0] + tolerance - grid.xmin) / r - 0.5)
        .ceil()
        .max(0.0) as usize)
        .min(grid.width.saturating_sub(1));
    let i_hi = (((position[1] + tolerance - grid.ymin) / r - 0.5)
        .ceil()
        .max(0.0) as usize)
        .min(grid.height.saturating_sub(1));
    let ks: &[usize] = match k {
        Some(ref k) => std::slice::from_ref(k),
        None => &[0, 1, 2, 3],
    };
    for i in i_lo..=i_hi {
        for j in j_lo..=j_hi {
            let (dx, dy) = (grid.x(j) - position[0], grid.y(i) - position[1]);
            if (dx * dx + dy * dy).sqrt() <= tolerance && ks.iter().any(|&k| mask.get(k, i, j)) {
                return true;
            }
        }
    }
    false
}

/// Two objects of the scene penetrate deeper than `threshold` on both axes.
pub fn has_major_collision(scene: &Scene, threshold: f64) -> bool {
    let boxes: Vec<_> = scene.objects.iter().map(|o| o.snapped_box()).collect();
    (0..boxes.len()).any(|a| {
        (0..a).any(|b| {
            let (ox, oy) = boxes[a].overlap(&boxes[b]);
            ox > threshold && oy > threshold
        })
    })
}

fn holds(ctx: &ExecContext, c: &Constraint, k: usize, p: [f64; 2]) -> bool {
    ctx.constraint_holds_at(c, k, p[0], p[1])
}

/// Every constraint that applies at the placement, in a fixed order.
fn applicable_constraints(
    ctx: &ExecContext,
    scene: &Scene,
    original: Placement,
    grammar: &LeafGrammar,
) -> Vec<Constraint> {
    let k = original.orientation();
    let p = original.position;
    let speaks = |kind| grammar.kind_id(kind).is_some();
    let leaf = |kind, r| Constraint::new(kind, r, Direction::Null);
    let mut refs: Vec<Reference> = (0..ctx.num_walls()).map(Reference::Wall).collect();
    refs.extend(
        scene
            .objects
            .iter()
            .enumerate()
            .filter(|(_, o)| !o.is_door())
            .map(|(i, _)| Reference::Object(i)),
    );
    let mut out = Vec::new();
    for r in refs {
        let (_, kr) = ctx.reference_box(r).expect("reference from this scene");
        let mut near = false;
        for d in Direction::SIDES {
            let c = Constraint::new(ConstraintKind::Attach, r, d);
            if holds(ctx, &c, k, p) {
                out.push(c);
                near = true;
            }
        }
        if ctx.holds_humans(r) {
            for d in Direction::SIDES {
                let c = Constraint::new(ConstraintKind::ReachableByArm, r, d);
                if holds(ctx, &c, k, p) {
                    out.push(c);
                    near = true;
                }
            }
        }
        let face = leaf(ConstraintKind::Face, r);
        let mut related = near;
        if near {
            if kr == k {
                out.push(leaf(ConstraintKind::Align, r));
            } else if holds(ctx, &face, k, p) {
                out.push(face);
            }
        } else if matches!(r, Reference::Object(_)) && kr == (k + 2) % 4 && holds(ctx, &face, k, p)
        {
            out.push(face);
            related = true;
        }
        let centred = leaf(ConstraintKind::Centred, r);
        if related && speaks(ConstraintKind::Centred) && holds(ctx, &centred, k, p) {
            out.push(centred);
        }
        let close = leaf(ConstraintKind::Near, r);
        if !near
            && matches!(r, Reference::Object(_))
            && speaks(ConstraintKind::Near)
            && holds(ctx, &close, k, p)
        {
            out.push(close);
        }
    }
    let touches_nothing = !out.iter().any(|c| c.kind.takes_side());
    if touches_nothing && speaks(ConstraintKind::Far) {
        out.extend(
            (0..ctx.num_walls())
                .map(|w| leaf(ConstraintKind::Far, Reference::Wall(w)))
                .filter(|c| holds(ctx, c, k, p)),
        );
    }
    if out.is_empty() {
        out.extend(
            (0..ctx.num_walls())
                .map(|w| leaf(ConstraintKind::Face, Reference::Wall(w)))
                .filter(|c| holds(ctx, c, k, p))
                .take(1),
        );
    }
    out
}

/// The naive program of one placement in `grammar`'s leaves, or `None` when
/// no subtree holds it.
pub fn naive_program(
    ctx: &ExecContext,
    scene: &Scene,
    original: Placement,
    config: &ExtractConfig,
    grammar: &LeafGrammar,
) -> Option<Extraction> {
    let k = original.orientation();
    let grid = *ctx.grid();
    let hits = |m: &Mask| mask_hits(m, &grid, original.position, config.hit_tolerance, Some(k));
    let program = Program::all_of(
        applicable_constraints(ctx, scene, original, grammar)
            .into_iter()
            .map(Program::Leaf),
    )?;
    let mut executor = ctx.executor();
    let mut mask = executor.run(&program);
    let mut program = if hits(&mask) {
        program
    } else {
        let found = program.subtrees().into_iter().skip(1).find_map(|sub| {
            let m = executor.run(sub);
            hits(&m).then(|| (sub.clone(), m))
        })?;
        mask = found.1;
        found.0
    };
    let mut i = 0;
    while i < program.num_leaves() {
        match program.without_leaf(i) {
            Some(smaller) => {
                let m = executor.run(&smaller);
                if m == mask {
                    program = smaller;
                } else {
                    i += 1;
                }
            }
            None => i += 1,
        }
    }
    let contains_original = hits(&mask);
    Some(Extraction {
        program,
        mask,
        contains_original,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use placer_dsl::parse_program;
    use placer_scene::{CategoryTable, Query, parse_scene};

    #[test]
    fn nightstand_by_the_bed_gets_a_tight_program() {
        let scene = parse_scene(
            r#"{"floor":[[0,0],[4,0],[4,3],[0,3]],
            "objects":[{"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0},
                       {"category":"double_bed","size":[1.6,2.0],"position":[2.0,2.0],"heading":180}]}"#,
            "t",
        )
        .unwrap();
        let ctx = ExecContext::new(
            &scene,
            &CategoryTable::embedded(),
            &Query::new("nightstand", [0.5, 0.4]),
            0.05,
            ValidityConfig::default(),
        )
        .unwrap();
        // East of the bed (its left, as it faces south), back to the north wall.
        let original = Placement {
            position: [3.06, 2.79],
            heading: 180.0,
        };
        let e = naive_program(
            &ctx,
            &scene,
            original,
            &ExtractConfig::default(),
            &LeafGrammar::paper(),
        )
        .unwrap();
        assert!(e.contains_original);
        let leaves = e.program.leaves();
        assert!(
            leaves.contains(&Constraint::new(
                ConstraintKind::Attach,
                Reference::Object(1),
                Direction::Left
            )),
            "{}",
            e.program
        );
        assert!(
            e.mask.count() < 40,
            "{} cells: {}",
            e.mask.count(),
            e.program
        );
        // Pruned: removing any leaf changes the mask.
        for i in 0..e.program.num_leaves() {
            if let Some(p) = e.program.without_leaf(i) {
                assert_ne!(ctx.execute(&p).unwrap(), e.mask);
            }
        }
        let reparsed = parse_program(&e.program.to_string()).unwrap();
        assert_eq!(reparsed, e.program);
    }

    #[test]
    fn v2_programs_say_centred_and_far() {
        // A sofa against the south wall facing north; a TV stand against the
        // north wall, facing it, centred on it; a table in the middle.
        let scene = parse_scene(
            r#"{"floor":[[0,0],[5,0],[5,4],[0,4]],
            "objects":[{"category":"multi_seat_sofa","size":[2.0,0.9],"position":[2.5,0.45],"heading":0}]}"#,
            "t",
        )
        .unwrap();
        let table = CategoryTable::embedded();
        let leaves_of = |query: Query, original: Placement, grammar: &LeafGrammar| {
            let ctx =
                ExecContext::new(&scene, &table, &query, 0.05, ValidityConfig::default()).unwrap();
            let e =
                naive_program(&ctx, &scene, original, &ExtractConfig::default(), grammar).unwrap();
            assert!(e.contains_original, "{}", e.program);
            e.program
                .leaves()
                .into_iter()
                .map(|c| c.kind)
                .collect::<Vec<_>>()
        };
        let tv = (
            Query::new("tv_stand", [1.2, 0.4]),
            Placement {
                position: [2.5, 3.8],
                heading: 180.0,
            },
        );
        let v2 = LeafGrammar::v2();
        assert!(leaves_of(tv.0.clone(), tv.1, &v2).contains(&ConstraintKind::Centred));
        assert!(!leaves_of(tv.0, tv.1, &LeafGrammar::paper()).contains(&ConstraintKind::Centred));
        let middle = Placement {
            position: [2.5, 2.4],
            heading: 0.0,
        };
        let kinds = leaves_of(Query::new("coffee_table", [0.6, 0.6]), middle, &v2);
        assert!(kinds.contains(&ConstraintKind::Far), "{kinds:?}");
        assert!(!kinds.contains(&ConstraintKind::Attach), "{kinds:?}");
    }

    #[test]
    fn collisions_are_detected() {
        let scene = parse_scene(
            r#"{"floor":[[0,0],[4,0],[4,3],[0,3]],
            "objects":[{"category":"desk","size":[1.2,0.6],"position":[1,1],"heading":0},
                       {"category":"chair","size":[0.5,0.5],"position":[1,1.2],"heading":0}]}"#,
            "t",
        )
        .unwrap();
        assert!(has_major_collision(&scene, 0.05));
        assert!(!has_major_collision(&scene.prefix(1), 0.05));
    }
}
