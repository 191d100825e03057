//! A trained model ready to predict: the generator and the category table
//! it was trained with, from a model folder or from the bytes a binary
//! embeds (loaded in memory, never unpacked to disk).

use std::path::Path;

use placer_data::PredictTask;
use placer_dsl::{ExecContext, Program};
use placer_model::Generator;
use placer_scene::{Placement, Query, Scene};

use crate::TrainError;
use crate::encode::Vocabulary;
use crate::layout::{ModelDir, embedded_categories};
use crate::predictor::ModelPredictor;

/// The files of a model folder's `generator/config.json`,
/// `generator/model.bpk` and `categories.json`, as a binary embeds them.
pub struct EmbeddedModel {
    pub config: &'static [u8],
    pub weights: &'static [u8],
    pub categories: &'static str,
}

pub struct TrainedModel {
    pub generator: Generator,
    pub vocab: Vocabulary,
}

impl TrainedModel {
    pub fn load(dir: &ModelDir) -> Result<TrainedModel, TrainError> {
        let origin =
            |e: TrainError| TrainError::Config(format!("model {}: {e}", dir.root().display()));
        if !dir.root().is_dir() {
            return Err(TrainError::Config(format!(
                "{}: model folder not found",
                dir.root().display()
            )));
        }
        let table = dir.read_categories().map_err(origin)?;
        let generator = Generator::load(dir.generator()).map_err(|e| origin(e.into()))?;
        let grammar = generator.config().grammar.clone();
        Ok(TrainedModel {
            generator,
            vocab: Vocabulary::with_grammar(table, grammar),
        })
    }

    pub fn from_embedded(model: &EmbeddedModel) -> Result<TrainedModel, TrainError> {
        let origin = Path::new("<shipped model>/generator");
        let generator = Generator::from_bytes(model.config, model.weights, origin)?;
        let grammar = generator.config().grammar.clone();
        Ok(TrainedModel {
            generator,
            vocab: Vocabulary::with_grammar(embedded_categories(model.categories)?, grammar),
        })
    }

    /// `path` when given; else a `placer-model/` folder beside the running
    /// binary; else the model the binary embeds.
    pub fn find(
        path: Option<&Path>,
        embedded: Option<&EmbeddedModel>,
    ) -> Result<TrainedModel, TrainError> {
        if let Some(p) = path {
            return TrainedModel::load(&ModelDir::new(p));
        }
        let beside = std::env::current_exe()
            .ok()
            .and_then(|e| e.parent().map(|d| d.join("placer-model")));
        if let Some(beside) = beside.filter(|b| b.is_dir()) {
            return TrainedModel::load(&ModelDir::new(beside));
        }
        match embedded {
            Some(e) => TrainedModel::from_embedded(e),
            None => Err(TrainError::Config(
                "this build ships no model: train one with `placer bootstrap` and pass --model DIR"
                    .into(),
            )),
        }
    }

    /// The greedy program for placing `query` in `scene` (`ctx` is its
    /// executor context); with `vote_over_frames` false the scene is read
    /// in its own frame only, even by a model trained on symmetries.
    pub fn suggest(
        &self,
        scene: &Scene,
        query: &Query,
        ctx: &ExecContext,
        vote_over_frames: bool,
    ) -> Result<Program, TrainError> {
        let mut predictor = ModelPredictor::new(&self.generator, &self.vocab);
        predictor.vote_over_frames &= vote_over_frames;
        let task = PredictTask {
            scene,
            query,
            ctx,
            categories: &self.vocab.table,
            // Unused by the model: only the naive predictor reads it.
            original: Placement {
                position: [0.0, 0.0],
                heading: 0.0,
            },
        };
        predictor
            .greedy_programs(std::slice::from_ref(&task))?
            .remove(0)
            .ok_or_else(|| {
                TrainError::Config("the model produced no executable program for this scene".into())
            })
    }
}
