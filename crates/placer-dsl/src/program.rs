//! Program trees: binary `and` / `or` nodes over constraint leaves, and the
//! tree edits self-training needs (leaf removal, orientation splits).

use std::fmt;

mod canonical;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ConstraintKind {
    Attach,
    ReachableByArm,
    Align,
    Face,
    /// The query's centre on the reference's centre line (DSL v2).
    Centred,
    /// A gap to the reference in (0.15, 1.0] m (DSL v2).
    Near,
    /// A gap to the reference over 1.0 m (DSL v2).
    Far,
    /// A gap to the reference in a band the leaf names, `(lo, hi]` in
    /// centimetres (in no grammar: counted templates write it, no model
    /// decodes it).
    Gap,
}

impl ConstraintKind {
    /// Every leaf kind this build executes, in model-id order.
    pub const ALL: [ConstraintKind; 8] = [
        ConstraintKind::Attach,
        ConstraintKind::ReachableByArm,
        ConstraintKind::Align,
        ConstraintKind::Face,
        ConstraintKind::Centred,
        ConstraintKind::Near,
        ConstraintKind::Far,
        ConstraintKind::Gap,
    ];
    /// The v2 grammar's kinds, frozen: a kind added to [`Self::ALL`] later
    /// does not change what a v2 checkpoint decodes or executes.
    pub const V2: [ConstraintKind; 7] = [
        ConstraintKind::Attach,
        ConstraintKind::ReachableByArm,
        ConstraintKind::Align,
        ConstraintKind::Face,
        ConstraintKind::Centred,
        ConstraintKind::Near,
        ConstraintKind::Far,
    ];
    /// The paper's leaf kinds (the shipped model's grammar).
    pub const PAPER: [ConstraintKind; 4] = [
        ConstraintKind::Attach,
        ConstraintKind::ReachableByArm,
        ConstraintKind::Align,
        ConstraintKind::Face,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ConstraintKind::Attach => "attach",
            ConstraintKind::ReachableByArm => "reachable_by_arm",
            ConstraintKind::Align => "align",
            ConstraintKind::Face => "face",
            ConstraintKind::Centred => "centred",
            ConstraintKind::Near => "near",
            ConstraintKind::Far => "far",
            ConstraintKind::Gap => "gap",
        }
    }

    /// How many rectangles (per orientation) a leaf's region is made of:
    /// `near`, `far` and `gap` are rings and complements of boxes, four
    /// parts each.
    pub const fn parts(self) -> usize {
        match self {
            ConstraintKind::Near | ConstraintKind::Far | ConstraintKind::Gap => 4,
            ConstraintKind::Attach
            | ConstraintKind::ReachableByArm
            | ConstraintKind::Align
            | ConstraintKind::Face
            | ConstraintKind::Centred => 1,
        }
    }

    /// The cache slots one reference gives a leaf of this kind: one per
    /// side it may take, times its parts. The executor's slot layout is
    /// derived from this (`exec/leaf.rs`), so a new kind cannot share
    /// another's slots. A `gap` leaf has none: its band is part of the
    /// leaf, so the executor keeps its rectangles by the whole constraint.
    pub const fn slots(self) -> usize {
        if matches!(self, ConstraintKind::Gap) {
            return 0;
        }
        let sides = if self.takes_side() { 4 } else { 1 };
        sides * self.parts()
    }

    /// Whether the leaf names a band of gaps (`gap(ref,lo,hi)`).
    pub const fn takes_band(self) -> bool {
        matches!(self, ConstraintKind::Gap)
    }

    /// Location constraints take a side; orientation constraints take `null`.
    pub const fn takes_side(self) -> bool {
        matches!(
            self,
            ConstraintKind::Attach | ConstraintKind::ReachableByArm
        )
    }

    pub fn allows(self, direction: Direction) -> bool {
        self.takes_side() == (direction != Direction::Null)
    }

    /// Whether the reference must hold humans (`reachable_by_arm`).
    pub fn needs_human_reference(self) -> bool {
        match self {
            ConstraintKind::ReachableByArm => true,
            ConstraintKind::Attach
            | ConstraintKind::Align
            | ConstraintKind::Face
            | ConstraintKind::Centred
            | ConstraintKind::Near
            | ConstraintKind::Far
            | ConstraintKind::Gap => false,
        }
    }

    pub fn from_name(name: &str) -> Option<ConstraintKind> {
        ConstraintKind::ALL.into_iter().find(|k| k.name() == name)
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// A direction in the reference's own frame (`up` = its front).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Direction {
    Up,
    Down,
    Left,
    Right,
    Null,
}

