//! Self-training of placement programs (the paper's §6, a PLAD instance):
//! the classifier's training data, the bootstrap loop with its search steps
//! and checkpoints, and the offline search step. What predicting needs (the
//! model folder, the scene/program bridge, the candidate search and its
//! accept rule) is `placer-infer`'s, which this crate builds on.

pub mod bootstrap;
pub mod classifier_data;
pub mod offline;

use thiserror::Error;

#[derive(Debug, Error)]
pub enum TrainError {
    #[error(transparent)]
    Io(#[from] placer_scene::PathError),
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Model(#[from] placer_model::ModelError),
    #[error(transparent)]
    Data(#[from] placer_data::DataError),
    #[error(transparent)]
    Scene(#[from] placer_scene::SceneError),
    #[error(transparent)]
    Infer(#[from] placer_infer::InferError),
}
