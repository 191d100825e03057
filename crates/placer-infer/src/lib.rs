//! Suggesting placements with a trained model, and nothing of training:
//! one placement request that every interface hands to the same `suggest`
//! and `exec` ([`request`]), reading a model folder (or the bytes a binary
//! embeds), the bridge from scenes and programs to the models' tokens, the
//! greedy predictor (or several generators voting), and the candidate search the classifier judges at
//! suggestion time (whose proposal and accept rule self-training, in
//! `placer-train`, reuses).

pub mod accept;
pub mod encode;
pub mod half;
pub mod judge;
pub mod layout;
pub mod model;
pub mod predictor;
pub mod request;
mod score;
pub mod search;
pub mod suggest_search;
pub mod templates;
pub mod tucks;
pub mod vote;

use std::path::Path;

use thiserror::Error;

#[derive(Debug, Error)]
pub enum InferError {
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

/// `value` as pretty JSON, written atomically to `path`.
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), InferError> {
    let text = serde_json::to_string_pretty(value).expect("plain data serialises");
    Ok(placer_scene::write_atomically(path, text.as_bytes())?)
}
