//! Generators voting: a model folder with `vote.json` holds further
//! generators in `voters/1/`, `voters/2/`, … beside `generator/`. Each
//! writes its greedy program, and the answer is the cells at least `need`
//! of them set, written as one program ([`Program::at_least`]). Generators
//! of other seeds and iterations err in other places, so where most agree
//! they are more often right than any one alone (docs/results.md,
//! "Generators voting").
//!
//! For the categories `vote.json`'s `sampled` names, the answer also holds
//! every program the generators draw: pieces that may stand free of the
//! walls (desks, sofas) have their plausible spots spread over many
//! programs, each drawn rarely, that no greedy program writes
//! (docs/results.md, "Drawn programs for free-standing pieces").

use placer_data::{DataError, PredictTask, Predictor};
use placer_dsl::{MAX_LEAVES, Mask, Program};
use placer_model::DecodeMode;
use placer_scene::CategoryTable;
use serde::Deserialize;

use crate::InferError;
use crate::predictor::{ModelPredictor, run_programs};

/// Format tag of `vote.json`.
pub const VOTE_FORMAT: &str = "placer-vote/1";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VoteFile {
    format: String,
    need: usize,
    #[serde(default)]
    sampled: Option<Sampled>,
}

/// How a model's generators answer together: the greedy programs at
/// least `need` of them agree on, and for `sampled`'s categories what
/// they draw besides.
#[derive(Clone, Debug, PartialEq)]
pub struct VoteRule {
    pub need: usize,
    pub sampled: Option<Sampled>,
}

impl VoteRule {
    /// One generator alone, greedy.
    pub const ALONE: VoteRule = VoteRule {
        need: 1,
        sampled: None,
    };
}

/// Categories whose answer also holds every program each generator draws
/// in `samples` draws at `temperature` (seeded by `seed`, each task alone,
/// so a pair's answer is the same in a batch and by itself).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sampled {
    pub categories: Vec<String>,
    pub samples: usize,
    pub temperature: f32,
    #[serde(default)]
    pub seed: u64,
}

/// Draws per generator a `sampled` may ask for.
pub const MAX_SAMPLES: usize = 64;

/// The rule of a `vote.json` (`text`) over `voters` generators in all:
/// `need` from 1 to `voters`; `sampled` of categories in `table`.
pub fn parse_vote(
    text: &str,
    voters: usize,
    table: &CategoryTable,
) -> Result<VoteRule, InferError> {
    let bad = |m: String| InferError::Config(format!("vote.json: {m}"));
    let file: VoteFile = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
    if file.format != VOTE_FORMAT {
        return Err(bad(format!(
            "format {:?}, expected {VOTE_FORMAT:?}",
            file.format
        )));
    }
    if !(1..=voters).contains(&file.need) {
        return Err(bad(format!(
            "need {} of {voters} generators (generator/ and voters/1/…): must be 1 to {voters}",
            file.need
        )));
    }
    if let Some(s) = &file.sampled {
        if !(1..=MAX_SAMPLES).contains(&s.samples) {
            return Err(bad(format!(
                "sampled.samples {}: must be 1 to {MAX_SAMPLES}",
                s.samples
            )));
        }
        if !(s.temperature > 0.0 && s.temperature.is_finite()) {
            return Err(bad(format!(
                "sampled.temperature {}: must be above 0",
                s.temperature
            )));
        }
        if let Some(c) = s.categories.iter().find(|c| table.get(c).is_none()) {
            return Err(bad(format!(
                "sampled.categories: {c:?} is not in the model's category table"
            )));
        }
    }
    Ok(VoteRule {
        need: file.need,
        sampled: file.sampled,
    })
}

/// The generators of a voting model, each greedy, and how they answer
/// together.
pub struct VotePredictor<'a> {
    pub voters: Vec<ModelPredictor<'a>>,
    pub rule: VoteRule,
}

impl VotePredictor<'_> {
    /// One program per task: the vote of the voters' greedy programs
    /// (`None` where fewer than `need` of them wrote one), or-ed with the
    /// programs they draw for a sampled category.
    pub fn programs(&self, tasks: &[PredictTask]) -> Result<Vec<Option<Program>>, DataError> {
        let mut each: Vec<Vec<Option<Program>>> = Vec::with_capacity(self.voters.len());
        for v in &self.voters {
            each.push(v.greedy_programs(tasks)?);
        }
        (0..tasks.len())
            .map(|t| {
                let written: Vec<Program> = each.iter().filter_map(|p| p[t].clone()).collect();
                let vote = Program::at_least(self.rule.need, &written);
                match &self.rule.sampled {
                    Some(s) if s.categories.contains(&tasks[t].query.category) => {
                        Ok(with_drawn(vote, self.drawn(&tasks[t], s)?))
                    }
                    _ => Ok(vote),
                }
            })
            .collect()
    }

    /// What every voter draws for `task`, each distinct program once
    /// (canonical), the most often drawn first.
    fn drawn(&self, task: &PredictTask, s: &Sampled) -> Result<Vec<Program>, DataError> {
        let repeated = vec![*task; s.samples];
        let mode = DecodeMode::Sample {
            temperature: s.temperature,
            seed: s.seed,
        };
        let mut distinct: Vec<(Program, usize)> = Vec::new();
        for v in &self.voters {
            for p in v.programs(&repeated, mode)?.into_iter().flatten() {
                let p = p.canonical();
                match distinct.iter_mut().find(|d| d.0 == p) {
                    Some(d) => d.1 += 1,
                    None => distinct.push((p, 1)),
                }
            }
        }
        // Stable: ties keep the order drawn.
        distinct.sort_by(|a, b| b.1.cmp(&a.1));
        Ok(distinct.into_iter().map(|d| d.0).collect())
    }
}