impl Direction {
    pub const SIDES: [Direction; 4] = [
        Direction::Up,
        Direction::Down,
        Direction::Left,
        Direction::Right,
    ];
    pub const ALL: [Direction; 5] = [
        Direction::Up,
        Direction::Down,
        Direction::Left,
        Direction::Right,
        Direction::Null,
    ];

    pub fn from_name(name: &str) -> Option<Direction> {
        Direction::ALL.into_iter().find(|d| d.name() == name)
    }

    /// The same side in a mirrored room (left and right swap).
    pub fn mirrored(self) -> Direction {
        match self {
            Direction::Left => Direction::Right,
            Direction::Right => Direction::Left,
            d @ (Direction::Up | Direction::Down | Direction::Null) => d,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
            Direction::Left => "left",
            Direction::Right => "right",
            Direction::Null => "null",
        }
    }

    /// Quarter turns clockwise from the reference's front.
    pub fn quarter_turns(self) -> Option<usize> {
        match self {
            Direction::Up => Some(0),
            Direction::Right => Some(1),
            Direction::Down => Some(2),
            Direction::Left => Some(3),
            Direction::Null => None,
        }
    }

    /// The side of a reference with orientation `k_ref` facing world direction `d`.
    pub fn from_world(k_ref: usize, d: usize) -> Direction {
        match (d + 4 - k_ref % 4) % 4 {
            0 => Direction::Up,
            1 => Direction::Right,
            2 => Direction::Down,
            _ => Direction::Left,
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// What a constraint is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reference {
    Wall(usize),
    Object(usize),
}

impl fmt::Display for Reference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Reference::Wall(i) => write!(f, "wall{i}"),
            Reference::Object(i) => write!(f, "obj{i}"),
        }
    }
}

/// A `gap` leaf's band of L∞ gaps, `(lo, hi]`, in whole centimetres so
/// that leaves compare, hash and print exactly; `hi` is `None` for no upper
/// bound. A negative gap is an overlap (a chair tucked under a table).
/// Every other kind carries [`GapBand::NONE`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct GapBand {
    pub lo_cm: i16,
    pub hi_cm: Option<i16>,
}

impl GapBand {
    pub const NONE: GapBand = GapBand {
        lo_cm: 0,
        hi_cm: None,
    };

    /// The bounds in metres (`hi` infinite when open).
    pub fn metres(self) -> (f64, f64) {
        let hi = self.hi_cm.map_or(f64::INFINITY, |h| f64::from(h) / 100.0);
        (f64::from(self.lo_cm) / 100.0, hi)
    }
}

impl fmt::Display for GapBand {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = |cm: i16| {
            let sign = if cm < 0 { "-" } else { "" };
            let a = cm.unsigned_abs();
            format!("{sign}{}.{:02}", a / 100, a % 100)
        };
        match self.hi_cm {
            Some(h) => write!(f, "{},{}", m(self.lo_cm), m(h)),
            None => write!(f, "{},inf", m(self.lo_cm)),
        }
    }
}

/// One leaf: `kind(reference, direction)`, or `gap(reference, lo, hi)`;
/// the query is implicit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Constraint {
    pub kind: ConstraintKind,
    pub reference: Reference,
    pub direction: Direction,
    pub band: GapBand,
}

impl Constraint {
    pub fn new(kind: ConstraintKind, reference: Reference, direction: Direction) -> Constraint {
        Constraint {
            kind,
            reference,
            direction,
            band: GapBand::NONE,
        }
    }

    /// `gap(reference, lo, hi)`.
    pub fn gap(reference: Reference, band: GapBand) -> Constraint {
        Constraint {
            band,
            ..Constraint::new(ConstraintKind::Gap, reference, Direction::Null)
        }
    }
}

impl fmt::Display for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.kind.takes_side() {
            write!(
                f,
                "{}({},{})",
                self.kind.name(),
                self.reference,
                self.direction.name()
            )
        } else if self.kind.takes_band() {
            write!(f, "{}({},{})", self.kind.name(), self.reference, self.band)
        } else {
            write!(f, "{}({})", self.kind.name(), self.reference)
        }
    }
}

