//! placer-model: token-level neural models of the placer pipeline (CVPR 2026 paper §5, §6 and
//! the appendix on edge attention), written on Burn 0.22.1.
//!
//! * [`features`] — object-token feature columns and edge features (defined once).
//! * [`program`] — program targets (prefix structure + leaf attributes) and grammar rules.
//! * [`nn`] — object encoder, edge attention (literal/factored), encoder/decoder stacks.
//!
//! This crate knows nothing about scenes or the DSL: the caller converts to [`SceneInput`] /
//! [`ProgramTarget`].

pub mod backend;
pub mod error;
pub mod features;
pub mod nn;
pub mod program;
pub mod rng;

pub use error::{ModelError, Result};
pub use features::{ObjectToken, SceneInput};
pub use nn::EdgeForm;
pub use program::{GeneratedProgram, LeafTarget, ProgramTarget, StructToken};
