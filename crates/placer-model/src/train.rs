//! Generic training loop (Adam, seeded shuffling, padded batches, validation figure per
//! epoch, checkpoint + resume) shared by the generator and the classifier.

use std::path::Path;
use std::time::Instant;

use burn::grad_clipping::GradientClippingConfig;
use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamConfig, GradientsAccumulator, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::checkpoint::*;
use crate::error::ModelError;
use crate::features::Symmetry;
use placer_scene::Rng;

/// Optimisation settings (saved in `config.json` beside the model config).
#[derive(Config, Debug, PartialEq)]
pub struct TrainConfig {
    /// Passes over the training set.
    #[config(default = 10)]
    pub epochs: usize,
    /// Samples per optimiser step.
    #[config(default = 64)]
    pub batch_size: usize,
    /// Adam learning rate.
    #[config(default = 1e-3)]
    pub learning_rate: f64,
    /// Seeds parameter init and shuffling.
    #[config(default = 42)]
    pub seed: u64,
    /// Gradient-norm clip (0 disables).
    #[config(default = 1.0)]
    pub grad_clip_norm: f32,
    /// Early stopping (with validation data): stop after this many epochs
    /// without a lower validation loss and keep the best epoch's weights.
    /// 0 trains every epoch and keeps the last.
    #[config(default = 0)]
    pub patience: usize,
    /// Train each item under a random symmetry of the square, drawn
    /// afresh every epoch ([`Symmetry`]); validation stays as it is.
    #[config(default = false)]
    pub augment: bool,
    /// Threads per batch: each takes an equal, contiguous share of the batch
    /// on a pool of its own with one-thread kernels, and their gradients are
    /// summed before the step (the same step as one worker's, up to float
    /// rounding). Fixed here rather than read off the machine, so that a
    /// seed gives the same model everywhere.
    #[config(default = 2)]
    pub workers: usize,
}

/// The most workers a batch is split between.
pub const MAX_WORKERS: usize = 16;

/// What one epoch did; handed to the progress callback and stored in `progress.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// 1-based epoch number.
    pub epoch: usize,
    /// Mean training loss over the epoch's batches.
    pub train_loss: f32,
    /// Mean validation loss (None without validation data).
    pub val_loss: Option<f32>,
    /// Validation accuracy: exact teacher-forced programs (generator) or classification
    /// accuracy at 0.5 (classifier).
    pub val_accuracy: Option<f32>,
    /// Training throughput.
    pub samples_per_sec: f32,
}

/// What training reports as it goes.
#[derive(Debug, Clone, Copy)]
pub enum TrainProgress<'a> {
    /// A batch finished: `samples` of the epoch's `of` are done, in epoch
    /// `epoch` (1-based) of `epochs`.
    Batch {
        epoch: usize,
        epochs: usize,
        samples: usize,
        of: usize,
    },
    /// An epoch finished.
    Epoch(&'a EpochReport),
}

/// Prints one line per epoch to stderr (a ready-made progress callback).
pub fn stderr_progress(p: &TrainProgress) {
    if let TrainProgress::Epoch(r) = p {
        eprintln!("{}", epoch_text(r));
    }
}

/// An epoch's figures as one line (without a leading label).
pub fn epoch_text(r: &EpochReport) -> String {
    let val = match (r.val_loss, r.val_accuracy) {
        (Some(l), Some(a)) => format!(" val_loss {l:.4} val_acc {:.1}%", 100.0 * a),
        _ => String::new(),
    };
    format!(
        "epoch {:>3} train_loss {:.4}{val} ({:.1} samples/s)",
        r.epoch, r.train_loss, r.samples_per_sec
    )
}

#[derive(Serialize, Deserialize)]
struct Progress {
    epochs_done: usize,
    history: Vec<EpochReport>,
}

