//! Throughput figures on random shapes (t = 8..24 objects, 3..15 structure tokens, 1..8
//! leaves) with the default 2 M-parameter architecture. Each figure is timed after one
//! warm-up step so allocator and thread-pool start-up are excluded.

use std::time::Instant;

use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::classifier::{ClassifierConfig, ClassifierModel};
use crate::error::Result;
use crate::generator::{DecodeMode, GeneratorConfig, GeneratorModel};
use crate::nn::EdgeForm;
use crate::toy::random_dataset;

/// Category count used by the benches.
pub const BENCH_CATEGORIES: usize = 32;

/// Training throughput (samples per second).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainBench {
    /// Generator, batch 64, literal edge formula.
    pub generator_literal: f32,
    /// Generator, batch 64, factored edge formula.
    pub generator_factored: f32,
    /// Generator, batch 64, plain attention.
    pub generator_plain: f32,
    /// Classifier, batch `classifier_batch`, literal edge formula.
    pub classifier_literal: f32,
    /// Classifier, factored edge formula.
    pub classifier_factored: f32,
    /// Classifier, plain attention.
    pub classifier_plain: f32,
    /// Classifier batch size used.
    pub classifier_batch: usize,
    /// Generator parameter count.
    pub generator_params: usize,
    /// Classifier parameter count.
    pub classifier_params: usize,
}

/// Greedy-decoding throughput.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InferBench {
    /// Milliseconds per program at batch 1 (KV cache on).
    pub greedy_ms_per_program_batch1: f32,
    /// Programs per second at batch 64.
    pub greedy_programs_per_sec_batch64: f32,
}

fn gen_config(edge: Option<EdgeForm>) -> GeneratorConfig {
    GeneratorConfig::new(BENCH_CATEGORIES)
        .with_edge_attention(edge.is_some())
        .with_edge_form(edge.unwrap_or(EdgeForm::Factored))
}

fn time_generator_train(
    edge: Option<EdgeForm>,
    steps: usize,
    device: &Device,
) -> Result<(f32, usize)> {
    let c = gen_config(edge);
    let data = random_dataset(64 * (steps + 1), BENCH_CATEGORIES, 9);
    let mut model = GeneratorModel::new(&c, device);
    let params = model.num_params();
    let mut optim = AdamConfig::new().init();
    let mut start = Instant::now();
    for (i, chunk) in data.chunks(64).enumerate() {
        if i == 1 {
            start = Instant::now(); // step 0 is warm-up
        }
        let items: Vec<_> = chunk.iter().map(|(s, p)| (s, p)).collect();
        let loss = model.loss(&c, &items, device, false)?.total;
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(1e-4, model, grads);
    }
    Ok(((64 * steps) as f32 / start.elapsed().as_secs_f32(), params))
}

fn time_classifier_train(
    edge: Option<EdgeForm>,
    steps: usize,
    batch: usize,
    device: &Device,
) -> Result<(f32, usize)> {
    let c = ClassifierConfig::new(BENCH_CATEGORIES)
        .with_edge_attention(edge.is_some())
        .with_edge_form(edge.unwrap_or(EdgeForm::Factored));
    let data = random_dataset(batch * (steps + 1), BENCH_CATEGORIES, 10);
    let mut model = ClassifierModel::new(&c, device);
    let params = model.num_params();
    let mut optim = AdamConfig::new().init();
    let mut start = Instant::now();
    for (i, chunk) in data.chunks(batch).enumerate() {
        if i == 1 {
            start = Instant::now();
        }
        let items: Vec<_> = chunk
            .iter()
            .enumerate()
            .map(|(k, (s, _))| (s, k % 2 == 0))
            .collect();
        let (loss, _) = model.loss(&c, &items, device, false)?;
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(1e-4, model, grads);
    }
    Ok((
        (batch * steps) as f32 / start.elapsed().as_secs_f32(),
        params,
    ))
}

/// Training throughput of both models in all three attention variants. `steps` timed steps
/// per figure (after a warm-up step); the classifier runs at batch 128 like the reference.
pub fn bench_train(steps: usize) -> Result<TrainBench> {
    let device = Device::flex().autodiff();
    device.seed(1);
    let (gl, generator_params) = time_generator_train(Some(EdgeForm::Literal), steps, &device)?;
    let (gf, _) = time_generator_train(Some(EdgeForm::Factored), steps, &device)?;
    let (gp, _) = time_generator_train(None, steps, &device)?;
    let cb = 128;
    let (cl, classifier_params) =
        time_classifier_train(Some(EdgeForm::Literal), steps, cb, &device)?;
    let (cf, _) = time_classifier_train(Some(EdgeForm::Factored), steps, cb, &device)?;
    let (cp, _) = time_classifier_train(None, steps, cb, &device)?;
    Ok(TrainBench {
        generator_literal: gl,
        generator_factored: gf,
        generator_plain: gp,
        classifier_literal: cl,
        classifier_factored: cf,
        classifier_plain: cp,
        classifier_batch: cb,
        generator_params,
        classifier_params,
    })
}

/// Greedy decoding throughput of an untrained default generator (factored edge attention).
/// Untrained weights decode programs of random length, so the structure length is not
/// favourable. `programs` is the number of batch-1 programs timed.
pub fn bench_infer(programs: usize) -> Result<InferBench> {
    let device = Device::flex();
    device.seed(2);
    let c = gen_config(Some(EdgeForm::Factored));
    let model = GeneratorModel::new(&c, &device);
    let scenes: Vec<_> = random_dataset(programs.max(64) + 1, BENCH_CATEGORIES, 11)
        .into_iter()
        .map(|x| x.0)
        .collect();
    model.generate(&c, &scenes[..1], DecodeMode::Greedy, &device)?; // warm-up
    let start = Instant::now();
    for s in &scenes[1..programs + 1] {
        model.generate(&c, std::slice::from_ref(s), DecodeMode::Greedy, &device)?;
    }
    let ms = start.elapsed().as_secs_f32() * 1000.0 / programs as f32;
    let start = Instant::now();
    let out = model.generate(&c, &scenes[1..65], DecodeMode::Greedy, &device)?;
    let pps = out.len() as f32 / start.elapsed().as_secs_f32();
    Ok(InferBench {
        greedy_ms_per_program_batch1: ms,
        greedy_programs_per_sec_batch64: pps,
    })
}
