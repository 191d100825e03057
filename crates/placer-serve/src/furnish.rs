//! `POST /api/next` and `/api/place`: the furnishing loop of `placer
//! synthesize`, one step at a time, for the page to drive (and undo).

use placer_scene::{Rng, scene_to_json};
use placer_synth::{FurnishOptions, SynthModel, next_piece, place_piece};
use serde_json::{Value, json};

use crate::api::Refusal;
use crate::app::App;
use crate::place::Placing;
use crate::wire::{self, NextBody, PlaceBody};

fn synth(app: &App) -> Result<&SynthModel, Refusal> {
    app.model
        .synth()
        .map_err(|why| Refusal::new(501, format!("furnishing needs synthesis files: {why}")))
}

/// The next category for the body's room and a size for it, or
/// `"category": null` when the model would stop.
pub fn next(app: &App, body: &[u8]) -> Result<Value, Refusal> {
    let model = synth(app)?;
    let b: NextBody = wire::parse_body(body)?;
    let scene = wire::scene(b.scene)?;
    let room_type = b.room_type.as_deref().unwrap_or(&scene.room_type);
    let mut rng = Rng::new(b.seed);
    let step = next_piece(&scene, room_type, model, &b.set_aside, 1.0, &mut rng)
        .map_err(|e| Refusal::bad(format!("room_type: {e}")))?;
    Ok(match step {
        Some((category, size)) => json!({"category": category, "size": size}),
        None => json!({"category": null}),
    })
}

/// Where the classifier puts the body's object (as `placer synthesize`
/// does), or `"object": null` when no program of the model finds it room;
/// the room with it added comes back too.
pub fn place(app: &App, body: &[u8]) -> Result<Value, Refusal> {
    let model = synth(app)?;
    let b: PlaceBody = wire::parse_body(body)?;
    let p = Placing::read(app, &b)?;
    // The piece is placed on synthesis's own grid, whatever the body's
    // resolution: that grid is the one the API's cell limit must bound.
    wire::grid(&p.scene, placer_synth::RESOLUTION)?;
    let options = FurnishOptions::default();
    let mut rng = Rng::new(b.seed.unwrap_or(0));
    let piece = place_piece(
        &p.scene,
        &p.query.category,
        p.query.size,
        model,
        &options,
        &mut rng,
    )
    .map_err(|e| Refusal::bad(e.to_string()))?;
    Ok(match piece {
        Some(piece) => {
            let mut scene = p.scene;
            scene.objects.push(piece);
            let scene = scene_to_json(&scene);
            let added = scene["objects"].as_array().and_then(|o| o.last()).cloned();
            json!({"object": added, "scene": scene})
        }
        None => json!({"object": null}),
    })
}