/// A CSG tree over constraint masks.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Program {
    Leaf(Constraint),
    And(Box<Program>, Box<Program>),
    Or(Box<Program>, Box<Program>),
}

impl fmt::Display for Program {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Program::Leaf(c) => write!(f, "{c}"),
            Program::And(a, b) => write!(f, "and({a},{b})"),
            Program::Or(a, b) => write!(f, "or({a},{b})"),
        }
    }
}

impl Program {
    pub fn leaf(kind: ConstraintKind, reference: Reference, direction: Direction) -> Program {
        Program::Leaf(Constraint::new(kind, reference, direction))
    }

    pub fn and(a: Program, b: Program) -> Program {
        Program::And(Box::new(a), Box::new(b))
    }

    pub fn or(a: Program, b: Program) -> Program {
        Program::Or(Box::new(a), Box::new(b))
    }

    /// `and` of all, left-folded; `None` for no programs.
    pub fn all_of(programs: impl IntoIterator<Item = Program>) -> Option<Program> {
        programs.into_iter().reduce(Program::and)
    }

    /// `or` of all, left-folded; `None` for no programs.
    pub fn any_of(programs: impl IntoIterator<Item = Program>) -> Option<Program> {
        programs.into_iter().reduce(Program::or)
    }

    /// The cells at least `need` of `programs` set: the `or` of the `and`
    /// of every `need` of them (masks are cell-wise, so this is the vote
    /// exactly), in canonical form, which drops the repeats of programs
    /// that agree, nested balanced ([`Program::balanced`]) so that it parses
    /// back. `None` when `need` is 0 or more than there are programs.
    pub fn at_least(need: usize, programs: &[Program]) -> Option<Program> {
        if need == 0 || need > programs.len() {
            return None;
        }
        let mut terms = Vec::new();
        let mut pick: Vec<usize> = (0..need).collect();
        loop {
            terms.push(Program::all_of(pick.iter().map(|&i| programs[i].clone()))?);
            // The next `need`-subset in lexicographic order.
            let Some(i) = (0..need)
                .rev()
                .find(|&i| pick[i] < programs.len() - need + i)
            else {
                break;
            };
            pick[i] += 1;
            for j in i + 1..need {
                pick[j] = pick[j - 1] + 1;
            }
        }
        Program::any_of(terms).map(|p| p.canonical().balanced())
    }

    /// Leaves in order of appearance (in-order = prefix order for leaves).
    pub fn leaves(&self) -> Vec<Constraint> {
        let mut out = Vec::new();
        self.visit_leaves(&mut |c| out.push(*c));
        out
    }

    pub fn visit_leaves(&self, f: &mut impl FnMut(&Constraint)) {
        match self {
            Program::Leaf(c) => f(c),
            Program::And(a, b) | Program::Or(a, b) => {
                a.visit_leaves(f);
                b.visit_leaves(f);
            }
        }
    }

    pub fn num_leaves(&self) -> usize {
        match self {
            Program::Leaf(_) => 1,
            Program::And(a, b) | Program::Or(a, b) => a.num_leaves() + b.num_leaves(),
        }
    }

    /// A leaf has depth 1.
    pub fn depth(&self) -> usize {
        match self {
            Program::Leaf(_) => 1,
            Program::And(a, b) | Program::Or(a, b) => 1 + a.depth().max(b.depth()),
        }
    }

    /// Number of nodes: the length of the prefix structure sequence.
    pub fn num_nodes(&self) -> usize {
        2 * self.num_leaves() - 1
    }

    /// The program with leaf `index` (in-order) removed: its parent is
    /// replaced by the sibling. `None` when the program is that single leaf.
    pub fn without_leaf(&self, index: usize) -> Option<Program> {
        fn go(p: &Program, index: &mut usize) -> Option<Program> {
            match p {
                Program::Leaf(_) => {
                    if *index == 0 {
                        *index = usize::MAX;
                        None
                    } else {
                        *index -= 1;
                        Some(p.clone())
                    }
                }
                Program::And(a, b) | Program::Or(a, b) => {
                    let left = go(a, index);
                    let right = go(b, index);
                    match (left, right) {
                        (Some(l), Some(r)) => Some(match p {
                            Program::And(..) => Program::and(l, r),
                            _ => Program::or(l, r),
                        }),
                        (Some(x), None) | (None, Some(x)) => Some(x),
                        (None, None) => None,
                    }
                }
            }
        }
        let mut i = index;
        go(self, &mut i)
    }

