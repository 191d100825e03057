//! Counted templates: programs a category's training pieces share, beside
//! the model's answer. A naive program with its references made variables
//! of their kind (a wall, or an object of a category) is a template:
//! `and(and(attach({0},up),attach({1},left)),align({1}))` with kinds
//! `["wall", "double_bed"]` is "against a wall, at the left of a double
//! bed, aligned with it". A model folder with `templates.json` holds, for
//! some categories, the templates enough training pieces of it hold, and
//! how their answer joins the model's: in place of it, `and`-ed with it or
//! `or`-ed with it. Each template is bound in the scene in every way its
//! variables can be (distinct variables, distinct entities) and the
//! bindings are or-ed; the answer is still one DSL program. The file is
//! written by `tools/templates.py`, which mines the templates and chooses
//! each category's rule on annotated pairs of training rooms
//! (docs/results.md, "Counted templates beside the vote"), and marked
//! `specific` where a binding should give way to a more specific one by
//! `tools/specific_bindings.py`.

use std::collections::{BTreeMap, BTreeSet, HashSet};

use placer_dsl::{Constraint, ExecContext, Program, Reference, parse_program};
use placer_scene::{CategoryTable, Scene};
use serde::Deserialize;

use crate::InferError;

/// Format tag of `templates.json`.
pub const TEMPLATES_FORMAT: &str = "placer-templates/1";

/// The most leaves the bound templates of one answer hold: a term that
/// would pass it is left out (later, smaller terms may still fit), so the
/// answer, with the model's program beside it, stays inside the parser's
/// 1024 leaves.
pub const MAX_BOUND_LEAVES: usize = 512;

