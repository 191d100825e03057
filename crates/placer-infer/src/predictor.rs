//! The trained generator as a predictor: greedy program per task, executed.
//! A generator trained on turned and mirrored scenes reads each scene in
//! all eight frames and keeps the program most frames agree on.

use placer_data::{DataError, PredictTask, Predictor};
use placer_dsl::{Mask, Program};
use placer_model::backend::side_by_side;
use placer_model::{DecodeMode, Generator, SceneInput, Symmetry};

use crate::encode::{Vocabulary, program_from_generated, scene_input};

/// Greedy decoding in batches of this many scenes.
pub const DECODE_BATCH: usize = 64;

/// Per task, per frame: the program decoded there with its
/// log-probability (`None` where the frame gave nothing executable).
pub type FramePrograms = Vec<Vec<Option<(Program, f32)>>>;

pub struct ModelPredictor<'a> {
    pub generator: &'a Generator,
    pub vocab: &'a Vocabulary,
    /// Vote over the eight frames of each scene (see [`Self::greedy_programs`]).
    pub vote_over_frames: bool,
}

impl<'a> ModelPredictor<'a> {
    /// Votes over frames when the generator was trained on them.
    pub fn new(generator: &'a Generator, vocab: &'a Vocabulary) -> ModelPredictor<'a> {
        ModelPredictor {
            generator,
            vocab,
            vote_over_frames: generator.trained_on_symmetries(),
        }
    }

    /// The greedy program of each task (`None` where nothing executable
    /// came out). With `vote_over_frames` each scene is decoded in its
    /// eight turned and mirrored frames, each program read back into the
    /// scene's own frame, and the one most frames produced wins (ties: the
    /// highest summed log-probability). A program the generator writes from
    /// every angle is less likely an accident of one frame.
    pub fn greedy_programs(
        &self,
        tasks: &[PredictTask],
    ) -> Result<Vec<Option<Program>>, DataError> {
        if self.vote_over_frames {
            let frames: Vec<Symmetry> = (0..8).map(Symmetry::from_index).collect();
            self.decode_in_frames(tasks, DecodeMode::Greedy, &frames)
        } else {
            self.programs(tasks, DecodeMode::Greedy)
        }
    }

    /// One program per task (`None` where decoding gave nothing executable).
    pub fn programs(
        &self,
        tasks: &[PredictTask],
        mode: DecodeMode,
    ) -> Result<Vec<Option<Program>>, DataError> {
        self.decode_in_frames(tasks, mode, &[Symmetry::IDENTITY])
    }

    /// Decodes every task in every frame and keeps, per task, the program
    /// most frames gave (see [`Self::greedy_programs`]).
    fn decode_in_frames(
        &self,
        tasks: &[PredictTask],
        mode: DecodeMode,
        frames: &[Symmetry],
    ) -> Result<Vec<Option<Program>>, DataError> {
        Ok(self
            .frame_programs(tasks, mode, frames)?
            .into_iter()
            .map(most_frames)
            .collect())
    }

    /// Every task decoded in every one of `frames`, each program read back
    /// into the scene's own frame with its log-probability (`None` where a
    /// frame gave nothing executable): per task, one entry per frame.
    pub fn frame_programs(
        &self,
        tasks: &[PredictTask],
        mode: DecodeMode,
        frames: &[Symmetry],
    ) -> Result<FramePrograms, DataError> {
        // A decoding runs to its end once started, so a request's deadline
        // (`placer serve`; the chunks' threads do not look at it) is looked
        // at before it.
        placer_dsl::deadline::check();
        // The model's own grammar: the one its ids were trained in.
        let grammar = &self.generator.config().grammar;
        // Chunks decode side by side, one per core: each decodes alone as it
        // would in turn (its own seeded draws), so the order of finishing
        // changes nothing, and a core runs a whole chunk rather than
        // waiting on its share of every small op.
        let chunks: Vec<&[PredictTask]> =
            tasks.chunks((DECODE_BATCH / frames.len()).max(1)).collect();
        let chunks: Vec<FramePrograms> = side_by_side(&chunks, |chunk| {
            self.decode_chunk(chunk, mode, frames, grammar)
        })
        .into_iter()
        .collect::<Result<_, _>>()?;
        Ok(chunks.into_iter().flatten().collect())
    }

    /// [`Self::frame_programs`] of one batch of tasks.
    fn decode_chunk(
        &self,
        chunk: &[PredictTask],
        mode: DecodeMode,
        frames: &[Symmetry],
        grammar: &placer_dsl::LeafGrammar,
    ) -> Result<FramePrograms, DataError> {
        let inputs: Vec<SceneInput> = chunk
            .iter()
            .flat_map(|t| {
                let input = scene_input(t.scene, self.vocab, t.query, None);
                frames.iter().map(move |&s| input.transformed(s, false))
            })
            .collect();
        let generated = self
            .generator
            .generate(&inputs, mode)
            .map_err(|e| DataError::Other(format!("generator: {e}")))?;
        Ok(chunk
            .iter()
            .zip(generated.chunks(frames.len()))
            .map(|(t, decoded)| {
                decoded
                    .iter()
                    .zip(frames)
                    .map(|(g, s)| {
                        let g = if s.mirror {
                            g.mirrored(grammar)
                        } else {
                            g.clone()
                        };
                        program_from_generated(&g, t.scene, grammar)
                            .filter(|p| t.ctx.check(p).is_ok())
                            .map(|p| (p, g.log_prob))
                    })
                    .collect()
            })
            .collect())
    }
}

/// The program most frames gave (ties: the highest summed log-probability).
fn most_frames(frames: Vec<Option<(Program, f32)>>) -> Option<Program> {
    let mut votes: Vec<(Program, usize, f32)> = Vec::new();
    for (p, log_prob) in frames.into_iter().flatten() {
        match votes.iter_mut().find(|v| v.0 == p) {
            Some(v) => {
                v.1 += 1;
                v.2 += log_prob;
            }
            None => votes.push((p, 1, log_prob)),
        }
    }
    votes
        .into_iter()
        .max_by(|a, b| a.1.cmp(&b.1).then(a.2.total_cmp(&b.2)))
        .map(|v| v.0)
}

impl Predictor for ModelPredictor<'_> {
    fn name(&self) -> &str {
        "model"
    }

    fn predict(&self, task: &PredictTask) -> Result<Mask, DataError> {
        Ok(self.predict_batch(std::slice::from_ref(task))?.remove(0))
    }

    fn predict_batch(&self, tasks: &[PredictTask]) -> Result<Vec<Mask>, DataError> {
        Ok(run_programs(tasks, self.greedy_programs(tasks)?))
    }
}

/// Each task's program executed on its grid (an empty mask for `None`).
pub(crate) fn run_programs(tasks: &[PredictTask], programs: Vec<Option<Program>>) -> Vec<Mask> {
    tasks
        .iter()
        .zip(programs)
        .map(|(t, p)| match p {
            Some(p) => t.ctx.executor().run(&p),
            None => Mask::empty(t.ctx.grid().width, t.ctx.grid().height),
        })
        .collect()
}
