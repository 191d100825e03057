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
    /// Per possible leaf (see `leaf_slot`) and orientation (index
    /// `slot * 4 + k`): the rows of its rectangle, and its columns as
    /// [`ExecContext::chunks`] chunks of [`ExecContext::chunk_words`] words.
    /// Tabulated once, so a program's leaves cost a lookup.
    leaf_rows: Vec<RowSpan>,
    leaf_cols: Vec<u64>,
    /// Rows are evaluated in chunks of a fixed number of words, so the
    /// tree's word operations compile to straight-line code: the whole row
    /// for rooms up to 256 cells wide, chunks of four words beyond.
    chunk_words: usize,
    chunks: usize,
}

/// attach × 4 sides, reachable_by_arm × 4 sides, align, face.
const LEAVES_PER_REFERENCE: usize = 10;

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
            leaf_rows: Vec::new(),
            leaf_cols: Vec::new(),
            chunk_words: 0,
            chunks: 0,
        };
        let wpr = grid.width.div_ceil(64);
        (ctx.chunk_words, ctx.chunks) = if wpr <= 4 {
            (wpr, 1)
        } else {
            (4, wpr.div_ceil(4))
        };
        ctx.validity = ctx.compute_validity(scene, config);
        ctx.compute_leaf_tables();
        Ok(ctx)
    }

    /// Index of a (checked) constraint in the leaf tables (times 4).
    fn leaf_slot(&self, c: &Constraint) -> usize {
        let r = match c.reference {
            Reference::Wall(i) => i,
            Reference::Object(i) => self.walls.len() + i,
        };
        let code = match (c.kind, c.direction.quarter_turns()) {
            (ConstraintKind::Attach, Some(t)) => t,
            (ConstraintKind::ReachableByArm, Some(t)) => 4 + t,
            (ConstraintKind::Align, _) => 8,
            _ => 9,
        };
        r * LEAVES_PER_REFERENCE + code
    }

    /// The rows and columns of every leaf this scene can hold, so executing
    /// a program only looks them up.
    fn compute_leaf_tables(&mut self) {
        let refs = (0..self.walls.len())
            .map(Reference::Wall)
            .chain((0..self.objects.len()).map(Reference::Object));
        let slots = (self.walls.len() + self.objects.len()) * LEAVES_PER_REFERENCE;
        let stride = self.chunk_words * self.chunks;
        let mut rows = Vec::with_capacity(4 * slots);
        let mut cols = vec![0; 4 * slots * stride];
        for r in refs {
            let kinds = [
                (ConstraintKind::Attach, Direction::SIDES),
                (ConstraintKind::ReachableByArm, Direction::SIDES),
            ];
            let mut leaves: Vec<Constraint> = kinds
                .iter()
                .flat_map(|(k, ds)| ds.map(|d| Constraint::new(*k, r, d)))
                .collect();
            // Direction::SIDES is up, down, left, right; slots go by quarter turns.
            leaves.sort_by_key(|c| (c.kind, c.direction.quarter_turns()));
            leaves.push(Constraint::new(ConstraintKind::Align, r, Direction::Null));
            leaves.push(Constraint::new(ConstraintKind::Face, r, Direction::Null));
            for c in leaves {
                let slot = self.leaf_slot(&c);
                debug_assert_eq!(rows.len(), 4 * slot);
                let mut spans = [RowSpan::EMPTY; 4];
                self.leaf_region(&c, |k, x, y| {
                    if let (Some((j0, j1)), Some((i0, i1))) =
                        (self.column_span(x), self.row_span(y))
                    {
                        spans[k] = RowSpan::new(i0, i1);
                        let at = (4 * slot + k) * stride;
                        set_columns(&mut cols[at..at + stride], j0, j1);
                    }
                });
                rows.extend(spans);
            }
        }
        self.leaf_rows = rows;
        self.leaf_cols = cols;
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
            leaves: Vec::new(),
            ops: Vec::new(),
            stack: Vec::new(),
            hulls: Vec::new(),
            breaks: Vec::new(),
            own: Mask::empty(0, 0),
            dirty: [None; 4],
        }
    }

    /// The plain evaluation (one full mask per tree node), kept to check the
    /// row-run executor against.
    #[cfg(test)]
    fn run_by_masks(&self, program: &Program) -> Mask {
        let mut out = self.empty_mask();
        match program {
            Program::Leaf(c) => self.constraint_mask_into(c, &mut out),
            Program::And(a, b) | Program::Or(a, b) => {
                out = self.run_by_masks(a);
                let rhs = self.run_by_masks(b);
                if matches!(program, Program::And(..)) {
                    out.and_assign(&rhs);
                } else {
                    out.or_assign(&rhs);
                }
            }
        }
        out
    }

    fn empty_mask(&self) -> Mask {
        Mask::empty(self.grid.width, self.grid.height)
    }

    /// Columns (or rows) whose centre lies in `[lo, hi]`, as an inclusive range.
    /// The index is first estimated from the grid formula, then moved until
    /// the exact comparisons on the stored centres agree, so the result is
    /// the same as scanning every centre.
    fn span(centres: &[f64], origin: f64, r: f64, band: Band) -> Option<(usize, usize)> {
        let n = centres.len();
        let estimate = |v: f64| v.max(0.0).min(n as f64) as usize;
        let mut first = estimate(((band.lo - origin) / r - 0.5).ceil());
        while first > 0 && centres[first - 1] >= band.lo {
            first -= 1;
        }
        while first < n && centres[first] < band.lo {
            first += 1;
        }
        let mut end = estimate(((band.hi - origin) / r - 0.5).floor() + 1.0);
        while end > 0 && centres[end - 1] > band.hi {
            end -= 1;
        }
        while end < n && centres[end] <= band.hi {
            end += 1;
        }
        (first < end).then(|| (first, end - 1))
    }

    fn column_span(&self, band: Band) -> Option<(usize, usize)> {
        Self::span(&self.xs, self.grid.xmin, self.grid.resolution, band)
    }

    fn row_span(&self, band: Band) -> Option<(usize, usize)> {
        Self::span(&self.ys, self.grid.ymin, self.grid.resolution, band)
    }

    fn fill(&self, out: &mut Mask, k: usize, x: Band, y: Band) {
        if let (Some((j0, j1)), Some((i0, i1))) = (self.column_span(x), self.row_span(y)) {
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

/// Executes programs on one context, reusing scratch buffers between calls.
///
/// Every leaf is at most one rectangle per orientation, so along the rows of
/// one orientation the set of leaves that cover a row changes only at the
/// leaves' first and last rows. The tree is evaluated once per run of equal
/// rows, on one row of column words, and the result is written (ANDed with
/// validity) into each row of the run. The cost is a few word operations per
/// breakpoint instead of a full-mask pass per tree node.
pub struct Executor<'a> {
    ctx: &'a ExecContext,
    /// Per leaf of the program (in order), its index in the leaf tables.
    leaves: Vec<usize>,
    /// The program in postfix order.
    ops: Vec<Op>,
    /// One row chunk per stack slot.
    stack: Vec<u64>,
    hulls: Vec<[RowSpan; 4]>,
    breaks: Vec<u32>,
    /// The mask of [`run_reused`](Executor::run_reused), and per
    /// orientation the rows its last run wrote.
    own: Mask,
    dirty: [Option<(usize, usize)>; 4],
}

impl<'a> Executor<'a> {
    /// The program's mask AND validity, in a new mask. The program must have
    /// been checked ([`ExecContext::check`]); unchecked references panic.
    pub fn run(&mut self, program: &Program) -> Mask {
        let mut out = self.ctx.empty_mask();
        self.write(program, &mut out);
        out
    }

    /// Like [`run`](Self::run), writing into `out` (which must be on this grid).
    pub fn run_into(&mut self, program: &Program, out: &mut Mask) {
        out.clear();
        self.write(program, out);
    }

    /// Like [`run`](Self::run), into the executor's own mask. Only the rows
    /// the last run wrote are cleared first, not the whole mask: most masks
    /// are a few bands, and clearing a room-sized mask would otherwise cost
    /// more than executing the program. For the many programs that are
    /// looked at once (counted, tested, then dropped).
    pub fn run_reused(&mut self, program: &Program) -> &Mask {
        let mut out = std::mem::replace(&mut self.own, Mask::empty(0, 0));
        if out.width() != self.ctx.grid.width || out.height() != self.ctx.grid.height {
            out = self.ctx.empty_mask();
        } else {
            for (k, dirty) in self.dirty.iter().enumerate() {
                if let Some((lo, hi)) = *dirty {
                    out.rows_mut(k, lo, hi + 1).fill(0);
                }
            }
        }
        self.dirty = self.write(program, &mut out);
        self.own = out;
        &self.own
    }

    /// Writes the program's rows into `out`, which must be empty; returns
    /// per orientation the rows it wrote (an inclusive hull).
    fn write(&mut self, program: &Program, out: &mut Mask) -> [Option<(usize, usize)>; 4] {
        let ctx = self.ctx;
        self.leaves.clear();
        self.ops.clear();
        let height = postfix(program, ctx, &mut self.leaves, &mut self.ops);
        self.stack.clear();
        self.stack.resize(height * ctx.chunk_words, 0);
        match ctx.chunk_words {
            1 => self.sweep::<1>(out),
            2 => self.sweep::<2>(out),
            3 => self.sweep::<3>(out),
            _ => self.sweep::<4>(out),
        }
    }

    /// The row-run sweep with rows cut into chunks of `W` words.
    fn sweep<const W: usize>(&mut self, out: &mut Mask) -> [Option<(usize, usize)>; 4] {
        let ctx = self.ctx;
        let (wpr, chunks) = (ctx.grid.width.div_ceil(64), ctx.chunks);
        let rows = &ctx.leaf_rows[..];
        let cols = ctx.leaf_cols.as_chunks::<W>().0;
        let stack = self.stack.as_chunks_mut::<W>().0;
        let mut written = [None; 4];
        let hulls = row_hulls(&self.ops, rows, &mut self.hulls);
        for (k, written) in written.iter_mut().enumerate() {
            // Rows outside the hull the tree allows (leaf spans; `and`
            // intersects, `or` joins) are empty; only the rows inside are evaluated.
            let hull = hulls[k];
            if hull.is_empty() {
                continue;
            }
            let (lo, end) = (hull.lo, hull.hi + 1);
            self.breaks.clear();
            self.breaks.extend([lo, end]);
            for &leaf in &self.leaves {
                let span = rows[leaf + k];
                if !span.is_empty() {
                    self.breaks
                        .extend([span.lo.clamp(lo, end), (span.hi + 1).clamp(lo, end)]);
                }
            }
            self.breaks.sort_unstable();
            self.breaks.dedup();
            for b in 1..self.breaks.len() {
                let (start, end) = (self.breaks[b - 1] as usize, self.breaks[b] as usize);
                let target = out.rows_mut(k, start, end);
                let valid = ctx.validity.rows(k, start, end);
                let mut any = false;
                for c in 0..chunks {
                    let at = Cursor {
                        k,
                        row: start as u32,
                        chunks,
                        chunk: c,
                    };
                    let pattern = eval_chunk::<W>(&self.ops, rows, cols, at, stack);
                    if pattern.iter().all(|&p| p == 0) {
                        continue;
                    }
                    any = true;
                    if chunks == 1 {
                        and_rows::<W>(target, valid, &pattern);
                    } else {
                        let words = c * W..((c + 1) * W).min(wpr);
                        for (o, v) in target.chunks_exact_mut(wpr).zip(valid.chunks_exact(wpr)) {
                            for (w, p) in words.clone().zip(pattern) {
                                o[w] = p & v[w];
                            }
                        }
                    }
                }
                if any {
                    *written = Some(match *written {
                        Some((first, _)) => (first, end - 1),
                        None => (start, end - 1),
                    });
                }
            }
        }
        written
    }

    pub fn context(&self) -> &'a ExecContext {
        self.ctx
    }
}

