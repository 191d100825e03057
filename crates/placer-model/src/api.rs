//! Public entry points: [`Generator`] and [`Classifier`] (load / save / infer) and the
//! training functions [`train_generator`] and [`train_classifier`].

use std::path::Path;

use burn::module::Module;
use burn::prelude::*;

use crate::backend;
use crate::checkpoint::*;
use crate::classifier::{ClassifierConfig, ClassifierModel};
use crate::error::{ModelError, Result};
use crate::features::{SceneInput, Symmetry};
use crate::generator::{DecodeMode, GeneratorConfig, GeneratorModel, LossCounts};
use crate::program::{GeneratedProgram, ProgramTarget};
use crate::train::{EpochReport, Task, TrainConfig, TrainProgress, fit};

const GENERATOR_KIND: &str = "generator";
const CLASSIFIER_KIND: &str = "classifier";

pub(crate) struct GenTask;
impl Task for GenTask {
    const KIND: &'static str = GENERATOR_KIND;
    type Config = GeneratorConfig;
    type Model = GeneratorModel;
    type Item = (SceneInput, ProgramTarget);
    fn init(config: &GeneratorConfig, device: &Device) -> GeneratorModel {
        GeneratorModel::new(config, device)
    }
    type Counts = LossCounts;
    fn counts(items: &[&Self::Item]) -> LossCounts {
        LossCounts::of(items.iter().map(|i| &i.1))
    }
    fn loss(
        model: &GeneratorModel,
        config: &GeneratorConfig,
        items: &[&Self::Item],
        whole: Option<LossCounts>,
        device: &Device,
        want: bool,
    ) -> Result<(Tensor<1>, usize)> {
        let pairs: Vec<(&SceneInput, &ProgramTarget)> =
            items.iter().map(|i| (&i.0, &i.1)).collect();
        let l = model.loss_share(config, &pairs, whole, device, want)?;
        Ok((l.total, l.exact))
    }
    fn transformed(
        config: &GeneratorConfig,
        (scene, target): &Self::Item,
        s: Symmetry,
    ) -> Self::Item {
        let target = if s.mirror {
            target.mirrored(&config.grammar)
        } else {
            target.clone()
        };
        (scene.transformed(s, false), target)
    }
}

pub(crate) struct ClsTask;
impl Task for ClsTask {
    const KIND: &'static str = CLASSIFIER_KIND;
    type Config = ClassifierConfig;
    type Model = ClassifierModel;
    type Item = (SceneInput, bool);
    fn init(config: &ClassifierConfig, device: &Device) -> ClassifierModel {
        ClassifierModel::new(config, device)
    }
    type Counts = usize;
    fn counts(items: &[&Self::Item]) -> usize {
        items.len()
    }
    fn loss(
        model: &ClassifierModel,
        config: &ClassifierConfig,
        items: &[&Self::Item],
        whole: Option<usize>,
        device: &Device,
        want: bool,
    ) -> Result<(Tensor<1>, usize)> {
        let pairs: Vec<(&SceneInput, bool)> = items.iter().map(|i| (&i.0, i.1)).collect();
        model.loss_share(config, &pairs, whole, device, want)
    }
    fn transformed(_: &ClassifierConfig, (scene, real): &Self::Item, s: Symmetry) -> Self::Item {
        (scene.transformed(s, true), *real)
    }
}

/// A model's weights and config from a checkpoint folder, on `device`
/// without autodiff (what both `load_on`s share).
/// Returns the weights, the model config, the device and whether the model
/// was trained on random symmetries.
pub(crate) fn load_checkpoint<T: Task>(
    dir: &Path,
    device: &Device,
) -> Result<(T::Model, T::Config, Device, bool)> {
    let (config, train): (T::Config, _) = read_config(dir, T::KIND)?;
    let device = device.clone().without_autodiff();
    let model = load_weights(dir, T::init(&config, &device), &device)?;
    Ok((model, config, device, trained_on_symmetries(train.as_ref())))
}

/// [`load_checkpoint`] from the bytes of `config.json` and `model.bpk` (a
/// model embedded in a binary), on the default inference device; `origin`
/// names the folder in errors.
pub(crate) fn checkpoint_from_bytes<T: Task>(
    config: &[u8],
    weights: &[u8],
    origin: &Path,
) -> Result<(T::Model, T::Config, Device, bool)> {
    let text = std::str::from_utf8(config).map_err(|e| ModelError::BadConfig {
        path: origin.join(CONFIG_FILE),
        message: e.to_string(),
    })?;
    let (config, train): (T::Config, _) = parse_config(text, &origin.join(CONFIG_FILE), T::KIND)?;
    let device = backend::inference_device().without_autodiff();
    let model = load_weights_bytes(weights, &origin.join(MODEL_FILE), T::init(&config, &device))?;
    Ok((model, config, device, trained_on_symmetries(train.as_ref())))
}

