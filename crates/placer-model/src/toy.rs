//! Token-level toy data: the appendix's nightstand experiment and random shapes for benches.
//!
//! Nightstand rooms: a square room (4 wall tokens), a bed with its headboard against a random
//! wall, one nightstand beside the headboard on a random side, and a second nightstand as the
//! query. The target is `attach(bed, <free side>)` in the bed's frame — only geometry relative
//! to the bed tells the sides apart, which is what edge attention is for.

use placer_dsl::{ConstraintKind, Direction};
use placer_scene::Rng;

use crate::features::{ObjectToken, SceneInput};
use crate::program::*;

/// The paper grammar's id of a direction (the toy programs are written in it).
pub fn paper_direction(d: Direction) -> u32 {
    LeafGrammar::paper()
        .direction_id(d)
        .expect("the paper grammar has every direction") as u32
}

/// The paper grammar's id of a leaf kind.
pub fn paper_kind(k: ConstraintKind) -> u32 {
    LeafGrammar::paper()
        .kind_id(k)
        .expect("the paper grammar has every kind") as u32
}

/// Toy category: wall.
pub const TOY_WALL: u32 = 0;
/// Toy category: bed.
pub const TOY_BED: u32 = 1;
/// Toy category: nightstand.
pub const TOY_NIGHTSTAND: u32 = 2;
/// Category count of the toy set.
pub const TOY_NUM_CATEGORIES: usize = 3;
/// Token index of the bed in every nightstand scene.
pub const TOY_BED_INDEX: usize = 4;

fn axes(h: f32) -> ([f32; 2], [f32; 2]) {
    let (s, c) = h.sin_cos();
    ([c, s], [s, -c]) // (front, right), see `features`
}

/// One nightstand scene and its target program.
pub fn nightstand_example(rng: &mut Rng) -> (SceneInput, ProgramTarget) {
    use std::f32::consts::{FRAC_PI_2, PI};
    let walls = [
        ([0.0, -1.0], FRAC_PI_2),
        ([1.0, 0.0], PI),
        ([0.0, 1.0], -FRAC_PI_2),
        ([-1.0, 0.0], 0.0),
    ];
    let mut tokens: Vec<ObjectToken> = walls
        .iter()
        .map(|&(p, h)| ObjectToken {
            category: TOY_WALL,
            size: [2.0, 0.05],
            position: p,
            heading_rad: h,
            holds_humans: false,
        })
        .collect();
    let (wall_pos, heading) = walls[rng.below(4)];
    let (front, right) = axes(heading);
    let (bw, bd) = (rng.range_f32(0.7, 0.9), rng.range_f32(0.9, 1.1));
    let u = rng.range_f32(-0.4, 0.4);
    let bed = [
        wall_pos[0] + front[0] * bd / 2.0 + right[0] * u,
        wall_pos[1] + front[1] * bd / 2.0 + right[1] * u,
    ];
    tokens.push(ObjectToken {
        category: TOY_BED,
        size: [bw, bd],
        position: bed,
        heading_rad: heading,
        holds_humans: true,
    });
    let ns = rng.range_f32(0.22, 0.3);
    let on_right = rng.below(2) == 1;
    let side = if on_right { 1.0 } else { -1.0 };
    let lateral = side * (bw / 2.0 + ns / 2.0 + 0.02);
    let back = -bd / 2.0 + ns / 2.0;
    let pos = [
        bed[0] + right[0] * lateral + front[0] * back,
        bed[1] + right[1] * lateral + front[1] * back,
    ];
    tokens.push(ObjectToken {
        category: TOY_NIGHTSTAND,
        size: [ns, ns],
        position: pos,
        heading_rad: heading,
        holds_humans: false,
    });
    // The query's pose is unknown (that is what the program decides): neutral pose.
    tokens.push(ObjectToken {
        category: TOY_NIGHTSTAND,
        size: [ns, ns],
        position: [0.0, 0.0],
        heading_rad: 0.0,
        holds_humans: false,
    });
    let n = tokens.len();
    let scene = SceneInput {
        query: n - 1,
        referenceable: (0..n).map(|i| i != n - 1).collect(),
        holds_humans_ref: (0..n).map(|i| i == TOY_BED_INDEX).collect(),
        tokens,
    };
    let direction = paper_direction(if on_right {
        Direction::Left
    } else {
        Direction::Right
    });
    let program = ProgramTarget {
        structure: vec![StructToken::Leaf],
        leaves: vec![LeafTarget {
            kind: paper_kind(ConstraintKind::Attach),
            reference: TOY_BED_INDEX,
            direction,
        }],
    };
    (scene, program)
}

