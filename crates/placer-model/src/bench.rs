//! Throughput figures on random shapes (t = 8..24 objects, 3..15 structure tokens, 1..8
//! leaves) with the default 2 M-parameter architecture. Each figure is timed after one
//! warm-up step so allocator and thread-pool start-up are excluded.

use std::time::Instant;

use burn::optim::AdamConfig;
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::api::{ClsTask, GenTask};
use crate::classifier::ClassifierConfig;
use crate::error::Result;
use crate::generator::{DecodeMode, GeneratorConfig, GeneratorModel};
use crate::nn::EdgeForm;
use crate::toy::random_dataset;
use crate::train::{Task, batch_gradients, worker_pools};

/// Category count used by the benches.
pub const BENCH_CATEGORIES: usize = 32;

/// Training throughput (samples per second) at one worker count.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainFigures {
    /// Workers per batch ([`TrainConfig::workers`](crate::TrainConfig::workers)).
    pub workers: usize,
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
}

/// Training throughput of both models, per worker count.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainBench {
    /// One entry per worker count timed.
    pub by_workers: Vec<TrainFigures>,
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

/// Samples per second of `steps` optimiser steps (after one warm-up step)
/// through the training loop's own step, [`batch_gradients`].
fn time_steps<T: Task>(
    config: &T::Config,
    data: &[T::Item],
    batch: usize,
    workers: usize,
    device: &Device,
) -> Result<(f32, usize)> {
    let pools = worker_pools(workers)?;
    let mut model = T::init(config, device);
    let params = model.num_params();
    let mut optim = AdamConfig::new().init();
    let mut start = Instant::now();
    for (i, chunk) in data.chunks(batch).enumerate() {
        if i == 1 {
            start = Instant::now(); // step 0 is warm-up
        }
        let items: Vec<&T::Item> = chunk.iter().collect();
        let (_, grads) = batch_gradients::<T>(&model, config, &items, &pools, device)?;
        model = optim.step(1e-4, model, grads);
    }
    let timed = data.len() - batch;
    Ok((timed as f32 / start.elapsed().as_secs_f32(), params))
}

fn time_generator(
    edge: Option<EdgeForm>,
    steps: usize,
    workers: usize,
    device: &Device,
) -> Result<(f32, usize)> {
    let data = random_dataset(64 * (steps + 1), BENCH_CATEGORIES, 9);
    time_steps::<GenTask>(&gen_config(edge), &data, 64, workers, device)
}

fn time_classifier(
    edge: Option<EdgeForm>,
    steps: usize,
    batch: usize,
    workers: usize,
    device: &Device,
) -> Result<(f32, usize)> {
    let c = ClassifierConfig::new(BENCH_CATEGORIES)
        .with_edge_attention(edge.is_some())
        .with_edge_form(edge.unwrap_or(EdgeForm::Factored));
    let data: Vec<_> = random_dataset(batch * (steps + 1), BENCH_CATEGORIES, 10)
        .into_iter()
        .enumerate()
        .map(|(k, (s, _))| (s, k % 2 == 0))
        .collect();
    time_steps::<ClsTask>(&c, &data, batch, workers, device)
}

/// Training throughput of both models in all three attention variants, for
/// each of `workers`. `steps` timed steps per figure (after a warm-up step);
/// the classifier runs at batch 128 like the reference.
pub fn bench_train(steps: usize, workers: &[usize]) -> Result<TrainBench> {
    let device = Device::flex().autodiff();
    device.seed(1);
    let cb = 128;
    let mut by_workers = Vec::new();
    let (mut generator_params, mut classifier_params) = (0, 0);
    for &w in workers {
        let (gl, gp_count) = time_generator(Some(EdgeForm::Literal), steps, w, &device)?;
        let (gf, _) = time_generator(Some(EdgeForm::Factored), steps, w, &device)?;
        let (gp, _) = time_generator(None, steps, w, &device)?;
        let (cl, cp_count) = time_classifier(Some(EdgeForm::Literal), steps, cb, w, &device)?;
        let (cf, _) = time_classifier(Some(EdgeForm::Factored), steps, cb, w, &device)?;
        let (cp, _) = time_classifier(None, steps, cb, w, &device)?;
        (generator_params, classifier_params) = (gp_count, cp_count);
        by_workers.push(TrainFigures {
            workers: w,
            generator_literal: gl,
            generator_factored: gf,
            generator_plain: gp,
            classifier_literal: cl,
            classifier_factored: cf,
            classifier_plain: cp,
        });
    }
    Ok(TrainBench {
        by_workers,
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
    // Through the same one-thread runner as `Generator::generate`.
    let decode = |s: &[crate::features::SceneInput]| {
        crate::backend::on_one_thread(|| model.generate(&c, s, DecodeMode::Greedy, &device))
    };
    decode(&scenes[..1])?; // warm-up
    let start = Instant::now();
    for s in &scenes[1..programs + 1] {
        decode(std::slice::from_ref(s))?;
    }
    let ms = start.elapsed().as_secs_f32() * 1000.0 / programs as f32;
    let start = Instant::now();
    let out = decode(&scenes[1..65])?;
    let pps = out.len() as f32 / start.elapsed().as_secs_f32();
    Ok(InferBench {
        greedy_ms_per_program_batch1: ms,
        greedy_programs_per_sec_batch64: pps,
    })
}
