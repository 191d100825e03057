//! The executor: program × partial scene × query → mask on the spec grid.
//!
//! An [`ExecContext`] holds everything that depends on the scene and the query
//! but not on the program — cell centres, snapped reference boxes, the
//! validity mask (inside the floor, no overlap with other objects' true
//! footprints beyond tucking) and, built
//! on first use, each leaf's rectangle per orientation — so the many programs
//! self-training tries on one pair pay only for lookups and word-wise `and` /
//! `or`. Every comparison is the one `docs/dsl.md` writes down.
//!
//! The parts: `validity` (the post-process mask), `leaf` (leaf regions and
//! their rectangles on the grid), `sweep` (the [`Executor`] and its row
//! sweep), `deadline` (a request's compute deadline, which the sweep and
//! validity look at).

pub mod deadline;
mod leaf;
mod sweep;
#[cfg(test)]
mod tests;
mod validity;

use std::sync::OnceLock;

use placer_scene::{
    AxisBox, CategoryTable, Grid, OrientedBox, Query, Scene, SceneError, SceneObject, half_extents,
};
use thiserror::Error;

use crate::mask::Mask;
use crate::program::{Constraint, ConstraintKind, Direction, Program, Reference};

use leaf::{LEAVES_PER_REFERENCE, LeafRects};
pub use sweep::Executor;

/// Overlap (and floor) tolerance in metres; `docs/dsl.md` says why 0.02.
pub const DEFAULT_TOLERANCE: f64 = 0.02;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidityConfig {
    /// A placement collides when it penetrates an object by more than this on both axes.
    pub overlap_tolerance: f64,
    /// The footprint, shrunk by this on each side, must lie inside the floor.
    pub floor_tolerance: f64,
    /// Whether the query may stand partly under the objects its category
    /// `tucks_under` (the category table's relation), and they under it.
    /// On by default: real rooms tuck chairs, and world-v1's masks, which do
    /// not, lose nothing measurable (docs/results.md, Validity).
    pub tuck: bool,
}

impl Default for ValidityConfig {
    fn default() -> Self {
        ValidityConfig {
            overlap_tolerance: DEFAULT_TOLERANCE,
            floor_tolerance: DEFAULT_TOLERANCE,
            tuck: true,
        }
    }
}

#[derive(Debug, Error)]
pub enum ExecError {
    #[error("program names obj{index}, but the scene has {count} objects")]
    MissingObject { index: usize, count: usize },
    #[error("program names wall{index}, but the floor has {count} walls")]
    MissingWall { index: usize, count: usize },
    #[error(
        "reachable_by_arm needs a reference that holds humans; {reference} ({category}) does not"
    )]
    NotHumanHolding {
        reference: Reference,
        category: String,
    },
    #[error("{constraint}: direction {direction} is not allowed for {kind}", direction = .constraint.direction.name(), kind = .constraint.kind.name())]
    DirectionNotAllowed { constraint: Constraint },
    #[error(transparent)]
    Scene(#[from] SceneError),
}

#[derive(Clone, Debug)]
struct ReferenceBox {
    bbox: AxisBox,
    orientation: usize,
    holds_humans: bool,
    category: String,
}

/// An object as validity sees it: its footprint's bounding box (the snapped
/// box unless it is rotated off the axes), the footprint itself when it is,
/// and whether the query may tuck under it or it under the query.
#[derive(Clone, Debug)]
struct Obstacle {
    bbox: AxisBox,
    oriented: Option<OrientedBox>,
    tuck: Option<TuckRule>,
}

/// Which of the query and an object stands partly under the other, how deep
/// at most, and (for the object) which way it faces.
#[derive(Clone, Copy, Debug, PartialEq)]
enum TuckRule {
    QueryUnder { depth: f64 },
    ObjectUnder { depth: f64, facing: usize },
}

impl TuckRule {
    fn between(categories: &CategoryTable, query: &Query, o: &SceneObject) -> Option<TuckRule> {
        if let Some(depth) = categories.tuck_depth(&query.category, &o.category) {
            return Some(TuckRule::QueryUnder { depth });
        }
        categories
            .tuck_depth(&o.category, &query.category)
            .map(|depth| TuckRule::ObjectUnder {
                depth,
                facing: o.orientation(),
            })
    }
}

/// What every program on one (partial scene, query) pair shares.
///
/// `Sync`: the leaf rectangles fill in through [`OnceLock`]s, so one context can
/// serve executors on many threads.
#[derive(Clone, Debug)]
pub struct ExecContext {
    grid: Grid,
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Query half-extents `(qx, qy)` per orientation.
    half: [(f64, f64); 4],
    walls: Vec<ReferenceBox>,
    objects: Vec<ReferenceBox>,
    obstacles: Vec<Obstacle>,
    validity: Mask,
    /// One slot per possible leaf (see `leaf_slot`), filled the first time a
    /// program uses that leaf: a program touches a handful of the scene's
    /// leaves, and many contexts serve only a few programs.
    leaves: Vec<OnceLock<LeafRects>>,
    /// Executors evaluate rows in chunks of a fixed number of words, so the
    /// tree's word operations compile to straight-line code: the whole row
    /// for rooms up to 256 cells wide, chunks of four words beyond.
    chunk_words: usize,
    chunks: usize,
}

