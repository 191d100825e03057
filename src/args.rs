//! The command-line contract of `shared/spec/cli.md`, as clap definitions.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

#[derive(Parser)]
#[command(name = "placer", version, about = "Learns where an object can go in a room.")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Execute a given program on a scene and write its mask.
    Exec(ExecArgs),
    /// Execute many (scene, query, program) jobs from a JSON-lines file.
    ExecBatch(ExecBatchArgs),
    /// Print speed figures.
    Bench(BenchArgs),
}

/// What every command that builds masks shares.
#[derive(Args, Clone)]
pub struct GridArgs {
    /// Mask resolution, metres per cell.
    #[arg(long, default_value_t = 0.05)]
    pub resolution: f64,
    /// Overlap tolerated between the query and other objects, metres.
    #[arg(long, default_value_t = placer_dsl::DEFAULT_TOLERANCE)]
    pub overlap_tolerance: f64,
    /// Category table (placer-categories/1); default: the embedded world-v1 table.
    #[arg(long)]
    pub categories: Option<PathBuf>,
}

#[derive(Args)]
pub struct ExecArgs {
    /// The partial scene (placer-scene/1).
    pub scene: PathBuf,
    /// Category of the object to place.
    #[arg(long)]
    pub object: String,
    /// The program text, or @FILE holding it.
    #[arg(long)]
    pub program: String,
    /// Width and depth of the object; default: its category's mean size.
    #[arg(long, num_args = 2, value_names = ["W", "D"], allow_negative_numbers = true)]
    pub size: Option<Vec<f64>>,
    #[command(flatten)]
    pub grid: GridArgs,
    /// Write the [4, H, W] mask as .npy.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the scene and the mask.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Print one JSON object instead of the summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct ExecBatchArgs {
    /// JSON lines: {"id", "scene": object or path, "object", "size"?, "program"}.
    #[arg(long)]
    pub jobs: PathBuf,
    /// Folder for ID.npy files (created if missing).
    #[arg(long)]
    pub out_dir: PathBuf,
    #[command(flatten)]
    pub grid: GridArgs,
}

#[derive(Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: BenchWhat,
}

#[derive(Subcommand)]
pub enum BenchWhat {
    /// Executor throughput on the fixed program set, single-threaded.
    Exec {
        /// Folder with scenes.jsonl and programs.jsonl.
        #[arg(long, default_value = "fixtures/bench")]
        set: PathBuf,
        /// Times over the set.
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        #[arg(long)]
        json: bool,
    },
}