/// One step of a program in postfix order.
#[derive(Clone, Copy, Debug)]
enum Op {
    /// Push the leaf at this index of the leaf tables.
    Leaf(usize),
    And,
    Or,
}

/// Appends the program's leaves (in order) and postfix ops; returns the
/// stack height its evaluation needs.
fn postfix(node: &Program, ctx: &ExecContext, leaves: &mut Vec<usize>, ops: &mut Vec<Op>) -> usize {
    match node {
        Program::Leaf(c) => {
            let at = 4 * ctx.leaf_slot(c);
            ops.push(Op::Leaf(at));
            leaves.push(at);
            1
        }
        Program::And(a, b) | Program::Or(a, b) => {
            let left = postfix(a, ctx, leaves, ops);
            let right = postfix(b, ctx, leaves, ops);
            ops.push(if matches!(node, Program::And(..)) {
                Op::And
            } else {
                Op::Or
            });
            left.max(right + 1)
        }
    }
}

/// An inclusive range of rows; empty when `lo > hi`. [`RowSpan::EMPTY`] is
/// the identity of [`join`](RowSpan::join) and absorbs in
/// [`meet`](RowSpan::meet), so hulls need no branches.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RowSpan {
    lo: u32,
    hi: u32,
}

impl RowSpan {
    const EMPTY: RowSpan = RowSpan {
        lo: u32::MAX,
        hi: 0,
    };