/// Refuses a checkpoint whose leaf grammar this build would execute differently.
fn check_grammar(config: &GeneratorConfig, path: &Path) -> Result<()> {
    config
        .grammar
        .check()
        .map_err(|message| ModelError::BadConfig {
            path: path.to_path_buf(),
            message,
        })
}

/// `TrainConfig::augment` in a checkpoint's train section; absent means no.
fn trained_on_symmetries(train: Option<&serde_json::Value>) -> bool {
    train
        .and_then(|t| t.get("augment").and_then(|a| a.as_bool()))
        .unwrap_or(false)
}

/// Writes `config.json` and `model.bpk` of a model into `dir`.
pub(crate) fn save_checkpoint<T: Task>(
    dir: &Path,
    model: &T::Model,
    config: &T::Config,
    augmented: bool,
) -> Result<()> {
    let train = augmented.then(|| serde_json::json!({ "augment": true }));
    write_config(dir, T::KIND, config, train)?;
    save_weights(dir, model)
}

/// A program generator ready for inference.
#[derive(Debug, Clone)]
pub struct Generator {
    model: GeneratorModel,
    config: GeneratorConfig,
    device: Device,
    augmented: bool,
}

impl Generator {
    /// Freshly initialised (untrained) generator on `device` (autodiff is stripped).
    pub fn new(config: GeneratorConfig, device: &Device) -> Self {
        let device = device.clone().without_autodiff();
        Self {
            model: GeneratorModel::new(&config, &device),
            config,
            device,
            augmented: false,
        }
    }
    /// Loads a checkpoint directory onto the default inference device.
    pub fn load(dir: impl AsRef<Path>) -> Result<Self> {
        Self::load_on(dir, &backend::inference_device())
    }
    /// Loads a checkpoint directory onto `device`.
    pub fn load_on(dir: impl AsRef<Path>, device: &Device) -> Result<Self> {
        let (model, config, device, augmented) = load_checkpoint::<GenTask>(dir.as_ref(), device)?;
        check_grammar(&config, &dir.as_ref().join(CONFIG_FILE))?;
        Ok(Self {
            model,
            config,
            device,
            augmented,
        })
    }
    /// Loads a checkpoint from the bytes of its `config.json` and `model.bpk` (a model
    /// embedded in a binary), onto the default inference device; `origin` names it in errors.
    pub fn from_bytes(config: &[u8], weights: &[u8], origin: &Path) -> Result<Self> {
        let (model, config, device, augmented) =
            checkpoint_from_bytes::<GenTask>(config, weights, origin)?;
        check_grammar(&config, &origin.join(CONFIG_FILE))?;
        Ok(Self {
            model,
            config,
            device,
            augmented,
        })
    }
    /// Writes `config.json` and `model.bpk` into `dir`.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<()> {
        save_checkpoint::<GenTask>(dir.as_ref(), &self.model, &self.config, self.augmented)
    }
    /// The architecture.
    pub fn config(&self) -> &GeneratorConfig {
        &self.config
    }
    /// Whether it was trained on random turns and mirrors of its scenes
    /// (`TrainConfig::augment`), so that every frame of a scene is one it
    /// knows.
    pub fn trained_on_symmetries(&self) -> bool {
        self.augmented
    }
    /// Trainable parameter count.
    pub fn num_params(&self) -> usize {
        self.model.num_params()
    }
    /// The underlying module (for custom evaluation).
    pub fn model(&self) -> &GeneratorModel {
        &self.model
    }
    /// Decodes one grammar-valid program per scene, batched.
    pub fn generate(
        &self,
        scenes: &[SceneInput],
        mode: DecodeMode,
    ) -> Result<Vec<GeneratedProgram>> {
        backend::on_one_thread(|| {
            self.model
                .generate(&self.config, scenes, mode, &self.device)
        })
    }
    /// Teacher-forced mean loss on `data` (for evaluation).
    pub fn loss(&self, data: &[(SceneInput, ProgramTarget)]) -> Result<f32> {
        crate::train::evaluate::<GenTask>(&self.model, &self.config, data, 64, &self.device)
            .map(|r| r.0)
    }
}

/// A placement classifier ready for inference.
#[derive(Debug, Clone)]
pub struct Classifier {
    model: ClassifierModel,
    config: ClassifierConfig,
    device: Device,
}

