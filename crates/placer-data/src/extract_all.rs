//! Naive extraction over a whole dataset: every training pair's program,
//! in parallel, with the pairs of scenes that have a major collision
//! skipped (`placer extract`).

use placer_dsl::ExecContext;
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

/// Extracts every training pair of `fraction` of the dataset's train
/// scenes (seeded); a pair whose grid cannot be built is an error naming it.
pub fn extract_all(
    d: &Dataset,
    fraction: f64,
    seed: u64,
    config: &ExtractConfig,
) -> Result<Extracted, DataError> {
    let pairs = training_pairs(&d.train, fraction, seed);
    let collided: Vec<bool> = d
        .train
        .iter()
        .map(|s| has_major_collision(s, config.major_collision))
        .collect();
    let programs: Vec<Option<Extraction>> = pairs
        .par_iter()
        .map(|p| {
            if collided[p.scene] {
                return Ok(None);
            }
            let ctx = ExecContext::new(
                &p.partial,
                &d.categories,
                p.query.size,
                config.resolution,
                config.validity,
            )
            .map_err(|e| DataError::Pair {
                pair: p.id.clone(),
                message: e.to_string(),
            })?;
            Ok(naive_program(&ctx, &p.partial, p.original, config))
        })
        .collect::<Result<_, DataError>>()?;
    let collision_skipped = pairs.iter().filter(|p| collided[p.scene]).count();
    Ok(Extracted {
        pairs,
        programs,
        collision_skipped,
    })
}
