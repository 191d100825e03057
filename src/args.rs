//! The command-line contract of `shared/spec/cli.md`, as clap definitions.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

mod synth;
pub use synth::{EvalSynthArgs, SynthesizeArgs, TrainSynthArgs};

#[derive(Parser)]
#[command(
    name = "placer",
    version,
    about = "Learns where an object can go in a room."
)]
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
    /// Predict the program for placing an object, execute it, report the options.
    Suggest(SuggestArgs),
    /// Train the generator on naive programs and the classifier (iteration 0).
    Train(TrainArgs),
    /// The whole self-training pipeline.
    Bootstrap(BootstrapArgs),
    /// Extract naive single-placement programs for every training pair.
    Extract(ExtractArgs),
    /// Score a predictor on evaluation pairs (or leave-one-out on real rooms).
    Eval(EvalArgs),
    /// One self-training search step measured offline: the targets it makes from each pair's naive program, scored against the pair's mask.
    SearchStep(SearchStepArgs),
    /// Print speed figures.
    Bench(BenchArgs),
    /// The ceiling of the DSL: per annotated pair, the best program found with the answer known.
    Fit(FitArgs),
    /// Print a leaf grammar of the DSL (kinds, their directions and references) as JSON.
    Grammar(GrammarArgs),
    /// Furnish a floor plan: scenes with furniture placed one piece at a time.
    #[command(
        long_about = "Furnish a floor plan: scenes with furniture placed one piece at a time.\n\n\
        Writes --count rooms per floor to --out, one placer-scene/1 a line: the floor's objects \
        first, then the placed furniture in the order it was placed; ids are the floor's id plus \
        -synth-K. Same seed, same rooms. Each piece's category comes from the next-category \
        model, its size from the training rooms, its place from the generator's program and the \
        placement classifier; none collides or leaves the floor. What did not fit is noted on \
        stderr; a floor too small for anything gives an empty room and a note."
    )]
    Synthesize(SynthesizeArgs),
    /// Check synthesized rooms against real ones (category KL, furniture per room, collisions, how pieces stand, a scene classifier).
    EvalSynth(EvalSynthArgs),
    /// Train what synthesis adds to a model folder: the next-category model and the size table.
    TrainSynth(TrainSynthArgs),
    /// A local web app: see rooms, ask for and edit programs, annotate, furnish.
    #[command(
        long_about = "A local web app: see rooms, ask for and edit programs, annotate, furnish.\n\n\
        Prints the URL and serves until Ctrl-C, on loopback unless --host says otherwise. The \
        page lists the scenes of --data or --scenes (default: the embedded sample), draws a room \
        to scale, shows the model's suggestion per orientation, executes a program as it is \
        typed, saves drawn masks as evaluation pairs into --annotations, and furnishes a room \
        one piece at a time. The JSON API is documented in docs/serve.md."
    )]
    Serve(ServeArgs),
    /// Rooms from ProcTHOR, 3D-FRONT or Sweet Home 3D files, one placer-scene/1 a line.
    Import(ImportArgs),
    /// Scenes as a binary glTF file (.glb): furniture boxes, floor, walls with door openings, a mask's tiles.
    Export(ExportArgs),
    /// A copy of a model folder with its weights in half precision (half the bytes; the same predictions up to rounding).
    HalfPrecision(HalfPrecisionArgs),
}