/// `vote` or-ed with the `drawn` programs, as many as fit the language's
/// [`MAX_LEAVES`] (most often drawn first), so the answer still prints
/// and parses as one program.
fn with_drawn(vote: Option<Program>, drawn: Vec<Program>) -> Option<Program> {
    let mut leaves = vote.as_ref().map_or(0, Program::num_leaves);
    let mut all: Vec<Program> = vote.into_iter().collect();
    for p in drawn {
        if all.contains(&p) || leaves + p.num_leaves() > MAX_LEAVES {
            continue;
        }
        leaves += p.num_leaves();
        all.push(p);
    }
    Program::any_of(all)
}

impl Predictor for VotePredictor<'_> {
    fn name(&self) -> &str {
        "model"
    }

    fn predict(&self, task: &PredictTask) -> Result<Mask, DataError> {
        Ok(self.predict_batch(std::slice::from_ref(task))?.remove(0))
    }

    fn predict_batch(&self, tasks: &[PredictTask]) -> Result<Vec<Mask>, DataError> {
        Ok(run_programs(tasks, self.programs(tasks)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_programs_join_the_vote_once_each_and_within_the_leaf_limit() {
        let p = |t: &str| placer_dsl::parse_program(t).unwrap();
        let vote = p("and(attach(wall0,up),align(wall0))");
        let drawn = vec![p("align(wall1)"), vote.clone(), p("face(obj0)")];
        assert_eq!(
            with_drawn(Some(vote.clone()), drawn).unwrap(),
            p("or(or(and(attach(wall0,up),align(wall0)),align(wall1)),face(obj0))")
        );
        assert_eq!(with_drawn(None, vec![p("align(wall1)")]).unwrap(), p("align(wall1)"));
        assert_eq!(with_drawn(None, Vec::new()), None);
        // A draw that would pass the limit is left out, a smaller one after it kept.
        let big = Program::all_of((0..MAX_LEAVES).map(|_| p("align(wall2)"))).unwrap();
        let got = with_drawn(Some(vote.clone()), vec![big, p("align(wall3)")]).unwrap();
        assert_eq!(got, p("or(and(attach(wall0,up),align(wall0)),align(wall3))"));
    }

    fn table() -> CategoryTable {
        placer_data::embedded_dataset().categories.clone()
    }

    #[test]
    fn a_vote_file_names_its_format_and_a_need_the_voters_can_meet() {
        assert_eq!(
            parse_vote(r#"{"format":"placer-vote/1","need":2}"#, 3, &table()).unwrap(),
            VoteRule {
                need: 2,
                sampled: None
            }
        );
        let sampled = r#"{"format":"placer-vote/1","need":2,"sampled":{"categories":["desk"],"samples":8,"temperature":1.0}}"#;
        assert_eq!(
            parse_vote(sampled, 3, &table()).unwrap().sampled,
            Some(Sampled {
                categories: vec!["desk".into()],
                samples: 8,
                temperature: 1.0,
                seed: 0
            })
        );
        for (text, needle) in [
            (r#"{"format":"placer-vote/1","need":4}"#, "must be 1 to 3"),
            (r#"{"format":"placer-vote/1","need":0}"#, "must be 1 to 3"),
            (r#"{"format":"placer-vote/2","need":2}"#, "format"),
            (
                r#"{"format":"placer-vote/1","need":2,"x":1}"#,
                "unknown field",
            ),
            ("[", "vote.json"),
            (
                r#"{"format":"placer-vote/1","need":2,"sampled":{"categories":["throne"],"samples":8,"temperature":1.0}}"#,
                "\"throne\" is not in the model's category table",
            ),
            (
                r#"{"format":"placer-vote/1","need":2,"sampled":{"categories":["desk"],"samples":0,"temperature":1.0}}"#,
                "sampled.samples 0",
            ),
            (
                r#"{"format":"placer-vote/1","need":2,"sampled":{"categories":["desk"],"samples":8,"temperature":0.0}}"#,
                "sampled.temperature 0",
            ),
        ] {
            let e = parse_vote(text, 3, &table()).unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
