//! The model placer ships (`models/default/`, written by `placer bootstrap`
//! and copied there), compiled into every program that depends on this
//! crate — the `placer` binary and the Python package — so that they work
//! from themselves alone. A build without the folder still works and says
//! so where a model is needed.

#[allow(unused_imports)] // named by the generated code when the model ships it
use placer_infer::model::{EmbeddedModel, EmbeddedSynth};

include!(concat!(env!("OUT_DIR"), "/embedded_model.rs"));
