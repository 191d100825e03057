//! The [`Executor`]: a program's postfix form evaluated once per run of rows
//! with the same active leaves, on fixed-width chunks of words.

use std::collections::HashMap;

use super::leaf::{LeafRects, set_columns};
use super::{ExecContext, deadline};
use crate::mask::Mask;
use crate::program::{Constraint, Program};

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
    /// The leaves this executor has met (their rectangles found by the
    /// context on first use), in one contiguous table the sweep reads
    /// directly and that outlives each run, so a program whose leaves are
    /// known only looks them up: per leaf n, its row span in orientation k
    /// at `4 * n + k`, and its columns as words, `chunks` chunks of
    /// `chunk_words` words (one stride) per orientation, at
    /// `(4 * n + k) * stride`.
    rows: Vec<RowSpan>,
    cols: Vec<u64>,
    /// Per leaf slot of the context, `4 * n` once the leaf is in the table.
    known: Vec<u32>,
    /// The same for `gap` leaves, which have no slot: by leaf and part.
    known_gaps: HashMap<(Constraint, usize), u32>,
    /// Per leaf of the program (in order), its `4 * n`.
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
    pub(super) fn new(ctx: &'a ExecContext) -> Executor<'a> {
        Executor {
            ctx,
            rows: Vec::new(),
            cols: Vec::new(),
            known: vec![u32::MAX; ctx.leaf_slots()],
            known_gaps: HashMap::new(),
            leaves: Vec::new(),
            ops: Vec::new(),
            stack: Vec::new(),
            hulls: Vec::new(),
            breaks: Vec::new(),
            own: Mask::empty(0, 0),
            dirty: [None; 4],
        }
    }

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
        let height = self.postfix(program);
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
        let rows = &self.rows[..];
        let cols = self.cols.as_chunks::<W>().0;
        let stack = self.stack.as_chunks_mut::<W>().0;
        let mut written = [None; 4];
        // Word operations done and not yet told to the deadline: told once
        // per program, or every `CHECK_EVERY` of them for a long one, so
        // short programs touch the deadline's thread-local only once.
        let mut spent = 0;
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
                spent += chunks * self.ops.len() + (end - start) * wpr;
                if spent >= deadline::CHECK_EVERY {
                    deadline::spend(spent);
                    spent = 0;
                }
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
        deadline::spend(spent);
        written
    }

    pub fn context(&self) -> &'a ExecContext {
        self.ctx
    }

    /// Appends the program's leaves (in order) and postfix ops, adding
    /// leaves this executor has not met to its table; returns the stack
    /// height the evaluation needs.
    /// Where part `part` of leaf `c` starts in the executor's table,
    /// tabulating it on first use.
    fn table_index(&mut self, c: &Constraint, part: usize) -> usize {
        if c.kind.slots() == 0 {
            if let Some(&at) = self.known_gaps.get(&(*c, part)) {
                return at as usize;
            }
            let at = self.tabulate(&self.ctx.build_leaf_rects(c, part));
            self.known_gaps.insert((*c, part), at);
            return at as usize;
        }
        let slot = self.ctx.leaf_slot(c, part);
        if self.known[slot] == u32::MAX {
            let rects = *self.ctx.leaf_rects(slot, c, part);
            self.known[slot] = self.tabulate(&rects);
        }
        self.known[slot] as usize
    }

    /// Appends a leaf's rectangles to the table; returns its `4 * n`.
    fn tabulate(&mut self, rects: &LeafRects) -> u32 {
        // At most 4 * parts per leaf of the programs run, far below u32::MAX.
        let at = self.rows.len() as u32;
        self.rows.extend(rects.rows);
        let stride = self.ctx.chunk_words * self.ctx.chunks;
        for k in 0..4 {
            let start = self.cols.len();
            self.cols.resize(start + stride, 0);
            if !rects.rows[k].is_empty() {
                let (j0, j1) = rects.cols[k];
                set_columns(&mut self.cols[start..], j0, j1);
            }
        }
        at
    }

    fn postfix(&mut self, node: &Program) -> usize {
        match node {
            Program::Leaf(c) => {
                // A leaf of several rectangles is the `or` of its parts.
                let parts = ExecContext::leaf_parts(c);
                for part in 0..parts {
                    let at = self.table_index(c, part);
                    self.ops.push(Op::Leaf(at));
                    self.leaves.push(at);
                    if part > 0 {
                        self.ops.push(Op::Or);
                    }
                }
                parts.min(2)
            }
            Program::And(a, b) | Program::Or(a, b) => {
                let left = self.postfix(a);
                let right = self.postfix(b);
                self.ops.push(if matches!(node, Program::And(..)) {
                    Op::And
                } else {
                    Op::Or
                });
                left.max(right + 1)
            }
        }
    }
}

/// One step of a program in postfix order.
#[derive(Clone, Copy, Debug)]
enum Op {
    /// Push the leaf whose orientation-0 row span is at this index of the
    /// executor's table.
    Leaf(usize),
    And,
    Or,
}

/// An inclusive range of rows; empty when `lo > hi`. [`RowSpan::EMPTY`] is
/// the identity of [`join`](RowSpan::join) and absorbs in
/// [`meet`](RowSpan::meet). `meet` is a plain max / min, so its empty
/// results can have any `lo > hi`; `join` therefore tests both sides for
/// emptiness rather than relying on a canonical empty value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct RowSpan {
    pub(super) lo: u32,
    pub(super) hi: u32,
}

impl RowSpan {
    pub(super) const EMPTY: RowSpan = RowSpan {
        lo: u32::MAX,
        hi: 0,
    };

    pub(super) fn new(i0: usize, i1: usize) -> RowSpan {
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
