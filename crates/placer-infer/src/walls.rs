//! How a placement stands against the room's walls: its back to one, its
//! front to one, only a side, or free of them all; and a prior over these
//! per category, learned from the placements a search step starts from.
//!
//! The classifier scores a desk side-on to a wall and a TV stand side-on
//! alike, yet in the training rooms desks stand so and TV stands never
//! (docs/results.md, "Decoding rules, offline"). Where a category never
//! stands in a relation, the search need not ask the classifier.
//!
//! A wall touches a placement where the DSL's `attach(wallN,up)` holds it
//! (docs/dsl.md), so the rule is the language's own attach band.

use std::collections::HashMap;

use placer_dsl::{Constraint, ConstraintKind, Direction, ExecContext, Reference};
use placer_scene::Placement;
use serde::{Deserialize, Serialize};

use crate::search::ShareRule;

/// How a placement stands against the walls, in this order of precedence
/// (a piece in a corner with its back to one wall and a side to another
/// has its back to a wall).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallRelation {
    Back,
    Front,
    Side,
    Free,
}

impl WallRelation {
    pub const ALL: [WallRelation; 4] = [
        WallRelation::Back,
        WallRelation::Front,
        WallRelation::Side,
        WallRelation::Free,
    ];

    fn index(self) -> usize {
        self as usize
    }
}

/// The walls of one pair's context, each as its `attach(wallN,up)` and its
/// orientation (the heading looking into the room).
pub struct WallRelations<'a> {
    ctx: &'a ExecContext,
    walls: Vec<(Constraint, usize)>,
}

impl<'a> WallRelations<'a> {
    pub fn new(ctx: &'a ExecContext) -> WallRelations<'a> {
        let walls = (0..ctx.num_walls())
            .filter_map(|w| {
                let wall = Reference::Wall(w);
                let (_, k) = ctx.reference_box(wall)?;
                Some((
                    Constraint::new(ConstraintKind::Attach, wall, Direction::Up),
                    k,
                ))
            })
            .collect();
        WallRelations { ctx, walls }
    }

    /// The relation of a query centred at `(x, y)` in orientation `k`
    /// (tested on the point, not on a cell, and before validity: a piece
    /// flush to a wall lies in no valid cell of its own): it looks the way
    /// a wall it touches does when its back is to that wall.
    pub fn at(&self, k: usize, x: f64, y: f64) -> WallRelation {
        let touched: Vec<usize> = (self.walls.iter())
            .filter(|(c, _)| self.ctx.constraint_holds_at(c, k, x, y))
            .map(|&(_, kw)| kw)
            .collect();
        if touched.contains(&k) {
            WallRelation::Back
        } else if touched.contains(&((k + 2) % 4)) {
            WallRelation::Front
        } else if touched.is_empty() {
            WallRelation::Free
        } else {
            WallRelation::Side
        }
    }

    /// The relation of mask cell `(k, i, j)`, at its centre.
    pub fn of_cell(&self, k: usize, i: usize, j: usize) -> WallRelation {
        let grid = self.ctx.grid();
        self.at(k, grid.x(j), grid.y(i))
    }

    /// The relation of a placement, in its snapped orientation.
    pub fn of(&self, p: Placement) -> WallRelation {
        self.at(p.orientation(), p.position[0], p.position[1])
    }
}

/// The relations a rule allows, per category.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WallPrior {
    allowed: HashMap<String, [bool; 4]>,
}

impl WallPrior {
    /// The prior of `rule` over `(category, relation of its placement)`:
    /// the relations a `min_share` of a category's placements show, for
    /// each category with at least `min_pairs` of them; every relation for
    /// the rest.
    pub fn learn<'a>(
        rule: ShareRule,
        placements: impl IntoIterator<Item = (&'a str, WallRelation)>,
    ) -> WallPrior {
        let mut counts: HashMap<&str, [usize; 4]> = HashMap::new();
        for (category, r) in placements {
            counts.entry(category).or_default()[r.index()] += 1;
        }
        let allowed = counts
            .into_iter()
            .filter(|(_, c)| c.iter().sum::<usize>() >= rule.min_pairs.max(1))
            .map(|(category, c)| {
                let total = c.iter().sum();
                (category.to_string(), c.map(|n| rule.holds(n, total)))
            })
            .collect();
        WallPrior { allowed }
    }

    /// Whether `category` may stand in `relation`.
    pub fn allows(&self, category: &str, relation: WallRelation) -> bool {
        self.allowed
            .get(category)
            .is_none_or(|a| a[relation.index()])
    }
}

#[cfg(test)]
mod tests {
    use placer_scene::Placement;

    use super::{WallPrior, WallRelation, WallRelations};
    use crate::search::ShareRule;
    use crate::search::tests::room;

    #[test]
    fn a_placement_stands_back_front_side_or_free_against_the_walls() {
        // A 4 x 3 m room, a 1.4 x 0.6 m wardrobe.
        let (_, ctx) = room();
        let walls = WallRelations::new(&ctx);
        let at = |x: f64, y: f64, heading: f64| {
            let position = [x, y];
            walls.of(Placement { position, heading })
        };
        // Against the south wall (y = 0), 0.3 m deep: facing north (0°)
        // its back is to it, facing south its front; flush too.
        assert_eq!(at(2.0, 0.32, 0.0), WallRelation::Back);
        assert_eq!(at(2.0, 0.3, 0.0), WallRelation::Back);
        assert_eq!(at(2.0, 0.32, 180.0), WallRelation::Front);
        // Turned east, its 1.4 m length across: a side to the wall.
        assert_eq!(at(2.0, 0.72, 90.0), WallRelation::Side);
        assert_eq!(at(2.0, 0.72, 0.0), WallRelation::Free);
        assert_eq!(at(2.0, 1.5, 0.0), WallRelation::Free);
        // In the south-east corner facing north: back to the south wall,
        // a side to the east one; the back wins.
        assert_eq!(at(3.28, 0.32, 0.0), WallRelation::Back);
        // Facing west there: its back to the east wall.
        assert_eq!(at(3.68, 1.5, 270.0), WallRelation::Back);
    }

    #[test]
    fn a_prior_allows_what_enough_of_a_categorys_pairs_show() {
        use WallRelation::*;
        let rule = ShareRule {
            min_share: 0.1,
            min_pairs: 10,
        };
        let seen = std::iter::repeat_n(("tv_stand", Back), 19)
            .chain([("tv_stand", Free)])
            .chain(std::iter::repeat_n(("desk", Side), 3))
            .chain(std::iter::repeat_n(("desk", Back), 7))
            .chain([("bed", Back)]);
        let prior = WallPrior::learn(rule, seen);
        assert!(prior.allows("tv_stand", Back));
        assert!(!prior.allows("tv_stand", Free), "1 of 20 is under a tenth");
        assert!(!prior.allows("tv_stand", Side));
        assert!(prior.allows("desk", Side) && prior.allows("desk", Back));
        assert!(!prior.allows("desk", Free));
        // Too few pairs, or none: anything.
        assert!(prior.allows("bed", Side));
        assert!(prior.allows("sofa", Front));
    }
}
