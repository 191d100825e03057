//! A trained model ready to predict: the generator (and those that vote
//! with it, [`crate::vote`]; the counted templates its answer is joined
//! with, [`crate::templates`]), the classifier that
//! judges its candidates at suggestion time, and the category table they
//! were trained with, from a model folder or from the bytes a binary
//! embeds (loaded in memory, never unpacked to disk).

use std::path::Path;

use placer_data::{DataError, PredictTask, Predictor};
use placer_dsl::{ExecContext, Mask, Program};
use placer_model::{Classifier, Generator};
use placer_scene::{CategoryTable, Placement, Query, Scene};

use crate::InferError;
use crate::encode::Vocabulary;
use crate::judge::Judge;
use crate::layout::{ModelDir, embedded_categories};
use crate::predictor::{ModelPredictor, run_programs};
use crate::suggest_search::{SearchPredictor, SuggestSearch};
use crate::templates::Templates;
use crate::tucks;
use crate::vote::{VotePredictor, parse_vote};

/// A checkpoint's `config.json` and `model.bpk`, as a binary embeds them.
pub type EmbeddedCheckpoint = (&'static [u8], &'static [u8]);

/// The files of a model folder's `generator/config.json`,
/// `generator/model.bpk` and `categories.json`, as a binary embeds them.
pub struct EmbeddedModel {
    pub config: &'static [u8],
    pub weights: &'static [u8],
    pub categories: &'static str,
    /// `classifier/config.json` and `classifier/model.bpk`, when shipped.
    pub classifier: Option<EmbeddedCheckpoint>,
    /// What scene synthesis adds, when shipped.
    pub synth: Option<EmbeddedSynth>,
    /// `vote.json` and each `voters/N/`'s `config.json` and `model.bpk`,
    /// when the shipped model votes.
    pub vote: Option<(&'static str, &'static [EmbeddedCheckpoint])>,
    /// `templates.json`, when shipped.
    pub templates: Option<&'static str>,
}

/// `next-category/config.json`, `next-category/model.bpk` and `sizes.json`
/// of a model folder, as a binary embeds them (read by `placer-synth`).
pub struct EmbeddedSynth {
    pub config: &'static [u8],
    pub weights: &'static [u8],
    pub sizes: &'static str,
}

/// Where a model is read from: a folder, or the bytes a binary embeds.
pub enum ModelSource<'a> {
    Dir(ModelDir),
    Embedded(&'a EmbeddedModel),
}

impl<'a> ModelSource<'a> {
    /// `path` when given, else the model the binary embeds. Nothing else
    /// is looked for: a folder found by where the binary lies would change
    /// the command line's and the server's answers unseen, and not
    /// Python's.
    pub fn find(
        path: Option<&Path>,
        embedded: Option<&'a EmbeddedModel>,
    ) -> Result<ModelSource<'a>, InferError> {
        if let Some(p) = path {
            return Ok(ModelSource::Dir(ModelDir::new(p)));
        }
        match embedded {
            Some(e) => Ok(ModelSource::Embedded(e)),
            None => Err(InferError::Config(
                "this build ships no model: train one with `placer bootstrap` and pass --model DIR"
                    .into(),
            )),
        }
    }
}

impl ModelSource<'_> {
    /// The category table the model was trained with, read without the
    /// model itself.
    pub fn categories(&self) -> Result<CategoryTable, InferError> {
        match self {
            ModelSource::Dir(dir) => dir
                .read_categories()
                .map_err(|e| InferError::Config(format!("model {}: {e}", dir.root().display()))),
            ModelSource::Embedded(e) => embedded_categories(e.categories),
        }
    }
}

pub struct TrainedModel {
    pub generator: Generator,
    /// The further generators that vote with it (`voters/`; none: it
    /// alone), and how many of all must agree.
    pub voters: Vec<Generator>,
    pub need: usize,
    /// `classifier/` and any `judges/N/` ([`Judge`]); absent in a folder
    /// without `classifier/`: then no search.
    pub judge: Option<Judge>,
    /// Counted templates joined with the answer (`templates.json`; none:
    /// the answer alone).
    pub templates: Option<Templates>,
    pub vocab: Vocabulary,
}

