//! The executor: program × partial scene × query → mask on the spec grid.
//!
//! An [`ExecContext`] holds everything that depends on the scene and the query
//! but not on the program — cell centres, snapped reference boxes and the
//! validity mask (inside the floor, no overlap with other objects) — so the
//! many programs self-training tries on one pair pay only for rectangle fills
//! and word-wise `and` / `or`. Every comparison is the one `docs/dsl.md`
//! writes down.

use placer_scene::{AxisBox, CategoryTable, Grid, Scene, SceneError, half_extents};
use thiserror::Error;

use crate::mask::Mask;
use crate::program::{Constraint, ConstraintKind, Direction, Program, Reference};
use crate::{ATTACH_DISTANCE, ATTACH_SINK, REACH_MAX, REACH_MIN};

/// Overlap (and floor) tolerance in metres; `docs/dsl.md` says why 0.02.
pub const DEFAULT_TOLERANCE: f64 = 0.02;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidityConfig {
    /// A placement collides when it penetrates an object by more than this on both axes.
    pub overlap_tolerance: f64,
    /// The footprint, shrunk by this on each side, must lie inside the floor.
    pub floor_tolerance: f64,
}

impl Default for ValidityConfig {
    fn default() -> Self {
        ValidityConfig {
            overlap_tolerance: DEFAULT_TOLERANCE,
            floor_tolerance: DEFAULT_TOLERANCE,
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

/// What every program on one (partial scene, query) pair shares.
#[derive(Clone, Debug)]
pub struct ExecContext {
    grid: Grid,
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Query half-extents `(qx, qy)` per orientation.
    half: [(f64, f64); 4],
    walls: Vec<ReferenceBox>,
    objects: Vec<ReferenceBox>,
    validity: Mask,
}

/// A closed interval of cell centres along one axis.
#[derive(Clone, Copy)]
struct Band {
    lo: f64,
    hi: f64,
}

impl ExecContext {
    pub fn new(
        scene: &Scene,
        categories: &CategoryTable,
        query_size: [f64; 2],
        resolution: f64,
        config: ValidityConfig,
    ) -> Result<ExecContext, ExecError> {
        let grid = Grid::for_floor(scene.floor(), resolution)?;
        let xs: Vec<f64> = (0..grid.width).map(|j| grid.x(j)).collect();
        let ys: Vec<f64> = (0..grid.height).map(|i| grid.y(i)).collect();
        let half = [0, 1, 2, 3].map(|k| half_extents(query_size, k));
        let walls = scene
            .walls()
            .iter()
            .map(|w| ReferenceBox {
                bbox: w.snapped_box(),
                orientation: w.orientation(),
                holds_humans: false,
                category: "wall".into(),
            })
            .collect();
        let objects = scene
            .objects
            .iter()
            .map(|o| ReferenceBox {
                bbox: o.snapped_box(),
                orientation: o.orientation(),
                holds_humans: o.holds_humans(categories),
                category: o.category.clone(),
            })
            .collect();
        let mut ctx = ExecContext {
            grid,
            xs,
            ys,
            half,
            walls,
            objects,
            validity: Mask::empty(grid.width, grid.height),
        };
        ctx.validity = ctx.compute_validity(scene, config);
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
        Executor {
            ctx: self,
            pool: Vec::new(),
        }
    }

    fn empty_mask(&self) -> Mask {
        Mask::empty(self.grid.width, self.grid.height)
    }

    /// Columns (or rows) whose centre lies in `[lo, hi]`, as an inclusive range.
    fn span(centres: &[f64], band: Band) -> Option<(usize, usize)> {
        let first = centres.partition_point(|&c| c < band.lo);
        let end = centres.partition_point(|&c| c <= band.hi);
        (first < end).then(|| (first, end - 1))
    }

    fn fill(&self, out: &mut Mask, k: usize, x: Band, y: Band) {
        if let (Some((j0, j1)), Some((i0, i1))) = (Self::span(&self.xs, x), Self::span(&self.ys, y))
        {
            out.fill_rect(k, i0, i1, j0, j1);
        }
    }

    /// The face of `b` towards world direction d: (coordinate, lateral band).
    fn side(b: &AxisBox, d: usize) -> (f64, Band) {
        match d {
            0 => (b.y1, Band { lo: b.x0, hi: b.x1 }),
            1 => (b.x1, Band { lo: b.y0, hi: b.y1 }),
            2 => (b.y0, Band { lo: b.x0, hi: b.x1 }),
            _ => (b.x0, Band { lo: b.y0, hi: b.y1 }),
        }
    }

    /// The band of gaps `[g0, g1]` off side d of `b` for orientation k, as
    /// (x band, y band) of centres. A NaN `g0` stands for the attach sink,
    /// `-(0.15 * e)`, which depends on the query's extent `e`.
    fn gap_band(&self, k: usize, b: &AxisBox, d: usize, g0: f64, g1: f64) -> (Band, Band) {
        let (s, lateral) = Self::side(b, d);
        let (qx, qy) = self.half[k];
        let e = if d % 2 == 0 { qy } else { qx };
        let g0 = if g0.is_nan() { -(ATTACH_SINK * e) } else { g0 };
        let normal = if d <= 1 {
            Band {
                lo: (s + e) + g0,
                hi: (s + e) + g1,
            }
        } else {
            Band {
                lo: (s - e) - g1,
                hi: (s - e) - g0,
            }
        };
        if d % 2 == 0 {
            (lateral, normal)
        } else {
            (normal, lateral)
        }
    }

    /// Calls `emit(k, x band, y band)` for each box of the leaf's region.
    /// The constraint must have been checked.
    fn leaf_region(&self, c: &Constraint, mut emit: impl FnMut(usize, Band, Band)) {
        let r = self
            .reference(c.reference)
            .expect("constraint checked before execution");
        let b = r.bbox;
        match c.kind {
            ConstraintKind::Attach | ConstraintKind::ReachableByArm => {
                let turns = c
                    .direction
                    .quarter_turns()
                    .expect("side constraint checked");
                let d = (r.orientation + turns) % 4;
                let (g0, g1) = if c.kind == ConstraintKind::Attach {
                    (f64::NAN, ATTACH_DISTANCE)
                } else {
                    (REACH_MIN, REACH_MAX)
                };
                for k in 0..4 {
                    let (x, y) = self.gap_band(k, &b, d, g0, g1);
                    emit(k, x, y);
                }
            }
            ConstraintKind::Align => {
                let all = Band {
                    lo: f64::NEG_INFINITY,
                    hi: f64::INFINITY,
                };
                emit(r.orientation, all, all);
            }
            ConstraintKind::Face => {
                for k in 0..4 {
                    let d = (k + 2) % 4;
                    let (s, lateral) = Self::side(&b, d);
                    let normal = if d <= 1 {
                        Band {
                            lo: s,
                            hi: f64::INFINITY,
                        }
                    } else {
                        Band {
                            lo: f64::NEG_INFINITY,
                            hi: s,
                        }
                    };
                    if d % 2 == 0 {
                        emit(k, lateral, normal);
                    } else {
                        emit(k, normal, lateral);
                    }
                }
            }
        }
    }

    /// The leaf's mask before validity. The constraint must have been checked.
    pub fn constraint_mask_into(&self, c: &Constraint, out: &mut Mask) {
        out.clear();
        self.leaf_region(c, |k, x, y| self.fill(out, k, x, y));
    }

    /// Whether a continuous placement (centre, orientation k) lies in the
    /// leaf's region: the same bands, tested on the point itself.
    pub fn constraint_holds_at(&self, c: &Constraint, k: usize, x: f64, y: f64) -> bool {
        let mut hit = false;
        self.leaf_region(c, |kk, bx, by| {
            hit |= kk == k && bx.lo <= x && x <= bx.hi && by.lo <= y && y <= by.hi;
        });
        hit
    }

    /// Snapped box and orientation of a reference (for extraction heuristics).
    pub fn reference_box(&self, reference: Reference) -> Option<(AxisBox, usize)> {
        self.reference(reference)
            .ok()
            .map(|r| (r.bbox, r.orientation))
    }

    /// Query half-extents `(qx, qy)` in orientation k.
    pub fn query_half_extents(&self, k: usize) -> (f64, f64) {
        self.half[k]
    }

    fn compute_validity(&self, scene: &Scene, config: ValidityConfig) -> Mask {
        let (w, h) = (self.grid.width, self.grid.height);
        let mut valid = self.empty_mask();
        let vertices = scene.floor().vertices();
        let n = vertices.len();
        let t = config.overlap_tolerance;
        let mut inside = vec![false; w * h];
        let mut crossings: Vec<f64> = Vec::with_capacity(n);
        let mut cols = vec![false; w];
        let mut rows = vec![false; h];
        for k in 0..4 {
            let (qx, qy) = self.half[k];
            let hx = qx - config.floor_tolerance;
            let hy = qy - config.floor_tolerance;
            inside.fill(true);
            // Each corner (xc ± hx, yc ± hy) must pass the crossing test. For one
            // corner row the crossing abscissae depend only on py, so they are
            // computed once per row with the exact expression of docs/dsl.md.
            for (sy, sx) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
                for (i, &yc) in self.ys.iter().enumerate() {
                    let py = if sy < 0.0 { yc - hy } else { yc + hy };
                    crossings.clear();
                    for e in 0..n {
                        let [xi, yi] = vertices[e];
                        let [xj, yj] = vertices[(e + 1) % n];
                        if (yi > py) != (yj > py) {
                            crossings.push((xj - xi) * (py - yi) / (yj - yi) + xi);
                        }
                    }
                    let row = &mut inside[i * w..(i + 1) * w];
                    for (j, &xc) in self.xs.iter().enumerate() {
                        let px = if sx < 0.0 { xc - hx } else { xc + hx };
                        let odd = crossings.iter().filter(|&&c| px < c).count() % 2 == 1;
                        row[j] &= odd;
                    }
                }
            }
            // No floor vertex strictly inside the shrunk footprint.
            for &[vx, vy] in vertices {
                for (j, &xc) in self.xs.iter().enumerate() {
                    cols[j] = xc - hx < vx && vx < xc + hx;
                }
                for (i, &yc) in self.ys.iter().enumerate() {
                    rows[i] = yc - hy < vy && vy < yc + hy;
                }
                clear_cross(&mut inside, w, &rows, &cols);
            }
            // No penetration deeper than t into any object, on both axes.
            for o in &self.objects {
                let b = o.bbox;
                for (j, &xc) in self.xs.iter().enumerate() {
                    cols[j] = (xc + qx).min(b.x1) - (xc - qx).max(b.x0) > t;
                }
                for (i, &yc) in self.ys.iter().enumerate() {
                    rows[i] = (yc + qy).min(b.y1) - (yc - qy).max(b.y0) > t;
                }
                clear_cross(&mut inside, w, &rows, &cols);
            }
            for i in 0..h {
                let row = valid.row_mut(k, i);
                for j in 0..w {
                    if inside[i * w + j] {
                        row[j / 64] |= 1 << (j % 64);
                    }
                }
            }
        }
        valid
    }
}

/// Clears every cell whose row and column are both flagged.
fn clear_cross(cells: &mut [bool], width: usize, rows: &[bool], cols: &[bool]) {
    if !cols.iter().any(|&c| c) {
        return;
    }
    for (i, _) in rows.iter().enumerate().filter(|(_, r)| **r) {
        for (cell, _) in cells[i * width..(i + 1) * width]
            .iter_mut()
            .zip(cols)
            .filter(|(_, c)| **c)
        {
            *cell = false;
        }
    }
}

/// Executes programs on one context, reusing scratch masks between calls.
pub struct Executor<'a> {
    ctx: &'a ExecContext,
    pool: Vec<Mask>,
}

impl Executor<'_> {
    /// The program's mask AND validity. The program must have been checked
    /// ([`ExecContext::check`]); unchecked references panic.
    pub fn run(&mut self, program: &Program) -> Mask {
        let mut out = self.ctx.empty_mask();
        self.run_into(program, &mut out);
        out
    }

