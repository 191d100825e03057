//! Errors of dataset loading and evaluation, each naming its file or line.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum DataError {
    #[error(transparent)]
    Io(#[from] placer_scene::PathError),
    #[error(
        "{path}: missing (a dataset folder has categories.json, scenes/train.jsonl, scenes/val.jsonl)"
    )]
    MissingFile { path: String },
    #[error("{path}:{line}: {message}")]
    BadLine {
        path: String,
        line: usize,
        message: String,
    },
    #[error(transparent)]
    Scene(#[from] placer_scene::SceneError),
    #[error(transparent)]
    Mask(#[from] placer_dsl::NpyError),
    #[error(transparent)]
    Exec(#[from] placer_dsl::ExecError),
    #[error("{pair}: mask is {found}, the scene's grid needs {expected}")]
    MaskShape {
        pair: String,
        found: String,
        expected: String,
    },
    #[error("{pair}: {message}")]
    Pair { pair: String, message: String },
    #[error("{0}")]
    Other(String),
}