    /// The program with leaf `index` (in-order) replaced by `leaf`; the
    /// program unchanged when it has no such leaf.
    pub fn with_leaf(&self, index: usize, leaf: Constraint) -> Program {
        fn go(p: &Program, index: &mut usize, leaf: Constraint) -> Program {
            match p {
                Program::Leaf(c) => {
                    let here = *index == 0;
                    *index = index.wrapping_sub(1);
                    Program::Leaf(if here { leaf } else { *c })
                }
                Program::And(a, b) => Program::and(go(a, index, leaf), go(b, index, leaf)),
                Program::Or(a, b) => Program::or(go(a, index, leaf), go(b, index, leaf)),
            }
        }
        let mut i = index;
        go(self, &mut i, leaf)
    }

    /// Every subtree, root first, then breadth-first (each node's left
    /// child before its right); the search relies on the root coming first.
    pub fn subtrees(&self) -> Vec<&Program> {
        self.breadth_first(|_| true)
    }

    /// The subtrees that hold no cell the program does not: the program
    /// and, in the order of [`Program::subtrees`], the children of every
    /// `or` among them. The child of an `and` holds more than its parent.
    pub fn or_parts(&self) -> Vec<&Program> {
        self.breadth_first(|p| matches!(p, Program::Or(..)))
    }

    /// The root, then breadth-first the children of the nodes `descend`
    /// takes.
    fn breadth_first(&self, descend: impl Fn(&Program) -> bool) -> Vec<&Program> {
        let mut out = vec![self];
        let mut i = 0;
        while i < out.len() {
            if let Program::And(a, b) | Program::Or(a, b) = out[i]
                && descend(out[i])
            {
                out.push(a);
                out.push(b);
            }
            i += 1;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn attach(i: usize) -> Program {
        Program::leaf(ConstraintKind::Attach, Reference::Wall(i), Direction::Up)
    }

    #[test]
    fn or_parts_leave_out_what_an_and_holds() {
        let p = Program::or(Program::and(attach(0), attach(1)), attach(2));
        let parts: Vec<String> = p.or_parts().iter().map(ToString::to_string).collect();
        assert_eq!(
            parts,
            [
                p.to_string(),
                "and(attach(wall0,up),attach(wall1,up))".into(),
                "attach(wall2,up)".into()
            ]
        );
        assert_eq!(p.subtrees().len(), 5);
    }

    #[test]
    fn a_leaf_is_replaced_in_place() {
        let p = Program::and(attach(0), Program::or(attach(1), attach(2)));
        let q = p.with_leaf(1, attach(5).leaves()[0]);
        assert_eq!(
            q.to_string(),
            "and(attach(wall0,up),or(attach(wall5,up),attach(wall2,up)))"
        );
        assert_eq!(p.with_leaf(3, attach(5).leaves()[0]), p);
    }

    #[test]
    fn leaf_removal_replaces_parent_with_sibling() {
        let p = Program::and(attach(0), Program::or(attach(1), attach(2)));
        assert_eq!(p.num_leaves(), 3);
        assert_eq!(p.depth(), 3);
        assert_eq!(p.without_leaf(0), Some(Program::or(attach(1), attach(2))));
        assert_eq!(p.without_leaf(2), Some(Program::and(attach(0), attach(1))));
        assert_eq!(attach(0).without_leaf(0), None);
        assert_eq!(p.subtrees().len(), p.num_nodes());
    }

    #[test]
    fn directions_map_between_frames() {
        for k in 0..4 {
            for d in Direction::SIDES {
                let world = (k + d.quarter_turns().unwrap()) % 4;
                assert_eq!(Direction::from_world(k, world), d);
            }
        }
        assert!(ConstraintKind::Attach.allows(Direction::Left));
        assert!(!ConstraintKind::Attach.allows(Direction::Null));
        assert!(ConstraintKind::Face.allows(Direction::Null));
        assert!(!ConstraintKind::Align.allows(Direction::Up));
    }
}
