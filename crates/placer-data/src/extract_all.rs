//! Naive extraction over a whole dataset: every training pair's program,
//! in parallel, with the pairs of scenes that have a major collision
//! skipped (`placer extract`).

use placer_dsl::{ExecContext, LeafGrammar};
use placer_scene::{CategoryTable, Scene};
use rayon::prelude::*;

use crate::dataset::Dataset;
use crate::error::DataError;
use crate::extract::{ExtractConfig, Extraction, has_major_collision, naive_program};
use crate::pairs::{TrainingPair, training_pairs};

/// Naive programs of a dataset's training pairs, in pair order.
pub struct Extracted {
    pub pairs: Vec<TrainingPair>,
    /// `None` where extraction failed or the scene has a major collision.
    pub programs: Vec<Option<Extraction>>,
    /// Pairs skipped because their scene has a major collision.
    pub collision_skipped: usize,
}

/// Each pair's executor context: `None` for a pair of a scene with a major
/// collision (never extracted nor searched), an error naming the pair where
/// its grid cannot be built.
pub fn pair_contexts(
    train: &[Scene],
    pairs: &[TrainingPair],
    categories: &CategoryTable,
    config: &ExtractConfig,
) -> Vec<Option<Result<ExecContext, DataError>>> {
    let collided: Vec<bool> = train
        .iter()
        .map(|s| has_major_collision(s, config.major_collision))
        .collect();
    pairs
        .par_iter()
        .map(|p| {
            (!collided[p.scene]).then(|| {
                ExecContext::new(
                    &p.partial,
                    categories,
                    &p.query,
                    config.resolution,
                    config.validity,
                )
                .map_err(|e| DataError::Pair {
                    pair: p.id.clone(),
                    message: e.to_string(),
                })
            })
        })
        .collect()
}

/// Extracts every training pair of `fraction` of the dataset's train
/// scenes (seeded) in `grammar`'s leaves; a pair whose grid cannot be built
/// is an error naming it.
pub fn extract_all(
    d: &Dataset,
    fraction: f64,
    seed: u64,
    config: &ExtractConfig,
    grammar: &LeafGrammar,
) -> Result<Extracted, DataError> {
    let pairs = training_pairs(&d.train, fraction, seed);
    let contexts = pair_contexts(&d.train, &pairs, &d.categories, config);
    let collision_skipped = contexts.iter().filter(|c| c.is_none()).count();
    let programs: Vec<Option<Extraction>> = pairs
        .par_iter()
        .zip(contexts)
        .map(|(p, ctx)| match ctx {
            None => Ok(None),
            Some(ctx) => Ok(naive_program(
                &ctx?, &p.partial, p.original, config, grammar,
            )),
        })
        .collect::<Result<_, DataError>>()?;
    Ok(Extracted {
        pairs,
        programs,
        collision_skipped,
    })
}