    /// Like [`run`](Self::run), writing into `out` (which must be on this grid).
    pub fn run_into(&mut self, program: &Program, out: &mut Mask) {
        self.raw_into(program, out);
        out.and_assign(&self.ctx.validity);
    }

    /// The program's mask without the validity pass.
    pub fn raw_into(&mut self, program: &Program, out: &mut Mask) {
        match program {
            Program::Leaf(c) => self.ctx.constraint_mask_into(c, out),
            Program::And(a, b) | Program::Or(a, b) => {
                self.raw_into(a, out);
                let mut tmp = self.pool.pop().unwrap_or_else(|| self.ctx.empty_mask());
                self.raw_into(b, &mut tmp);
                if matches!(program, Program::And(..)) {
                    out.and_assign(&tmp);
                } else {
                    out.or_assign(&tmp);
                }
                self.pool.push(tmp);
            }
        }
    }

    pub fn context(&self) -> &ExecContext {
        self.ctx
    }
}

/// Returns true for directions a leaf kind accepts; re-exported for generators.
pub fn allowed_directions(kind: ConstraintKind) -> &'static [Direction] {
    if kind.takes_side() {
        &Direction::SIDES
    } else {
        &[Direction::Null]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_program;
    use placer_scene::parse_scene;

    fn bedroom() -> Scene {
        // 4 m x 3 m; a bed against the north wall (heading 180 = faces south),
        // a nightstand on the bed's left (its left is +x when it faces south).
        parse_scene(
            r#"{"format":"placer-scene/1","id":"b","room_type":"bedroom",
            "floor":[[0,0],[4,0],[4,3],[0,3]],
            "objects":[{"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0},
                       {"category":"double_bed","size":[1.6,2.0],"position":[2.0,2.0],"heading":180},
                       {"category":"nightstand","size":[0.5,0.4],"position":[3.1,2.8],"heading":180}]}"#,
            "bedroom",
        )
        .unwrap()
    }

    fn ctx(scene: &Scene) -> ExecContext {
        ExecContext::new(
            scene,
            &CategoryTable::embedded(),
            [0.5, 0.4],
            0.05,
            ValidityConfig::default(),
        )
        .unwrap()
    }

    fn run(ctx: &ExecContext, text: &str) -> Mask {
        ctx.execute(&parse_program(text).unwrap()).unwrap()
    }

    #[test]
    fn nightstand_goes_beside_the_bed_against_the_wall() {
        let s = bedroom();
        let c = ctx(&s);
        // The bed faces south, so its right is -x (west side, x < 1.2).
        let m = run(
            &c,
            "and(and(attach(obj1,right),attach(wall2,up)),align(wall2))",
        );
        assert!(m.count() > 0);
        for (k, i, j) in m.cells() {
            assert_eq!(k, 2, "aligned with the north wall, facing south");
            let (x, y) = (c.grid().x(j), c.grid().y(i));
            assert!(x < 1.2 && x > 0.7, "x {x}");
            assert!(y > 2.6, "y {y}");
        }
        // The left side is taken by the existing nightstand at the wall.
        let left = run(
            &c,
            "and(and(attach(obj1,left),attach(wall2,up)),align(wall2))",
        );
        assert!(left.is_empty());
    }

    #[test]
    fn validity_keeps_the_query_inside_and_clear() {
        let s = bedroom();
        let c = ctx(&s);
        let v = c.validity();
        for (k, i, j) in v.cells() {
            let (qx, qy) = half_extents([0.5, 0.4], k);
            let (x, y) = (c.grid().x(j), c.grid().y(i));
            assert!(x - qx >= -0.02 && x + qx <= 4.02 && y - qy >= -0.02 && y + qy <= 3.02);
            assert!(
                !(x > 1.2 + 0.1 && x < 2.8 - 0.1 && y > 1.0 + 0.1 && y < 3.0 - 0.1),
                "inside bed"
            );
        }
        assert!(v.count() > 0);
    }

    #[test]
    fn face_points_the_query_at_the_reference() {
        let s = bedroom();
        let c = ctx(&s);
        let m = run(&c, "face(obj1)");
        // South of the bed, facing north: orientation 0 only below it.
        for (k, i, j) in m.cells() {
            let (x, y) = (c.grid().x(j), c.grid().y(i));
            match k {
                0 => assert!(y <= 1.0 && (1.2..=2.8).contains(&x)),
                1 => assert!(x <= 1.2),
                3 => assert!(x >= 2.8),
                _ => panic!("nothing north of the bed faces it: {x} {y}"),
            }
        }
        assert!(m.count_orientation(0) > 0);
    }

    #[test]
    fn reachable_needs_a_human_holder_and_bounds_the_gap() {
        let s = bedroom();
        let c = ctx(&s);
        assert!(matches!(
            c.execute(&parse_program("reachable_by_arm(obj2,up)").unwrap()),
            Err(ExecError::NotHumanHolding { .. })
        ));
        assert!(matches!(
            c.execute(&parse_program("face(obj7)").unwrap()),
            Err(ExecError::MissingObject { index: 7, count: 3 })
        ));
        let m = run(&c, "reachable_by_arm(obj1,up)");
        for (k, i, _) in m.cells() {
            let (_, qy) = half_extents([0.5, 0.4], k);
            let gap = 1.0 - (c.grid().y(i) + qy);
            assert!((0.15 - 1e-9..=0.60 + 1e-9).contains(&gap), "gap {gap}");
        }
        assert!(m.count() > 0);
    }

    #[test]
    fn and_or_are_set_operations() {
        let s = bedroom();
        let c = ctx(&s);
        let a = run(&c, "attach(wall0,up)");
        let b = run(&c, "align(wall1)");
        let and = run(&c, "and(attach(wall0,up),align(wall1))");
        let or = run(&c, "or(attach(wall0,up),align(wall1))");
        let mut expect_and = a.clone();
        expect_and.and_assign(&b);
        let mut expect_or = a.clone();
        expect_or.or_assign(&b);
        assert_eq!(and, expect_and);
        assert_eq!(or, expect_or);
        assert!(and.count() < a.count() && or.count() > b.count());
    }
}