    fn new(i0: usize, i1: usize) -> RowSpan {
        // Grids have at most 4096 rows (`placer_scene::Grid`).
        RowSpan {
            lo: i0 as u32,
            hi: i1 as u32,
        }
    }

    fn is_empty(self) -> bool {
        self.lo > self.hi
    }

    fn contains(self, row: u32) -> bool {
        self.lo <= row && row <= self.hi
    }

    fn meet(self, other: RowSpan) -> RowSpan {
        RowSpan {
            lo: self.lo.max(other.lo),
            hi: self.hi.min(other.hi),
        }
    }

    fn join(self, other: RowSpan) -> RowSpan {
        if self.is_empty() {
            return other;
        }
        if other.is_empty() {
            return self;
        }
        RowSpan {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }
}

/// Per orientation, the rows the tree can set, as an inclusive hull: a leaf
/// gives its span, `and` the intersection, `or` the smallest range holding
/// both.
fn row_hulls(ops: &[Op], rows: &[RowSpan], stack: &mut Vec<[RowSpan; 4]>) -> [RowSpan; 4] {
    stack.clear();
    for op in ops {
        match *op {
            Op::Leaf(l) => stack.push([rows[l], rows[l + 1], rows[l + 2], rows[l + 3]]),
            Op::And | Op::Or => {
                let b = stack.pop().expect("postfix is well formed");
                let a = stack.last_mut().expect("postfix is well formed");
                for k in 0..4 {
                    a[k] = if matches!(op, Op::And) {
                        a[k].meet(b[k])
                    } else {
                        a[k].join(b[k])
                    };
                }
            }
        }
    }
    stack.pop().expect("a program has a leaf")
}

/// Where [`eval_chunk`] evaluates: orientation, row, and which of the
/// row's chunks.
#[derive(Clone, Copy)]
struct Cursor {
    k: usize,
    row: u32,
    chunks: usize,
    chunk: usize,
}

/// Evaluates the postfix program on one row chunk.
fn eval_chunk<const W: usize>(
    ops: &[Op],
    rows: &[RowSpan],
    cols: &[[u64; W]],
    at: Cursor,
    stack: &mut [[u64; W]],
) -> [u64; W] {
    let mut top = 0;
    for op in ops {
        match *op {
            Op::Leaf(l) => {
                let slot = l + at.k;
                stack[top] = if rows[slot].contains(at.row) {
                    cols[slot * at.chunks + at.chunk]
                } else {
                    [0; W]
                };
                top += 1;
            }
            Op::And => {
                top -= 1;
                let right = stack[top];
                let left = &mut stack[top - 1];
                for w in 0..W {
                    left[w] &= right[w];
                }
            }
            Op::Or => {
                top -= 1;
                let right = stack[top];
                let left = &mut stack[top - 1];
                for w in 0..W {
                    left[w] |= right[w];
                }
            }
        }
    }
    stack[0]
}

/// `target[row] = pattern & valid[row]` for rows of `W` words (a fixed
/// width lets the compiler unroll and vectorise the common room sizes).
fn and_rows<const W: usize>(target: &mut [u64], valid: &[u64], p: &[u64; W]) {
    for (o, v) in target.chunks_exact_mut(W).zip(valid.chunks_exact(W)) {
        for w in 0..W {
            o[w] = p[w] & v[w];
        }
    }
}

/// Sets columns `j0..=j1` in a row of words.
fn set_columns(words: &mut [u64], j0: usize, j1: usize) {
    let (w0, w1) = (j0 / 64, j1 / 64);
    for (w, word) in words.iter_mut().enumerate().take(w1 + 1).skip(w0) {
        let lo = if w == w0 { j0 % 64 } else { 0 };
        let hi = if w == w1 { j1 % 64 } else { 63 };
        *word |= (u64::MAX >> (63 - hi)) & (u64::MAX << lo);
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

    /// The bedroom's furniture in a room `length` metres long, so rows span
    /// one to several chunks of words.
    fn long_room(length: f64) -> Scene {
        let text = r#"{"floor":[[0,0],[L,0],[L,3],[0,3]],
            "objects":[{"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0},
                       {"category":"double_bed","size":[1.6,2.0],"position":[M,2.0],"heading":180},
                       {"category":"nightstand","size":[0.5,0.4],"position":[N,2.8],"heading":180}]}"#
            .replace('L', &length.to_string())
            .replace('M', &(length - 3.0).to_string())
            .replace('N', &(length - 1.9).to_string());
        parse_scene(&text, "long").unwrap()
    }

    #[test]
    fn row_runs_agree_with_full_mask_evaluation() {
        // 80 cells (two words a row), 150 (three), 300 (two chunks, the
        // second partial) and 520 (three chunks) wide.
        for s in [bedroom(), long_room(7.5), long_room(15.0), long_room(26.0)] {
            row_runs_agree_on(&s);
        }
    }

    fn row_runs_agree_on(s: &Scene) {
        let c = ctx(s);
        let mut seed = 12345u64;
        let mut next = move |n: usize| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize % n
        };
        let mut executor = c.executor();
        let mut reused = c.executor();
        for _ in 0..500 {
            fn random(next: &mut impl FnMut(usize) -> usize, depth: usize) -> Program {
                if depth == 1 || next(3) == 0 {
                    let kind = ConstraintKind::ALL[next(4)];
                    let reference = if kind == ConstraintKind::ReachableByArm {
                        Reference::Object(1)
                    } else if next(2) == 0 {
                        Reference::Wall(next(4))
                    } else {
                        Reference::Object(next(3))
                    };
                    let direction = if kind.takes_side() {
                        Direction::SIDES[next(4)]
                    } else {
                        Direction::Null
                    };
                    return Program::leaf(kind, reference, direction);
                }
                let (a, b) = (random(next, depth - 1), random(next, depth - 1));
                if next(2) == 0 {
                    Program::and(a, b)
                } else {
                    Program::or(a, b)
                }
            }
            let p = random(&mut next, 4);
            let mut expect = c.run_by_masks(&p);
            expect.and_assign(c.validity());
            assert_eq!(executor.run(&p), expect, "{p}");
            // The reused mask, cleared only where the previous program wrote.
            assert_eq!(reused.run_reused(&p), &expect, "{p}");
            let mut dirty = expect.clone();
            dirty.fill_orientation(next(4));
            executor.run_into(&p, &mut dirty);
            assert_eq!(dirty, expect, "{p}");
        }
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
