//! The JSON of the API (`docs/serve.md`): request bodies, and masks, grids
//! and programs as the page and other clients read them.

use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use placer_dsl::{Mask, Program, Reference};
use placer_scene::{Grid, Scene, scene_from_value};
use serde::Deserialize;
use serde_json::{Value, json};

use crate::api::Refusal;

/// The most cells one mask of the API may have per orientation: a grid
/// past it is refused before anything is allocated for it.
pub const MAX_API_CELLS: usize = 1 << 20;

/// A scene, the object to place in it and the grid: what every placement
/// endpoint reads.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaceBody {
    pub scene: Value,
    pub object: String,
    #[serde(default)]
    pub size: Option<Vec<f64>>,
    #[serde(default)]
    pub resolution: Option<f64>,
    /// `/api/suggest`: seeds the example placements.
    #[serde(default)]
    pub seed: Option<u64>,
    /// `/api/exec`: the program text.
    #[serde(default)]
    pub program: Option<String>,
    /// `/api/annotations` and `/api/fit`: the drawn mask.
    #[serde(default)]
    pub mask: Option<MaskBody>,
    /// `/api/annotations`: the pair's id (its file names).
    #[serde(default)]
    pub id: Option<String>,
    /// `/api/annotations`: one placement of the object (`original` of
    /// placer-pair/1); default: the first annotated cell.
    #[serde(default)]
    pub original: Option<PlacementBody>,
    /// `/api/fit`: `paper` (default) or `v2`.
    #[serde(default)]
    pub grammar: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaskBody {
    pub shape: [usize; 3],
    /// `4 * H * W` bytes, C order, 0 or 1.
    pub base64: String,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct PlacementBody {
    pub position: [f64; 2],
    pub heading: f64,
}

/// `/api/next`: the room to furnish further.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NextBody {
    pub scene: Value,
    #[serde(default)]
    pub room_type: Option<String>,
    #[serde(default)]
    pub seed: u64,
    /// Categories not to draw (they found no room).
    #[serde(default)]
    pub set_aside: Vec<String>,
}

/// The body as `T`, or a 400 naming what is wrong with it.
pub fn parse_body<'a, T: Deserialize<'a>>(body: &'a [u8]) -> Result<T, Refusal> {
    serde_json::from_slice(body).map_err(|e| Refusal::bad(format!("request body: {e}")))
}

pub fn scene(value: Value) -> Result<Scene, Refusal> {
    scene_from_value(value, "scene").map_err(|e| Refusal::bad(e.to_string()))
}

/// The grid of `scene` at `resolution`, refused past [`MAX_API_CELLS`].
pub fn grid(scene: &Scene, resolution: f64) -> Result<Grid, Refusal> {
    let g = Grid::for_floor(scene.floor(), resolution).map_err(|e| Refusal::bad(e.to_string()))?;
    if g.width * g.height > MAX_API_CELLS {
        return Err(Refusal::bad(format!(
            "resolution {resolution}: the floor's grid is {} x {} cells, over the {MAX_API_CELLS} the API serves; use a coarser resolution",
            g.width, g.height
        )));
    }
    Ok(g)
}

pub fn grid_json(g: &Grid) -> Value {
    json!({"xmin": g.xmin, "ymin": g.ymin, "resolution": g.resolution, "width": g.width, "height": g.height})
}

pub fn mask_json(mask: &Mask) -> Value {
    json!({"shape": [4, mask.height(), mask.width()], "base64": STANDARD.encode(mask.to_bytes())})
}

/// The mask of a body, which must have the shape of `grid`.
pub fn mask(body: &MaskBody, grid: &Grid) -> Result<Mask, Refusal> {
    let expected = [4, grid.height, grid.width];
    if body.shape != expected {
        return Err(Refusal::bad(format!(
            "mask.shape: {:?}, but the scene's grid needs {expected:?}",
            body.shape
        )));
    }
    let bytes = STANDARD
        .decode(body.base64.as_bytes())
        .map_err(|e| Refusal::bad(format!("mask.base64: {e}")))?;
    if bytes.len() != 4 * grid.width * grid.height {
        return Err(Refusal::bad(format!(
            "mask.base64: {} bytes, the shape {expected:?} needs {}",
            bytes.len(),
            4 * grid.width * grid.height
        )));
    }
    if let Some(b) = bytes.iter().find(|&&b| b > 1) {
        return Err(Refusal::bad(format!(
            "mask.base64: cells are 0 or 1, found {b}"
        )));
    }
    Ok(Mask::from_bytes(grid.width, grid.height, &bytes))
}

/// The program's leaves in printed order, each with what it references, so
/// a page can light up the object or wall a leaf names.
pub fn leaves_json(program: &Program) -> Value {
    let leaves: Vec<Value> = program
        .leaves()
        .iter()
        .map(|c| {
            let (kind, index) = match c.reference {
                Reference::Wall(i) => ("wall", i),
                Reference::Object(i) => ("object", i),
            };
            json!({"text": c.to_string(), "constraint": c.kind.name(), "reference": {"kind": kind, "index": index}})
        })
        .collect();
    Value::Array(leaves)
}