/// `n` nightstand examples from `seed`.
pub fn nightstand_dataset(n: usize, seed: u64) -> Vec<(SceneInput, ProgramTarget)> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| nightstand_example(&mut rng)).collect()
}

/// A random scene of `t` tokens (last one is the query) for throughput measurements.
pub fn random_scene(rng: &mut Rng, num_categories: usize, t: usize) -> SceneInput {
    let tokens: Vec<ObjectToken> = (0..t)
        .map(|_| ObjectToken {
            category: rng.below(num_categories) as u32,
            size: [rng.range_f32(0.1, 1.0), rng.range_f32(0.1, 1.0)],
            position: [rng.range_f32(-1.0, 1.0), rng.range_f32(-1.0, 1.0)],
            heading_rad: rng.range_f32(-std::f32::consts::PI, std::f32::consts::PI),
            holds_humans: rng.below(4) == 0,
        })
        .collect();
    let mut holds: Vec<bool> = tokens.iter().map(|t| t.holds_humans).collect();
    holds[0] = true; // guarantee a legal reachable_by_arm reference
    holds[t - 1] = false;
    SceneInput {
        query: t - 1,
        referenceable: (0..t).map(|i| i != t - 1).collect(),
        holds_humans_ref: holds,
        tokens,
    }
}

fn random_tree(rng: &mut Rng, leaves: usize, out: &mut Vec<StructToken>) {
    if leaves == 1 {
        out.push(StructToken::Leaf);
        return;
    }
    out.push(if rng.below(2) == 0 {
        StructToken::And
    } else {
        StructToken::Or
    });
    let left = 1 + rng.below(leaves - 1);
    random_tree(rng, left, out);
    random_tree(rng, leaves - left, out);
}

/// A random valid program with `leaves` leaves for `scene`.
pub fn random_program(rng: &mut Rng, scene: &SceneInput, leaves: usize) -> ProgramTarget {
    let grammar = LeafGrammar::paper();
    let mut structure = Vec::new();
    random_tree(rng, leaves, &mut structure);
    let leaves = (0..leaves)
        .map(|_| {
            let kind = rng.below(grammar.num_kinds()) as u32;
            let refs: Vec<usize> = (0..scene.tokens.len())
                .filter(|&r| reference_allowed(&grammar, scene, kind, r))
                .collect();
            let reference = refs[rng.below(refs.len())];
            let directions = &grammar.kinds[kind as usize].directions;
            let direction = match directions[..] {
                [only] => only as u32,
                _ => directions[rng.below(directions.len())] as u32,
            };
            LeafTarget {
                kind,
                reference,
                direction,
            }
        })
        .collect();
    ProgramTarget { structure, leaves }
}

/// Random (scene, program) pairs with t in 8..=24 tokens and 2..=8 leaves (3..15 tokens).
pub fn random_dataset(
    n: usize,
    num_categories: usize,
    seed: u64,
) -> Vec<(SceneInput, ProgramTarget)> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            let t = 8 + rng.below(17);
            let scene = random_scene(&mut rng, num_categories, t);
            let leaves = 2 + rng.below(7);
            let p = random_program(&mut rng, &scene, leaves);
            (scene, p)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toy_targets_are_valid_and_balanced() {
        let data = nightstand_dataset(400, 1);
        let mut right = 0;
        for (s, p) in &data {
            s.validate(TOY_NUM_CATEGORIES).unwrap();
            p.validate(s, 15, &LeafGrammar::paper()).unwrap();
            right += (p.leaves[0].direction == paper_direction(Direction::Right)) as usize;
        }
        assert!(
            (150..250).contains(&right),
            "sides should be balanced, got {right}/400"
        );
        for (s, p) in random_dataset(50, 10, 2) {
            s.validate(10).unwrap();
            p.validate(&s, 15, &LeafGrammar::paper()).unwrap();
        }
    }

    #[test]
    fn free_side_is_opposite_the_existing_nightstand() {
        let mut rng = Rng::new(5);
        for _ in 0..50 {
            let (s, p) = nightstand_example(&mut rng);
            let e = crate::features::edge_features(&s.tokens[TOY_BED_INDEX], &s.tokens[5]);
            let existing_right = e[crate::features::EDGE_RIGHT] > 0.0;
            assert_eq!(
                p.leaves[0].direction == paper_direction(Direction::Left),
                existing_right
            );
        }
    }
}
