//! placer-model: token-level neural models of the placer pipeline (CVPR 2026 paper §5, §6 and
//! the appendix on edge attention), written on Burn 0.22.1 (Flex CPU backend by default).
//!
//! * [`features`] — object-token feature columns and edge features (defined once).
//! * [`program`] — program targets (prefix structure + leaf attributes) and grammar rules.
//! * [`nn`] — object encoder, edge attention (literal/factored), encoder/decoder stacks, the
//!   classifier's convolutional branch over a [`raster`] of the scene around its query.
//! * [`EncoderConfig`] — the encoder settings every family's config nests (flat in its JSON).
//! * [`SceneModel`] — a whole scene and its room type → class logits (scene synthesis).
//! * [`Trained`] — one model family's weights and config: load / save / train with
//!   checkpoints; [`Generator`] / [`Classifier`] / [`SceneModel`] add inference.
//! * [`toy`] — the nightstand toy set and random shapes; [`bench`] — throughput figures.
//!
//! This crate knows nothing about scenes or the DSL's semantics: the caller converts to
//! [`SceneInput`] / [`ProgramTarget`]. Only the DSL's leaf vocabulary comes in, as data
//! ([`LeafGrammar`] from `placer-dsl`, recorded in `GeneratorConfig::grammar`), sizing the
//! leaf heads and masking them; a checkpoint in a grammar this build does not execute is
//! refused on load.

mod api;
pub mod backend;
mod batch;
pub mod bench;
mod checkpoint;
pub mod classifier;
pub mod encoder;
pub mod error;
pub mod features;
pub mod generator;
pub mod nn;
pub mod program;
pub mod raster;
pub mod scene_model;
pub mod toy;
pub mod train;

pub use api::{Classifier, ClsTask, GenTask, Generator, Trained, copy_in_half_precision};
pub use checkpoint::{CONFIG_FILE, FORMAT_VERSION, MODEL_FILE, OPTIMIZER_FILE, PROGRESS_FILE};
pub use classifier::ClassifierConfig;
pub use encoder::EncoderConfig;
pub use error::{ModelError, Result};
pub use features::{Frame, ObjectToken, SceneInput, Symmetry};
pub use generator::{DecodeMode, GeneratorConfig};
pub use nn::{Activation, EdgeForm, RasterConfig};
pub use program::{GeneratedProgram, LeafGrammar, LeafTarget, ProgramTarget, StructToken};
pub use scene_model::{SceneItem, SceneModel, SceneModelConfig, SceneTask};
pub use train::{
    EpochReport, Task, TrainConfig, TrainData, TrainProgress, best_epoch, epoch_text,
    stderr_progress,
};
