//! The leaf vocabulary as data: which kinds of leaf exist, which directions
//! each takes and which references it needs, in the order the models number
//! them. This crate owns it ([`LeafGrammar::paper`] is derived from
//! [`ConstraintKind`] and [`Direction`]); a model records the grammar it was
//! trained with in its checkpoint, and a grammar that means anything other
//! than what this build's executor does is refused by [`LeafGrammar::check`].

use serde::{Deserialize, Deserializer, Serialize};

use crate::program::{Constraint, ConstraintKind, Direction, Reference};

/// Deserialises as written, and as [`LeafGrammar::paper`] where a record
/// has none (a model config written before grammars were recorded: those
/// models were all trained on the paper's).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct LeafGrammar {
    /// A name for messages (`paper`).
    pub name: String,
    /// Leaf kinds; a kind's position is its model id.
    pub kinds: Vec<LeafKind>,
    /// Direction words; a direction's position is its model id.
    pub directions: Vec<String>,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LeafKind {
    pub name: String,
    /// Ids (into [`LeafGrammar::directions`]) of the directions it takes.
    pub directions: Vec<usize>,
    /// Whether its reference must hold humans.
    pub needs_human_reference: bool,
}

#[derive(Deserialize)]
struct Record {
    name: String,
    kinds: Vec<LeafKind>,
    directions: Vec<String>,
}

impl<'de> Deserialize<'de> for LeafGrammar {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        // A missing field reaches an `Option` as `None`.
        Ok(match Option::<Record>::deserialize(deserializer)? {
            Some(r) => LeafGrammar {
                name: r.name,
                kinds: r.kinds,
                directions: r.directions,
            },
            None => LeafGrammar::paper(),
        })
    }
}

impl LeafGrammar {
    /// The paper's DSL: attach, reachable_by_arm, align, face.
    pub fn paper() -> LeafGrammar {
        LeafGrammar::of("paper", &ConstraintKind::PAPER)
    }

    /// The paper's leaves and `centred`, `near`, `far` (a fixed list, not
    /// "every kind": see [`ConstraintKind::V2`]).
    pub fn v2() -> LeafGrammar {
        LeafGrammar::of("v2", &ConstraintKind::V2)
    }

