//! Self-training of placement programs (the paper's §6, a PLAD instance):
//! the bridge from scenes and programs to model tokens, the classifier's
//! training data, candidate search and combination, the bootstrap loop with
//! its checkpoints, the model folder it writes, and the same search run
//! at suggestion time.

pub mod bootstrap;
pub mod classifier_data;
pub mod encode;
pub mod layout;
pub mod model;
pub mod offline;
pub mod predictor;
pub mod search;
pub mod suggest_search;

use std::path::Path;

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
}

pub(crate) fn write_json_atomic<T: serde::Serialize>(
    path: &Path,
    value: &T,
) -> Result<(), TrainError> {
    let text = serde_json::to_string_pretty(value).expect("plain data serialises");
    Ok(placer_scene::write_atomically(path, text.as_bytes())?)
}
