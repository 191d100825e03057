//! What a run records and prints: one [`IterationRecord`] per iteration
//! (a line of `metrics.jsonl`) and the progress lines.

use placer_data::Scores;
use placer_model::EpochReport;
use serde::{Deserialize, Serialize};

use crate::TrainError;
use crate::layout::ModelDir;
use crate::search::SearchCounts;

/// Callback for progress lines.
pub type Progress<'a> = &'a mut dyn FnMut(&str);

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
    pub loo_hit: Option<f64>,
    pub loo_area: Option<f64>,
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
        "iteration {}: val precision {:.3} recall {:.3} F1 {:.3} hit {:.3}{} ({:.0} s)",
        r.iteration,
        r.val.precision,
        r.val.recall,
        r.val.f1,
        r.val.hit,
        match (r.loo_hit, r.loo_area) {
            (Some(h), Some(a)) => format!("; real leave-one-out hit {h:.3} area {a:.3}"),
            _ => String::new(),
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
