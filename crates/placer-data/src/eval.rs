//! Scoring predictors: on evaluation pairs (the metric per room type) and by
//! leave-one-out on real rooms (hit rate and predicted area).

use std::collections::BTreeMap;

use placer_dsl::{ExecContext, LeafGrammar, Mask};
use placer_scene::{CategoryTable, Placement, Query, Scene};
use rayon::prelude::*;
use serde::Serialize;

use crate::dataset::EvalPair;
use crate::error::DataError;
use crate::extract::{ExtractConfig, mask_hits, naive_program};
use crate::metric::{Scores, score};

/// What a predictor sees: the partial scene, the query and the executor
/// context on the pair's grid. `original` is there only for the
/// single-placement reference predictor.
pub struct PredictTask<'a> {
    pub scene: &'a Scene,
    pub query: &'a Query,
    pub ctx: &'a ExecContext,
    pub categories: &'a CategoryTable,
    pub original: Placement,
}

pub trait Predictor: Sync {
    fn name(&self) -> &str;
    fn predict(&self, task: &PredictTask) -> Result<Mask, DataError>;

    /// Predicts many tasks; models override this to batch their forward passes.
    fn predict_batch(&self, tasks: &[PredictTask]) -> Result<Vec<Mask>, DataError> {
        tasks.par_iter().map(|t| self.predict(t)).collect()
    }
}

/// Every cell where the query fits.
pub struct FreePredictor;

impl Predictor for FreePredictor {
    fn name(&self) -> &str {
        "free"
    }

    fn predict(&self, task: &PredictTask) -> Result<Mask, DataError> {
        Ok(task.ctx.validity().clone())
    }
}

/// The naive program of the pair's own original placement, in a grammar's leaves.
pub struct NaivePredictor(pub ExtractConfig, pub LeafGrammar);

impl Predictor for NaivePredictor {
    fn name(&self) -> &str {
        "naive"
    }

