//! Furnishing a floor plan, one piece at a time (the paper's appendix): the
//! next-category model says what comes next (or stop), the size table how
//! big it is, the generator's program where it may go, and the placement
//! classifier which of the mask's cells it goes to. A category that finds no
//! room is set aside until something else has been placed; the room is done
//! at *stop*, at the piece limit, or when nothing left fits.

use placer_data::PredictTask;
use placer_dsl::{ExecContext, Program, ValidityConfig};
use placer_infer::encode::scene_input;
use placer_infer::model::PredictOptions;
use placer_infer::predictor::ModelPredictor;
use placer_infer::search::{cell_placement, sample_cells};
use placer_model::{DecodeMode, SceneItem, Symmetry};
use placer_scene::{Grid, Placement, Query, Rng, Scene, SceneObject};

use crate::SynthError;
use crate::model::SynthModel;
use crate::next::{room_type_id, slot_input};

/// The grid placements are drawn on, metres per cell (the datasets').
pub const RESOLUTION: f64 = placer_scene::DEFAULT_RESOLUTION;

#[derive(Clone, Debug)]
pub struct FurnishOptions {
    /// Rooms to furnish from the one floor.
    pub count: usize,
    pub seed: u64,
    /// The most pieces one room gets added.
    pub max_objects: usize,
    /// Generator samples tried, after the greedy program, when a program's
    /// mask is empty.
    pub program_samples: usize,
    /// Cells of a mask the classifier ranks.
    pub candidates: usize,
    /// Softmax temperature of the next category: below 1 favours the
    /// categories the model finds likely.
    pub temperature: f32,
}

impl Default for FurnishOptions {
    fn default() -> Self {
        FurnishOptions {
            count: 1,
            seed: 0,
            max_objects: 12,
            program_samples: 4,
            candidates: 16,
            temperature: 1.0,
        }
    }
}

/// One furnished room and what did not go as asked.
#[derive(Clone, Debug)]
pub struct Furnished {
    pub scene: Scene,
    pub notes: Vec<String>,
}

/// `options.count` rooms furnished from `floor` (its objects kept, first).
/// `room_type` overrides the floor's own.
pub fn furnish(
    floor: &Scene,
    room_type: Option<&str>,
    model: &SynthModel,
    options: &FurnishOptions,
) -> Result<Vec<Furnished>, SynthError> {
    let room_type = room_type.unwrap_or(&floor.room_type).to_string();
    let room = room_type_id(&room_type)?;
    // A floor whose grid is over the limit cannot be furnished: say so
    // once, not per piece.
    Grid::for_floor(floor.floor(), RESOLUTION)?;
    (0..options.count)
        .map(|k| {
            let mut scene = floor.clone();
            scene.id = format!("{}-synth-{k}", floor.id);
            scene.room_type = room_type.clone();
            let mut rng = Rng::new(options.seed ^ id_hash(&floor.id)).fork(k as u64);
            furnish_one(scene, room, model, options, &mut rng)
        })
        .collect()
}

/// One step of furnishing, for a caller that places pieces itself (the
/// browser's furnishing loop): the next category drawn for `scene` of
/// `room_type` and a size for it, leaving out `set_aside` categories;
/// `None` when the model says stop or nothing it allows is left.
pub fn next_piece(
    scene: &Scene,
    room_type: &str,
    model: &SynthModel,
    set_aside: &[String],
    temperature: f32,
    rng: &mut Rng,
) -> Result<Option<(String, [f64; 2])>, SynthError> {
    let room = room_type_id(room_type)?;
    let set_aside: Vec<usize> = set_aside
        .iter()
        .filter_map(|c| model.choices.class(c))
        .collect();
    let Some(class) = next_class(scene, room, model, &set_aside, temperature, rng)? else {
        return Ok(None);
    };
    if class == model.choices.stop() {
        return Ok(None);
    }
    let category = &model.choices.categories[class];
    Ok(model
        .sizes
        .draw(scene, category, rng)
        .map(|size| (category.clone(), size)))
}