/// A trainable model family: the generator, the classifier, the scene
/// model. Training ([`fit`]), checkpoints and [`Trained`](crate::Trained)
/// are written once over it.
pub trait Task {
    /// The `kind` a checkpoint's `config.json` records.
    const KIND: &'static str;
    /// Whether inference votes over the symmetries of a scene when the model
    /// was trained on them, so that a checkpoint records it (the generator's).
    const RECORDS_SYMMETRIES: bool;
    type Config: Serialize + DeserializeOwned + PartialEq + Clone + Sync + std::fmt::Debug;
    type Model: Module;
    type Item: Sync;
    /// What the loss of a batch divides its sums by (target counts).
    type Counts: Copy + Send + Sync;
    fn init(config: &Self::Config, device: &Device) -> Self::Model;
    /// Refuses a loaded config this build cannot run as it was trained
    /// (one line, without the path).
    fn check(_config: &Self::Config) -> Result<(), String> {
        Ok(())
    }
    /// The counts of a batch.
    fn counts(items: &[&Self::Item]) -> Self::Counts;
    /// Loss scalar and (when asked) the number of correct items. The loss
    /// divides by `whole`, the counts of the batch these items are part of
    /// (`None`: the items are the whole batch).
    fn loss(
        model: &Self::Model,
        config: &Self::Config,
        items: &[&Self::Item],
        whole: Option<Self::Counts>,
        device: &Device,
        want_correct: bool,
    ) -> crate::error::Result<(Tensor<1>, usize)>;
    /// The item as it reads under symmetry `s` (input and target alike).
    fn transformed(config: &Self::Config, item: &Self::Item, s: Symmetry) -> Self::Item;
}

fn scalar(t: Tensor<1>) -> crate::error::Result<f32> {
    t.into_data()
        .try_to_vec::<f32>()
        .map_err(|e| ModelError::Readback(format!("{e:?}")))
        .map(|v| v[0])
}

fn optimizer(tc: &TrainConfig) -> ModuleOptimizer {
    let mut cfg = AdamConfig::new();
    if tc.grad_clip_norm > 0.0 {
        cfg = cfg.with_grad_clipping(Some(GradientClippingConfig::Norm(tc.grad_clip_norm)));
    }
    cfg.init()
}

/// Mean loss and accuracy over `data` with the model in validation mode.
pub(crate) fn evaluate<T: Task>(
    model: &T::Model,
    config: &T::Config,
    data: &[T::Item],
    batch: usize,
    device: &Device,
) -> crate::error::Result<(f32, f32)> {
    let device = device.clone().without_autodiff();
    let valid = model.valid();
    let (mut loss_sum, mut correct) = (0.0f32, 0usize);
    for chunk in data.chunks(batch.max(1)) {
        let items: Vec<&T::Item> = chunk.iter().collect();
        let (l, c) = T::loss(&valid, config, &items, None, &device, true)?;
        loss_sum += scalar(l)? * chunk.len() as f32;
        correct += c;
    }
    let n = data.len().max(1) as f32;
    Ok((loss_sum / n, correct as f32 / n))
}

/// What a training run learns from, and where it keeps its checkpoint.
#[derive(Debug, Clone, Copy)]
pub struct TrainData<'a, I> {
    /// The training items.
    pub train: &'a [I],
    /// Held-out items scored after every epoch (early stopping watches them).
    pub val: &'a [I],
    /// A folder the checkpoint is written to after every epoch.
    pub checkpoint: Option<&'a Path>,
    /// Continue from what `checkpoint` holds, when it holds progress.
    pub resume: bool,
}

impl<'a, I> TrainData<'a, I> {
    /// `train` and `val`, with no checkpoint.
    pub fn new(train: &'a [I], val: &'a [I]) -> Self {
        TrainData {
            train,
            val,
            checkpoint: None,
            resume: false,
        }
    }
}

