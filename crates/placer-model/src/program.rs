//! Program targets at token level: the tree structure in prefix order over `And` / `Or` /
//! `Leaf`, plus the leaves' attributes in order of appearance, and the grammar rules shared by
//! training (target validation, masks) and constrained decoding. Leaf kinds and directions
//! are ids of a [`LeafGrammar`] (the DSL's vocabulary as data, `GeneratorConfig::grammar`).

pub use placer_dsl::LeafGrammar;
use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};
use crate::features::SceneInput;

/// Structure vocabulary id: padding (never predicted).
pub const STRUCT_PAD: u32 = 0;
/// Structure vocabulary id: start of sequence (decoder input only).
pub const STRUCT_BOS: u32 = 1;
/// Structure vocabulary id: end of sequence.
pub const STRUCT_EOS: u32 = 2;
/// Structure vocabulary id: `And` node.
pub const STRUCT_AND: u32 = 3;
/// Structure vocabulary id: `Or` node.
pub const STRUCT_OR: u32 = 4;
/// Structure vocabulary id: a leaf (a constraint).
pub const STRUCT_LEAF: u32 = 5;
/// Size of the structure vocabulary.
pub const STRUCT_VOCAB: usize = 6;

/// One node of the program tree in prefix order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum StructToken {
    /// Binary conjunction.
    And,
    /// Binary disjunction.
    Or,
    /// A constraint; its attributes are the next [`LeafTarget`].
    Leaf,
}

impl StructToken {
    /// Vocabulary id (`STRUCT_*`).
    pub fn id(self) -> u32 {
        match self {
            StructToken::And => STRUCT_AND,
            StructToken::Or => STRUCT_OR,
            StructToken::Leaf => STRUCT_LEAF,
        }
    }
    /// Inverse of [`StructToken::id`]; `None` for PAD/BOS/EOS.
    pub fn from_id(id: u32) -> Option<Self> {
        match id {
            STRUCT_AND => Some(StructToken::And),
            STRUCT_OR => Some(StructToken::Or),
            STRUCT_LEAF => Some(StructToken::Leaf),
            _ => None,
        }
    }
}

/// Attributes of one leaf constraint (the query object is implicit: always the scene's query).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct LeafTarget {
    /// Kind id in the grammar.
    pub kind: u32,
    /// Token index of the reference object.
    pub reference: usize,
    /// Direction id in the grammar.
    pub direction: u32,
}

/// A program: prefix-order structure and its leaves in order of appearance.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct ProgramTarget {
    /// Prefix-order tree; must be a complete binary tree.
    pub structure: Vec<StructToken>,
    /// One entry per `Leaf` in `structure`, same order.
    pub leaves: Vec<LeafTarget>,
}

/// A decoded program with the log-probability of the choices made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeneratedProgram {
    /// Prefix-order tree (always complete).
    pub structure: Vec<StructToken>,
    /// Leaf attributes (always grammar-valid for the scene).
    pub leaves: Vec<LeafTarget>,
    /// Sum of log-probabilities of every decoded token under the decoding distribution.
    pub log_prob: f32,
}

/// Leaves with `left` and `right` swapped (the program of a mirrored scene).
fn mirrored_leaves(grammar: &LeafGrammar, leaves: &[LeafTarget]) -> Vec<LeafTarget> {
    leaves
        .iter()
        .map(|l| LeafTarget {
            direction: grammar.mirrored_direction(l.direction as usize) as u32,
            ..*l
        })
        .collect()
}

impl GeneratedProgram {
    /// What this program of a mirrored scene says in the scene itself.
    pub fn mirrored(&self, grammar: &LeafGrammar) -> GeneratedProgram {
        GeneratedProgram {
            leaves: mirrored_leaves(grammar, &self.leaves),
            ..self.clone()
        }
    }
}

/// Whether `kind` accepts `direction`.
pub fn direction_allowed(grammar: &LeafGrammar, kind: u32, direction: u32) -> bool {
    grammar.allows(kind as usize, direction as usize)
}

