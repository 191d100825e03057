//! `placer export`: scenes as one binary glTF 2.0 file (`.glb`), built with
//! the `gltf` crate's document model and GLB container.
//!
//! Every room is a top-level node named by its scene id, laid out side by
//! side along +X in one glTF scene (the first room keeps its own
//! coordinates). Under it: a node per object (`objN category`: a box of the
//! piece's footprint and its category's height, `heights.rs`; a door is a
//! flat marker of its swing clearance and an opening in its wall), the
//! floor (ear-clipped, `triangulate.rs`), a thin box per wall with the doors
//! cut out (`walls.rs`), and optionally a mask as coloured floor tiles, one
//! node per orientation (`tiles.rs`). Metres, Y up, north -Z (`frame.rs`);
//! `docs/export.md` is the user's account.

mod document;
pub mod frame;
pub mod heights;
mod mesh;
mod room;
pub mod tiles;
mod triangulate;
mod walls;

use gltf::json;
use placer_dsl::Mask;
use placer_scene::{Grid, Scene, SceneError};
use thiserror::Error;

pub use room::DOOR_MARKER_UP;

/// Gap between rooms laid side by side, metres (beyond their walls).
pub const ROOM_GAP: f64 = 1.0;

#[derive(Debug, Error)]
pub enum ExportError {
    #[error("no scenes to export")]
    NoScenes,
    #[error("a mask belongs to one scene, and the input holds {0}; export that scene alone")]
    MaskForSeveralScenes(usize),
    #[error(
        "shape [4, {got_h}, {got_w}] does not match scene {id}'s grid [4, {h}, {w}] at resolution {resolution} m"
    )]
    MaskShape {
        id: String,
        got_h: usize,
        got_w: usize,
        h: usize,
        w: usize,
        resolution: f64,
    },
    #[error("{0} allowed cells over 4 orientations, more than the {max} tiles an export draws", max = tiles::MAX_TILES)]
    TooManyTiles(usize),
    #[error("the file would be {0} bytes, over glTF's 4 GiB limit of a .glb")]
    TooLarge(usize),
    #[error(transparent)]
    Grid(#[from] SceneError),
    #[error("glTF: {0}")]
    Gltf(String),
}

/// A mask and the grid of its scene, checked to fit each other.
pub struct MaskTiles<'a> {
    mask: &'a Mask,
    grid: Grid,
}

impl<'a> MaskTiles<'a> {
    /// The grid of `scene` at `resolution` (as `placer exec` and `suggest`
    /// build it), refusing a mask of another shape or too many cells.
    pub fn new(
        scene: &Scene,
        mask: &'a Mask,
        resolution: f64,
    ) -> Result<MaskTiles<'a>, ExportError> {
        let grid = Grid::for_floor(scene.floor(), resolution)?;
        if (mask.width(), mask.height()) != (grid.width, grid.height) {
            return Err(ExportError::MaskShape {
                id: scene.id.clone(),
                got_h: mask.height(),
                got_w: mask.width(),
                h: grid.height,
                w: grid.width,
                resolution,
            });
        }
        if mask.count() > tiles::MAX_TILES {
            return Err(ExportError::TooManyTiles(mask.count()));
        }
        Ok(MaskTiles { mask, grid })
    }
}

/// The `.glb` bytes, and notes (doors that open no wall).
#[derive(Debug)]
pub struct Exported {
    pub glb: Vec<u8>,
    pub notes: Vec<String>,
}

/// The X offset of every room: the first at 0, each next one `ROOM_GAP`
/// beyond the walls of the one before.
pub fn room_offsets(scenes: &[Scene]) -> Vec<f64> {
    let outside = heights::WALL_THICKNESS;
    let mut offsets = Vec::with_capacity(scenes.len());
    let mut cursor = None;
    for s in scenes {
        let (xmin, _, xmax, _) = s.floor().bounds();
        let offset = cursor.map_or(0.0, |c: f64| c - (xmin - outside));
        offsets.push(offset);
        cursor = Some(xmax + outside + offset + ROOM_GAP);
    }
    offsets
}

/// Exports `scenes` (with `mask` drawn in the one scene it belongs to).
pub fn export_glb(scenes: &[Scene], mask: Option<&MaskTiles>) -> Result<Exported, ExportError> {
    if scenes.is_empty() {
        return Err(ExportError::NoScenes);
    }
    if mask.is_some() && scenes.len() != 1 {
        return Err(ExportError::MaskForSeveralScenes(scenes.len()));
    }
    let mut doc = document::Document::new();
    let mut top = Vec::with_capacity(scenes.len());
    let mut notes = Vec::new();
    for (scene, offset) in scenes.iter().zip(room_offsets(scenes)) {
        let tiles = mask.map(|m| (m.mask, &m.grid));
        let (children, room_notes) = room::room_children(&mut doc, scene, tiles);
        notes.extend(room_notes);
        let info = serde_json::json!({"id": scene.id, "room_type": scene.room_type});
        top.push(doc.node(json::Node {
            name: Some(scene.id.clone()),
            children: Some(children),
            translation: (offset != 0.0).then_some([offset as f32, 0.0, 0.0]),
            extras: serde_json::value::to_raw_value(&info).ok(),
            ..json::Node::default()
        }));
    }
    let name = match scenes {
        [one] => one.id.clone(),
        _ => format!("{} rooms", scenes.len()),
    };
    Ok(Exported {
        glb: doc.finish(&name, top)?,
        notes,
    })
}