impl ExecContext {
    pub fn new(
        scene: &Scene,
        categories: &CategoryTable,
        query: &Query,
        resolution: f64,
        config: ValidityConfig,
    ) -> Result<ExecContext, ExecError> {
        let grid = Grid::for_floor(scene.floor(), resolution)?;
        let xs: Vec<f64> = (0..grid.width).map(|j| grid.x(j)).collect();
        let ys: Vec<f64> = (0..grid.height).map(|i| grid.y(i)).collect();
        let half = [0, 1, 2, 3].map(|k| half_extents(query.size, k));
        let walls: Vec<ReferenceBox> = scene
            .walls()
            .iter()
            .map(|w| ReferenceBox {
                bbox: w.snapped_box(),
                orientation: w.orientation(),
                holds_humans: false,
                category: "wall".into(),
            })
            .collect();
        let objects: Vec<ReferenceBox> = scene
            .objects
            .iter()
            .map(|o| ReferenceBox {
                bbox: o.snapped_box(),
                orientation: o.orientation(),
                holds_humans: o.holds_humans(categories),
                category: o.category.clone(),
            })
            .collect();
        let obstacles = scene
            .objects
            .iter()
            .map(|o| {
                let oriented = o.oriented_box();
                Obstacle {
                    bbox: oriented.map_or_else(|| o.snapped_box(), |b| b.bounds()),
                    oriented,
                    tuck: if config.tuck {
                        TuckRule::between(categories, query, o)
                    } else {
                        None
                    },
                }
            })
            .collect();
        let wpr = grid.width.div_ceil(64);
        let (chunk_words, chunks) = if wpr <= 4 {
            (wpr, 1)
        } else {
            (4, wpr.div_ceil(4))
        };
        let slots = (walls.len() + objects.len()) * LEAVES_PER_REFERENCE;
        let mut ctx = ExecContext {
            grid,
            xs,
            ys,
            half,
            walls,
            objects,
            obstacles,
            validity: Mask::empty(0, 0),
            leaves: (0..slots).map(|_| OnceLock::new()).collect(),
            chunk_words,
            chunks,
        };
        ctx.validity = ctx.compute_validity(scene.floor().vertices(), config);
        Ok(ctx)
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Cells where the query fits at all: the `free` predictor.
    pub fn validity(&self) -> &Mask {
        &self.validity
    }

    pub fn num_objects(&self) -> usize {
        self.objects.len()
    }

    pub fn num_walls(&self) -> usize {
        self.walls.len()
    }

    /// Whether the reference exists and holds humans.
    pub fn holds_humans(&self, reference: Reference) -> bool {
        self.reference(reference).is_ok_and(|r| r.holds_humans)
    }

    fn reference(&self, reference: Reference) -> Result<&ReferenceBox, ExecError> {
        match reference {
            Reference::Wall(i) => self.walls.get(i).ok_or(ExecError::MissingWall {
                index: i,
                count: self.walls.len(),
            }),
            Reference::Object(i) => self.objects.get(i).ok_or(ExecError::MissingObject {
                index: i,
                count: self.objects.len(),
            }),
        }
    }

    /// Checks a constraint against this scene.
    pub fn check_constraint(&self, c: &Constraint) -> Result<(), ExecError> {
        let r = self.reference(c.reference)?;
        if !c.kind.allows(c.direction) {
            return Err(ExecError::DirectionNotAllowed { constraint: *c });
        }
        if c.kind == ConstraintKind::ReachableByArm && !r.holds_humans {
            return Err(ExecError::NotHumanHolding {
                reference: c.reference,
                category: r.category.clone(),
            });
        }
        Ok(())
    }

    /// Checks every leaf of a program against this scene.
    pub fn check(&self, program: &Program) -> Result<(), ExecError> {
        let mut result = Ok(());
        program.visit_leaves(&mut |c| {
            if result.is_ok() {
                result = self.check_constraint(c);
            }
        });
        result
    }

    /// Checks and executes a program: the program's mask AND validity.
    pub fn execute(&self, program: &Program) -> Result<Mask, ExecError> {
        self.check(program)?;
        Ok(self.executor().run(program))
    }

    /// A reusable executor with its own scratch masks (one per thread).
    pub fn executor(&self) -> Executor<'_> {
        Executor::new(self)
    }

    /// Snapped box and orientation of a reference (for extraction heuristics).
    pub fn reference_box(&self, reference: Reference) -> Option<(AxisBox, usize)> {
        self.reference(reference)
            .ok()
            .map(|r| (r.bbox, r.orientation))
    }

    /// How deep the query may stand under scene object `index`, where
    /// validity lets it tuck under that object at all.
    pub fn query_tuck_depth(&self, index: usize) -> Option<f64> {
        match self.obstacles.get(index)?.tuck? {
            TuckRule::QueryUnder { depth } => Some(depth),
            TuckRule::ObjectUnder { .. } => None,
        }
    }

    /// How deep scene object `index` may stand under the query, where
    /// validity lets it tuck under the query at all.
    pub fn object_tuck_depth(&self, index: usize) -> Option<f64> {
        match self.obstacles.get(index)?.tuck? {
            TuckRule::ObjectUnder { depth, .. } => Some(depth),
            TuckRule::QueryUnder { .. } => None,
        }
    }

    /// Query half-extents `(qx, qy)` in orientation k.
    pub fn query_half_extents(&self, k: usize) -> (f64, f64) {
        self.half[k]
    }

    fn empty_mask(&self) -> Mask {
        Mask::empty(self.grid.width, self.grid.height)
    }
}

/// The directions a leaf kind accepts: the four sides for `attach` and
/// `reachable_by_arm`, only `null` for `align` and `face`. Re-exported for
/// generators, which draw a leaf's direction from this list.
pub fn allowed_directions(kind: ConstraintKind) -> &'static [Direction] {
    if kind.takes_side() {
        &Direction::SIDES
    } else {
        &[Direction::Null]
    }
}