/// Whether token `reference` of `scene` may be the reference of a `kind` leaf.
pub fn reference_allowed(
    grammar: &LeafGrammar,
    scene: &SceneInput,
    kind: u32,
    reference: usize,
) -> bool {
    reference < scene.tokens.len()
        && reference != scene.query
        && scene.referenceable[reference]
        && (!grammar.needs_human_reference(kind as usize) || scene.holds_humans_ref[reference])
}

/// Whether a scene offers at least one legal reference for `kind`.
pub fn kind_possible(grammar: &LeafGrammar, scene: &SceneInput, kind: u32) -> bool {
    (kind as usize) < grammar.num_kinds()
        && (0..scene.tokens.len()).any(|r| reference_allowed(grammar, scene, kind, r))
}

/// Largest leaf count a structure of at most `max_len` tokens can hold.
pub fn max_leaves(max_len: usize) -> usize {
    max_len.div_ceil(2)
}

/// Open-slot counter for prefix binary trees: guarantees decoding always ends in a complete
/// tree of at most `max_len` tokens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Grammar {
    open: usize,
    len: usize,
    max_len: usize,
    done: bool,
}

impl Grammar {
    /// Empty tree with one open slot (the root).
    pub fn new(max_len: usize) -> Self {
        Self {
            open: 1,
            len: 0,
            max_len,
            done: false,
        }
    }
    /// Whether `EOS` has been accepted.
    pub fn is_done(&self) -> bool {
        self.done
    }
    /// Whether structure id `token` may come next.
    pub fn allowed(&self, token: u32) -> bool {
        if self.done {
            return false;
        }
        match token {
            STRUCT_EOS => self.open == 0,
            // An inner node fills one slot and opens two: afterwards `open + 1` leaves are still
            // needed, which must fit in the remaining positions.
            STRUCT_AND | STRUCT_OR => self.open > 0 && self.len + self.open + 2 <= self.max_len,
            STRUCT_LEAF => self.open > 0 && self.len < self.max_len,
            _ => false,
        }
    }
    /// Accepts `token` (must be [`allowed`](Self::allowed)).
    pub fn push(&mut self, token: u32) {
        debug_assert!(self.allowed(token));
        match token {
            STRUCT_EOS => self.done = true,
            STRUCT_AND | STRUCT_OR => {
                self.open += 1;
                self.len += 1;
            }
            _ => {
                self.open -= 1;
                self.len += 1;
            }
        }
    }
}

impl ProgramTarget {
    /// The program of the mirrored scene: `left` and `right` swap, since
    /// a mirror turns every frame's right axis into its left.
    pub fn mirrored(&self, grammar: &LeafGrammar) -> ProgramTarget {
        ProgramTarget {
            structure: self.structure.clone(),
            leaves: mirrored_leaves(grammar, &self.leaves),
        }
    }

    /// Number of `Leaf` tokens in the structure.
    pub fn num_leaves(&self) -> usize {
        self.structure
            .iter()
            .filter(|t| **t == StructToken::Leaf)
            .count()
    }

