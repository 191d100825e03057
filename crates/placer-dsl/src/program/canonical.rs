//! One written form per program, for training targets.
//!
//! `and` and `or` are commutative, associative and idempotent over masks, so
//! `and(a,and(b,c))`, `and(and(c,b),a)` and `and(a,and(b,and(c,a)))` all run
//! to the same mask, yet a generator taught all three must spread its
//! probability over forms that mean one thing. The canonical form flattens
//! each chain of one operator, writes its operands in a fixed order (leaves
//! first, in the order of [`Constraint`]'s fields, then compound terms by
//! their text), drops repeats, and folds them back from the left.

use super::{Constraint, Program};

impl Program {
    /// The canonical form of this program: the same mask, one way of
    /// writing it (see the module doc).
    pub fn canonical(&self) -> Program {
        let Some((is_and, operands)) = self.chain_operands() else {
            return self.clone();
        };
        let mut keyed: Vec<(Key, Program)> = operands
            .into_iter()
            .map(|p| {
                let c = p.canonical();
                (Key::of(&c), c)
            })
            .collect();
        keyed.sort_by(|a, b| a.0.cmp(&b.0));
        keyed.dedup_by(|a, b| a.1 == b.1);
        let terms = keyed.into_iter().map(|(_, p)| p);
        let folded = if is_and {
            Program::all_of(terms)
        } else {
            Program::any_of(terms)
        };
        folded.expect("a chain has at least two operands")
    }
}

impl Program {
    /// The same program with each chain of one operator nested as a
    /// balanced tree, its operands in order: a chain of n operands nests
    /// about log2(n) levels, not n, so long answers (a vote's `or` of
    /// terms, a template's bindings) stay inside the parser's 64 levels.
    pub fn balanced(&self) -> Program {
        let Some((is_and, operands)) = self.chain_operands() else {
            return self.clone();
        };
        let mut level: Vec<Program> = operands.iter().map(Program::balanced).collect();
        while level.len() > 1 {
            let mut next = Vec::with_capacity(level.len().div_ceil(2));
            let mut it = level.into_iter();
            while let Some(a) = it.next() {
                next.push(match it.next() {
                    Some(b) if is_and => Program::and(a, b),
                    Some(b) => Program::or(a, b),
                    None => a,
                });
            }
            level = next;
        }
        level.pop().expect("a chain has at least two operands")
    }
}

impl Program {
    /// Whether this is an `and` (else an `or`) and the operands of the
    /// chain of that operator rooted here; `None` for a leaf.
    fn chain_operands(&self) -> Option<(bool, Vec<Program>)> {
        let is_and = match self {
            Program::Leaf(_) => return None,
            Program::And(..) => true,
            Program::Or(..) => false,
        };
        let mut operands = Vec::new();
        chain(self, is_and, &mut operands);
        Some((is_and, operands))
    }
}

/// The operands of the chain of `and` (or `or`) nodes rooted at `p`.
fn chain(p: &Program, is_and: bool, out: &mut Vec<Program>) {
    match (p, is_and) {
        (Program::And(a, b), true) | (Program::Or(a, b), false) => {
            chain(a, is_and, out);
            chain(b, is_and, out);
        }
        _ => out.push(p.clone()),
    }
}

/// Where an operand goes: leaves before compound terms.
#[derive(PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    Leaf(Constraint),
    Compound(String),
}

impl Key {
    fn of(p: &Program) -> Key {
        match p {
            Program::Leaf(c) => Key::Leaf(*c),
            _ => Key::Compound(p.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::parse_program;

    fn canonical(text: &str) -> String {
        parse_program(text).unwrap().canonical().to_string()
    }

    #[test]
    fn every_writing_of_one_program_has_one_canonical_form() {
        let forms = [
            "and(attach(wall1,up),and(attach(obj1,left),align(obj1)))",
            "and(and(align(obj1),attach(obj1,left)),attach(wall1,up))",
            "and(attach(obj1,left),and(attach(wall1,up),and(align(obj1),attach(wall1,up))))",
        ];
        let first = canonical(forms[0]);
        for f in forms {
            assert_eq!(canonical(f), first, "{f}");
        }
        // Leaves first, and the form is a fixed point.
        assert_eq!(canonical(&first), first);
        assert!(first.starts_with("and(and("), "{first}");
    }

    #[test]
    fn operators_are_not_mixed_up() {
        // An `or` inside an `and` stays one operand; it is ordered inside.
        let c = canonical("and(or(attach(wall2,up),attach(wall0,up)),face(obj0))");
        assert_eq!(
            c,
            canonical("and(face(obj0),or(attach(wall0,up),attach(wall2,up)))")
        );
        assert_ne!(
            c,
            canonical("or(and(attach(wall2,up),face(obj0)),attach(wall0,up))")
        );
        assert_eq!(canonical("attach(wall3,left)"), "attach(wall3,left)");
    }
}