    fn predict(&self, task: &PredictTask) -> Result<Mask, DataError> {
        Ok(
            naive_program(task.ctx, task.scene, task.original, &self.0, &self.1)
                .map(|e| e.mask)
                .unwrap_or_else(|| Mask::empty(task.ctx.grid().width, task.ctx.grid().height)),
        )
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct EvalRow {
    pub room_type: String,
    pub pairs: usize,
    #[serde(flatten)]
    pub scores: Scores,
}

#[derive(Clone, Debug, Serialize)]
pub struct EvalTable {
    pub predictor: String,
    pub tolerance: f64,
    pub rows: Vec<EvalRow>,
    /// Per pair, in input order: (id, scores).
    #[serde(skip)]
    pub per_pair: Vec<(String, Scores)>,
}

impl EvalTable {
    /// The table of per-pair `(id, room type, scores)`: one row per room
    /// type (sorted), then `all`.
    pub fn from_scores(
        predictor: &str,
        tolerance: f64,
        per_pair: Vec<(String, String, Scores)>,
    ) -> EvalTable {
        let mut by_type: BTreeMap<String, Vec<Scores>> = BTreeMap::new();
        for (_, t, s) in &per_pair {
            by_type.entry(t.clone()).or_default().push(*s);
        }
        let mut rows: Vec<EvalRow> = by_type
            .into_iter()
            .map(|(room_type, s)| EvalRow {
                room_type,
                pairs: s.len(),
                scores: Scores::mean(&s),
            })
            .collect();
        let all: Vec<Scores> = per_pair.iter().map(|p| p.2).collect();
        rows.push(EvalRow {
            room_type: "all".into(),
            pairs: all.len(),
            scores: Scores::mean(&all),
        });
        EvalTable {
            predictor: predictor.to_string(),
            tolerance,
            rows,
            per_pair: per_pair.into_iter().map(|(id, _, s)| (id, s)).collect(),
        }
    }

    pub fn all(&self) -> &EvalRow {
        self.rows.last().expect("the table ends with the 'all' row")
    }

    pub fn render(&self) -> String {
        let mut s = format!(
            "{:<12} {:>5} {:>9} {:>7} {:>7} {:>6} {:>11}\n",
            "room type", "pairs", "precision", "recall", "F1", "hit", "oriented F1"
        );
        for r in &self.rows {
            s += &format!(
                "{:<12} {:>5} {:>9.3} {:>7.3} {:>7.3} {:>6.3} {:>11.3}\n",
                r.room_type,
                r.pairs,
                r.scores.precision,
                r.scores.recall,
                r.scores.f1,
                r.scores.hit,
                r.scores.oriented_f1
            );
        }
        s
    }
}

pub fn evaluate(
    pairs: &[EvalPair],
    predictor: &dyn Predictor,
    categories: &CategoryTable,
    config: &ExtractConfig,
    tolerance: f64,
) -> Result<EvalTable, DataError> {
    let contexts: Vec<ExecContext> = pairs
        .par_iter()
        .map(|p| {
            ExecContext::new(
                &p.pair.scene,
                categories,
                &p.pair.query,
                p.pair.resolution,
                config.validity,
            )
        })
        .collect::<Result<_, _>>()?;
    let tasks: Vec<PredictTask> = pairs
        .iter()
        .zip(&contexts)
        .map(|(p, ctx)| PredictTask {
            scene: &p.pair.scene,
            query: &p.pair.query,
            ctx,
            categories,
            original: p.pair.original,
        })
        .collect();
    let predicted = predictor.predict_batch(&tasks)?;
    let per_pair: Vec<(String, String, Scores)> = pairs
        .par_iter()
        .zip(&contexts)
        .zip(&predicted)
        .map(|((p, ctx), m)| {
            let s = score(m, &p.truth, ctx.grid(), &p.pair.original, tolerance);
            (p.pair.id.clone(), p.pair.scene.room_type.clone(), s)
        })
        .collect();
    Ok(EvalTable::from_scores(
        predictor.name(),
        tolerance,
        per_pair,
    ))
}

#[derive(Clone, Debug, Serialize)]
pub struct LooReport {
    pub predictor: String,
    pub scenes: usize,
    pub objects: usize,
    /// Fraction of removed objects with a predicted cell within the tolerance.
    pub hit: f64,
    /// Mean predicted cells over collision-free cells (collapsed).
    pub area_fraction: f64,
    /// Per room type: objects, hit, area.
    pub per_room_type: BTreeMap<String, (usize, f64, f64)>,
    /// Per category of the removed object: objects, hit, area.
    pub per_category: BTreeMap<String, (usize, f64, f64)>,
}

/// Objects, hit rate and mean area per group of `(group, hit, area)` rows.
fn per_group<'a>(
    rows: impl Iterator<Item = (&'a str, bool, f64)>,
) -> BTreeMap<String, (usize, f64, f64)> {
    let mut per: BTreeMap<String, (usize, f64, f64)> = BTreeMap::new();
    for (group, hit, area) in rows {
        let e = per.entry(group.to_string()).or_default();
        e.0 += 1;
        e.1 += hit as u8 as f64;
        e.2 += area;
    }
    for e in per.values_mut() {
        e.1 /= e.0 as f64;
        e.2 /= e.0 as f64;
    }
    per
}

/// Removes each furniture object of a known category in turn, predicts it
/// back into the rest of its room, and reports hit rate and predicted area.
pub fn leave_one_out(
    scenes: &[Scene],
    predictor: &dyn Predictor,
    categories: &CategoryTable,
    config: &ExtractConfig,
    tolerance: f64,
) -> Result<LooReport, DataError> {
    let tasks: Vec<(usize, usize)> = scenes
        .iter()
        .enumerate()
        .flat_map(|(s, scene)| {
            scene
                .objects
                .iter()
                .enumerate()
                .filter(|(_, o)| !o.is_door() && categories.get(&o.category).is_some())
                .map(move |(i, _)| (s, i))
        })
        .collect();
    struct Removed {
        rest: Scene,
        query: Query,
        original: Placement,
        ctx: ExecContext,
    }
    let removed: Vec<Removed> = tasks
        .par_iter()
        .map(|&(s, i)| {
            let full = &scenes[s];
            let o = &full.objects[i];
            let mut rest = full.clone();
            rest.objects.remove(i);
            let ctx = ExecContext::new(
                &rest,
                categories,
                &o.as_query(),
                config.resolution,
                config.validity,
            )?;
            Ok(Removed {
                rest,
                query: o.as_query(),
                original: o.placement(),
                ctx,
            })
        })
        .collect::<Result<_, DataError>>()?;
    let predict_tasks: Vec<PredictTask> = removed
        .iter()
        .map(|r| PredictTask {
            scene: &r.rest,
            query: &r.query,
            ctx: &r.ctx,
            categories,
            original: r.original,
        })
        .collect();
    let predicted = predictor.predict_batch(&predict_tasks)?;
    let results: Vec<(&str, &str, bool, f64)> = removed
        .par_iter()
        .zip(&predicted)
        .zip(&tasks)
        .map(|((r, m), &(s, _))| {
            let hit = mask_hits(m, r.ctx.grid(), r.original.position, tolerance, None);
            let free = r.ctx.validity().collapsed().iter().filter(|&&c| c).count();
            let cells = m.collapsed().iter().filter(|&&c| c).count();
            let area = if free == 0 {
                0.0
            } else {
                cells as f64 / free as f64
            };
            (
                scenes[s].room_type.as_str(),
                r.query.category.as_str(),
                hit,
                area,
            )
        })
        .collect();
    let n = results.len().max(1) as f64;
    Ok(LooReport {
        predictor: predictor.name().to_string(),
        scenes: scenes.len(),
        objects: results.len(),
        hit: results.iter().filter(|r| r.2).count() as f64 / n,
        area_fraction: results.iter().map(|r| r.3).sum::<f64>() / n,
        per_room_type: per_group(results.iter().map(|r| (r.0, r.2, r.3))),
        per_category: per_group(results.iter().map(|r| (r.1, r.2, r.3))),
    })
}