    /// The names [`LeafGrammar::by_name`] knows, for messages.
    pub const NAMES: [&'static str; 2] = ["paper", "v2"];

    /// The grammar of that name ([`LeafGrammar::paper`] or
    /// [`LeafGrammar::v2`]), as a request or a flag names it.
    pub fn by_name(name: &str) -> Option<LeafGrammar> {
        match name {
            "paper" => Some(LeafGrammar::paper()),
            "v2" => Some(LeafGrammar::v2()),
            _ => None,
        }
    }

    fn of(name: &str, kinds: &[ConstraintKind]) -> LeafGrammar {
        let directions: Vec<Direction> = Direction::ALL.to_vec();
        LeafGrammar {
            name: name.to_string(),
            kinds: kinds
                .iter()
                .map(|&k| LeafKind {
                    name: k.name().to_string(),
                    directions: (0..directions.len())
                        .filter(|&d| k.allows(directions[d]))
                        .collect(),
                    needs_human_reference: k.needs_human_reference(),
                })
                .collect(),
            directions: directions.iter().map(|d| d.name().to_string()).collect(),
        }
    }

    pub fn num_kinds(&self) -> usize {
        self.kinds.len()
    }

    pub fn num_directions(&self) -> usize {
        self.directions.len()
    }

    /// Whether kind `kind` takes direction `direction` (ids; false when out of range).
    pub fn allows(&self, kind: usize, direction: usize) -> bool {
        self.kinds
            .get(kind)
            .is_some_and(|k| k.directions.contains(&direction))
    }

    pub fn needs_human_reference(&self, kind: usize) -> bool {
        self.kinds
            .get(kind)
            .is_some_and(|k| k.needs_human_reference)
    }

    /// The id of the same direction in a mirrored room.
    pub fn mirrored_direction(&self, direction: usize) -> usize {
        self.direction(direction)
            .map(Direction::mirrored)
            .and_then(|d| self.direction_id(d))
            .unwrap_or(direction)
    }

    pub fn kind(&self, id: usize) -> Option<ConstraintKind> {
        ConstraintKind::from_name(&self.kinds.get(id)?.name)
    }

    pub fn direction(&self, id: usize) -> Option<Direction> {
        Direction::from_name(self.directions.get(id)?)
    }

    pub fn kind_id(&self, kind: ConstraintKind) -> Option<usize> {
        self.kinds.iter().position(|k| k.name == kind.name())
    }

    pub fn direction_id(&self, direction: Direction) -> Option<usize> {
        self.directions.iter().position(|d| d == direction.name())
    }

    /// The leaf of model ids `(kind, direction)` on `reference`, when both
    /// ids mean something here and go together.
    pub fn constraint(
        &self,
        kind: usize,
        reference: Reference,
        direction: usize,
    ) -> Option<Constraint> {
        let (k, d) = (self.kind(kind)?, self.direction(direction)?);
        k.allows(d).then(|| Constraint::new(k, reference, d))
    }

    /// Checks that every kind and direction is one this build executes and
    /// that each kind takes exactly the directions the executor gives it,
    /// so a model trained on this grammar means here what it meant there.
    pub fn check(&self) -> Result<(), String> {
        for (i, d) in self.directions.iter().enumerate() {
            if Direction::from_name(d).is_none() {
                return Err(format!(
                    "grammar '{}': direction {i} '{d}' is unknown to this build",
                    self.name
                ));
            }
        }
        for k in &self.kinds {
            let Some(kind) = ConstraintKind::from_name(&k.name) else {
                return Err(format!(
                    "grammar '{}': leaf kind '{}' is unknown to this build",
                    self.name, k.name
                ));
            };
            let expected: Vec<usize> = (0..self.directions.len())
                .filter(|&d| self.direction(d).is_some_and(|d| kind.allows(d)))
                .collect();
            if k.directions != expected || k.needs_human_reference != kind.needs_human_reference() {
                return Err(format!(
                    "grammar '{}': leaf kind '{}' takes other directions or references here",
                    self.name, k.name
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_grammar_names_every_kind_and_direction_once() {
        let g = LeafGrammar::paper();
        g.check().unwrap();
        assert_eq!(g.num_kinds(), ConstraintKind::PAPER.len());
        assert_eq!(g.num_directions(), Direction::ALL.len());
        LeafGrammar::v2().check().unwrap();
        assert_eq!(LeafGrammar::v2().num_kinds(), ConstraintKind::V2.len());
        assert_eq!(g.kind_id(ConstraintKind::Centred), None);
        // `gap` names numbers, which no model decodes.
        assert_eq!(LeafGrammar::v2().kind_id(ConstraintKind::Gap), None);
        for k in ConstraintKind::PAPER {
            let id = g.kind_id(k).unwrap();
            assert_eq!(g.kind(id), Some(k));
            assert_eq!(g.needs_human_reference(id), k.needs_human_reference());
            for d in Direction::ALL {
                assert_eq!(g.allows(id, g.direction_id(d).unwrap()), k.allows(d));
            }
        }
        let (l, r) = (
            g.direction_id(Direction::Left).unwrap(),
            g.direction_id(Direction::Right).unwrap(),
        );
        assert_eq!((g.mirrored_direction(l), g.mirrored_direction(r)), (r, l));
        // The ids the shipped model was trained with.
        assert_eq!(g.kind_id(ConstraintKind::Face), Some(3));
        assert_eq!(g.direction_id(Direction::Null), Some(4));
    }

    #[test]
    fn every_name_gives_the_grammar_of_that_name() {
        for name in LeafGrammar::NAMES {
            assert_eq!(
                LeafGrammar::by_name(name).map(|g| g.name),
                Some(name.into())
            );
        }
        assert_eq!(LeafGrammar::by_name("v2"), Some(LeafGrammar::v2()));
        assert_eq!(LeafGrammar::by_name("paper"), Some(LeafGrammar::paper()));
        assert_eq!(LeafGrammar::by_name("V2"), None);
    }

    #[test]
    fn a_grammar_this_build_does_not_execute_is_refused() {
        let mut g = LeafGrammar::paper();
        g.kinds[0].name = "hover".into();
        assert!(g.check().unwrap_err().contains("hover"));
        let mut g = LeafGrammar::paper();
        g.kinds[3].directions = vec![0];
        assert!(g.check().unwrap_err().contains("face"));
        let mut g = LeafGrammar::paper();
        g.directions[0] = "north".into();
        assert!(g.check().unwrap_err().contains("north"));
    }

    #[test]
    fn a_record_without_a_grammar_reads_as_the_paper() {
        #[derive(Deserialize)]
        struct Config {
            #[allow(dead_code)]
            width: usize,
            grammar: LeafGrammar,
        }
        let old: Config = serde_json::from_str(r#"{"width": 3}"#).unwrap();
        assert_eq!(old.grammar, LeafGrammar::paper());
        let mut v2 = LeafGrammar::paper();
        v2.name = "renamed".into();
        let text = format!(
            r#"{{"width": 3, "grammar": {}}}"#,
            serde_json::to_string(&v2).unwrap()
        );
        let new: Config = serde_json::from_str(&text).unwrap();
        assert_eq!(new.grammar, v2);
    }
}
