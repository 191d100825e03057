//! The one error type of the scene crate: every variant names the field or
//! value at fault so the CLI can print it on one line.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum SceneError {
    #[error(transparent)]
    Io(#[from] crate::files::PathError),
    #[error("{origin}: malformed JSON: {message}")]
    Json { origin: String, message: String },
    #[error("{origin}: {field}: {message}")]
    Invalid {
        origin: String,
        field: String,
        message: String,
    },
    #[error("unknown category '{0}'")]
    UnknownCategory(String),
    #[error(
        "grid of {width} x {height} cells at resolution {resolution} exceeds the limit ({limit})"
    )]
    GridTooLarge {
        width: usize,
        height: usize,
        resolution: f64,
        limit: String,
    },
}

impl SceneError {
    pub(crate) fn invalid(
        origin: &str,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        SceneError::Invalid {
            origin: origin.to_string(),
            field: field.into(),
            message: message.into(),
        }
    }
}
