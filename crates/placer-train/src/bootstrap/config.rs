//! Every count and threshold of a bootstrap run, and how they scale with
//! the size of the run.

use std::path::Path;

use placer_data::{Dataset, ExtractConfig, split_scenes, training_pairs};
use placer_dsl::LeafGrammar;
use placer_infer::encode::Vocabulary;
use placer_infer::search::SearchConfig;
use placer_model::{Activation, ClassifierConfig, GeneratorConfig, TrainConfig};
use serde::{Deserialize, Serialize};

use crate::TrainError;
use crate::classifier_data::ClassifierDataConfig;

/// Every count and threshold of a run (saved as `config.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BootstrapConfig {
    pub seed: u64,
    pub train_fraction: f64,
    pub extract: ExtractConfigSer,
    pub generator: GeneratorConfig,
    /// Epochs of iteration 0 (from scratch), at most.
    pub generator_epochs: usize,
    /// Iteration 0 stops after this many epochs without a lower loss on
    /// the held-out scenes' naive programs and keeps its best epoch (0:
    /// never).
    /// Small runs need many epochs for enough optimiser steps, and then
    /// overfit.
    #[serde(default)]
    pub generator_patience: usize,
    /// Fraction of the train scenes held out of training, for the
    /// generator's validation loss (early stopping) and the classifier's
    /// held-out figures ([`placer_data::split_scenes`]). Older configs have
    /// none (0) and validated on the dataset's val scenes, which now hold
    /// every dev and val pair.
    #[serde(default)]
    pub holdout_fraction: f64,
    /// Epochs of fine-tuning per later iteration.
    pub finetune_epochs: usize,
    pub generator_batch: usize,
    pub learning_rate: f64,
    pub classifier: ClassifierConfig,
    pub classifier_epochs: usize,
    pub classifier_batch: usize,
    pub classifier_data: ClassifierDataConfig,
    /// Further classifiers of the same recipe, each from its own seed
    /// ([`judge_seed`]), averaged with the first wherever the search judges
    /// (`judges/N/`, [`placer_infer::judge`]): which wrong relaxations one
    /// classifier accepts depends on its seed. Absent in older configs:
    /// none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub judges: usize,
    /// Fraction of training pairs searched per iteration.
    #[serde(alias = "pairs_per_iteration")]
    pub searched_fraction: f64,
    pub search: SearchConfig,
    /// Metric tolerance of the per-iteration evaluation.
    pub eval_tolerance: f64,
    /// Train both models on a random turn or mirror of each scene, drawn
    /// afresh every epoch (`placer_model::Symmetry`); the generator then
    /// votes over the eight frames when it predicts. Programs live in their
    /// references' frames, so this is free data for a run that would
    /// otherwise see its few scenes many times over (see
    /// [`BootstrapConfig::scaled_for`]). Absent in older configs: off.
    #[serde(default)]
    pub augment: bool,
    /// Threads each training batch is split between
    /// ([`TrainConfig::workers`]). Absent in older configs: 1, the single
    /// pool they were trained with.
    #[serde(default = "one_worker")]
    pub workers: usize,
    /// Teach the generator every target in its canonical form
    /// ([`placer_dsl::Program::canonical`]), one way of writing each mask,
    /// rather than as extraction and search wrote it. Absent in older
    /// configs: off.
    #[serde(default)]
    pub canonical_targets: bool,
}

