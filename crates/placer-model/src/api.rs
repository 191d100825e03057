//! Public entry points: [`Trained`], one wrapper of a model family's weights
//! and config (load / save / train), and what each family adds for
//! inference: [`Generator`] decodes programs, [`Classifier`] scores
//! placements ([`SceneModel`](crate::SceneModel) is the third).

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
use crate::train::{EpochReport, Task, TrainConfig, TrainData, TrainProgress, fit};

const GENERATOR_KIND: &str = "generator";
const CLASSIFIER_KIND: &str = "classifier";

/// The program generator's family ([`Generator`]).
#[derive(Debug, Clone, Copy)]
pub struct GenTask;
impl Task for GenTask {
    const KIND: &'static str = GENERATOR_KIND;
    const RECORDS_SYMMETRIES: bool = true;
    type Config = GeneratorConfig;
    type Model = GeneratorModel;
    type Item = (SceneInput, ProgramTarget);
    fn init(config: &GeneratorConfig, device: &Device) -> GeneratorModel {
        config.init(device)
    }
    /// A checkpoint in a grammar this build would execute differently.
    fn check(config: &GeneratorConfig) -> std::result::Result<(), String> {
        config.grammar.check()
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

/// The placement classifier's family ([`Classifier`]).
#[derive(Debug, Clone, Copy)]
pub struct ClsTask;
impl Task for ClsTask {
    const KIND: &'static str = CLASSIFIER_KIND;
    const RECORDS_SYMMETRIES: bool = false;
    type Config = ClassifierConfig;
    type Model = ClassifierModel;
    type Item = (SceneInput, bool);
    fn init(config: &ClassifierConfig, device: &Device) -> ClassifierModel {
        config.init(device)
    }
    fn check(config: &ClassifierConfig) -> std::result::Result<(), String> {
        config.raster.as_ref().map_or(Ok(()), |r| r.check())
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

/// A model of family `T` ready for inference: its weights, its config, the
/// device it runs on, and whether it was trained on random symmetries.
#[derive(Debug, Clone)]
pub struct Trained<T: Task> {
    pub(crate) model: T::Model,
    pub(crate) config: T::Config,
    pub(crate) device: Device,
    augmented: bool,
}

/// A program generator.
pub type Generator = Trained<GenTask>;
/// A placement classifier.
pub type Classifier = Trained<ClsTask>;

impl<T: Task> Trained<T> {
    /// Freshly initialised (untrained) on `device` (autodiff is stripped).
    pub fn new(config: T::Config, device: &Device) -> Self {
        let device = device.clone().without_autodiff();
        Self {
            model: T::init(&config, &device),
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
        let dir = dir.as_ref();
        let (config, train): (T::Config, _) = read_config(dir, T::KIND)?;
        Self::check(&config, dir)?;
        let device = device.clone().without_autodiff();
        let model = load_weights(dir, T::init(&config, &device), &device)?;
        Ok(Self::loaded(model, config, device, train.as_ref()))
    }

    /// Loads a checkpoint from the bytes of its `config.json` and `model.bpk`
    /// (a model embedded in a binary), onto the default inference device;
    /// `origin` names the folder in errors.
    pub fn from_bytes(config: &[u8], weights: &[u8], origin: &Path) -> Result<Self> {
        let text = std::str::from_utf8(config).map_err(|e| ModelError::BadConfig {
            path: origin.join(CONFIG_FILE),
            message: e.to_string(),
        })?;
        let (config, train): (T::Config, _) =
            parse_config(text, &origin.join(CONFIG_FILE), T::KIND)?;
        Self::check(&config, origin)?;
        let device = backend::inference_device().without_autodiff();
        let model =
            load_weights_bytes(weights, &origin.join(MODEL_FILE), T::init(&config, &device))?;
        Ok(Self::loaded(model, config, device, train.as_ref()))
    }

    fn check(config: &T::Config, dir: &Path) -> Result<()> {
        T::check(config).map_err(|message| ModelError::BadConfig {
            path: dir.join(CONFIG_FILE),
            message,
        })
    }

    /// `TrainConfig::augment` in a checkpoint's train section; absent means no.
    fn loaded(
        model: T::Model,
        config: T::Config,
        device: Device,
        train: Option<&serde_json::Value>,
    ) -> Self {
        let augmented = train
            .and_then(|t| t.get("augment").and_then(|a| a.as_bool()))
            .unwrap_or(false);
        Self {
            model,
            config,
            device,
            augmented,
        }
    }

    /// Writes `config.json` and `model.bpk` into `dir`.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<()> {
        let dir = dir.as_ref();
        let train = self
            .augmented
            .then(|| serde_json::json!({ "augment": true }));
        write_config(dir, T::KIND, &self.config, train)?;
        save_weights(dir, &self.model)
    }

    /// Trains one on the default training device. With `data.checkpoint`,
    /// writes the checkpoint after every epoch; with `data.resume` too,
    /// continues from what is there. `progress` hears of every batch and
    /// epoch.
    pub fn train(
        config: &T::Config,
        train_config: &TrainConfig,
        data: TrainData<'_, T::Item>,
        progress: &mut dyn FnMut(&TrainProgress),
    ) -> Result<(Self, Vec<EpochReport>)> {
        Self::train_on(
            config,
            train_config,
            data,
            &backend::training_device(),
            progress,
        )
    }

    /// [`train`](Self::train) on an explicit device.
    pub fn train_on(
        config: &T::Config,
        train_config: &TrainConfig,
        data: TrainData<'_, T::Item>,
        device: &Device,
        progress: &mut dyn FnMut(&TrainProgress),
    ) -> Result<(Self, Vec<EpochReport>)> {
        T::check(config).map_err(ModelError::InvalidInput)?;
        let (model, history) = fit::<T>(config, train_config, data, device, progress)?;
        let trained = Self {
            model: model.valid(),
            config: config.clone(),
            device: device.clone().without_autodiff(),
            augmented: T::RECORDS_SYMMETRIES && train_config.augment,
        };
        Ok((trained, history))
    }

    /// The architecture.
    pub fn config(&self) -> &T::Config {
        &self.config
    }

    /// Whether it was trained on random turns and mirrors of its scenes
    /// (`TrainConfig::augment`), so that every frame of a scene is one it
    /// knows (recorded for the generator, which votes over them).
    pub fn trained_on_symmetries(&self) -> bool {
        self.augmented
    }

    /// Trainable parameter count.
    pub fn num_params(&self) -> usize {
        self.model.num_params()
    }

    /// The underlying module (for custom evaluation).
    pub fn model(&self) -> &T::Model {
        &self.model
    }
}

impl Generator {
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

impl Classifier {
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

/// Copies the checkpoint in `from` into `to` (`config.json` as it is) with
/// its weights in half precision, whatever its kind: half the bytes for a
/// model that ships inside the binary. It loads like any checkpoint and
/// computes in single precision; only the stored numbers are rounded.
pub fn copy_in_half_precision(from: &Path, to: &Path) -> Result<()> {
    fn copy<T: Task>(from: &Path, to: &Path) -> Result<()> {
        let trained = Trained::<T>::load_on(from, &backend::inference_device())?;
        let config = from.join(CONFIG_FILE);
        let text = std::fs::read(&config).map_err(placer_scene::io_at(&config))?;
        std::fs::create_dir_all(to).map_err(placer_scene::io_at(to))?;
        write_atomic(&to.join(CONFIG_FILE), &text)?;
        save_weights_half(to, &trained.model)
    }
    match checkpoint_kind(from)?.as_str() {
        GENERATOR_KIND => copy::<GenTask>(from, to),
        CLASSIFIER_KIND => copy::<ClsTask>(from, to),
        crate::scene_model::SCENE_MODEL_KIND => copy::<crate::SceneTask>(from, to),
        other => Err(ModelError::BadConfig {
            path: from.join(CONFIG_FILE),
            message: format!("kind {other:?}: not a checkpoint this build knows"),
        }),
    }
}
