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
#[derive(Clone, Copy)]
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

/// The mean scores of the pairs placing one category.
#[derive(Clone, Debug, Serialize)]
pub struct CategoryRow {
    pub category: String,
    pub pairs: usize,
    #[serde(flatten)]
    pub scores: Scores,
}

/// One pair's scores with what they are grouped by.
pub struct PairScores {
    pub id: String,
    pub room_type: String,
    /// The query's category.
    pub category: String,
    pub scores: Scores,
}

/// `(key, pairs, mean scores)` per key, sorted by key.
fn mean_by<'a>(items: impl Iterator<Item = (&'a str, Scores)>) -> Vec<(String, usize, Scores)> {
    let mut by: BTreeMap<&str, Vec<Scores>> = BTreeMap::new();
    for (k, s) in items {
        by.entry(k).or_default().push(s);
    }
    by.into_iter()
        .map(|(k, s)| (k.to_string(), s.len(), Scores::mean(&s)))
        .collect()
}

#[derive(Clone, Debug, Serialize)]
pub struct EvalTable {
    pub predictor: String,
    pub tolerance: f64,
    pub rows: Vec<EvalRow>,
    /// Per query category (sorted), besides the room types of `rows`.
    pub per_category: Vec<CategoryRow>,
    /// Per pair, in input order: (id, scores).
    #[serde(skip)]
    pub per_pair: Vec<(String, Scores)>,
}

impl EvalTable {
    /// The table of per-pair scores: one row per room type (sorted), then
    /// `all`; and one row per query category.
    pub fn from_scores(predictor: &str, tolerance: f64, per_pair: Vec<PairScores>) -> EvalTable {
        let mut rows: Vec<EvalRow> = mean_by(per_pair.iter().map(|p| (&*p.room_type, p.scores)))
            .into_iter()
            .map(|(room_type, pairs, scores)| EvalRow {
                room_type,
                pairs,
                scores,
            })
            .collect();
        let all: Vec<Scores> = per_pair.iter().map(|p| p.scores).collect();
        rows.push(EvalRow {
            room_type: "all".into(),
            pairs: all.len(),
            scores: Scores::mean(&all),
        });
        let per_category = mean_by(per_pair.iter().map(|p| (&*p.category, p.scores)))
            .into_iter()
            .map(|(category, pairs, scores)| CategoryRow {
                category,
                pairs,
                scores,
            })
            .collect();
        EvalTable {
            predictor: predictor.to_string(),
            tolerance,
            rows,
            per_category,
            per_pair: per_pair.into_iter().map(|p| (p.id, p.scores)).collect(),
        }
    }

    pub fn all(&self) -> &EvalRow {
        self.rows.last().expect("the table ends with the 'all' row")
    }

    /// The room-type table, then (when there is one) the category table.
    pub fn render(&self) -> String {
        let rows = self
            .rows
            .iter()
            .map(|r| (&*r.room_type, r.pairs, &r.scores));
        let mut s = render_rows("room type", rows);
        if !self.per_category.is_empty() {
            let rows = self
                .per_category
                .iter()
                .map(|r| (&*r.category, r.pairs, &r.scores));
            s += "\n";
            s += &render_rows("category", rows);
        }
        s
    }
}

fn render_rows<'a>(key: &str, rows: impl Iterator<Item = (&'a str, usize, &'a Scores)>) -> String {
    let mut s = format!(
        "{:<18} {:>5} {:>9} {:>7} {:>7} {:>6} {:>11}\n",
        key, "pairs", "precision", "recall", "F1", "hit", "oriented F1"
    );
    for (name, pairs, r) in rows {
        s += &format!(
            "{:<18} {:>5} {:>9.3} {:>7.3} {:>7.3} {:>6.3} {:>11.3}\n",
            name, pairs, r.precision, r.recall, r.f1, r.hit, r.oriented_f1
        );
    }
    s
}

/// Each evaluation pair's context, at the pair's own resolution.
pub fn eval_contexts(
    pairs: &[EvalPair],
    categories: &CategoryTable,
    validity: placer_dsl::ValidityConfig,
) -> Result<Vec<ExecContext>, DataError> {
    Ok(pairs
        .par_iter()
        .map(|p| {
            ExecContext::new(
                &p.pair.scene,
                categories,
                &p.pair.query,
                p.pair.resolution,
                validity,
            )
        })
        .collect::<Result<_, _>>()?)
}

/// The prediction task of each evaluation pair, over its context.
pub fn eval_tasks<'a>(
    pairs: &'a [EvalPair],
    contexts: &'a [ExecContext],
    categories: &'a CategoryTable,
) -> Vec<PredictTask<'a>> {
    pairs
        .iter()
        .zip(contexts)
        .map(|(p, ctx)| PredictTask {
            scene: &p.pair.scene,
            query: &p.pair.query,
            ctx,
            categories,
            original: p.pair.original,
        })
        .collect()
}

pub fn evaluate(
    pairs: &[EvalPair],
    predictor: &dyn Predictor,
    categories: &CategoryTable,
    config: &ExtractConfig,
    tolerance: f64,
) -> Result<EvalTable, DataError> {
    let contexts = eval_contexts(pairs, categories, config.validity)?;
    let tasks = eval_tasks(pairs, &contexts, categories);
    let predicted = predictor.predict_batch(&tasks)?;
    let per_pair: Vec<PairScores> = pairs
        .par_iter()
        .zip(&contexts)
        .zip(&predicted)
        .map(|((p, ctx), m)| PairScores {
            id: p.pair.id.clone(),
            room_type: p.pair.scene.room_type.clone(),
            category: p.pair.query.category.clone(),
            scores: score(m, &p.truth, ctx.grid(), &p.pair.original, tolerance),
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
    if tasks.is_empty() {
        return Err(DataError::Other("leave-one-out: nothing to place (no object of a category of the table; doors and `other` are never placed)".into()));
    }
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