/// FNV-1a of a floor's id: floors of one file draw their own streams, and a
/// floor gets the same rooms wherever it is listed.
fn id_hash(id: &str) -> u64 {
    id.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

fn furnish_one(
    mut scene: Scene,
    room: usize,
    model: &SynthModel,
    options: &FurnishOptions,
    rng: &mut Rng,
) -> Result<Furnished, SynthError> {
    // Classes that found no room since the last piece was placed, and
    // every category that ever found none.
    let mut set_aside: Vec<usize> = Vec::new();
    let mut no_room: Vec<&str> = Vec::new();
    let mut added = 0;
    if !model
        .choices
        .categories
        .iter()
        .any(|c| model.sizes.allows(&scene, c))
    {
        let note = "nothing fits on this floor: it is smaller than every training room of its type";
        return Ok(Furnished {
            scene,
            notes: vec![note.to_string()],
        });
    }
    while added < options.max_objects {
        let Some(class) = next_class(&scene, room, model, &set_aside, options.temperature, rng)?
        else {
            break;
        };
        if class == model.choices.stop() {
            break;
        }
        let category = model.choices.categories[class].as_str();
        let placed = match model.sizes.draw(&scene, category, rng) {
            Some(size) => place_piece(&scene, category, size, model, options, rng)?,
            None => None,
        };
        match placed {
            Some(piece) => {
                scene.objects.push(piece);
                added += 1;
                set_aside.clear();
            }
            None => {
                set_aside.push(class);
                if !no_room.contains(&category) {
                    no_room.push(category);
                }
            }
        }
    }
    let mut notes = Vec::new();
    if added == 0 && !no_room.is_empty() {
        notes.push(format!(
            "nothing fits on this floor (tried {})",
            no_room.join(", ")
        ));
    } else if !no_room.is_empty() {
        notes.push(format!("found no room for {}", no_room.join(", ")));
    } else if added == 0 {
        notes.push("the next-category model stopped before placing anything".to_string());
    }
    if added == options.max_objects {
        notes.push(format!("stopped at --max-objects {}", options.max_objects));
    }
    Ok(Furnished { scene, notes })
}

/// The next class drawn from the model (at `temperature`), among *stop*
/// and the categories the size table allows on this floor that are not
/// set aside; `None` when none of them has any probability.
fn next_class(
    scene: &Scene,
    room: usize,
    model: &SynthModel,
    set_aside: &[usize],
    temperature: f32,
    rng: &mut Rng,
) -> Result<Option<usize>, SynthError> {
    // The model trained on every turn and mirror of its rooms: read the
    // room in all eight frames and average, as the generator votes.
    let input = slot_input(scene, &model.placement.vocab);
    let frames: Vec<SceneItem> = (0..8)
        .map(|i| SceneItem {
            scene: input.transformed(Symmetry::from_index(i), false),
            room_type: room,
            class: 0,
        })
        .collect();
    let per_frame = model.next.probabilities(&frames)?;
    let mut p: Vec<f32> = (0..model.choices.len())
        .map(|c| per_frame.iter().map(|f| f[c]).sum::<f32>() / 8.0)
        .collect();
    let stop = model.choices.stop();
    for (c, v) in p.iter_mut().enumerate() {
        let known = c == stop || model.sizes.allows(scene, &model.choices.categories[c]);
        *v = if !known || set_aside.contains(&c) {
            0.0
        } else {
            v.powf(1.0 / temperature)
        };
    }
    let total: f32 = p.iter().sum();
    if total <= 0.0 {
        return Ok(None);
    }
    let mut pick = rng.next_f32() * total;
    for (c, v) in p.iter().enumerate() {
        if pick < *v {
            return Ok(Some(c));
        }
        pick -= v;
    }
    Ok(p.iter().rposition(|v| *v > 0.0))
}

/// Where a `category` piece of `size` goes: the first of the greedy program
/// and `program_samples` sampled ones whose mask is not empty, at the cell
/// the classifier likes best among `candidates` drawn from it. `None` when
/// every mask is empty.
pub fn place_piece(
    scene: &Scene,
    category: &str,
    size: [f64; 2],
    model: &SynthModel,
    options: &FurnishOptions,
    rng: &mut Rng,
) -> Result<Option<SceneObject>, SynthError> {
    let table = &model.placement.vocab.table;
    let query = Query {
        category: category.to_string(),
        size,
        holds_humans: None,
    };
    let ctx = ExecContext::new(scene, table, &query, RESOLUTION, ValidityConfig::default())?;
    if ctx.validity().is_empty() {
        return Ok(None);
    }
    let task = PredictTask {
        scene,
        query: &query,
        ctx: &ctx,
        categories: table,
        original: Placement {
            position: [0.0, 0.0],
            heading: 0.0,
        },
    };
    let greedy = model
        .placement
        .predictor(PredictOptions {
            vote_over_frames: true,
            search: None,
        })?
        .programs(std::slice::from_ref(&task))?;
    let mut programs: Vec<Program> = greedy.into_iter().flatten().collect();
    let mut executor = ctx.executor();
    for attempt in 0..=options.program_samples {
        if attempt > 0 {
            let sampler = ModelPredictor::new(&model.placement.generator, &model.placement.vocab);
            let mode = DecodeMode::Sample {
                temperature: 1.0,
                seed: rng.next_u64(),
            };
            programs.extend(
                sampler
                    .programs(std::slice::from_ref(&task), mode)?
                    .into_iter()
                    .flatten(),
            );
        }
        while let Some(program) = programs.pop() {
            let mask = executor.run(&program);
            if mask.is_empty() {
                continue;
            }
            let mut cells = sample_cells(&mask, options.candidates, rng);
            cells.sort_unstable();
            cells.dedup();
            let placements: Vec<Placement> = cells
                .iter()
                .map(|&(k, i, j)| cell_placement(&ctx, k, i, j))
                .collect();
            let best = match &model.placement.judge {
                Some(judge) => {
                    let inputs: Vec<_> = placements
                        .iter()
                        .map(|p| scene_input(scene, &model.placement.vocab, &query, Some(*p)))
                        .collect();
                    let scores = judge.score(&inputs)?;
                    (0..placements.len())
                        .max_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(b.cmp(&a)))
                        .unwrap_or(0)
                }
                None => 0,
            };
            let p = placements[best];
            // Exactly the cell centre (not rounded): JSON keeps every bit,
            // so a check of the room reads the very position validity
            // was computed at.
            return Ok(Some(SceneObject {
                category: category.to_string(),
                size,
                position: p.position,
                heading: p.heading,
                holds_humans: None,
            }));
        }
    }
    Ok(None)
}
