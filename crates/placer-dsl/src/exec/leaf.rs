//! Leaf regions: the bands of `docs/dsl.md` for each leaf kind, turned into
//! ranges of rows and columns on the grid.

use placer_scene::AxisBox;

use super::ExecContext;
use super::sweep::RowSpan;
use crate::mask::Mask;
#[cfg(test)]
use crate::program::Program;
use crate::program::{Constraint, ConstraintKind, Reference};
use crate::{
    ATTACH_DISTANCE, ATTACH_SINK, CENTRED_DISTANCE, NEAR_MAX, NEAR_MIN, REACH_MAX, REACH_MIN,
};

/// Cache slots per reference: every kind's [`ConstraintKind::slots`], laid
/// out in [`ConstraintKind::ALL`] order.
pub(super) const LEAVES_PER_REFERENCE: usize = first_slot(ConstraintKind::ALL.len());

/// The first slot of the `n`-th kind of [`ConstraintKind::ALL`] (at `n` =
/// the number of kinds: the slots of all of them).
const fn first_slot(n: usize) -> usize {
    let (mut sum, mut i) = (0, 0);
    while i < n {
        sum += ConstraintKind::ALL[i].slots();
        i += 1;
    }
    sum
}

/// A leaf on the grid: per orientation its region is one rectangle (or
/// none), given as its rows and columns (inclusive).
#[derive(Clone, Copy, Debug)]
pub(super) struct LeafRects {
    /// Empty in the orientations the region misses.
    pub(super) rows: [RowSpan; 4],
    /// Meaningful where `rows` is not empty.
    pub(super) cols: [(usize, usize); 4],
}

/// A closed interval of cell centres along one axis.
#[derive(Clone, Copy)]
struct Band {
    lo: f64,
    hi: f64,
}

impl ExecContext {
    /// How many rectangles (per orientation) a leaf's region is made of:
    /// `near` and `far` are rings and complements of boxes, four parts each.
    pub(super) fn leaf_parts(c: &Constraint) -> usize {
        c.kind.parts()
    }

    /// Index of part `part` of a (checked) constraint's slots in [`ExecContext::leaves`].
    pub(super) fn leaf_slot(&self, c: &Constraint, part: usize) -> usize {
        let r = match c.reference {
            Reference::Wall(i) => i,
            Reference::Object(i) => self.walls.len() + i,
        };
        // Every kind has its own run of slots; sided kinds always carry a
        // side once checked (`ConstraintKind::allows`).
        let side = c.direction.quarter_turns().unwrap_or(0);
        let code = first_slot(c.kind.index()) + side * c.kind.parts() + part;
        r * LEAVES_PER_REFERENCE + code
    }

    /// The rectangles of leaf `c` (in slot `slot`), found on first use. The
    /// constraint must have been checked.
    pub(super) fn leaf_rects(&self, slot: usize, c: &Constraint, part: usize) -> &LeafRects {
        self.leaves[slot].get_or_init(|| self.build_leaf_rects(c, part))
    }

    /// How many leaf slots the scene has.
    pub(super) fn leaf_slots(&self) -> usize {
        self.leaves.len()
    }

    /// The rectangle of part `part` of the leaf in each orientation (a
    /// leaf region emits its parts in order, orientation by orientation).
    pub(super) fn build_leaf_rects(&self, c: &Constraint, part: usize) -> LeafRects {
        let mut rects = LeafRects {
            rows: [RowSpan::EMPTY; 4],
            cols: [(0, 0); 4],
        };
        let mut seen = [0usize; 4];
        self.leaf_region(c, |k, x, y| {
            let this = seen[k];
            seen[k] += 1;
            if this != part {
                return;
            }
            if let (Some(cols), Some((i0, i1))) = (self.column_span(x), self.row_span(y)) {
                rects.rows[k] = RowSpan::new(i0, i1);
                rects.cols[k] = cols;
            }
        });
        rects
    }

