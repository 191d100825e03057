//! Substitutions: a proposed program with one leaf moved to another
//! reference of the same kind, or to the mirrored side of its reference,
//! or a wall's touch widened to the band off it. Relaxations only delete
//! leaves, so a search that starts from one placement's program cannot
//! reach the room's other walls (a desk or a sofa stands against any of
//! several), the other side of a bed (the second nightstand) or the strip
//! a little off the wall (a desk with room for its chair behind) unless
//! the generator happens to sample them.

use placer_dsl::{Constraint, ConstraintKind, Direction, LeafGrammar, Program, Reference};
use placer_scene::{Rng, Scene};
use serde::{Deserialize, Serialize};

/// Which substitutions are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Substitute {
    /// Another wall for a wall.
    pub walls: bool,
    /// Another object of the same category for an object.
    pub objects: bool,
    /// The other side, left or right, of the same reference.
    pub sides: bool,
    /// A wall's `attach(wall,up)` for `near(wall)`, the band 0.15 to 1 m
    /// off it: only for a generator whose grammar writes `near`
    /// ([`Substitute::fits`]). Absent in older configs: off.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub bands: bool,
}

impl Default for Substitute {
    /// The three moves; not `bands`, which older configs never drew.
    fn default() -> Self {
        Substitute {
            walls: true,
            objects: true,
            sides: true,
            bands: false,
        }
    }
}

impl Substitute {
    /// Refuses leaves `grammar` cannot write: a target the generator cannot
    /// say is a target it cannot learn.
    pub fn fits(&self, grammar: &LeafGrammar) -> Result<(), String> {
        match !self.bands || grammar.kind_id(ConstraintKind::Near).is_some() {
            true => Ok(()),
            false => Err(format!(
                "search.substitute.bands: writes near, which grammar {} has not",
                grammar.name
            )),
        }
    }
}

/// Every single substitution of leaf `c` of the `kinds` asked for.
fn alternatives(c: Constraint, scene: &Scene, kinds: Substitute) -> Vec<Constraint> {
    let mut out: Vec<Constraint> = match c.reference {
        Reference::Wall(_) if !kinds.walls => Vec::new(),
        Reference::Object(_) if !kinds.objects => Vec::new(),
        Reference::Wall(i) => (0..scene.walls().len())
            .filter(|&j| j != i)
            .map(|j| Constraint {
                reference: Reference::Wall(j),
                ..c
            })
            .collect(),
        Reference::Object(i) => match scene.objects.get(i) {
            Some(of) => (0..scene.objects.len())
                .filter(|&j| j != i && scene.objects[j].category == of.category)
                .map(|j| Constraint {
                    reference: Reference::Object(j),
                    ..c
                })
                .collect(),
            None => Vec::new(),
        },
    };
    if kinds.sides && matches!(c.direction, Direction::Left | Direction::Right) {
        out.push(Constraint {
            direction: c.direction.mirrored(),
            ..c
        });
    }
    if kinds.bands
        && c.kind == ConstraintKind::Attach
        && c.direction == Direction::Up
        && matches!(c.reference, Reference::Wall(_))
    {
        out.push(Constraint::new(
            ConstraintKind::Near,
            c.reference,
            Direction::Null,
        ));
    }
    out
}

/// Up to `n` distinct random single substitutions of `program` in `scene`
/// (fewer where it has fewer).
pub fn substitutions(
    program: &Program,
    scene: &Scene,
    kinds: Substitute,
    n: usize,
    rng: &mut Rng,
) -> Vec<Program> {
    let all: Vec<(usize, Constraint)> = program
        .leaves()
        .into_iter()
        .enumerate()
        .flat_map(|(i, c)| {
            alternatives(c, scene, kinds)
                .into_iter()
                .map(move |a| (i, a))
        })
        .collect();
    let mut picked: Vec<usize> = Vec::new();
    while picked.len() < n.min(all.len()) {
        let k = rng.below(all.len());
        if !picked.contains(&k) {
            picked.push(k);
        }
    }
    picked
        .into_iter()
        .map(|k| program.with_leaf(all[k].0, all[k].1))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use placer_dsl::parse_program;
    use placer_scene::parse_scene;

    #[test]
    fn substitutes_walls_same_category_objects_and_sides() {
        let scene = parse_scene(
            r#"{"floor":[[0,0],[4,0],[4,3],[0,3]],"objects":[
                {"category":"double_bed","size":[1.6,2.0],"position":[2,1.0],"heading":0},
                {"category":"wardrobe","size":[1.2,0.6],"position":[0.6,2.7],"heading":180},
                {"category":"double_bed","size":[1.6,2.0],"position":[3,1.0],"heading":0}]}"#,
            "t",
        )
        .unwrap();
        let p = parse_program("and(attach(obj0,left),attach(wall1,up))").unwrap();
        let every = Substitute::default();
        let all = substitutions(&p, &scene, every, 100, &mut Rng::new(3));
        let mut got: Vec<String> = all.iter().map(ToString::to_string).collect();
        got.sort();
        // obj2 is the only other bed; wall1 has three other walls.
        assert_eq!(
            got,
            [
                "and(attach(obj0,left),attach(wall0,up))",
                "and(attach(obj0,left),attach(wall2,up))",
                "and(attach(obj0,left),attach(wall3,up))",
                "and(attach(obj0,right),attach(wall1,up))",
                "and(attach(obj2,left),attach(wall1,up))",
            ]
        );
        let two = substitutions(&p, &scene, every, 2, &mut Rng::new(3));
        assert_eq!(two.len(), 2);
        assert!(two.iter().all(|q| all.contains(q)));
        assert_eq!(two, substitutions(&p, &scene, every, 2, &mut Rng::new(3)));
        let sides = Substitute {
            walls: false,
            objects: false,
            sides: true,
            bands: false,
        };
        let only = substitutions(&p, &scene, sides, 100, &mut Rng::new(3));
        assert_eq!(only.len(), 1);
        assert_eq!(
            only[0].to_string(),
            "and(attach(obj0,right),attach(wall1,up))"
        );
    }

    #[test]
    fn a_band_widens_only_a_walls_touch_and_only_where_the_grammar_has_near() {
        let scene = parse_scene(
            r#"{"floor":[[0,0],[4,0],[4,3],[0,3]],"objects":[
                {"category":"double_bed","size":[1.6,2.0],"position":[2,1.0],"heading":0}]}"#,
            "t",
        )
        .unwrap();
        let bands = Substitute {
            walls: false,
            objects: false,
            sides: false,
            bands: true,
        };
        let p = parse_program("and(and(attach(wall1,up),attach(obj0,left)),align(wall1))").unwrap();
        let got: Vec<String> = substitutions(&p, &scene, bands, 100, &mut Rng::new(3))
            .iter()
            .map(ToString::to_string)
            .collect();
        // The object's touch and the align stay: a band is off a wall.
        assert_eq!(
            got,
            ["and(and(near(wall1),attach(obj0,left)),align(wall1))"]
        );
        assert!(bands.fits(&LeafGrammar::v2()).is_ok());
        assert!(
            bands
                .fits(&LeafGrammar::paper())
                .unwrap_err()
                .contains("paper")
        );
        assert!(Substitute::default().fits(&LeafGrammar::paper()).is_ok());
        // Older configs name three kinds: the band stays off.
        let old: Substitute =
            serde_json::from_str(r#"{"walls":true,"objects":true,"sides":true}"#).unwrap();
        assert_eq!(old, Substitute::default());
    }
}
