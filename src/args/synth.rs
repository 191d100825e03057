//! The flags of scene synthesis's commands: `synthesize`, `eval-synth`,
//! `train-synth`.

use std::path::PathBuf;

use clap::Args;

use super::DataArgs;

/// `placer synthesize` (docs/architecture.md, "Scene synthesis").
#[derive(Args)]
pub struct SynthesizeArgs {
    /// The floor plan: a placer-scene/1 scene (floor, doors, optionally some
    /// furniture), or a JSON-lines file of them (each furnished in turn).
    pub floor: PathBuf,
    /// Room type to furnish as (bedroom, livingroom, diningroom, library);
    /// default: the scene's.
    #[arg(long)]
    pub room_type: Option<String>,
    /// Rooms furnished per floor.
    #[arg(long, default_value_t = 1)]
    pub count: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The most pieces added to one room.
    #[arg(long, default_value_t = 12)]
    pub max_objects: usize,
    /// Softmax temperature of the next category (docs/architecture.md, "Scene synthesis").
    #[arg(long, default_value_t = 1.0)]
    pub temperature: f32,
    /// Cells drawn from a piece's mask for the placement classifier to
    /// choose among, 1 to 256 (1: a cell of the mask at random).
    #[arg(long, default_value_t = placer_synth::FurnishOptions::default().candidates as u32,
          value_parser = clap::value_parser!(u32).range(1..=256))]
    pub candidates: u32,
    /// Remove the floor's furniture first (doors stay): furnish real rooms
    /// afresh.
    #[arg(long)]
    pub clear_furniture: bool,
    /// Model folder; default: the shipped model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The furnished rooms, one placer-scene/1 a line.
    #[arg(long)]
    pub out: PathBuf,
    /// Draw each furnished room as ID.png in this folder.
    #[arg(long)]
    pub png_dir: Option<PathBuf>,
}

#[derive(Args)]
pub struct EvalSynthArgs {
    /// Synthesized rooms (JSON lines).
    pub scenes: PathBuf,
    /// Real rooms to compare with (JSON lines), e.g. those the floors came from.
    #[arg(long)]
    pub against: PathBuf,
    /// Seeds the scene classifier's split and training.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Category table; default: the embedded world-v1 table.
    #[arg(long)]
    pub categories: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct TrainSynthArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// The model folder to add to (it must hold categories.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Epochs of the next-category model (it stops early on held-out
    /// rooms), 1 to 10000.
    #[arg(long, default_value_t = 12)]
    pub epochs: usize,
    /// Width of the next-category model: a multiple of 4 from 4 to 512.
    #[arg(long, default_value_t = 64)]
    pub d_model: usize,
    /// Encoder layers of the next-category model, 1 to 12.
    #[arg(long, default_value_t = 2)]
    pub layers: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Continue an interrupted training from --out's work folder.
    #[arg(long)]
    pub resume: bool,
}
