//! The bridge between scenes / programs and the models' tokens.
//!
//! Token order: the walls (wall i is token i), then the partial scene's
//! objects (object i is token `walls + i`), then the query. Category ids are
//! the category table's order, then one id for walls and one for
//! categories the table does not know. Positions are metres from the centre
//! of the floor's bounding box; headings become the models' convention
//! (radians counter-clockwise from +x to the front, i.e. `90° - heading`).

use placer_dsl::{LeafGrammar, Program, Reference};
use placer_model::{
    GeneratedProgram, LeafTarget, ObjectToken, ProgramTarget, SceneInput, StructToken,
};
use placer_scene::{CategoryTable, Placement, Query, Scene};

/// Category ids of the models for one category table, and the leaf
/// grammar their programs are written in.
#[derive(Clone, Debug)]
pub struct Vocabulary {
    pub table: CategoryTable,
    pub grammar: LeafGrammar,
}

impl Vocabulary {
    /// The table with the paper's grammar.
    pub fn new(table: CategoryTable) -> Vocabulary {
        Vocabulary::with_grammar(table, LeafGrammar::paper())
    }

    pub fn with_grammar(table: CategoryTable, grammar: LeafGrammar) -> Vocabulary {
        Vocabulary { table, grammar }
    }

    pub fn wall(&self) -> u32 {
        self.table.len() as u32
    }

    pub fn unknown(&self) -> u32 {
        self.table.len() as u32 + 1
    }

    /// Number of category ids the models need.
    pub fn num_categories(&self) -> usize {
        self.table.len() + 2
    }

    pub fn category(&self, name: &str) -> u32 {
        self.table
            .id(name)
            .map(|i| i as u32)
            .unwrap_or_else(|| self.unknown())
    }
}

fn model_heading(heading_deg: f64) -> f32 {
    (90.0 - heading_deg).to_radians() as f32
}

/// Tokens of a partial scene plus the query. With a placement the query
/// token stands there (the classifier's input); without, it sits at the
/// room centre facing +x and only its category, size and flags speak.
pub fn scene_input(
    scene: &Scene,
    vocab: &Vocabulary,
    query: &Query,
    placement: Option<Placement>,
) -> SceneInput {
    let (x0, y0, x1, y1) = scene.floor().bounds();
    let (cx, cy) = ((x0 + x1) * 0.5, (y0 + y1) * 0.5);
    let at = |p: [f64; 2]| [(p[0] - cx) as f32, (p[1] - cy) as f32];
    let mut tokens = Vec::with_capacity(scene.walls().len() + scene.objects.len() + 1);
    let mut holds = Vec::with_capacity(tokens.capacity());
    for w in scene.walls() {
        tokens.push(ObjectToken {
            category: vocab.wall(),
            size: [w.length as f32, 0.0],
            position: at(w.center),
            heading_rad: model_heading(w.heading),
            holds_humans: false,
        });
        holds.push(false);
    }
    for o in &scene.objects {
        let h = o.holds_humans(&vocab.table);
        tokens.push(ObjectToken {
            category: vocab.category(&o.category),
            size: [o.size[0] as f32, o.size[1] as f32],
            position: at(o.position),
            heading_rad: model_heading(o.heading),
            holds_humans: h,
        });
        holds.push(h);
    }
    let query_holds = query
        .holds_humans
        .unwrap_or_else(|| vocab.table.holds_humans(&query.category));
    let (position, heading_rad) = match placement {
        Some(p) => (at(p.position), model_heading(p.heading)),
        None => ([0.0, 0.0], 0.0),
    };
    tokens.push(ObjectToken {
        category: vocab.category(&query.category),
        size: [query.size[0] as f32, query.size[1] as f32],
        position,
        heading_rad,
        holds_humans: query_holds,
    });
    holds.push(false);
    let n = tokens.len();
    let mut referenceable = vec![true; n];
    referenceable[n - 1] = false;
    SceneInput {
        tokens,
        query: n - 1,
        referenceable,
        holds_humans_ref: holds,
    }
}

fn token_of(scene: &Scene, r: Reference) -> usize {
    match r {
        Reference::Wall(i) => i,
        Reference::Object(i) => scene.walls().len() + i,
    }
}

fn reference_of(scene: &Scene, token: usize) -> Option<Reference> {
    let walls = scene.walls().len();
    if token < walls {
        Some(Reference::Wall(token))
    } else if token < walls + scene.objects.len() {
        Some(Reference::Object(token - walls))
    } else {
        None
    }
}

