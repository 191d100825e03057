use placer_scene::PathError;
use thiserror::Error;

/// Why a file could not be imported; always one line naming the file (and
/// the field, where one is at fault).
#[derive(Debug, Error)]
pub enum ImportError {
    #[error(transparent)]
    Path(#[from] PathError),
    /// A field of the file is missing or wrong.
    #[error("{origin}: {field}: {message}")]
    Field {
        origin: String,
        field: String,
        message: String,
    },
    /// The file as a whole is wrong (not JSON, not a zip, no rooms).
    #[error("{origin}: {message}")]
    File { origin: String, message: String },
}

impl ImportError {
    pub fn field(origin: &str, field: impl Into<String>, message: impl Into<String>) -> Self {
        ImportError::Field {
            origin: origin.to_string(),
            field: field.into(),
            message: message.into(),
        }
    }

    pub fn file(origin: &str, message: impl Into<String>) -> Self {
        ImportError::File {
            origin: origin.to_string(),
            message: message.into(),
        }
    }
}
