//! Self-training of placement programs (the paper's §6, a PLAD instance):
//! the bridge from scenes and programs to model tokens, the classifier's
//! training data, candidate search and combination, and the bootstrap loop
//! with its checkpoints.

pub mod bootstrap;
pub mod classifier_data;
pub mod encode;
pub mod predictor;
pub mod search;

use std::path::Path;

use thiserror::Error;

#[derive(Debug, Error)]
pub enum TrainError {
    #[error("{path}: {error}")]
    Io { path: String, error: std::io::Error },
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Model(#[from] placer_model::ModelError),
    #[error(transparent)]
    Data(#[from] placer_data::DataError),
}

impl TrainError {
    pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
        move |error| TrainError::Io {
            path: path.display().to_string(),
            error,
        }
    }
}

pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    placer_dsl::write_atomically(path, bytes).map_err(TrainError::io(path))
}

pub(crate) fn write_json_atomic<T: serde::Serialize>(
    path: &Path,
    value: &T,
) -> Result<(), TrainError> {
    let text = serde_json::to_string_pretty(value).expect("plain data serialises");
    write_atomic(path, text.as_bytes())
}
