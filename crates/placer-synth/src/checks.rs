//! Checks of synthesized rooms against real ones (`placer eval-synth`), in
//! the spirit of the paper's appendix table:
//!
//! - category KL per room type: KL(reference ‖ synthesized) of the
//!   frequencies of furniture categories (doors are the floor plan's and
//!   left out; a category the synthesized rooms never hold counts at
//!   frequency [`KL_FLOOR`]); over all rooms, the mean of the room types';
//! - furniture per room, synthesized against reference;
//! - the collision rate: pieces whose own cell, in their orientation, is
//!   not valid for them among the rest of their room (`docs/dsl.md`,
//!   Validity) — the same rule suggestions obey;
//! - per category, how the pieces stand ([`crate::stands`]): the share
//!   standing a way real pieces of it usually do;
//! - a scene classifier's accuracy: a [`SceneModel`] trained to tell the
//!   reference rooms from the synthesized ones on some floors and tested on
//!   the others; 50 % means it cannot tell.
//!
//! FID would need pretrained image weights, which this project cannot
//! fetch; it is not computed.

use std::collections::{BTreeMap, BTreeSet};

use placer_dsl::{ExecContext, ValidityConfig};
use placer_infer::encode::Vocabulary;
use placer_model::{
    SceneItem, SceneModel, SceneModelConfig, TrainConfig, TrainData, TrainProgress,
};
use placer_scene::{CategoryTable, Rng, Scene};
use rayon::prelude::*;
use serde::Serialize;

use crate::SynthError;
use crate::furnish::RESOLUTION;
use crate::next::{ROOM_TYPES, room_type_id, slot_input};
use crate::stands::{CategoryStands, compare, stands};

/// The frequency a category missing from the synthesized rooms counts at.
pub const KL_FLOOR: f64 = 1e-4;

#[derive(Clone, Debug, Serialize)]
pub struct RoomTypeCheck {
    pub room_type: String,
    pub reference_rooms: usize,
    pub synthesized_rooms: usize,
    pub category_kl: f64,
    /// Furniture (doors left out) per room.
    pub reference_objects: f64,
    pub synthesized_objects: f64,
    /// Synthesized pieces that collide, over all synthesized pieces.
    pub collision_rate: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct ClassifierCheck {
    pub train_rooms: usize,
    pub test_rooms: usize,
    /// Test accuracy; 0.5 is best.
    pub accuracy: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct SynthChecks {
    pub per_room_type: Vec<RoomTypeCheck>,
    pub all: RoomTypeCheck,
    /// Per category the reference holds, how its pieces stand.
    pub stands: Vec<CategoryStands>,
    pub scene_classifier: Option<ClassifierCheck>,
    pub fid: &'static str,
}

fn furniture(scene: &Scene) -> impl Iterator<Item = &str> {
    scene
        .objects
        .iter()
        .filter(|o| !o.is_door())
        .map(|o| o.category.as_str())
}

/// KL(reference ‖ synthesized) of the category frequencies of two sets of rooms.
pub fn category_kl(reference: &[&Scene], synthesized: &[&Scene]) -> f64 {
    fn counts<'a>(rooms: &[&'a Scene]) -> (BTreeMap<&'a str, f64>, f64) {
        let mut c: BTreeMap<&str, f64> = BTreeMap::new();
        for r in rooms {
            for cat in furniture(r) {
                *c.entry(cat).or_default() += 1.0;
            }
        }
        let total: f64 = c.values().sum();
        (c, total)
    }
    let (r, rt) = counts(reference);
    let (s, st) = counts(synthesized);
    if rt == 0.0 {
        return 0.0;
    }
    r.iter()
        .map(|(cat, n)| {
            let p = n / rt;
            let q = if st == 0.0 {
                KL_FLOOR
            } else {
                (s.get(cat).copied().unwrap_or(0.0) / st).max(KL_FLOOR)
            };
            p * (p / q).ln()
        })
        .sum()
}

/// Whether piece `i` of `scene` stands where the validity rule allows it.
pub fn collides(scene: &Scene, i: usize, table: &CategoryTable) -> Result<bool, SynthError> {
    let piece = &scene.objects[i];
    let mut rest = scene.clone();
    rest.objects.remove(i);
    let ctx = ExecContext::new(
        &rest,
        table,
        &piece.as_query(),
        RESOLUTION,
        ValidityConfig::default(),
    )?;
    let Some((row, col)) = ctx.grid().cell_of(piece.position[0], piece.position[1]) else {
        return Ok(true);
    };
    Ok(!ctx.validity().get(piece.orientation(), row, col))
}

