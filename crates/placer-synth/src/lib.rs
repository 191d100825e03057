//! Scene synthesis from a floor plan (the paper's appendix, made whole):
//! a next-category model (which piece comes next, or stop) and a size table
//! learnt from the training rooms, the placement model to put each piece
//! where its program allows and its classifier prefers, and the checks of
//! synthesized rooms against real ones (how many of what, and how each
//! piece stands).

mod checks;
mod furnish;
mod model;
mod next;
mod sizes;
mod stands;

use thiserror::Error;

pub use checks::{
    ClassifierCheck, KL_FLOOR, RoomTypeCheck, SynthChecks, category_kl, check, collides,
};
pub use furnish::{FurnishOptions, Furnished, RESOLUTION, furnish, next_piece, place_piece};
pub use model::{LoadedModel, SynthModel, SynthTraining, train_synth};
pub use next::{Choices, ROOM_TYPES, room_type_id, slot_input, training_items};
pub use sizes::{SIZES_FORMAT, SizeTable};
pub use stands::{
    CategoryStands, FREE, NO_PROGRAM, USUAL_SHARE, compare as compare_stands, stand, stands,
};

#[derive(Debug, Error)]
pub enum SynthError {
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Infer(#[from] placer_infer::InferError),
    #[error(transparent)]
    Model(#[from] placer_model::ModelError),
    #[error(transparent)]
    Data(#[from] placer_data::DataError),
    #[error(transparent)]
    Exec(#[from] placer_dsl::ExecError),
    #[error(transparent)]
    Io(#[from] placer_scene::PathError),
    #[error(transparent)]
    Scene(#[from] placer_scene::SceneError),
}