#[derive(Args)]
pub struct HalfPrecisionArgs {
    /// The model folder (from `placer train` / `placer bootstrap`, or models/default).
    pub model: PathBuf,
    /// The new folder to write; must not exist.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args)]
pub struct ExportArgs {
    /// The scenes: one placer-scene/1 .json file, or a JSON-lines .jsonl file of them (rooms side by side).
    pub scenes: PathBuf,
    /// Output binary glTF 2.0 file (.glb).
    #[arg(long)]
    pub gltf: PathBuf,
    /// A mask of the (one) scene, [4, H, W] .npy as `suggest --out` writes it, drawn as floor tiles per orientation.
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// The mask's resolution, metres per cell [default: 0.05]; only with --mask.
    #[arg(long, allow_negative_numbers = true)]
    pub resolution: Option<f64>,
}

#[derive(Args)]
pub struct ImportArgs {
    /// The source format.
    #[arg(value_enum)]
    pub format: ImportFormat,
    /// The house file (a ProcTHOR or 3D-FRONT house JSON, a `.sh3d` file).
    pub input: PathBuf,
    /// ProcTHOR: the asset database (object sizes by asset id).
    #[arg(long)]
    pub assets: Option<PathBuf>,
    /// 3D-FRONT: model tables (3D-FUTURE's `model_info.json`, the 3D-FRONT-ToolBox's
    /// `model_info.json` and `ModelCategoryMapping.csv`); may be given more than once.
    #[arg(long)]
    pub models: Vec<PathBuf>,
    /// Output JSON-lines file of scenes.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(clap::ValueEnum, Clone, Copy, PartialEq, Eq, Debug)]
pub enum ImportFormat {
    Procthor,
    #[value(name = "3dfront")]
    ThreeDFront,
    Sh3d,
}

#[derive(Args)]
pub struct ServeArgs {
    /// Port to listen on (0: any free port; the URL printed tells which).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to listen on; anything but loopback lets other machines in.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Dataset folder whose scenes are listed (val, then train).
    #[arg(long, conflicts_with = "scenes")]
    pub data: Option<PathBuf>,
    /// A JSON-lines file of scenes to list.
    #[arg(long)]
    pub scenes: Option<PathBuf>,
    /// Model folder; default: the shipped model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Folder annotations are saved into (as placer-pair/1 files); without
    /// it, saving is off.
    #[arg(long)]
    pub annotations: Option<PathBuf>,
    /// Seconds a request may compute (1 to 3600); one that computes longer
    /// is stopped and answered 504.
    #[arg(long, default_value_t = placer_serve::DEFAULT_DEADLINE_SECONDS,
          value_parser = clap::value_parser!(u32).range(1..=placer_serve::MAX_DEADLINE_SECONDS as i64))]
    pub deadline: u32,
}

/// Where training data comes from.
#[derive(Args, Clone)]
pub struct DataArgs {
    /// Dataset folder (or a folder of scene files); default: the embedded sample.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Fraction of training scenes to use (seeded); default: a `--config`
    /// file's where the command takes one, else 1.
    #[arg(long)]
    pub train_fraction: Option<f64>,
    /// What to do with a JSON line that does not parse.
    #[arg(long, value_enum, default_value_t = BadLinesArg::Stop)]
    pub bad_lines: BadLinesArg,
}

#[derive(clap::ValueEnum, Clone, Copy, PartialEq, Eq)]
pub enum BadLinesArg {
    Stop,
    Skip,
}

#[derive(Args)]
pub struct ExtractArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// Program cache (JSON lines: pair id and program text).
    #[arg(long, default_value = "runs/naive-programs.jsonl")]
    pub out: PathBuf,
    /// The leaves naive programs are written in.
    #[arg(long, value_enum, default_value_t = GrammarArg::Paper)]
    pub grammar: GrammarArg,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct SuggestArgs {
    #[command(flatten)]
    pub place: PlacementArgs,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Seeds the sampled example placements.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Which trained model predicts, and how (shared by `suggest` and `eval`).
#[derive(Args, Clone)]
pub struct ModelArgs {
    /// Model folder (from `placer train` / `placer bootstrap`); default: the shipped model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Decode the scene in its own frame only, not in its eight turned and
    /// mirrored frames with a vote (models trained on symmetries vote).
    #[arg(long)]
    pub single_frame: bool,
    /// Refine the greedy program by search with the model's classifier
    /// (docs/architecture.md, "Search at suggestion time"); a model without one cannot.
    #[arg(long)]
    pub search: bool,
    /// Generator samples the search draws besides the greedy program, 0 to
    /// 32 (default 8).
    #[arg(long)]
    pub search_samples: Option<usize>,
    /// Mean classifier score a searched candidate needs, 0–1.
    #[arg(long)]
    pub search_threshold: Option<f32>,
}

/// Settings shared by `train` and `bootstrap`.
#[derive(Args, Clone)]
pub struct RunArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// Run folder: checkpoints, config, metrics.
    #[arg(long, default_value = "runs/bootstrap")]
    pub out: PathBuf,
    /// Seed; default: the `--config` file's, else 0.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Continue from the last finished iteration in --out.
    #[arg(long)]
    pub resume: bool,
    /// Evaluation pairs scored after every iteration; default: the dataset's
    /// pairs/val, else the embedded val pairs.
    #[arg(long)]
    pub pairs: Option<PathBuf>,
    /// Real rooms (JSON lines) for the leave-one-out check after every iteration.
    #[arg(long)]
    pub real: Option<PathBuf>,
    /// Exhaustive pairs of train rooms (world-v1's pairs/train-probe): after
    /// every iteration the loop's targets and the generator are scored on
    /// those that are training pairs of the run (`probe` in metrics.jsonl).
    #[arg(long)]
    pub probe: Option<PathBuf>,
    /// Counted templates (a model folder's templates.json), copied into
    /// --out so that the run's model answers with them; after every
    /// iteration its answers, and on --probe its targets, are also scored
    /// joined with them (`val_joined`, `probe.joined` in metrics.jsonl);
    /// a config with `search.template_share` holds proposals to them.
    /// A resumed run takes the same file or none.
    #[arg(long)]
    pub templates: Option<PathBuf>,
    /// A JSON file overriding the run's settings (the format of DIR/config.json).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Generator epochs of iteration 0, 1 to 10000.
    #[arg(long)]
    pub epochs: Option<usize>,
    /// The leaves programs are written in (extraction, search, the model's
    /// heads); default: the config's, else the paper's.
    #[arg(long, value_enum)]
    pub grammar: Option<GrammarArg>,
}

