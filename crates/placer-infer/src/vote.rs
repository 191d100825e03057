//! Generators voting: a model folder with `vote.json` holds further
//! generators in `voters/1/`, `voters/2/`, … beside `generator/`. Each
//! writes its greedy program, and the answer is the cells at least `need`
//! of them set, written as one program ([`Program::at_least`]). Generators
//! of other seeds and iterations err in other places, so where most agree
//! they are more often right than any one alone (docs/results.md,
//! "Generators voting").

use placer_data::{DataError, PredictTask, Predictor};
use placer_dsl::{Mask, Program};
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
}

/// The `need` of a `vote.json` (`text`) over `voters` generators in all:
/// from 1 to `voters`.
pub fn parse_vote(text: &str, voters: usize) -> Result<usize, InferError> {
    let file: VoteFile =
        serde_json::from_str(text).map_err(|e| InferError::Config(format!("vote.json: {e}")))?;
    if file.format != VOTE_FORMAT {
        return Err(InferError::Config(format!(
            "vote.json: format {:?}, expected {VOTE_FORMAT:?}",
            file.format
        )));
    }
    if !(1..=voters).contains(&file.need) {
        return Err(InferError::Config(format!(
            "vote.json: need {} of {voters} generators (generator/ and voters/1/…): must be 1 to {voters}",
            file.need
        )));
    }
    Ok(file.need)
}

/// The generators of a voting model, each greedy, and how many must agree.
pub struct VotePredictor<'a> {
    pub voters: Vec<ModelPredictor<'a>>,
    pub need: usize,
}

impl VotePredictor<'_> {
    /// One program per task: the vote of the voters' greedy programs
    /// (`None` where fewer than `need` of them wrote one).
    pub fn programs(&self, tasks: &[PredictTask]) -> Result<Vec<Option<Program>>, DataError> {
        let mut each: Vec<Vec<Option<Program>>> = Vec::with_capacity(self.voters.len());
        for v in &self.voters {
            each.push(v.greedy_programs(tasks)?);
        }
        Ok((0..tasks.len())
            .map(|t| {
                let written: Vec<Program> = each.iter().filter_map(|p| p[t].clone()).collect();
                Program::at_least(self.need, &written)
            })
            .collect())
    }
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
    fn a_vote_file_names_its_format_and_a_need_the_voters_can_meet() {
        assert_eq!(
            parse_vote(r#"{"format":"placer-vote/1","need":2}"#, 3).unwrap(),
            2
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
        ] {
            let e = parse_vote(text, 3).unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
