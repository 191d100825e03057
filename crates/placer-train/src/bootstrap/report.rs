//! What a run records and prints: one [`IterationRecord`] per iteration
//! (a line of `metrics.jsonl`) and the progress lines.

use placer_data::Scores;
use placer_infer::layout::ModelDir;
use placer_infer::search::SearchCounts;
use placer_model::{EpochReport, TrainProgress};
use serde::{Deserialize, Serialize};

use super::ProbeRecord;
use crate::TrainError;

/// Callback for what a run reports as it goes.
pub type Progress<'a> = &'a mut dyn FnMut(&RunEvent);

/// What a run reports: lines for its log, and where it is, for a live bar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunEvent<'a> {
    /// A line to keep.
    Line(&'a str),
    /// Where the run is. `phase` names what it does now, `done` of
    /// `total` samples into it; `iterations_done` counts the iterations
    /// behind it, fractions included, out of `iterations` + 1 (iteration 0
    /// is the first).
    At {
        phase: &'a str,
        done: usize,
        total: usize,
        iterations_done: f64,
        iterations: usize,
    },
}

/// Sends `line` to the log.
pub(super) fn say(progress: Progress, line: &str) {
    progress(&RunEvent::Line(line));
}

/// A training callback reporting through `progress`: each epoch's line
/// (labelled `what`), and after each batch where the run is. The phase is
/// the `phase`-th of an iteration's `phases` (iteration `iteration` of
/// `iterations`) and runs `epochs` epochs, numbered from `first_epoch`.
pub(super) struct Phase<'a> {
    pub what: &'a str,
    pub name: String,
    pub iteration: usize,
    pub iterations: usize,
    pub phase: usize,
    pub phases: usize,
    pub first_epoch: usize,
    pub epochs: usize,
}

impl Phase<'_> {
    /// The callback for `placer_model`'s training functions.
    pub fn watch<'p>(&'p self, progress: Progress<'p>) -> impl FnMut(&TrainProgress) + 'p {
        move |p: &TrainProgress| match *p {
            TrainProgress::Epoch(r) => say(progress, &epoch_line(self.what, r)),
            TrainProgress::Batch {
                epoch, samples, of, ..
            } => {
                let total = of * self.epochs.max(1);
                let done = (of * epoch.saturating_sub(self.first_epoch) + samples).min(total);
                self.at(progress, done, total);
            }
        }
    }

    /// Reports `done` of `total` samples into this phase.
    pub fn at(&self, progress: Progress, done: usize, total: usize) {
        let within = (self.phase as f64 + done as f64 / total.max(1) as f64) / self.phases as f64;
        progress(&RunEvent::At {
            phase: &self.name,
            done,
            total,
            iterations_done: self.iteration as f64 + within.min(1.0),
            iterations: self.iterations,
        });
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Seconds {
    pub finetune: f64,
    pub search: f64,
    pub score: f64,
    pub eval: f64,
    pub total: f64,
}

/// One line of `metrics.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    pub iteration: usize,
    pub val: Scores,
    /// `val` with the generator's answers joined with the run's templates
    /// (`--templates`); absent without them and in older records.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub val_joined: Option<Scores>,
    pub loo_hit: Option<f64>,
    pub loo_area: Option<f64>,
    /// The loop's targets and the generator on the train rooms' exhaustive
    /// pairs (`--probe`); absent without them and in older records.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe: Option<ProbeRecord>,
    pub programs_changed: usize,
    pub mean_mask_cells: f64,
    pub candidates: SearchCounts,
    pub seconds: Seconds,
    /// Classifier held-out figures (iteration 0 only, where it is trained).
    pub classifier_accuracy: Option<f64>,
    pub classifier_auc: Option<f64>,
}

pub(super) fn write_metrics(dir: &ModelDir, records: &[IterationRecord]) -> Result<(), TrainError> {
    let mut text = String::new();
    for r in records {
        text += &serde_json::to_string(r).expect("records serialise");
        text.push('\n');
    }
    Ok(placer_scene::write_atomically(
        &dir.metrics(),
        text.as_bytes(),
    )?)
}

/// `[####----]`: `done` of `total` iterations finished.
pub fn progress_bar(done: usize, total: usize) -> String {
    const WIDTH: usize = 20;
    let filled = (done * WIDTH)
        .checked_div(total)
        .unwrap_or(WIDTH)
        .min(WIDTH);
    format!("[{}{}]", "#".repeat(filled), "-".repeat(WIDTH - filled))
}

pub fn epoch_line(what: &str, r: &EpochReport) -> String {
    let val = match (r.val_loss, r.val_accuracy) {
        (Some(l), Some(a)) => format!(", val loss {l:.4}, val accuracy {:.1}%", 100.0 * a),
        _ => String::new(),
    };
    format!(
        "  {what} epoch {}: loss {:.4}{val} ({:.0} samples/s)",
        r.epoch, r.train_loss, r.samples_per_sec
    )
}

pub fn record_line(r: &IterationRecord) -> String {
    format!(
        "iteration {}: val precision {:.3} recall {:.3} F1 {:.3} hit {:.3}{}{} ({:.0} s)",
        r.iteration,
        r.val.precision,
        r.val.recall,
        r.val.f1,
        r.val.hit,
        match (r.loo_hit, r.loo_area) {
            (Some(h), Some(a)) => format!("; real leave-one-out hit {h:.3} area {a:.3}"),
            _ => String::new(),
        },
        match &r.probe {
            Some(p) => format!(
                "; probe ({} train pairs) targets F1 {:.3}, generator F1 {:.3}",
                p.pairs, p.targets.f1, p.model.f1
            ),
            None => String::new(),
        },
        r.seconds.total
    )
}

/// The run's table, one row per iteration, for the terminal.
pub fn records_table(records: &[IterationRecord]) -> String {
    let mut out = String::from(
        "iteration  precision  recall     F1    hit  loo hit  loo area  changed  seconds\n",
    );
    let opt = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    for r in records {
        out += &format!(
            "{:>9}  {:>9.3}  {:>6.3}  {:>5.3}  {:>5.3}  {:>7}  {:>8}  {:>7}  {:>7.0}\n",
            r.iteration,
            r.val.precision,
            r.val.recall,
            r.val.f1,
            r.val.hit,
            opt(r.loo_hit),
            opt(r.loo_area),
            r.programs_changed,
            r.seconds.total
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bar_fills_with_the_iterations() {
        assert_eq!(progress_bar(0, 8), format!("[{}]", "-".repeat(20)));
        assert_eq!(
            progress_bar(4, 8),
            format!("[{}{}]", "#".repeat(10), "-".repeat(10))
        );
        assert_eq!(progress_bar(0, 0), format!("[{}]", "#".repeat(20)));
    }
}