/// How a category's templates join the model's program.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Join {
    /// The templates' program alone.
    Instead,
    /// The cells both set.
    Both,
    /// The cells either sets.
    Either,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TemplateEntry {
    program: String,
    kinds: Vec<String>,
    /// Training pieces whose naive program this is (a record, not used).
    #[allow(dead_code)]
    pieces: usize,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CategoryEntry {
    join: Join,
    /// Whether a binding gives way to a more specific one ([`readable`]).
    #[serde(default)]
    specific: bool,
    templates: Vec<TemplateEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TemplatesFile {
    format: String,
    categories: BTreeMap<String, CategoryEntry>,
}

/// One template: a program whose `Object(i)` references are its variables,
/// and each variable's kind (`None`: a wall; else an object category).
#[derive(Clone, Debug)]
struct Template {
    program: Program,
    kinds: Vec<Option<String>>,
}

/// The templates of `templates.json`, by query category.
#[derive(Clone, Debug)]
pub struct Templates {
    by_category: BTreeMap<String, Category>,
}

/// One category's rule: its join, whether a binding gives way to a more
/// specific one, and its templates.
#[derive(Clone, Debug)]
struct Category {
    join: Join,
    specific: bool,
    templates: Vec<Template>,
}

impl Templates {
    /// Reads `templates.json` (`text`), checking each category and kind
    /// against the model's table and each template's text.
    pub fn parse(text: &str, table: &CategoryTable) -> Result<Templates, InferError> {
        let err = |m: String| InferError::Config(format!("templates.json: {m}"));
        let file: TemplatesFile = serde_json::from_str(text).map_err(|e| err(e.to_string()))?;
        if file.format != TEMPLATES_FORMAT {
            return Err(err(format!(
                "format {:?}, expected {TEMPLATES_FORMAT:?}",
                file.format
            )));
        }
        let mut by_category = BTreeMap::new();
        for (category, entry) in file.categories {
            if table.get(&category).is_none() {
                return Err(err(format!("unknown category {category:?}")));
            }
            let templates = (entry.templates.iter().enumerate())
                .map(|(i, t)| {
                    template(t, table).map_err(|m| err(format!("{category}, template {i}: {m}")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            let rule = Category {
                join: entry.join,
                specific: entry.specific,
                templates,
            };
            by_category.insert(category, rule);
        }
        Ok(Templates { by_category })
    }

    /// The model's `program` for a query of `category` in `scene`, joined
    /// with the category's bound templates; unchanged for a category
    /// without templates or where none binds.
    pub fn join(
        &self,
        category: &str,
        scene: &Scene,
        ctx: &ExecContext,
        program: Option<Program>,
    ) -> Option<Program> {
        let Some(rule) = self.by_category.get(category) else {
            return program;
        };
        let Some(bound) = bind_all(&rule.templates, scene, ctx, rule.specific) else {
            return program;
        };
        let joined = match (rule.join, program) {
            (_, None) | (Join::Instead, _) => bound,
            (Join::Both, Some(p)) => Program::and(p, bound),
            (Join::Either, Some(p)) => Program::or(p, bound),
        };
        // Balanced here too, not only where `suggest` prints: `eval` and
        // synthesis execute the joined program as it is, and hundreds of
        // bindings folded in a chain would nest as deep.
        Some(joined.balanced())
    }

    /// The bound templates of a category whose answer they add cells
    /// beside (`or`-ed with it); `None` for the other joins, a category
    /// without templates, or where none binds.
    pub fn added_region(
        &self,
        category: &str,
        scene: &Scene,
        ctx: &ExecContext,
    ) -> Option<Program> {
        self.bound_if(category, scene, ctx, |join| join == Join::Either)
    }

    /// The bound templates of a category whose answer they bound: those
    /// joined in place of the model's program or `and`-ed with it. Where
    /// they are `or`-ed they add cells beside it and bound nothing, so
    /// `None`, as for a category without templates or where none binds.
    pub fn bound_region(
        &self,
        category: &str,
        scene: &Scene,
        ctx: &ExecContext,
    ) -> Option<Program> {
        self.bound_if(category, scene, ctx, |join| join != Join::Either)
    }

    /// The category's bound templates where its join passes `joins`.
    fn bound_if(
        &self,
        category: &str,
        scene: &Scene,
        ctx: &ExecContext,
        joins: impl Fn(Join) -> bool,
    ) -> Option<Program> {
        let rule = self.by_category.get(category)?;
        let bound = joins(rule.join).then(|| bind_all(&rule.templates, scene, ctx, rule.specific));
        bound.flatten().map(|p| p.balanced())
    }
}

/// A template entry read: `{i}` in its text is variable `i`; every
/// reference is a variable, and every variable is used.
fn template(entry: &TemplateEntry, table: &CategoryTable) -> Result<Template, String> {
    let fixed = |word: &str| {
        (entry.program.match_indices(word))
            .any(|(i, _)| entry.program[i + word.len()..].starts_with(|c: char| c.is_ascii_digit()))
    };
    if fixed("wall") || fixed("obj") {
        return Err(format!(
            "{:?} names a wall or an object, not a variable",
            entry.program
        ));
    }
    let mut text = entry.program.clone();
    let mut unused = None;
    for i in 0..entry.kinds.len() {
        let var = format!("{{{i}}}");
        if !text.contains(&var) {
            unused = unused.or(Some(i));
        }
        text = text.replace(&var, &format!("obj{i}"));
    }
    if text.contains('{') {
        return Err(format!(
            "{:?} names a variable past its {} kinds",
            entry.program,
            entry.kinds.len()
        ));
    }
    if let Some(i) = unused {
        return Err(format!("{:?} does not use variable {i}", entry.program));
    }
    let program = parse_program(&text).map_err(|e| format!("{:?}: {e}", entry.program))?;
    let kinds = (entry.kinds.iter())
        .map(|k| match k.as_str() {
            "wall" => Ok(None),
            c if table.get(c).is_some() => Ok(Some(c.to_string())),
            c => Err(format!("unknown kind {c:?}")),
        })
        .collect::<Result<_, _>>()?;
    Ok(Template { program, kinds })
}

/// The most bindings of one template visited (in order, those that name
/// an entity twice or fail the check included), so that a room of many
/// walls and objects costs a bounded time.
pub const MAX_BINDINGS_VISITED: usize = 1 << 16;

/// The `or` of every binding of every template, in file order, each
/// binding in order of its entities' indices; `None` when none binds.
fn bind_all(
    templates: &[Template],
    scene: &Scene,
    ctx: &ExecContext,
    specific: bool,
) -> Option<Program> {
    let walls: Vec<Reference> = (0..scene.walls().len()).map(Reference::Wall).collect();
    let entities = |kind: &Option<String>| -> Vec<Reference> {
        match kind {
            None => walls.clone(),
            Some(c) => (scene.objects.iter().enumerate())
                .filter(|(_, o)| &o.category == c)
                .map(|(i, _)| Reference::Object(i))
                .collect(),
        }
    };
    let mut terms = Vec::new();
    let mut leaves = 0;
    // Bindings that only permute like variables (`far` from walls 0 and 1,
    // or 1 and 0) are one term, bound once: they would spend the leaf
    // budget on the same mask.
    let mut seen = HashSet::new();
    for t in templates {
        let choices: Vec<Vec<Reference>> = t.kinds.iter().map(entities).collect();
        let per_term = t.program.num_leaves();
        each_binding(&choices, |binding| {
            if leaves + per_term > MAX_BOUND_LEAVES {
                return false;
            }
            let term = bind(&t.program, binding);
            if ctx.check(&term).is_ok() && seen.insert(term.canonical()) {
                leaves += per_term;
                terms.push(term);
            }
            true
        });
    }
    readable(terms, ctx, specific)
}

/// The `or` of `terms` without those that hold no cell in the room (a
/// nightstand's template bound to walls its bed does not touch): the same
/// mask, an answer a user can read. With `specific`, a conjunction also
/// gives way to a held one of its leaves and more: beside a seat against a
/// wall, "at its side and against the wall" says where a corner side table
/// goes, and "at its side" alone no longer does. `None` when there are no
/// terms; when every term is empty, the first alone (the same empty mask).
fn readable(terms: Vec<Program>, ctx: &ExecContext, specific: bool) -> Option<Program> {
    let first = terms.first().cloned();
    let mut ex = ctx.executor();
    let held: Vec<(Program, Option<BTreeSet<Constraint>>)> = (terms.into_iter())
        .filter(|t| !ex.run(t).is_empty())
        .map(|t| {
            let leaves = specific.then(|| conjuncts(&t)).flatten();
            (t, leaves)
        })
        .collect();
    let narrowed = |a: &BTreeSet<Constraint>| {
        (held.iter()).any(|(_, b)| {
            b.as_ref()
                .is_some_and(|b| b.len() > a.len() && b.is_superset(a))
        })
    };
    let kept = (held.iter())
        .filter(|(_, leaves)| !leaves.as_ref().is_some_and(narrowed))
        .map(|(t, _)| t.clone());
    Program::any_of(kept).or(first)
}

/// The leaves of a program of `and`s alone; `None` where it has an `or`.
fn conjuncts(p: &Program) -> Option<BTreeSet<Constraint>> {
    match p {
        Program::Leaf(c) => Some(BTreeSet::from([*c])),
        Program::And(a, b) => {
            let mut leaves = conjuncts(a)?;
            leaves.extend(conjuncts(b)?);
            Some(leaves)
        }
        Program::Or(..) => None,
    }
}

/// Calls `f` on every choice of one entity per variable that names no
/// entity twice, in lexicographic order of the choices' positions (the
/// last variable turning fastest), until `f` returns false or
/// [`MAX_BINDINGS_VISITED`] choices were visited.
fn each_binding(choices: &[Vec<Reference>], mut f: impl FnMut(&[Reference]) -> bool) {
    if choices.iter().any(Vec::is_empty) {
        return;
    }
    let mut at = vec![0; choices.len()];
    let mut binding: Vec<Reference> = choices.iter().map(|c| c[0]).collect();
    for _ in 0..MAX_BINDINGS_VISITED {
        for (v, (c, &i)) in binding.iter_mut().zip(choices.iter().zip(&at)) {
            *v = c[i];
        }
        let distinct = (1..binding.len()).all(|i| !binding[..i].contains(&binding[i]));
        if distinct && !f(&binding) {
            return;
        }
        // The next choice: the last position that can still move moves.
        let Some(v) = (0..at.len()).rev().find(|&v| at[v] + 1 < choices[v].len()) else {
            return;
        };
        at[v] += 1;
        at[v + 1..].fill(0);
    }
}

/// The template with variable `i` (its `Object(i)`) replaced by `binding[i]`.
fn bind(program: &Program, binding: &[Reference]) -> Program {
    match program {
        Program::Leaf(c) => {
            let mut c = *c;
            if let Reference::Object(i) = c.reference {
                c.reference = binding[i];
            }
            Program::Leaf(c)
        }
        Program::And(a, b) => Program::and(bind(a, binding), bind(b, binding)),
        Program::Or(a, b) => Program::or(bind(a, binding), bind(b, binding)),
    }
}

#[cfg(test)]
mod tests;