fn one_worker() -> usize {
    1
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The seed of classifier `i` of a run of `seed` (0: the run's own, for
/// `classifier/`; then `judges/i/`): far from the small seeds runs are
/// given, so that a run's further judges are not another run's first.
pub fn judge_seed(seed: u64, i: usize) -> u64 {
    seed.wrapping_add((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// Workers of a new run: this project's machines have two cores.
pub const DEFAULT_WORKERS: usize = 2;

/// The extraction settings, in a serialisable form.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExtractConfigSer {
    pub resolution: f64,
    pub overlap_tolerance: f64,
    pub floor_tolerance: f64,
    /// Older configs predate tucking, which was never on for them.
    #[serde(default)]
    pub tuck: bool,
    pub hit_tolerance: f64,
    pub major_collision: f64,
}

impl From<ExtractConfigSer> for ExtractConfig {
    fn from(e: ExtractConfigSer) -> Self {
        ExtractConfig {
            resolution: e.resolution,
            validity: placer_dsl::ValidityConfig {
                overlap_tolerance: e.overlap_tolerance,
                floor_tolerance: e.floor_tolerance,
                tuck: e.tuck,
            },
            hit_tolerance: e.hit_tolerance,
            major_collision: e.major_collision,
        }
    }
}

impl BootstrapConfig {
    pub fn new(num_categories: usize, seed: u64, train_fraction: f64) -> BootstrapConfig {
        let d = ExtractConfig::default();
        // New runs use ReLU: on dev it scores as GELU does and it trains
        // faster (docs/results.md, "Activation and the recipe"). A config
        // or checkpoint without the field still reads as GELU.
        let mut generator = GeneratorConfig::new(num_categories);
        generator.encoder.activation = Activation::Relu;
        let mut classifier = ClassifierConfig::new(num_categories);
        classifier.encoder.activation = Activation::Relu;
        BootstrapConfig {
            seed,
            train_fraction,
            extract: ExtractConfigSer {
                resolution: d.resolution,
                overlap_tolerance: d.validity.overlap_tolerance,
                floor_tolerance: d.validity.floor_tolerance,
                // Training follows world-v1, whose scenes never tuck a chair:
                // tucked cells would be judged by a classifier that never saw
                // one (docs/results.md, Validity, has the figures on dev).
                tuck: false,
                hit_tolerance: d.hit_tolerance,
                major_collision: d.major_collision,
            },
            generator,
            generator_epochs: 8,
            generator_patience: 3,
            holdout_fraction: HOLDOUT_FRACTION,
            finetune_epochs: 2,
            generator_batch: 64,
            learning_rate: 1e-3,
            classifier,
            classifier_epochs: 4,
            classifier_batch: 128,
            classifier_data: ClassifierDataConfig::default(),
            judges: 0,
            searched_fraction: SEARCHED_FRACTION,
            search: SearchConfig::default(),
            eval_tolerance: 0.10,
            augment: false,
            workers: DEFAULT_WORKERS,
            canonical_targets: false,
        }
    }
}

/// Fraction of the train scenes a new run holds out for validation.
pub const HOLDOUT_FRACTION: f64 = 0.05;

/// Optimiser steps the generator gets at least in iteration 0 and in each
/// fine-tune, and the fewest epochs. A small run (the 5 % data-sparsity
/// run: 874 pairs, 14 steps an epoch) needs many epochs to see as many
/// steps as the embedded sample (about 2,000 pairs) in 9 + 2 epochs; a large one
/// (full world-v1, 273 steps an epoch) already has them in 5 + 1, and
/// fewer epochs keep its eight iterations short.
pub const MIN_STEPS: (usize, usize) = (288, 64);
pub const MIN_EPOCHS: (usize, usize) = (5, 1);
/// Pairs searched per iteration: this fraction of them, but at least
/// [`MIN_SEARCHED_PAIRS`] (all of a smaller run).
pub const SEARCHED_FRACTION: f64 = 0.25;
pub const MIN_SEARCHED_PAIRS: usize = 500;
/// Positive classifier samples drawn at least, over all scenes. Each
/// sample is a fresh random subset of a scene with a random query, so a
/// run with few scenes draws more per scene instead of training its
/// classifier on a handful of batches.
pub const MIN_CLASSIFIER_POSITIVES: usize = 4_000;

impl BootstrapConfig {
    /// Epochs, searched fraction and classifier samples for a run of
    /// `pairs` training pairs from `scenes` scenes.
    pub fn scaled_for(mut self, pairs: usize, scenes: usize) -> BootstrapConfig {
        let steps_per_epoch = pairs.div_ceil(self.generator_batch).max(1);
        let epochs = |steps: usize, least: usize| steps.div_ceil(steps_per_epoch).max(least);
        self.generator_epochs = epochs(MIN_STEPS.0, MIN_EPOCHS.0);
        self.finetune_epochs = epochs(MIN_STEPS.1, MIN_EPOCHS.1);
        let least = MIN_SEARCHED_PAIRS.min(pairs);
        self.searched_fraction = if ((pairs as f64 * SEARCHED_FRACTION).ceil() as usize) < least {
            least as f64 / pairs as f64
        } else {
            SEARCHED_FRACTION
        };
        // A run that must pass over its pairs more than the fewest epochs to
        // get its steps trains on symmetries: they help the small runs on
        // world-v1 val and not the full one (docs/architecture.md, "Symmetries").
        self.augment = steps_per_epoch * MIN_EPOCHS.0 < MIN_STEPS.0;
        let per_scene = MIN_CLASSIFIER_POSITIVES.div_ceil(scenes.max(1));
        self.classifier_data.samples_per_scene =
            self.classifier_data.samples_per_scene.max(per_scene);
        self
    }
}

impl BootstrapConfig {
    /// The settings of a run on `dataset`: read from `file` (the format of
    /// a run's `config.json`) when given, else the defaults scaled for the
    /// run's pairs and scenes; `seed`, `train_fraction` and `grammar`,
    /// where given, replace the file's (without a file: 0, 1 and the
    /// paper's), before the settings are checked. A file's own seed is
    /// kept when none is given: a config written for seed 1 runs seed 1.
    pub fn for_run(
        dataset: &Dataset,
        seed: Option<u64>,
        train_fraction: Option<f64>,
        grammar: Option<LeafGrammar>,
        file: Option<&Path>,
    ) -> Result<BootstrapConfig, TrainError> {
        let mut config: BootstrapConfig = match file {
            Some(path) => {
                let text = placer_scene::read_document(path)?;
                serde_json::from_str(&text).map_err(|e| {
                    TrainError::Config(format!("{}: not a bootstrap config: {e}", path.display()))
                })?
            }
            None => {
                let (seed, train_fraction) = (seed.unwrap_or(0), train_fraction.unwrap_or(1.0));
                let vocab = Vocabulary::new(dataset.categories.clone());
                let split = split_scenes(&dataset.train, HOLDOUT_FRACTION, seed);
                let pairs = training_pairs(&split.train, train_fraction, seed);
                let scenes: std::collections::BTreeSet<usize> =
                    pairs.iter().map(|p| p.scene).collect();
                BootstrapConfig::new(vocab.num_categories(), seed, train_fraction)
                    .scaled_for(pairs.len(), scenes.len())
            }
        };
        config.seed = seed.unwrap_or(config.seed);
        config.train_fraction = train_fraction.unwrap_or(config.train_fraction);
        if let Some(g) = grammar {
            config.generator.grammar = g;
        }
        config.check()?;
        Ok(config)
    }

    /// Refuses settings outside their range, naming the first.
    pub fn check(&self) -> Result<(), TrainError> {
        let share = |name: &str, v: f64| match v > 0.0 && v <= 1.0 {
            true => Ok(()),
            false => Err(TrainError::Config(format!(
                "{name}: must be in (0, 1], got {v}"
            ))),
        };
        share("train_fraction", self.train_fraction)?;
        if let Some(s) = self.search.template_share {
            share("search.template_share", s)?;
        }
        if let Some(s) = self.search.template_admission {
            share("search.template_admission", s)?;
        }
        (self.search.substitute)
            .fits(&self.generator.grammar)
            .map_err(TrainError::Config)
    }
}

/// The model crate's training settings for `epochs` epochs of `batch`.
pub(super) fn train_config(config: &BootstrapConfig, epochs: usize, batch: usize) -> TrainConfig {
    TrainConfig::new()
        .with_epochs(epochs)
        .with_batch_size(batch)
        .with_learning_rate(config.learning_rate)
        .with_seed(config.seed)
        .with_augment(config.augment)
        .with_workers(config.workers)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epochs_and_search_scale_with_the_run() {
        // The pair and scene counts of world-v1's train scenes less the
        // held-out ones: full, the embedded sample, and 5 %.
        let full = BootstrapConfig::new(30, 0, 1.0).scaled_for(16_590, 2_945);
        assert_eq!(
            (
                full.generator_epochs,
                full.finetune_epochs,
                full.searched_fraction
            ),
            (5, 1, 0.25)
        );
        assert_eq!(full.classifier_data.samples_per_scene, 4);
        assert!(!full.augment);
        let embedded = BootstrapConfig::new(30, 0, 1.0).scaled_for(2_058, 360);
        assert_eq!(
            (
                embedded.generator_epochs,
                embedded.finetune_epochs,
                embedded.searched_fraction
            ),
            (9, 2, 0.25)
        );
        assert_eq!(embedded.classifier_data.samples_per_scene, 12);
        assert!(embedded.augment);
        let sparse = BootstrapConfig::new(30, 0, 0.05).scaled_for(830, 147);
        assert_eq!((sparse.generator_epochs, sparse.finetune_epochs), (23, 5));
        assert!((sparse.searched_fraction * 830.0 - 500.0).abs() < 1e-9);
        assert_eq!(sparse.classifier_data.samples_per_scene, 28);
        assert!(sparse.augment);
        assert_eq!(full.holdout_fraction, HOLDOUT_FRACTION);
    }

    #[test]
    fn a_config_files_seed_and_fraction_hold_unless_the_caller_gives_others() {
        let d = placer_data::embedded_dataset();
        let dir = std::env::temp_dir().join(format!("placer-for-run-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("config.json");
        let n = Vocabulary::new(d.categories.clone()).num_categories();
        let mut written = BootstrapConfig::new(n, 3, 0.5);
        written.generator_epochs = 7;
        std::fs::write(&file, serde_json::to_string(&written).unwrap()).unwrap();
        let read = |seed, fraction| BootstrapConfig::for_run(&d, seed, fraction, None, Some(&file));
        let own = read(None, None).unwrap();
        assert_eq!(
            (own.seed, own.train_fraction, own.generator_epochs),
            (3, 0.5, 7)
        );
        let given = read(Some(5), Some(0.25)).unwrap();
        assert_eq!((given.seed, given.train_fraction), (5, 0.25));
        assert!(read(None, Some(0.0)).is_err());
        let bare = BootstrapConfig::for_run(&d, None, None, None, None).unwrap();
        assert_eq!((bare.seed, bare.train_fraction), (0, 1.0));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_older_runs_config_reads_with_its_absent_fields_off() {
        // The run config of the model shipped before 2026-12-23, written
        // before these fields existed.
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../docs/runs/shipped/bootstrap-config.json");
        let text = std::fs::read_to_string(path).unwrap();
        let config: BootstrapConfig = serde_json::from_str(&text).unwrap();
        assert!(!text.contains("canonical_targets"));
        assert!(!config.canonical_targets && !config.augment);
        assert_eq!(config.workers, 1);
        assert!(!BootstrapConfig::new(30, 0, 1.0).canonical_targets);
        for absent in [
            "raster",
            "substituted_negatives",
            "quantile_per_category",
            "sample_quantile",
        ] {
            assert!(!text.contains(absent), "{absent}");
        }
        assert!(config.classifier.raster.is_none());
        assert_eq!(config.classifier_data.substituted_negatives, 0.0);
        assert_eq!(config.search.quantile_per_category, None);
        assert_eq!(config.search.sample_quantile, None);
    }

    #[test]
    fn a_band_substitution_is_refused_for_a_grammar_without_near() {
        let mut config = BootstrapConfig::new(30, 0, 1.0);
        config.search.substitute.bands = true;
        let err = config.check().unwrap_err().to_string();
        assert!(
            err.contains("search.substitute.bands") && err.contains("paper"),
            "{err}"
        );
        config.generator.grammar = LeafGrammar::v2();
        assert!(config.check().is_ok());
    }
}
