//! Turning arguments into the crates' inputs, each checked once: category
//! tables, validity settings, queries, programs, datasets, pairs and models.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use placer_data::{
    BadLines, Dataset, EvalPair, embedded_dataset, embedded_pairs, load_dataset, load_pairs,
};
use placer_dsl::{Program, ValidityConfig, parse_program};
use placer_infer::model::{ModelSource, PredictOptions, TrainedModel};
use placer_infer::request::{PlaceRequest, RequestError, size_pair, table_of};
use placer_infer::suggest_search::SuggestSearch;
use placer_scene::{CategoryTable, DEFAULT_RESOLUTION, read_categories, read_scene};

use crate::args::{BadLinesArg, DataArgs, GridArgs, ModelArgs, PlacementArgs};

pub use placer_shipped::EMBEDDED_MODEL;

/// `--categories`, else the embedded world-v1 table.
pub fn categories(grid: &GridArgs) -> Result<CategoryTable> {
    category_table(grid.categories.as_deref())
}

/// The table at `path`, else the embedded world-v1 table.
pub fn category_table(path: Option<&Path>) -> Result<CategoryTable> {
    Ok(match path {
        Some(path) => read_categories(path).context("--categories")?,
        None => CategoryTable::embedded(),
    })
}

/// Refuses `--categories` where the model's own table decides.
pub fn no_categories_flag(grid: &GridArgs, command: &str) -> Result<()> {
    if let Some(path) = &grid.categories {
        bail!(
            "--categories {}: `{command}` with a model uses the table the model was trained with (its categories.json); drop the flag",
            path.display()
        );
    }
    Ok(())
}

/// `--resolution`, checked, else [`DEFAULT_RESOLUTION`].
pub fn resolution(grid: &GridArgs) -> Result<f64> {
    match grid.resolution {
        None => Ok(DEFAULT_RESOLUTION),
        Some(r) if r.is_finite() && r > 0.0 => Ok(r),
        Some(r) => bail!("--resolution: must be a positive number of metres, got {r}"),
    }
}

pub fn validity_config(grid: &GridArgs) -> Result<ValidityConfig> {
    let t = grid.overlap_tolerance;
    if !(t.is_finite() && t >= 0.0) {
        bail!("--overlap-tolerance: must be a non-negative number, got {t}");
    }
    Ok(ValidityConfig {
        overlap_tolerance: t,
        tuck: !grid.no_tuck,
        ..ValidityConfig::default()
    })
}

/// The request of `place`: its scene, `--object` (with `--size W D`, else
/// its category's mean size) and grid flags, `--categories` carried as the
/// table in place of the model's.
pub fn place_request(place: &PlacementArgs) -> Result<PlaceRequest> {
    let scene = read_scene(&place.scene)?;
    Ok(PlaceRequest {
        size: size_pair(place.size.as_deref()).map_err(anyhow::Error::msg)?,
        resolution: resolution(&place.grid)?,
        validity: validity_config(&place.grid)?,
        categories: place
            .grid
            .categories
            .as_deref()
            .map(|p| read_categories(p).context("--categories"))
            .transpose()?,
        ..PlaceRequest::new(scene, &place.object)
    })
}

/// A request's failure as the command line says it: a scene the grid
/// cannot be laid on is named by its file.
pub fn request_error(e: RequestError, scene: &Path) -> anyhow::Error {
    match e {
        RequestError::Context(e) => anyhow::Error::new(e).context(scene.display().to_string()),
        e => e.into(),
    }
}

/// The category table of the model the binary uses (as [`model`] finds it,
/// without loading it): what `exec` places with unless `--categories` says.
pub fn model_categories() -> Result<CategoryTable> {
    let source = ModelSource::find(None, EMBEDDED_MODEL.as_ref()).ok();
    Ok(table_of(source.as_ref())?)
}

/// Program text, or the contents of `@FILE`.
pub fn program_arg(arg: &str) -> Result<Program> {
    let (text, origin) = match arg.strip_prefix('@') {
        Some(path) => (
            placer_scene::read_document(Path::new(path)).context("program file")?,
            path.to_string(),
        ),
        None => (arg.to_string(), "--program".to_string()),
    };
    parse_program(text.trim()).with_context(|| origin)
}

pub fn bad_lines(arg: BadLinesArg) -> BadLines {
    match arg {
        BadLinesArg::Stop => BadLines::Stop,
        BadLinesArg::Skip => BadLines::Skip,
    }
}

/// `--data DIR`, else the embedded sample; reports skipped lines.
pub fn dataset(args: &DataArgs) -> Result<Dataset> {
    if let Some(f) = args.train_fraction
        && !(f > 0.0 && f <= 1.0)
    {
        bail!("--train-fraction: must be in (0, 1], got {f}");
    }
    let d = match &args.data {
        Some(dir) => load_dataset(dir, bad_lines(args.bad_lines))?,
        None => embedded_dataset(),
    };
    if d.skipped_lines > 0 {
        eprintln!(
            "placer: skipped {} malformed lines in {}",
            d.skipped_lines, d.origin
        );
    }
    Ok(d)
}

/// `--pairs DIR`, else the embedded val pairs.
pub fn eval_pairs(dir: Option<&Path>) -> Result<Vec<EvalPair>> {
    Ok(match dir {
        Some(d) => load_pairs(d)?,
        None => embedded_pairs()?,
    })
}

/// Most generator samples `--search` draws (each is decoded and scored in
/// every frame, so the time grows with it).
pub const MAX_SEARCH_SAMPLES: usize = 32;

/// Largest metric tolerance, metres: the metric dilates by a disk of this
/// radius, whose cells grow with its square.
pub const MAX_TOLERANCE: f64 = 1.0;

/// `--tolerance`, checked: 0 to [`MAX_TOLERANCE`] metres.
pub fn tolerance(t: f64) -> Result<f64> {
    if !(t.is_finite() && (0.0..=MAX_TOLERANCE).contains(&t)) {
        bail!("--tolerance: must be 0 to {MAX_TOLERANCE} metres, got {t}");
    }
    Ok(t)
}

/// How `--single-frame`, `--search` and its settings ask the model to
/// predict.
pub fn predict_options(args: &ModelArgs) -> Result<PredictOptions> {
    if !args.search && (args.search_samples.is_some() || args.search_threshold.is_some()) {
        bail!("--search-samples and --search-threshold apply with --search only");
    }
    let mut search = SuggestSearch::default();
    if let Some(n) = args.search_samples {
        if n > MAX_SEARCH_SAMPLES {
            bail!("--search-samples: at most {MAX_SEARCH_SAMPLES}, got {n}");
        }
        search.samples = n;
    }
    if let Some(t) = args.search_threshold {
        if !(0.0..=1.0).contains(&t) {
            bail!("--search-threshold: must be between 0 and 1, got {t}");
        }
        search.threshold = t;
    }
    Ok(PredictOptions {
        vote_over_frames: !args.single_frame,
        search: args.search.then_some(search),
    })
}

/// The files of the model folder [`model`] reads (none for the embedded
/// model): inputs, which no output may name.
pub fn model_files(path: Option<&Path>) -> Vec<PathBuf> {
    match ModelSource::find(path, EMBEDDED_MODEL.as_ref()) {
        Ok(ModelSource::Dir(dir)) => placer_scene::files_under(dir.root()),
        _ => Vec::new(),
    }
}

/// `--model DIR`, else the model embedded at build time.
pub fn model(path: Option<&Path>) -> Result<TrainedModel> {
    Ok(TrainedModel::find(path, EMBEDDED_MODEL.as_ref())?)
}