impl Classifier {
    /// Freshly initialised classifier on `device`.
    pub fn new(config: ClassifierConfig, device: &Device) -> Self {
        let device = device.clone().without_autodiff();
        Self {
            model: ClassifierModel::new(&config, &device),
            config,
            device,
        }
    }
    /// Loads a checkpoint directory onto the default inference device.
    pub fn load(dir: impl AsRef<Path>) -> Result<Self> {
        Self::load_on(dir, &backend::inference_device())
    }
    /// Loads a checkpoint directory onto `device`.
    pub fn load_on(dir: impl AsRef<Path>, device: &Device) -> Result<Self> {
        let (model, config, device, _) = load_checkpoint::<ClsTask>(dir.as_ref(), device)?;
        Ok(Self {
            model,
            config,
            device,
        })
    }
    /// Loads a checkpoint from the bytes of its `config.json` and
    /// `model.bpk` (see [`Generator::from_bytes`]).
    pub fn from_bytes(config: &[u8], weights: &[u8], origin: &Path) -> Result<Self> {
        let (model, config, device, _) = checkpoint_from_bytes::<ClsTask>(config, weights, origin)?;
        Ok(Self {
            model,
            config,
            device,
        })
    }
    /// Writes `config.json` and `model.bpk` into `dir`.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<()> {
        save_checkpoint::<ClsTask>(dir.as_ref(), &self.model, &self.config, false)
    }
    /// The architecture.
    pub fn config(&self) -> &ClassifierConfig {
        &self.config
    }
    /// Trainable parameter count.
    pub fn num_params(&self) -> usize {
        self.model.num_params()
    }
    /// Probability that each scene's query placement is real, batched.
    pub fn score(&self, scenes: &[SceneInput]) -> Result<Vec<f32>> {
        if scenes.is_empty() {
            return Ok(Vec::new());
        }
        backend::on_one_thread(|| {
            let refs: Vec<&SceneInput> = scenes.iter().collect();
            let z = self.model.logits(&self.config, &refs, &self.device)?;
            crate::batch::to_host(burn::tensor::activation::sigmoid(z))
        })
    }
}

/// Trains a generator. With `checkpoint`, writes the checkpoint after every epoch; with
/// `resume` too, continues from what is there. `progress` is called once per epoch.
pub fn train_generator(
    config: &GeneratorConfig,
    train_config: &TrainConfig,
    train: &[(SceneInput, ProgramTarget)],
    val: &[(SceneInput, ProgramTarget)],
    checkpoint: Option<&Path>,
    resume: bool,
    progress: &mut dyn FnMut(&TrainProgress),
) -> Result<(Generator, Vec<EpochReport>)> {
    train_generator_on(
        config,
        train_config,
        train,
        val,
        checkpoint,
        resume,
        &backend::training_device(),
        progress,
    )
}

/// [`train_generator`] on an explicit device.
#[allow(clippy::too_many_arguments)]
pub fn train_generator_on(
    config: &GeneratorConfig,
    train_config: &TrainConfig,
    train: &[(SceneInput, ProgramTarget)],
    val: &[(SceneInput, ProgramTarget)],
    checkpoint: Option<&Path>,
    resume: bool,
    device: &Device,
    progress: &mut dyn FnMut(&TrainProgress),
) -> Result<(Generator, Vec<EpochReport>)> {
    let (model, history) = fit::<GenTask>(
        config,
        train_config,
        train,
        val,
        checkpoint,
        resume,
        device,
        progress,
    )?;
    Ok((
        Generator {
            model: model.valid(),
            config: config.clone(),
            device: device.clone().without_autodiff(),
            augmented: train_config.augment,
        },
        history,
    ))
}

/// Trains a classifier (same checkpoint/resume semantics as [`train_generator`]).
pub fn train_classifier(
    config: &ClassifierConfig,
    train_config: &TrainConfig,
    train: &[(SceneInput, bool)],
    val: &[(SceneInput, bool)],
    checkpoint: Option<&Path>,
    resume: bool,
    progress: &mut dyn FnMut(&TrainProgress),
) -> Result<(Classifier, Vec<EpochReport>)> {
    train_classifier_on(
        config,
        train_config,
        train,
        val,
        checkpoint,
        resume,
        &backend::training_device(),
        progress,
    )
}

/// [`train_classifier`] on an explicit device.
#[allow(clippy::too_many_arguments)]
pub fn train_classifier_on(
    config: &ClassifierConfig,
    train_config: &TrainConfig,
    train: &[(SceneInput, bool)],
    val: &[(SceneInput, bool)],
    checkpoint: Option<&Path>,
    resume: bool,
    device: &Device,
    progress: &mut dyn FnMut(&TrainProgress),
) -> Result<(Classifier, Vec<EpochReport>)> {
    let (model, history) = fit::<ClsTask>(
        config,
        train_config,
        train,
        val,
        checkpoint,
        resume,
        device,
        progress,
    )?;
    Ok((
        Classifier {
            model: model.valid(),
            config: config.clone(),
            device: device.clone().without_autodiff(),
        },
        history,
    ))
}