#[derive(Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Args)]
pub struct BootstrapArgs {
    /// Self-training iterations after iteration 0, at most 100.
    #[arg(long, default_value_t = 8)]
    pub iters: usize,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(clap::ValueEnum, Clone, Copy, PartialEq, Eq, Debug)]
pub enum PredictorArg {
    /// The trained generator (greedy program).
    Model,
    /// Every cell where the query fits.
    Free,
    /// The naive program of the pair's own original placement.
    Naive,
}

#[derive(clap::ValueEnum, Clone, Copy, PartialEq, Eq, Debug)]
pub enum GrammarArg {
    /// The paper's leaves: attach, reachable_by_arm, align, face.
    Paper,
    /// The paper's leaves and centred, near, far.
    V2,
}

impl GrammarArg {
    pub fn grammar(self) -> placer_dsl::LeafGrammar {
        match self {
            GrammarArg::Paper => placer_dsl::LeafGrammar::paper(),
            GrammarArg::V2 => placer_dsl::LeafGrammar::v2(),
        }
    }
}

#[derive(Args)]
pub struct GrammarArgs {
    #[arg(long, value_enum, default_value_t = GrammarArg::V2)]
    pub grammar: GrammarArg,
}

#[derive(Args)]
pub struct FitArgs {
    /// Folder of placer-pair/1 files; default: the embedded val pairs.
    #[arg(long)]
    pub pairs: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = GrammarArg::Paper)]
    pub grammar: GrammarArg,
    /// Metric tolerance t, metres, 0 to 1.
    #[arg(long, default_value_t = 0.10, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Category table (placer-categories/1); default: the embedded world-v1 table.
    #[arg(long)]
    pub categories: Option<PathBuf>,
    /// Search budget: leaves grown into terms each round, 1 to 64.
    #[arg(long, default_value_t = placer_data::FitConfig::default().starts)]
    pub starts: usize,
    /// Search budget: leaves in one and-term, at most; 1 to 8.
    #[arg(long, default_value_t = placer_data::FitConfig::default().term_leaves)]
    pub term_leaves: usize,
    /// Search budget: and-terms or-ed together, at most; 1 to 8.
    #[arg(long, default_value_t = placer_data::FitConfig::default().max_terms)]
    pub max_terms: usize,
    /// Search budget: passes that search each term again with the others
    /// fixed, 0 to 4.
    #[arg(long, default_value_t = placer_data::FitConfig::default().refine_passes)]
    pub refine_passes: usize,
    /// One JSON object: rows per room type (as `eval --json`), the search
    /// settings, seconds and every pair's program.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct EvalArgs {
    /// Folder of placer-pair/1 files; default: the embedded val pairs.
    #[arg(long)]
    pub pairs: Option<PathBuf>,
    /// Leave-one-out on a JSON-lines file of real rooms instead of pairs.
    #[arg(long)]
    pub leave_one_out: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = PredictorArg::Model)]
    pub predictor: PredictorArg,
    /// The leaves of `--predictor naive`.
    #[arg(long, value_enum, default_value_t = GrammarArg::Paper)]
    pub grammar: GrammarArg,
    /// The model of `--predictor model`.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Metric tolerance t, metres, 0 to 1.
    #[arg(long, default_value_t = 0.10, allow_negative_numbers = true)]
    pub tolerance: f64,
    #[command(flatten)]
    pub grid: GridArgs,
    #[arg(long)]
    pub json: bool,
}

