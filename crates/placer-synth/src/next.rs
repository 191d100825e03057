//! What comes next: the next-category model's classes, its input, and its
//! training items.
//!
//! world-v1 lists a room's objects in placement order (doors, then the
//! primary pieces, then the pieces that relate to them), so the model
//! learns that order: for every training room and every k, the doors and
//! the first k pieces of furniture are the input and piece k + 1's category
//! (or *stop*, after the last) is the class.

use placer_infer::encode::{Vocabulary, scene_input};
use placer_model::{SceneInput, SceneItem};
use placer_scene::{CategoryTable, Query, Scene, SceneObject};

use crate::SynthError;

/// The room types synthesis furnishes (the slot's room-type ids, in order).
pub const ROOM_TYPES: [&str; 4] = ["bedroom", "livingroom", "diningroom", "library"];

/// The id of a room type, or the one-line refusal naming the choices.
pub fn room_type_id(name: &str) -> Result<usize, SynthError> {
    ROOM_TYPES.iter().position(|r| *r == name).ok_or_else(|| {
        SynthError::Config(format!(
            "room type {name:?}: synthesis knows {}",
            ROOM_TYPES.join(", ")
        ))
    })
}

/// The classes: every category of the table but doors, in table order,
/// then *stop*.
#[derive(Clone, Debug, PartialEq)]
pub struct Choices {
    pub categories: Vec<String>,
}

impl Choices {
    pub fn new(table: &CategoryTable) -> Choices {
        Choices {
            categories: table
                .categories()
                .iter()
                .filter(|c| c.name != "door")
                .map(|c| c.name.clone())
                .collect(),
        }
    }

    /// The class meaning "the room is done".
    pub fn stop(&self) -> usize {
        self.categories.len()
    }

    pub fn len(&self) -> usize {
        self.categories.len() + 1
    }

    pub fn is_empty(&self) -> bool {
        false
    }

    pub fn class(&self, category: &str) -> Option<usize> {
        self.categories.iter().position(|c| c == category)
    }
}

/// The scene's tokens and an empty slot: the query token has no category
/// the table knows and no place; in place of a size it carries the floor's
/// area and the area its furniture leaves free, in tens of square metres,
/// which say how much more a room can take (the walls say it only
/// indirectly).
pub fn slot_input(scene: &Scene, vocab: &Vocabulary) -> SceneInput {
    let area = scene.floor().area();
    let used: f64 = scene
        .objects
        .iter()
        .filter(|o| !o.is_door())
        .map(|o| o.size[0] * o.size[1])
        .sum();
    let slot = Query {
        category: String::new(),
        size: [area / 10.0, (area - used).max(0.0) / 10.0],
        holds_humans: Some(false),
    };
    scene_input(scene, vocab, &slot, None)
}

/// The scene with its doors and the first `k` other objects, in order.
fn with_first(scene: &Scene, furniture: &[&SceneObject], k: usize) -> Scene {
    let objects = scene
        .objects
        .iter()
        .filter(|o| o.is_door())
        .chain(furniture[..k].iter().copied())
        .cloned()
        .collect();
    Scene::new(
        scene.id.clone(),
        scene.room_type.clone(),
        scene.floor().clone(),
        objects,
    )
}

/// Every training item of `scenes` (see the module comment). A room of a
/// type synthesis does not know gives none; one holding a category the
/// classes lack gives the items before that piece.
pub fn training_items(scenes: &[Scene], vocab: &Vocabulary, choices: &Choices) -> Vec<SceneItem> {
    let mut items = Vec::new();
    for scene in scenes {
        let Ok(room_type) = room_type_id(&scene.room_type) else {
            continue;
        };
        let furniture: Vec<&SceneObject> = scene.objects.iter().filter(|o| !o.is_door()).collect();
        for k in 0..=furniture.len() {
            let class = match furniture.get(k) {
                Some(o) => match choices.class(&o.category) {
                    Some(c) => c,
                    None => break,
                },
                None => choices.stop(),
            };
            items.push(SceneItem {
                scene: slot_input(&with_first(scene, &furniture, k), vocab),
                room_type,
                class,
            });
        }
    }
    items
}
