//! `placer synthesize`, `placer eval-synth` and `placer train-synth`: scene
//! synthesis from a floor plan and its checks (the work is in
//! `crates/placer-synth`).

use std::path::Path;

use anyhow::{Context, Result, bail};
use placer_data::{BadLines, read_scenes_jsonl};
use placer_infer::layout::ModelDir;
use placer_scene::{
    Grid, MAX_OBJECTS, Scene, read_scene, refuse_inputs_as_outputs, scene_to_json,
    write_all_or_nothing,
};
use placer_synth::{
    FurnishOptions, RESOLUTION, SynthChecks, SynthModel, SynthTraining, furnish, room_type_id,
};

use crate::args::{EvalSynthArgs, SynthesizeArgs, TrainSynthArgs};
use crate::inputs::{EMBEDDED_MODEL, category_table, dataset, model_files};

/// The most rooms one call furnishes per floor.
const MAX_COUNT: usize = 1000;

/// A scene file, or every scene of a JSON-lines file.
fn read_floors(path: &Path) -> Result<Vec<Scene>> {
    if path.extension().is_some_and(|e| e == "jsonl") {
        Ok(read_scenes_jsonl(path, BadLines::Stop)?.0)
    } else {
        Ok(vec![read_scene(path)?])
    }
}

pub fn synthesize(args: SynthesizeArgs) -> Result<()> {
    if !(1..=MAX_COUNT).contains(&args.count) {
        bail!("--count: must be 1 to {MAX_COUNT}, got {}", args.count);
    }
    if args.max_objects > MAX_OBJECTS {
        bail!(
            "--max-objects: at most {MAX_OBJECTS}, got {}",
            args.max_objects
        );
    }
    if !(args.temperature > 0.0 && args.temperature <= 10.0) {
        bail!(
            "--temperature: must be in (0, 10], got {}",
            args.temperature
        );
    }
    if let Some(rt) = &args.room_type {
        room_type_id(rt).context("--room-type")?;
    }
    let mut inputs = model_files(args.model.as_deref());
    inputs.push(args.floor.clone());
    let input_refs: Vec<&Path> = inputs.iter().map(|p| p.as_path()).collect();
    refuse_inputs_as_outputs(&[&args.out], &input_refs)?;
    if let Some(dir) = args.png_dir.as_ref().filter(|d| d.exists() && !d.is_dir()) {
        bail!("--png-dir {}: not a folder", dir.display());
    }
    let mut floors = read_floors(&args.floor)?;
    for f in &mut floors {
        if args.room_type.is_none() {
            room_type_id(&f.room_type)
                .with_context(|| format!("{}: scene {}", args.floor.display(), f.id))?;
        }
        if args.clear_furniture {
            f.objects.retain(|o| o.is_door());
        }
        if f.objects.len() + args.max_objects > MAX_OBJECTS {
            bail!(
                "scene {}: {} objects and --max-objects {} pass the limit of {MAX_OBJECTS}",
                f.id,
                f.objects.len(),
                args.max_objects
            );
        }
    }
    let model = SynthModel::find(args.model.as_deref(), EMBEDDED_MODEL.as_ref())?;
    let options = FurnishOptions {
        count: args.count,
        seed: args.seed,
        max_objects: args.max_objects,
        temperature: args.temperature,
        candidates: args.candidates as usize,
        ..FurnishOptions::default()
    };
    let start = std::time::Instant::now();
    let mut lines = String::new();
    let mut pictures: Vec<(std::path::PathBuf, Vec<u8>)> = Vec::new();
    let (mut rooms, mut pieces) = (0, 0);
    for floor in &floors {
        for room in furnish(floor, args.room_type.as_deref(), &model, &options)? {
            for note in &room.notes {
                eprintln!("placer: note: {}: {note}", room.scene.id);
            }
            pieces += room.scene.objects.len() - floor.objects.len();
            rooms += 1;
            lines.push_str(&serde_json::to_string(&scene_to_json(&room.scene))?);
            lines.push('\n');
            if let Some(dir) = &args.png_dir {
                let grid = Grid::for_floor(room.scene.floor(), RESOLUTION)?;
                let name = format!("{}.png", room.scene.id.replace(['/', '\\'], "_"));
                pictures.push((
                    dir.join(name),
                    placer_viz::render_png(&room.scene, &grid, None),
                ));
            }
        }
    }
    let mut files: Vec<(&Path, &[u8])> = vec![(args.out.as_path(), lines.as_bytes())];
    files.extend(pictures.iter().map(|(p, b)| (p.as_path(), b.as_slice())));
    let targets: Vec<&Path> = files.iter().map(|(p, _)| *p).collect();
    refuse_inputs_as_outputs(&targets, &input_refs)?;
    write_into_new_folder(args.png_dir.as_deref(), &files)?;
    println!(
        "{rooms} rooms, {pieces} pieces placed, in {:.2} s: {}",
        start.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

/// Writes `files` all or nothing, creating `dir` for them first if it is
/// missing, and removing it again if the writing fails.
fn write_into_new_folder(dir: Option<&Path>, files: &[(&Path, &[u8])]) -> Result<()> {
    let made = match dir.filter(|d| !d.exists()) {
        Some(d) => {
            std::fs::create_dir_all(d).with_context(|| format!("--png-dir {}", d.display()))?;
            Some(d)
        }
        None => None,
    };
    let written = write_all_or_nothing(files);
    if let (Err(_), Some(d)) = (&written, made) {
        let _ = std::fs::remove_dir(d);
    }
    Ok(written?)
}

fn render_checks(c: &SynthChecks) -> String {
    let mut out = format!(
        "{:<12} {:>6} {:>6} {:>8} {:>9} {:>9} {:>10}\n",
        "room type", "real", "synth", "cat KL", "obj real", "obj synth", "collisions"
    );
    for r in c.per_room_type.iter().chain(std::iter::once(&c.all)) {
        out += &format!(
            "{:<12} {:>6} {:>6} {:>8.4} {:>9.2} {:>9.2} {:>10.4}\n",
            r.room_type,
            r.reference_rooms,
            r.synthesized_rooms,
            r.category_kl,
            r.reference_objects,
            r.synthesized_objects,
            r.collision_rate
        );
    }
    out += &render_stands(&c.stands);
    match &c.scene_classifier {
        Some(s) => {
            out += &format!(
                "scene classifier: accuracy {:.3} on {} test rooms ({} trained on; 0.5 is best)\n",
                s.accuracy, s.test_rooms, s.train_rooms
            )
        }
        None => {
            out += "scene classifier: not run (fewer than 10 floors hold both a real and a synthesized room)\n"
        }
    }
    out + &format!("FID: {}\n", c.fid)
}

/// Categories with fewer reference pieces than this are in `--json` only.
const MIN_STAND_PIECES: usize = 20;

/// How pieces stand, per category of at least [`MIN_STAND_PIECES`]
/// reference pieces, most pieces first.
fn render_stands(stands: &[placer_synth::CategoryStands]) -> String {
    let mut rows: Vec<_> = (stands.iter())
        .filter(|s| s.reference_pieces >= MIN_STAND_PIECES)
        .collect();
    rows.sort_by(|a, b| {
        (b.reference_pieces.cmp(&a.reference_pieces)).then(a.category.cmp(&b.category))
    });
    let mut out = format!(
        "\nhow pieces stand (a usual stand: held by at least {:.0} % of the real pieces of the category)\n{:<20} {:>6} {:>6} {:>11} {:>12} {:>5}  {}\n",
        100.0 * placer_synth::USUAL_SHARE,
        "category",
        "real",
        "synth",
        "usual real",
        "usual synth",
        "TV",
        "most common real stand (real / synth share)"
    );
    for s in rows {
        out += &format!(
            "{:<20} {:>6} {:>6} {:>11.3} {:>12.3} {:>5.2}  {} ({:.2} / {:.2})\n",
            s.category,
            s.reference_pieces,
            s.synthesized_pieces,
            s.reference_usual,
            s.synthesized_usual,
            s.total_variation,
            s.top_stand,
            s.top_reference,
            s.top_synthesized
        );
    }
    out + "\n"
}

pub fn eval_synth(args: EvalSynthArgs) -> Result<()> {
    let table = category_table(args.categories.as_deref())?;
    let synthesized = read_scenes_jsonl(&args.scenes, BadLines::Stop)?.0;
    let reference = read_scenes_jsonl(&args.against, BadLines::Stop)?.0;
    let checks = placer_synth::check(&reference, &synthesized, &table, args.seed, &mut |_| {})?;
    if args.json {
        println!("{}", serde_json::to_string(&checks)?);
    } else {
        print!("{}", render_checks(&checks));
    }
    Ok(())
}

/// Largest `--d-model` of `train-synth` (the shipped model's is 64).
const MAX_SYNTH_D_MODEL: usize = 512;
/// Most `--layers` of `train-synth`.
const MAX_SYNTH_LAYERS: usize = 12;
/// Most `--epochs` of `train-synth`.
const MAX_SYNTH_EPOCHS: usize = 10_000;

/// `train-synth`'s numeric flags, checked before anything is read or written.
fn check_synth_flags(args: &TrainSynthArgs) -> Result<()> {
    if !(1..=MAX_SYNTH_EPOCHS).contains(&args.epochs) {
        bail!(
            "--epochs: must be 1 to {MAX_SYNTH_EPOCHS}, got {}",
            args.epochs
        );
    }
    if !(1..=MAX_SYNTH_LAYERS).contains(&args.layers) {
        bail!(
            "--layers: must be 1 to {MAX_SYNTH_LAYERS}, got {}",
            args.layers
        );
    }
    if !(4..=MAX_SYNTH_D_MODEL).contains(&args.d_model) || !args.d_model.is_multiple_of(4) {
        bail!(
            "--d-model: must be a multiple of 4 (the heads) from 4 to {MAX_SYNTH_D_MODEL}, got {}",
            args.d_model
        );
    }
    Ok(())
}

/// Whether `dir` holds a placement model (a generator and a classifier):
/// a model folder, as `bootstrap` makes, ships or a user copies one, that
/// `train-synth` adds its parts to.
fn holds_placement_model(dir: &ModelDir) -> bool {
    [dir.generator(), dir.classifier()]
        .iter()
        .all(|part| part.join("config.json").is_file())
}

pub fn train_synth(args: TrainSynthArgs) -> Result<()> {
    check_synth_flags(&args)?;
    let d = dataset(&args.data)?;
    let dir = ModelDir::new(&args.out);
    // Into a model folder, a run's folder or a new or empty one (then
    // marked as a run's); never into a user's other folder.
    if !holds_placement_model(&dir) {
        dir.claim(args.resume)?;
    }
    if !dir.categories().exists() {
        dir.write_categories(&d.categories)?;
    }
    let options = SynthTraining {
        seed: args.seed,
        epochs: args.epochs,
        d_model: args.d_model,
        encoder_layers: args.layers,
        ..SynthTraining::default()
    };
    let history = placer_synth::train_synth(
        &d.train,
        &dir,
        &options,
        args.resume,
        &mut placer_model::stderr_progress,
    )?;
    let best = history
        .iter()
        .filter_map(|r| r.val_accuracy)
        .fold(0.0f32, f32::max);
    println!(
        "next-category model and sizes in {} ({} epochs, best held-out accuracy {:.3})",
        args.out.display(),
        history.len(),
        best
    );
    Ok(())
}