/// `placer search-step` (docs/results.md, "Self-training offline").
#[derive(Args)]
pub struct SearchStepArgs {
    /// Folder of placer-pair/1 files; default: the embedded val pairs.
    #[arg(long)]
    pub pairs: Option<PathBuf>,
    /// Model folder whose generator samples and whose classifier judges;
    /// default: the shipped model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Bootstrap config (a run's config.json) giving the search, the
    /// extraction and the seed; default: the model folder's own, else a new
    /// run's defaults.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Search steps after the naive programs (each one a bootstrap
    /// iteration's search, with the same model throughout).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(0..=20))]
    pub steps: u32,
    /// Metric tolerance t, metres, 0 to 1.
    #[arg(long, default_value_t = 0.10, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Also write every pair's target after every step, one JSON object a
    /// line (step, pair, category, program, its scores).
    #[arg(long)]
    pub programs: Option<PathBuf>,
    /// Also score each step's targets joined with the model folder's
    /// templates.json, as its answers are, where the joined program still
    /// holds the pair's original placement.
    #[arg(long)]
    pub join_templates: bool,
    #[arg(long)]
    pub json: bool,
}

/// What every command that builds masks shares.
#[derive(Args, Clone)]
pub struct GridArgs {
    /// Mask resolution, metres per cell [default: 0.05; pairs carry their own].
    #[arg(long, allow_negative_numbers = true)]
    pub resolution: Option<f64>,
    /// Overlap tolerated between the query and other objects, metres.
    #[arg(long, default_value_t = placer_dsl::DEFAULT_TOLERANCE, allow_negative_numbers = true)]
    pub overlap_tolerance: f64,
    /// Forbid tucking: by default a query may stand partly under what its
    /// category `tucks_under` in the category table, and the other way round
    /// (chairs under tables; docs/dsl.md, Validity).
    #[arg(long)]
    pub no_tuck: bool,
    /// Category table (placer-categories/1) in place of the model's own (`exec`, `exec-batch`; the
    /// shipped model's is world-v1's); `eval --predictor free|naive`: the embedded world-v1 table.
    #[arg(long)]
    pub categories: Option<PathBuf>,
}

/// A partial scene, the object to place and where the result goes
/// (shared by `exec` and `suggest`).
#[derive(Args)]
pub struct PlacementArgs {
    /// The partial scene (placer-scene/1).
    pub scene: PathBuf,
    /// Category of the object to place.
    #[arg(long)]
    pub object: String,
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
pub struct ExecArgs {
    #[command(flatten)]
    pub place: PlacementArgs,
    /// The program text, or @FILE holding it.
    #[arg(long)]
    pub program: String,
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
        /// Times over the set (enough that one run takes a measurable
        /// tenth of a second).
        #[arg(long, default_value_t = 50)]
        repeats: usize,
        #[arg(long)]
        json: bool,
    },
    /// Generator and classifier training samples/s on random shapes.
    Train {
        /// Timed optimiser steps per figure.
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
        steps: u32,
        /// Worker counts to time, each a full set of figures (1 to 16).
        #[arg(long, value_delimiter = ',', default_value = "1,2",
              value_parser = clap::value_parser!(u32).range(1..=16))]
        workers: Vec<u32>,
        /// Time only these forms (comma-separated): generator-literal,
        /// generator-factored, generator-plain, classifier-literal,
        /// classifier-factored, classifier-plain. Default: all six.
        #[arg(long, value_delimiter = ',')]
        only: Option<Vec<String>>,
        /// The perceptrons' activation: gelu (as the models ship) or relu
        /// (as the PyTorch reference networks are written).
        #[arg(long, default_value = "gelu", value_parser = ["gelu", "relu"])]
        activation: String,
        /// The CPU backend: flex (as placer ships) or ndarray (a build with
        /// `--features placer-model/ndarray`).
        #[arg(long, default_value = "flex", value_parser = ["flex", "ndarray"])]
        backend: String,
        #[arg(long)]
        json: bool,
    },
    /// Greedy decoding speed.
    Infer {
        /// Batch-1 programs timed.
        #[arg(long, default_value_t = 20)]
        programs: usize,
        #[arg(long)]
        json: bool,
    },
}