/// A program as the generator's training target.
/// Leaf kinds and directions become `grammar`'s ids; the program must be
/// one the grammar can say (every program of this build's DSL is).
pub fn program_target(program: &Program, scene: &Scene, grammar: &LeafGrammar) -> ProgramTarget {
    fn go(p: &Program, scene: &Scene, g: &LeafGrammar, t: &mut ProgramTarget) {
        match p {
            Program::Leaf(c) => {
                t.structure.push(StructToken::Leaf);
                t.leaves.push(LeafTarget {
                    kind: g
                        .kind_id(c.kind)
                        .expect("the grammar has every kind of the DSL")
                        as u32,
                    reference: token_of(scene, c.reference),
                    direction: g
                        .direction_id(c.direction)
                        .expect("the grammar has every direction of the DSL")
                        as u32,
                });
            }
            Program::And(a, b) | Program::Or(a, b) => {
                t.structure.push(if matches!(p, Program::And(..)) {
                    StructToken::And
                } else {
                    StructToken::Or
                });
                go(a, scene, g, t);
                go(b, scene, g, t);
            }
        }
    }
    let mut t = ProgramTarget {
        structure: Vec::new(),
        leaves: Vec::new(),
    };
    go(program, scene, grammar, &mut t);
    t
}

/// A decoded program back as a DSL program; `None` if it is not a complete
/// tree or names something the scene lacks (grammar-constrained decoding
/// makes both impossible, this is the check).
pub fn program_from_generated(
    g: &GeneratedProgram,
    scene: &Scene,
    grammar: &LeafGrammar,
) -> Option<Program> {
    struct Reader<'a> {
        structure: &'a [StructToken],
        leaves: &'a [LeafTarget],
        scene: &'a Scene,
        grammar: &'a LeafGrammar,
    }
    fn go(r: &Reader, s: &mut usize, l: &mut usize) -> Option<Program> {
        let (structure, leaves, scene) = (r.structure, r.leaves, r.scene);
        let token = *structure.get(*s)?;
        *s += 1;
        match token {
            StructToken::Leaf => {
                let leaf = leaves.get(*l)?;
                *l += 1;
                let reference = reference_of(scene, leaf.reference)?;
                r.grammar
                    .constraint(leaf.kind as usize, reference, leaf.direction as usize)
                    .map(Program::Leaf)
            }
            StructToken::And | StructToken::Or => {
                let a = go(r, s, l)?;
                let b = go(r, s, l)?;
                Some(if token == StructToken::And {
                    Program::and(a, b)
                } else {
                    Program::or(a, b)
                })
            }
        }
    }
    let (mut s, mut l) = (0, 0);
    let reader = Reader {
        structure: &g.structure,
        leaves: &g.leaves,
        scene,
        grammar,
    };
    let p = go(&reader, &mut s, &mut l)?;
    (s == g.structure.len() && l == g.leaves.len()).then_some(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use placer_dsl::parse_program;
    use placer_scene::parse_scene;

    #[test]
    fn programs_round_trip_through_targets() {
        let scene = parse_scene(
            r#"{"floor":[[0,0],[4,0],[4,3],[0,3]],"objects":[
              {"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0},
              {"category":"double_bed","size":[1.6,2],"position":[2,2],"heading":180},
              {"category":"spaceship","size":[1,1],"position":[3.5,0.5],"heading":0}]}"#,
            "t",
        )
        .unwrap();
        let vocab = Vocabulary::new(CategoryTable::embedded());
        let query = Query {
            category: "nightstand".into(),
            size: [0.5, 0.4],
            holds_humans: None,
        };
        let input = scene_input(&scene, &vocab, &query, None);
        assert_eq!(input.tokens.len(), 4 + 3 + 1);
        assert_eq!(input.query, 7);
        assert!(input.holds_humans_ref[5] && !input.holds_humans_ref[4]);
        assert_eq!(input.tokens[6].category, vocab.unknown());
        assert_eq!(input.tokens[0].category, vocab.wall());
        // The bed faces south: its front in the models' frame is -y, angle -90°.
        assert!((input.tokens[5].heading_rad - (-90f32).to_radians()).abs() < 1e-6);
        let p = parse_program(
            "or(and(attach(obj1,left),attach(wall2,up)),reachable_by_arm(obj1,right))",
        )
        .unwrap();
        let t = program_target(&p, &scene, &vocab.grammar);
        assert_eq!(t.leaves[0].reference, 5);
        let g = GeneratedProgram {
            structure: t.structure.clone(),
            leaves: t.leaves.clone(),
            log_prob: 0.0,
        };
        assert_eq!(program_from_generated(&g, &scene, &vocab.grammar), Some(p));
    }
}