    /// Columns (or rows) whose centre lies in `[lo, hi]`, as an inclusive range.
    /// The index is first estimated from the grid formula, then moved until
    /// the exact comparisons on the stored centres agree, so the result is
    /// the same as scanning every centre.
    fn span(centres: &[f64], origin: f64, r: f64, band: Band) -> Option<(usize, usize)> {
        let n = centres.len();
        // About how many centres lie below v. Only a starting point, so a
        // plain truncation (`as` saturates: NaN and negatives give 0) will
        // do where `ceil` / `floor` would cost a library call.
        let estimate = |v: f64| (((v - origin) / r + 0.5) as usize).min(n);
        let mut first = estimate(band.lo);
        while first > 0 && centres[first - 1] >= band.lo {
            first -= 1;
        }
        while first < n && centres[first] < band.lo {
            first += 1;
        }
        let mut end = estimate(band.hi);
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
        let e = if d.is_multiple_of(2) { qy } else { qx };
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
        if d.is_multiple_of(2) {
            (lateral, normal)
        } else {
            (normal, lateral)
        }
    }

    /// The four boxes (x band, y band) of centres in orientation `k` whose
    /// footprint's L∞ gap to `b` is in `(lo, hi]`: top, bottom, left,
    /// right. `near` is `(NEAR_MIN, NEAR_MAX]`, `far` `(NEAR_MAX, inf)`. A
    /// strict bound is the closed bound at the next float; an infinite `hi`
    /// grows the outer box to the whole plane.
    fn gap_ring(&self, k: usize, b: &AxisBox, lo: f64, hi: f64) -> [(Band, Band); 4] {
        let (qx, qy) = self.half[k];
        let grown = |g: f64| {
            (
                (b.x0 - qx) - g,
                (b.x1 + qx) + g,
                (b.y0 - qy) - g,
                (b.y1 + qy) + g,
            )
        };
        let band = |lo: f64, hi: f64| Band { lo, hi };
        let (ox0, ox1, oy0, oy1) = grown(hi);
        let (ix0, ix1, iy0, iy1) = grown(lo);
        if ix0 > ix1 || iy0 > iy1 {
            // A negative `lo` below the box's half-extent shrinks it to
            // nothing: the whole grown box, as four copies of itself.
            return [(band(ox0, ox1), band(oy0, oy1)); 4];
        }
        [
            (band(ox0, ox1), band(iy1.next_up(), oy1)),
            (band(ox0, ox1), band(oy0, iy0.next_down())),
            (band(ox0, ix0.next_down()), band(iy0, iy1)),
            (band(ix1.next_up(), ox1), band(iy0, iy1)),
        ]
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
            ConstraintKind::Centred => {
                let all = Band {
                    lo: f64::NEG_INFINITY,
                    hi: f64::INFINITY,
                };
                let around = |c: f64| Band {
                    lo: c - CENTRED_DISTANCE,
                    hi: c + CENTRED_DISTANCE,
                };
                // The centre line runs along the reference's front axis.
                for k in 0..4 {
                    if r.orientation.is_multiple_of(2) {
                        emit(k, around((b.x0 + b.x1) * 0.5), all);
                    } else {
                        emit(k, all, around((b.y0 + b.y1) * 0.5));
                    }
                }
            }
            ConstraintKind::Near | ConstraintKind::Far | ConstraintKind::Gap => {
                let (lo, hi) = match c.kind {
                    ConstraintKind::Near => (NEAR_MIN, NEAR_MAX),
                    ConstraintKind::Far => (NEAR_MAX, f64::INFINITY),
                    _ => c.band.metres(),
                };
                for k in 0..4 {
                    for (x, y) in self.gap_ring(k, &b, lo, hi) {
                        emit(k, x, y);
                    }
                }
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
                    if d.is_multiple_of(2) {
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
        self.leaf_region(c, |k, x, y| {
            if let (Some((j0, j1)), Some((i0, i1))) = (self.column_span(x), self.row_span(y)) {
                out.fill_rect(k, i0, i1, j0, j1);
            }
        });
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

    /// The plain evaluation (one full mask per tree node), kept to check the
    /// row-run executor against.
    #[cfg(test)]
    pub(super) fn run_by_masks(&self, program: &Program) -> Mask {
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
}

/// Sets columns `j0..=j1` in a row of words.
pub(super) fn set_columns(words: &mut [u64], j0: usize, j1: usize) {
    let (w0, w1) = (j0 / 64, j1 / 64);
    for (w, word) in words.iter_mut().enumerate().take(w1 + 1).skip(w0) {
        let lo = if w == w0 { j0 % 64 } else { 0 };
        let hi = if w == w1 { j1 % 64 } else { 63 };
        *word |= (u64::MAX >> (63 - hi)) & (u64::MAX << lo);
    }
}
