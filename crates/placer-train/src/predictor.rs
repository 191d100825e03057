//! The trained generator as a predictor: greedy program per task, executed.

use placer_data::{DataError, PredictTask, Predictor};
use placer_dsl::{Mask, Program};
use placer_model::{DecodeMode, Generator};

use crate::encode::{Vocabulary, program_from_generated, scene_input};

/// Greedy decoding in batches of this many scenes.
pub const DECODE_BATCH: usize = 64;

pub struct ModelPredictor<'a> {
    pub generator: &'a Generator,
    pub vocab: &'a Vocabulary,
}

impl ModelPredictor<'_> {
    /// One program per task (`None` where decoding gave nothing executable).
    pub fn programs(
        &self,
        tasks: &[PredictTask],
        mode: DecodeMode,
    ) -> Result<Vec<Option<Program>>, DataError> {
        let mut out = Vec::with_capacity(tasks.len());
        for chunk in tasks.chunks(DECODE_BATCH) {
            let inputs: Vec<_> = chunk
                .iter()
                .map(|t| scene_input(t.scene, self.vocab, t.query, None))
                .collect();
            let generated = self
                .generator
                .generate(&inputs, mode)
                .map_err(|e| DataError::Other(format!("generator: {e}")))?;
            for (t, g) in chunk.iter().zip(&generated) {
                out.push(program_from_generated(g, t.scene).filter(|p| t.ctx.check(p).is_ok()));
            }
        }
        Ok(out)
    }
}

impl Predictor for ModelPredictor<'_> {
    fn name(&self) -> &str {
        "model"
    }

    fn predict(&self, task: &PredictTask) -> Result<Mask, DataError> {
        Ok(self.predict_batch(std::slice::from_ref(task))?.remove(0))
    }

    fn predict_batch(&self, tasks: &[PredictTask]) -> Result<Vec<Mask>, DataError> {
        let programs = self.programs(tasks, DecodeMode::Greedy)?;
        Ok(tasks
            .iter()
            .zip(programs)
            .map(|(t, p)| match p {
                Some(p) => t.ctx.executor().run(&p),
                None => Mask::empty(t.ctx.grid().width, t.ctx.grid().height),
            })
            .collect())
    }
}