/// How a trained model predicts.
#[derive(Clone, Copy, Debug)]
pub struct PredictOptions {
    /// Vote over the eight frames (only a model trained on them does).
    pub vote_over_frames: bool,
    /// Search with the classifier ([`crate::suggest_search`]); `None`: the
    /// greedy program alone.
    pub search: Option<SuggestSearch>,
}

/// The greedy predictor, the generators voting, or the greedy refined by
/// search.
pub enum PredictorKind<'a> {
    Greedy(ModelPredictor<'a>),
    Vote(VotePredictor<'a>),
    Search(SearchPredictor<'a>),
}

/// A trained model's predictor: its kind, and the templates its programs
/// are joined with.
pub struct TrainedPredictor<'a> {
    pub kind: PredictorKind<'a>,
    pub templates: Option<&'a Templates>,
}

impl TrainedPredictor<'_> {
    /// One program per task (`None` where nothing executable came out).
    pub fn programs(&self, tasks: &[PredictTask]) -> Result<Vec<Option<Program>>, DataError> {
        let programs = match &self.kind {
            PredictorKind::Greedy(p) => p.greedy_programs(tasks)?,
            PredictorKind::Vote(p) => p.programs(tasks)?,
            PredictorKind::Search(p) => p.programs(tasks)?,
        };
        Ok((tasks.iter().zip(programs))
            .map(|(t, p)| join_answer(self.templates, t, p))
            .collect())
    }
}

/// A generator's `program` for `task` as a trained model answers it: joined
/// with the category's counted templates (where the model has them), then
/// with the room's tucking. The one place both joins happen, so that what
/// self-training scores as an answer is what `suggest` answers.
pub fn join_answer(
    templates: Option<&Templates>,
    task: &PredictTask,
    program: Option<Program>,
) -> Option<Program> {
    let program = match templates {
        Some(t) => t.join(&task.query.category, task.scene, task.ctx, program),
        None => program,
    };
    tucks::join(task.scene, task.query, task.ctx, program)
}

impl Predictor for TrainedPredictor<'_> {
    fn name(&self) -> &str {
        match &self.kind {
            PredictorKind::Greedy(p) => p.name(),
            PredictorKind::Vote(p) => p.name(),
            PredictorKind::Search(p) => p.name(),
        }
    }

    fn predict(&self, task: &PredictTask) -> Result<Mask, DataError> {
        Ok(self.predict_batch(std::slice::from_ref(task))?.remove(0))
    }

    fn predict_batch(&self, tasks: &[PredictTask]) -> Result<Vec<Mask>, DataError> {
        Ok(run_programs(tasks, self.programs(tasks)?))
    }
}

impl TrainedModel {
    pub fn load(dir: &ModelDir) -> Result<TrainedModel, InferError> {
        let origin =
            |e: InferError| InferError::Config(format!("model {}: {e}", dir.root().display()));
        if !dir.root().is_dir() {
            return Err(InferError::Config(format!(
                "{}: model folder not found",
                dir.root().display()
            )));
        }
        let table = dir.read_categories().map_err(origin)?;
        let generator = Generator::load(dir.generator()).map_err(|e| origin(e.into()))?;
        let judge = Judge::load(dir).map_err(origin)?;
        let (voters, need) = if dir.vote().is_file() {
            let voters = (dir.voters().into_iter())
                .map(|d| Generator::load(d).map_err(|e| origin(e.into())))
                .collect::<Result<Vec<_>, _>>()?;
            let text = placer_scene::read_document(&dir.vote()).map_err(|e| origin(e.into()))?;
            let need = parse_vote(&text, voters.len() + 1).map_err(origin)?;
            (voters, need)
        } else {
            (Vec::new(), 1)
        };
        let templates = if dir.templates().is_file() {
            let text =
                placer_scene::read_document(&dir.templates()).map_err(|e| origin(e.into()))?;
            Some(Templates::parse(&text, &table).map_err(origin)?)
        } else {
            None
        };
        TrainedModel::new(generator, voters, need, judge, templates, table).map_err(origin)
    }