/// Trains from scratch or resumes from the checkpoint (when `resume` and it holds progress).
/// Returns the trained model (on the autodiff `device`) and every epoch's report.
pub(crate) fn fit<T: Task>(
    config: &T::Config,
    tc: &TrainConfig,
    data: TrainData<'_, T::Item>,
    device: &Device,
    progress: &mut dyn FnMut(&TrainProgress),
) -> crate::error::Result<(T::Model, Vec<EpochReport>)> {
    let TrainData {
        train,
        val,
        checkpoint,
        resume,
    } = data;
    if train.is_empty() {
        return Err(ModelError::InvalidInput("empty training set".into()));
    }
    let device = device.clone().autodiff();
    device.seed(tc.seed);
    let mut model = T::init(config, &device);
    materialize(&model);
    let mut optim = optimizer(tc);
    let mut history = Vec::new();
    let mut start = 0;
    if let Some(dir) = checkpoint.filter(|d| resume && d.join(PROGRESS_FILE).exists()) {
        {
            let (saved, _): (T::Config, _) = read_config(dir, T::KIND)?;
            if &saved != config {
                return Err(ModelError::InvalidInput(format!(
                    "checkpoint {} was trained with a different model config",
                    dir.display()
                )));
            }
            model = load_weights(dir, model, &device)?;
            let opath = dir.join(OPTIMIZER_FILE);
            if !opath.exists() {
                return Err(ModelError::MissingFile { path: opath });
            }
            optim = optim.load(&opath).map_err(|e| ModelError::Weights {
                path: opath.clone(),
                message: format!("{e:?}"),
            })?;
            let ppath = dir.join(PROGRESS_FILE);
            let text = placer_scene::read_document(&ppath)?;
            let p: Progress = serde_json::from_str(&text).map_err(|e| ModelError::BadConfig {
                path: ppath.clone(),
                message: e.to_string(),
            })?;
            start = p.epochs_done;
            history = p.history;
        }
    }
    // Early stopping keeps the best epoch's weights, in memory and (for a
    // resumed run) in the checkpoint; its epoch comes from the history.
    let early = tc.patience > 0 && !val.is_empty();
    let mut best: Option<(usize, f32, T::Model)> = None;
    let last_epoch = |h: &[EpochReport]| h.last().map_or(0, |r| r.epoch);
    if early && let Some((e, loss)) = best_epoch(&history) {
        let weights = if e == last_epoch(&history) {
            model.clone()
        } else {
            let dir = checkpoint.expect("a resumed run has a checkpoint");
            load_weights_from(dir, BEST_MODEL_FILE, T::init(config, &device), &device)?
        };
        best = Some((e, loss, weights));
    }
    let pools = worker_pools(tc.workers)?;
    let mut order: Vec<usize> = (0..train.len()).collect();
    for epoch in start..tc.epochs {
        if early && best.as_ref().is_some_and(|b| epoch - b.0 >= tc.patience) {
            break;
        }
        // Shuffle from (seed, epoch) so a resumed run sees the same order as an unbroken one.
        let mut rng = Rng::new(tc.seed ^ (epoch as u64).wrapping_mul(0xA24B_AED4_963E_E407));
        order.sort_unstable();
        rng.shuffle(&mut order);
        let clock = Instant::now();
        let (mut loss_sum, mut batches, mut samples) = (0.0f32, 0usize, 0usize);
        for idx in order.chunks(tc.batch_size.max(1)) {
            // Drawn from the epoch's generator after the shuffle, so a
            // resumed run draws the same symmetries.
            let augmented: Vec<T::Item> = if tc.augment {
                idx.iter()
                    .map(|&i| {
                        T::transformed(config, &train[i], Symmetry::from_index(rng.next_u64()))
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let items: Vec<&T::Item> = if tc.augment {
                augmented.iter().collect()
            } else {
                idx.iter().map(|&i| &train[i]).collect()
            };
            let (loss, grads) = batch_gradients::<T>(&model, config, &items, &pools, &device)?;
            loss_sum += loss;
            batches += 1;
            model = optim.step(tc.learning_rate, model, grads);
            samples += idx.len();
            progress(&TrainProgress::Batch {
                epoch: epoch + 1,
                epochs: tc.epochs,
                samples,
                of: order.len(),
            });
        }
        let secs = clock.elapsed().as_secs_f32().max(1e-9);
        let (val_loss, val_accuracy) = if val.is_empty() {
            (None, None)
        } else {
            let (l, a) = evaluate::<T>(&model, config, val, tc.batch_size, &device)?;
            (Some(l), Some(a))
        };
        let report = EpochReport {
            epoch: epoch + 1,
            train_loss: loss_sum / batches.max(1) as f32,
            val_loss,
            val_accuracy,
            samples_per_sec: train.len() as f32 / secs,
        };
        progress(&TrainProgress::Epoch(&report));
        history.push(report);
        if early
            && let Some(loss) = val_loss
            && best.as_ref().is_none_or(|b| loss < b.1)
        {
            if let Some(dir) = checkpoint {
                save_weights_as(dir, BEST_MODEL_FILE, &model)?;
            }
            best = Some((epoch + 1, loss, model.clone()));
        }
        if let Some(dir) = checkpoint {
            write_config(
                dir,
                T::KIND,
                config,
                Some(serde_json::to_value(tc).expect("train config serialises")),
            )?;
            save_weights(dir, &model)?;
            save_via_temp(&dir.join(OPTIMIZER_FILE), |tmp| optim.save(tmp))?;
            write_progress(dir, epoch + 1, &history)?;
        }
    }
    if let Some((_, _, weights)) = best.filter(|b| b.0 < last_epoch(&history)) {
        // Stopped early (or ran past the best epoch): the checkpoint
        // becomes the best epoch's weights with the epoch budget spent, so
        // a later `fit` over more epochs continues from there.
        model = weights;
        if let Some(dir) = checkpoint {
            save_weights(dir, &model)?;
            write_progress(dir, tc.epochs, &history)?;
        }
    }
    Ok((model, history))
}

/// Draws every lazily initialised parameter now, in the module's own order.
/// Left lazy, each would be drawn from the device's one generator when first
/// used, so the weights would depend on the order the forward pass (or a
/// worker's replica) touches them.
fn materialize(model: &impl Module) {
    struct Touch;
    impl ModuleVisitor for Touch {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let _ = param.val();
        }
    }
    model.visit(&mut Touch);
}

/// One single-threaded pool per worker (none for one worker: it runs on the
/// caller's pool, whose kernels may use every core).
pub(crate) fn worker_pools(workers: usize) -> crate::error::Result<Vec<rayon::ThreadPool>> {
    if !(1..=MAX_WORKERS).contains(&workers) {
        return Err(ModelError::InvalidInput(format!(
            "workers must be 1 to {MAX_WORKERS}, got {workers}"
        )));
    }
    if workers == 1 {
        return Ok(Vec::new());
    }
    (0..workers)
        .map(|k| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name(move |_| format!("placer-train-{k}"))
                .build()
                .map_err(|e| ModelError::InvalidInput(format!("worker thread: {e}")))
        })
        .collect()
}

/// The batch's mean loss and its gradients. With worker pools the batch is
/// cut into contiguous shares, each run forward and backward on its own
/// replica of the model (fresh autodiff leaves, so the shares' graphs stay
/// apart and lock nothing in common), each dividing by the whole batch's
/// counts; the shares' gradients are summed in share order, so the result
/// does not depend on which thread finishes first.
pub(crate) fn batch_gradients<T: Task>(
    model: &T::Model,
    config: &T::Config,
    items: &[&T::Item],
    pools: &[rayon::ThreadPool],
    device: &Device,
) -> crate::error::Result<(f32, GradientsParams)> {
    let shares = pools.len().min(items.len());
    if shares <= 1 {
        let (loss, _) = T::loss(model, config, items, None, device, false)?;
        let value = scalar(loss.clone())?;
        return Ok((value, GradientsParams::from_grads(loss.backward(), model)));
    }
    let whole = T::counts(items);
    let size = items.len().div_ceil(shares);
    let results: Vec<crate::error::Result<(f32, GradientsParams)>> = std::thread::scope(|s| {
        let handles: Vec<_> = items
            .chunks(size)
            .zip(pools)
            .map(|(part, pool)| {
                let replica = model.clone().fork(device);
                s.spawn(move || {
                    pool.install(move || {
                        let (loss, _) =
                            T::loss(&replica, config, part, Some(whole), device, false)?;
                        let value = scalar(loss.clone())?;
                        Ok((
                            value,
                            GradientsParams::from_grads(loss.backward(), &replica),
                        ))
                    })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    let mut sum = GradientsAccumulator::<T::Model>::new();
    let mut loss = 0.0;
    for r in results {
        let (value, grads) = r?;
        loss += value;
        sum.accumulate(model, grads);
    }
    Ok((loss, sum.grads()))
}

fn write_progress(
    dir: &Path,
    epochs_done: usize,
    history: &[EpochReport],
) -> crate::error::Result<()> {
    let p = Progress {
        epochs_done,
        history: history.to_vec(),
    };
    write_atomic(
        &dir.join(PROGRESS_FILE),
        serde_json::to_string_pretty(&p)
            .expect("progress serialises")
            .as_bytes(),
    )
}

/// The 1-based epoch with the lowest validation loss (the first, on ties),
/// and that loss.
pub fn best_epoch(history: &[EpochReport]) -> Option<(usize, f32)> {
    history
        .iter()
        .filter_map(|r| Some((r.epoch, r.val_loss?)))
        .fold(None, |best, (e, l)| match best {
            Some((_, b)) if b <= l => best,
            _ => Some((e, l)),
        })
}