fn room_check(
    room_type: &str,
    reference: &[&Scene],
    synthesized: &[&Scene],
    table: &CategoryTable,
) -> Result<RoomTypeCheck, SynthError> {
    let per_room = |rooms: &[&Scene]| {
        rooms.iter().map(|r| furniture(r).count()).sum::<usize>() as f64 / rooms.len().max(1) as f64
    };
    let pieces: Vec<(&Scene, usize)> = synthesized
        .iter()
        .flat_map(|s| {
            (0..s.objects.len())
                .filter(|&i| !s.objects[i].is_door())
                .map(move |i| (*s, i))
        })
        .collect();
    let collisions = pieces
        .par_iter()
        .map(|&(s, i)| collides(s, i, table).map(|c| c as usize))
        .collect::<Result<Vec<_>, _>>()?
        .iter()
        .sum::<usize>();
    Ok(RoomTypeCheck {
        room_type: room_type.to_string(),
        reference_rooms: reference.len(),
        synthesized_rooms: synthesized.len(),
        category_kl: category_kl(reference, synthesized),
        reference_objects: per_room(reference),
        synthesized_objects: per_room(synthesized),
        collision_rate: collisions as f64 / pieces.len().max(1) as f64,
    })
}

/// The floor a synthesized room was furnished from: its id up to `-synth-K`.
fn floor_id(id: &str) -> &str {
    id.rfind("-synth-").map_or(id, |at| &id[..at])
}

/// Every check of `synthesized` against `reference`. The scene classifier
/// trains on the rooms of 70 % of the floors (seeded) and is tested on the
/// rest, one reference and one synthesized room per floor, so that both
/// classes weigh the same and no floor is on both sides.
pub fn check(
    reference: &[Scene],
    synthesized: &[Scene],
    table: &CategoryTable,
    seed: u64,
    progress: &mut dyn FnMut(&TrainProgress),
) -> Result<SynthChecks, SynthError> {
    let mut per_room_type = Vec::new();
    for rt in ROOM_TYPES {
        let r: Vec<&Scene> = reference.iter().filter(|s| s.room_type == rt).collect();
        let s: Vec<&Scene> = synthesized.iter().filter(|s| s.room_type == rt).collect();
        if !r.is_empty() || !s.is_empty() {
            per_room_type.push(room_check(rt, &r, &s, table)?);
        }
    }
    let refs: Vec<&Scene> = reference.iter().collect();
    let synth: Vec<&Scene> = synthesized.iter().collect();
    let mut all = room_check("all", &refs, &synth, table)?;
    // Pooled frequencies would mix room types in whatever proportions the
    // two files hold them: the mean of the per-type figures says more.
    let kls: Vec<f64> = per_room_type.iter().map(|r| r.category_kl).collect();
    all.category_kl = kls.iter().sum::<f64>() / kls.len().max(1) as f64;
    let stands = compare(&stands(&refs, table)?, &stands(&synth, table)?);
    Ok(SynthChecks {
        per_room_type,
        all,
        stands,
        scene_classifier: scene_classifier(reference, synthesized, table, seed, progress)?,
        fid: "not computed: it needs pretrained image weights, which cannot be fetched here",
    })
}

fn scene_classifier(
    reference: &[Scene],
    synthesized: &[Scene],
    table: &CategoryTable,
    seed: u64,
    progress: &mut dyn FnMut(&TrainProgress),
) -> Result<Option<ClassifierCheck>, SynthError> {
    // One reference and the first synthesized room of each floor both have.
    let mut first: BTreeMap<&str, &Scene> = BTreeMap::new();
    for s in synthesized {
        first.entry(floor_id(&s.id)).or_insert(s);
    }
    let mut floors: Vec<(&Scene, &Scene)> = reference
        .iter()
        .filter_map(|r| first.get(r.id.as_str()).map(|s| (r, *s)))
        .filter(|(r, _)| room_type_id(&r.room_type).is_ok())
        .collect();
    let distinct: BTreeSet<&str> = floors.iter().map(|f| f.0.id.as_str()).collect();
    if distinct.len() < 10 {
        return Ok(None);
    }
    Rng::new(seed).shuffle(&mut floors);
    let cut = floors.len() * 7 / 10;
    let vocab = Vocabulary::new(table.clone());
    let items = |floors: &[(&Scene, &Scene)]| -> Vec<SceneItem> {
        floors
            .iter()
            .flat_map(|(r, s)| [(*r, 1), (*s, 0)])
            .map(|(scene, class)| SceneItem {
                scene: slot_input(scene, &vocab),
                room_type: room_type_id(&scene.room_type).unwrap_or(0),
                class,
            })
            .collect()
    };
    let (train, test) = (items(&floors[..cut]), items(&floors[cut..]));
    let config = SceneModelConfig::new(vocab.num_categories(), ROOM_TYPES.len(), 2);
    let tc = TrainConfig::new()
        .with_epochs(20)
        .with_seed(seed)
        .with_augment(true);
    let (model, _) = SceneModel::train(&config, &tc, TrainData::new(&train, &[]), progress)?;
    let p = model.probabilities(&test)?;
    let correct = p
        .iter()
        .zip(&test)
        .filter(|(p, it)| ((p[1] > p[0]) as usize) == it.class)
        .count();
    Ok(Some(ClassifierCheck {
        train_rooms: train.len(),
        test_rooms: test.len(),
        accuracy: correct as f64 / test.len().max(1) as f64,
    }))
}
