//! Error type of the crate: every fallible public function returns [`ModelError`], so a bad
//! model file or a malformed scene becomes a message for the CLI instead of a panic.

use std::path::PathBuf;

/// Everything that can go wrong when building, training, saving or loading a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A file the checkpoint needs is not there.
    #[error("model file {path} is missing")]
    MissingFile {
        /// The file that was looked for.
        path: PathBuf,
    },
    /// Reading or writing a file failed.
    #[error(transparent)]
    Io(#[from] placer_scene::PathError),
    /// The JSON beside the weights could not be parsed (truncated or not ours).
    #[error("config file {path} is unreadable: {message}")]
    BadConfig {
        /// The config file.
        path: PathBuf,
        /// Parser message.
        message: String,
    },
    /// The checkpoint was written by an incompatible version of this crate.
    #[error("checkpoint {path} has format version {found}, this build reads version {expected}")]
    WrongVersion {
        /// The checkpoint directory.
        path: PathBuf,
        /// Version found in the file.
        found: u32,
        /// Version this build understands.
        expected: u32,
    },
    /// The checkpoint holds a different model (e.g. a classifier given to `Generator::load`).
    #[error("checkpoint {path} holds a {found} model, expected a {expected} model")]
    WrongKind {
        /// The checkpoint directory.
        path: PathBuf,
        /// Kind found.
        found: String,
        /// Kind expected.
        expected: String,
    },
    /// Burn could not read or apply the weight file (truncated, corrupt, shape mismatch).
    #[error("weights {path} could not be loaded: {message}")]
    Weights {
        /// The weight file.
        path: PathBuf,
        /// Burn's message.
        message: String,
    },
    /// A scene or program handed in by the caller breaks an invariant documented on its type.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A tensor could not be read back from the device.
    #[error("tensor read-back failed: {0}")]
    Readback(String),
}

/// Shorthand used throughout the crate.
pub type Result<T> = std::result::Result<T, ModelError>;