    /// The parts, checked: every voter must write the generator's grammar.
    fn new(
        generator: Generator,
        voters: Vec<Generator>,
        need: usize,
        judge: Option<Judge>,
        templates: Option<Templates>,
        table: CategoryTable,
    ) -> Result<TrainedModel, InferError> {
        let grammar = generator.config().grammar.clone();
        if voters.iter().any(|v| v.config().grammar != grammar) {
            return Err(InferError::Config(
                "voters/: a voter writes another grammar than generator/".into(),
            ));
        }
        Ok(TrainedModel {
            generator,
            voters,
            need,
            judge,
            templates,
            vocab: Vocabulary::with_grammar(table, grammar),
        })
    }

    pub fn from_embedded(model: &EmbeddedModel) -> Result<TrainedModel, InferError> {
        let origin = Path::new("<shipped model>/generator");
        let generator = Generator::from_bytes(model.config, model.weights, origin)?;
        let judge = match model.classifier {
            Some((config, weights)) => Some(Judge::one(Classifier::from_bytes(
                config,
                weights,
                Path::new("<shipped model>/classifier"),
            )?)),
            None => None,
        };
        let (voters, need) = match model.vote {
            Some((text, voters)) => {
                let voters = (voters.iter().enumerate())
                    .map(|(i, (config, weights))| {
                        let origin = format!("<shipped model>/voters/{}", i + 1);
                        Generator::from_bytes(config, weights, Path::new(&origin))
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                let need = parse_vote(text, voters.len() + 1)?;
                (voters, need)
            }
            None => (Vec::new(), 1),
        };
        let table = embedded_categories(model.categories)?;
        let templates = match model.templates {
            Some(text) => Some(Templates::parse(text, &table)?),
            None => None,
        };
        TrainedModel::new(generator, voters, need, judge, templates, table)
    }

    /// The model [`ModelSource::find`] finds.
    pub fn find(
        path: Option<&Path>,
        embedded: Option<&EmbeddedModel>,
    ) -> Result<TrainedModel, InferError> {
        TrainedModel::from_source(&ModelSource::find(path, embedded)?)
    }

    pub fn from_source(source: &ModelSource) -> Result<TrainedModel, InferError> {
        match source {
            ModelSource::Dir(dir) => TrainedModel::load(dir),
            ModelSource::Embedded(e) => TrainedModel::from_embedded(e),
        }
    }

    /// The predictor `options` ask for; search needs the model's classifier
    /// and refines the first generator's program alone.
    pub fn predictor(&self, options: PredictOptions) -> Result<TrainedPredictor<'_>, InferError> {
        let greedy_of = |g| {
            let mut p = ModelPredictor::new(g, &self.vocab);
            p.vote_over_frames &= options.vote_over_frames;
            p
        };
        let greedy = greedy_of(&self.generator);
        let kind = if options.search.is_none() && !self.voters.is_empty() {
            let mut voters = vec![greedy];
            voters.extend(self.voters.iter().map(greedy_of));
            PredictorKind::Vote(VotePredictor {
                voters,
                need: self.need,
            })
        } else {
            match (options.search, &self.judge) {
                (Some(search), Some(judge)) => PredictorKind::Search(SearchPredictor {
                    model: greedy,
                    judge,
                    search,
                }),
                (Some(_), None) => {
                    return Err(InferError::Config(
                        "--search: this model has no classifier/ to judge candidates with".into(),
                    ));
                }
                (None, _) => PredictorKind::Greedy(greedy),
            }
        };
        Ok(TrainedPredictor {
            kind,
            templates: self.templates.as_ref(),
        })
    }

    /// The program for placing `query` in `scene` (`ctx` is its executor
    /// context).
    pub fn suggest(
        &self,
        scene: &Scene,
        query: &Query,
        ctx: &ExecContext,
        options: PredictOptions,
    ) -> Result<Program, InferError> {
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
        self.predictor(options)?
            .programs(std::slice::from_ref(&task))?
            .remove(0)
            .ok_or_else(|| {
                InferError::Config("the model produced no executable program for this scene".into())
            })
    }
}