    /// Checks the program against the grammar, the length limit and the scene's reference rules.
    pub fn validate(
        &self,
        scene: &SceneInput,
        max_len: usize,
        grammar: &LeafGrammar,
    ) -> Result<()> {
        let mut g = Grammar::new(max_len);
        for t in &self.structure {
            if !g.allowed(t.id()) {
                return Err(ModelError::InvalidInput(format!(
                    "structure {:?} is not a complete binary prefix tree of <= {max_len} tokens",
                    self.structure
                )));
            }
            g.push(t.id());
        }
        if !g.allowed(STRUCT_EOS) {
            return Err(ModelError::InvalidInput(format!(
                "structure {:?} is incomplete",
                self.structure
            )));
        }
        if self.leaves.len() != self.num_leaves() {
            return Err(ModelError::InvalidInput(format!(
                "{} leaves for {} Leaf tokens",
                self.leaves.len(),
                self.num_leaves()
            )));
        }
        for l in &self.leaves {
            if !direction_allowed(grammar, l.kind, l.direction)
                || !reference_allowed(grammar, scene, l.kind, l.reference)
            {
                return Err(ModelError::InvalidInput(format!("illegal leaf {l:?}")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use StructToken::*;
    use placer_dsl::{ConstraintKind, Direction};

    /// The paper grammar's ids of a kind and a direction.
    fn ids(k: ConstraintKind, d: Direction) -> (u32, u32) {
        let g = LeafGrammar::paper();
        (
            g.kind_id(k).unwrap() as u32,
            g.direction_id(d).unwrap() as u32,
        )
    }

    #[test]
    fn mirroring_swaps_left_and_right_only() {
        let g = LeafGrammar::paper();
        let leaf = |(kind, direction)| LeafTarget {
            kind,
            reference: 3,
            direction,
        };
        let t = ProgramTarget {
            structure: vec![And, Leaf, Or, Leaf, Leaf],
            leaves: vec![
                leaf(ids(ConstraintKind::Attach, Direction::Left)),
                leaf(ids(ConstraintKind::ReachableByArm, Direction::Right)),
                leaf(ids(ConstraintKind::Face, Direction::Null)),
            ],
        };
        let m = t.mirrored(&g);
        assert_eq!(m.structure, t.structure);
        let dirs: Vec<u32> = m.leaves.iter().map(|l| l.direction).collect();
        let d = |x| g.direction_id(x).unwrap() as u32;
        assert_eq!(
            dirs,
            [d(Direction::Right), d(Direction::Left), d(Direction::Null)]
        );
        assert_eq!(m.mirrored(&g), t);
        let gp = GeneratedProgram {
            structure: t.structure.clone(),
            leaves: t.leaves.clone(),
            log_prob: -1.5,
        };
        let gm = gp.mirrored(&g);
        assert_eq!((gm.leaves, gm.log_prob), (m.leaves, -1.5));
        for dir in [Direction::Up, Direction::Down] {
            let one = ProgramTarget {
                structure: vec![Leaf],
                leaves: vec![leaf(ids(ConstraintKind::Attach, dir))],
            };
            assert_eq!(one.mirrored(&g), one);
        }
    }

    #[test]
    fn grammar_accepts_complete_trees_only() {
        let accepts = |s: &[StructToken], max| {
            let mut g = Grammar::new(max);
            s.iter().all(|t| {
                let ok = g.allowed(t.id());
                if ok {
                    g.push(t.id());
                }
                ok
            }) && g.allowed(STRUCT_EOS)
        };
        assert!(accepts(&[Leaf], 15));
        assert!(accepts(&[And, Leaf, Or, Leaf, Leaf], 15));
        assert!(!accepts(&[And, Leaf], 15));
        assert!(!accepts(&[Leaf, Leaf], 15));
        assert!(
            !accepts(&[And, And, Leaf, Leaf, Leaf], 4),
            "5 tokens > max 4"
        );
    }

    #[test]
    fn grammar_never_traps_the_decoder() {
        // Greedily preferring inner nodes must still terminate within max_len.
        for max in [1usize, 2, 3, 7, 15] {
            let mut g = Grammar::new(max);
            let mut n = 0;
            while !g.is_done() {
                let t = [STRUCT_AND, STRUCT_LEAF, STRUCT_EOS]
                    .into_iter()
                    .find(|&t| g.allowed(t))
                    .expect("some token allowed");
                g.push(t);
                n += 1;
            }
            assert!(n - 1 <= max);
        }
        assert_eq!(max_leaves(15), 8);
    }

    #[test]
    fn direction_rules_come_from_the_grammar() {
        let g = LeafGrammar::paper();
        let allowed = |k, d| {
            let (k, d) = ids(k, d);
            direction_allowed(&g, k, d)
        };
        assert!(allowed(ConstraintKind::Attach, Direction::Left));
        assert!(!allowed(ConstraintKind::Attach, Direction::Null));
        assert!(allowed(ConstraintKind::Face, Direction::Null));
        assert!(!allowed(ConstraintKind::Align, Direction::Up));
        assert!(allowed(ConstraintKind::ReachableByArm, Direction::Down));
        assert!(!direction_allowed(&g, 99, 0));
    }
}
