//! Rooms from other formats as placer-scene/1 scenes (`docs/import.md`).
//!
//! Three readers, one per format ([`procthor`], [`threedfront`], [`sh3d`]),
//! each turn a house file into [`Room`]s in placer's frame (metres, x east,
//! y north, headings clockwise from north); [`Room::finish`] then cleans the
//! floor, lays the doors against their walls and checks the scene with
//! placer's own parser. A malformed file is an [`ImportError`] naming the
//! file and the field; a room that fails placer's checks is a note and is
//! left out.

use std::path::Path;

use serde::Serialize;

mod budget;
mod error;
mod geometry;
mod json;
pub mod models;
mod outline;
pub mod procthor;
mod procthor_assets;
mod procthor_house;
pub mod sh3d;
mod sh3d_names;
mod sh3d_pieces;
pub mod threedfront;
mod threedfront_house;
mod threedfront_names;
mod threedfront_pieces;

pub(crate) use budget::Budget;
pub use budget::{MAX_MESH_NUMBERS, MAX_PLACEMENT_TESTS, MAX_ROOM_DOORS};
pub use error::ImportError;
pub use geometry::{Span, clean_floor, door_against_wall, door_span};
pub use outline::outline;

/// Largest house file read (a ProcTHOR or 3D-FRONT house JSON), in bytes.
pub const MAX_HOUSE_BYTES: u64 = 64 << 20;
/// Largest database read (`--assets`, `--models`), in bytes.
pub const MAX_DATABASE_BYTES: u64 = 128 << 20;
/// Largest `Home.xml` decompressed from a `.sh3d`, in bytes.
pub const MAX_HOME_XML_BYTES: u64 = 64 << 20;
/// Deepest door footprint, metres (`min(width, this)`), as in real-v1.
pub const DOOR_DEPTH: f64 = 0.9;

/// The source formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Procthor,
    ThreeDFront,
    Sh3d,
}

/// What an import gives: one JSON line per room that passed, and notes
/// (rooms and objects left out, and why).
#[derive(Debug, Default)]
pub struct Import {
    /// `placer-scene/1` objects as JSON text (one line each, fields in the
    /// spec's order), each already checked by `placer_scene`.
    pub scenes: Vec<String>,
    pub notes: Vec<String>,
}

impl Import {
    /// The scenes as JSON lines, each ending in a newline.
    pub fn to_jsonl(&self) -> String {
        let mut out = String::new();
        for s in &self.scenes {
            out.push_str(s);
            out.push('\n');
        }
        out
    }

    /// The scenes as JSON values.
    pub fn values(&self) -> Vec<serde_json::Value> {
        self.scenes
            .iter()
            .map(|s| serde_json::from_str(s).expect("written by serde_json"))
            .collect()
    }

    /// The import, or an error when no room made it.
    fn done(self, origin: &str) -> Result<Import, ImportError> {
        if self.scenes.is_empty() {
            let why = match self.notes.iter().rev().find(|n| n.starts_with("skipped ")) {
                Some(n) => format!(" (last: {n})"),
                None => String::new(),
            };
            return Err(ImportError::file(
                origin,
                format!("no room could be imported{why}"),
            ));
        }
        Ok(self)
    }

    fn add(&mut self, room: Room) {
        let id = room.id.clone();
        let mut notes = std::mem::take(&mut self.notes);
        match room.finish(&mut notes) {
            Ok(scene) => self.scenes.push(scene),
            Err(why) => notes.push(format!("skipped {id}: {why}")),
        }
        self.notes = notes;
    }
}

#[derive(Serialize)]
struct OutObject<'a> {
    category: &'a str,
    size: [f64; 2],
    position: [f64; 2],
    heading: f64,
    orig: &'a str,
}

#[derive(Serialize)]
struct OutScene<'a> {
    format: &'static str,
    id: &'a str,
    room_type: &'a str,
    floor: &'a [[f64; 2]],
    objects: Vec<OutObject<'a>>,
    source: &'a str,
}

/// One object in placer's frame (before validation).
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub category: String,
    /// `[width, depth]`, metres.
    pub size: [f64; 2],
    pub position: [f64; 2],
    /// Degrees clockwise from north.
    pub heading: f64,
    /// The source's own name for it (asset id, model category, name).
    pub orig: String,
}

/// A door before it is laid against a wall: a point in (or near) the wall
/// and the door's width.
#[derive(Clone, Debug, PartialEq)]
pub struct Door {
    pub center: [f64; 2],
    pub width: f64,
    pub orig: String,
    /// How far from the room's outline `center` may be, metres.
    pub reach: f64,
    /// The door's width direction (unit) where the source gives it: only
    /// walls parallel to it can hold the door.
    pub axis: Option<[f64; 2]>,
}

/// One room in placer's frame, as a reader found it.
#[derive(Clone, Debug, Default)]
pub struct Room {
    pub id: String,
    pub room_type: String,
    /// The `source` field of the scene: file and room.
    pub source: String,
    /// The floor outline as the source gives it (any orientation, repeated
    /// vertices allowed).
    pub floor: Vec<[f64; 2]>,
    pub doors: Vec<Door>,
    pub furniture: Vec<Object>,
}

fn round(v: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    let r = (v * s).round() / s;
    if r == 0.0 { 0.0 } else { r }
}

/// Headings in [0, 360), to a thousandth of a degree.
fn norm_heading(h: f64) -> f64 {
    let r = round(h.rem_euclid(360.0), 3);
    if r >= 360.0 { 0.0 } else { r }
}

impl Room {
    /// Adds a door; past [`MAX_ROOM_DOORS`] only one more is kept, enough
    /// for [`Room::finish`] to leave the room out.
    pub fn add_door(&mut self, door: Door) {
        if self.doors.len() <= MAX_ROOM_DOORS {
            self.doors.push(door);
        }
    }

    /// Adds a piece; past the scene limit only one more is kept, enough
    /// for [`Room::finish`] to leave the room out.
    pub fn add_piece(&mut self, piece: Object) {
        if self.furniture.len() <= placer_scene::MAX_OBJECTS {
            self.furniture.push(piece);
        }
    }

    /// The checked `placer-scene/1` object, or why the room cannot be one.
    /// Doors that touch none of the room's walls are noted and left out.
    pub fn finish(self, notes: &mut Vec<String>) -> Result<String, String> {
        if self.doors.len() > MAX_ROOM_DOORS {
            return Err(format!("more than {MAX_ROOM_DOORS} doors"));
        }
        if self.furniture.len() > placer_scene::MAX_OBJECTS {
            return Err(format!(
                "more than {} pieces of furniture, the most a scene holds",
                placer_scene::MAX_OBJECTS
            ));
        }
        let floor = clean_floor(&self.floor)?;
        let mut objects: Vec<Object> = Vec::new();
        let mut spans = Vec::new();
        for d in &self.doors {
            match door_span(&floor, d.center, d.width, d.reach, d.axis) {
                Some(s) => spans.push((s, d.orig.clone())),
                None => notes.push(format!(
                    "{}: skipped door {}: no wall of the room within {} m",
                    self.id, d.orig, d.reach
                )),
            }
        }
        let pieces: Vec<[[f64; 2]; 4]> = self
            .furniture
            .iter()
            .map(|o| geometry::corners(o.position, o.size, o.heading))
            .collect();
        for (span, orig) in geometry::merge_spans(&spans) {
            let depth = geometry::free_depth(&floor, span, &pieces);
            let (position, size, heading) = geometry::footprint(&floor, span, depth);
            objects.push(Object {
                category: "door".into(),
                size,
                position,
                heading,
                orig,
            });
        }
        let mut furniture = self.furniture;
        // Real data has no placement order: biggest first, as real-v1.
        furniture.sort_by(|a, b| (b.size[0] * b.size[1]).total_cmp(&(a.size[0] * a.size[1])));
        objects.extend(furniture);
        let scene = OutScene {
            format: "placer-scene/1",
            id: &self.id,
            room_type: &self.room_type,
            floor: &floor,
            objects: objects
                .iter()
                .map(|o| OutObject {
                    category: &o.category,
                    size: [round(o.size[0], 4), round(o.size[1], 4)],
                    position: [round(o.position[0], 4), round(o.position[1], 4)],
                    heading: norm_heading(o.heading),
                    orig: &o.orig,
                })
                .collect(),
            source: &self.source,
        };
        let value = serde_json::to_value(&scene).map_err(|e| e.to_string())?;
        placer_scene::scene_from_value(value, &self.id).map_err(|e| e.to_string())?;
        serde_json::to_string(&scene).map_err(|e| e.to_string())
    }
}

/// A name fit for a scene id: lowercase letters, digits, `-`, `_` and `.`
/// kept, anything else dropped (`room|4` → `room4`).
pub fn id_part(s: &str) -> String {
    s.chars()
        .filter(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// placer's room type for a source's, by a format's table; a type the
/// table does not name is kept as an id-safe lowercase name.
pub fn room_type(table: &[(&str, &str)], source: &str) -> String {
    table
        .iter()
        .find(|(s, _)| s.eq_ignore_ascii_case(source))
        .map(|&(_, p)| p.to_string())
        .unwrap_or_else(|| id_part(source))
}

/// The scene id of a room: `<file stem>-<room>`.
pub fn scene_id(stem: &str, room: &str) -> String {
    let room = id_part(room);
    format!("{stem}-{room}")
}

/// The file stem scene ids start with.
pub fn file_stem(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    // `train.jsonl.gz` → `train`.
    let stem = stem.strip_suffix(".jsonl").unwrap_or(&stem);
    let stem = id_part(stem);
    let stem = stem.trim_start_matches('.');
    if stem.is_empty() {
        "house".into()
    } else {
        stem.chars().take(100).collect()
    }
}

/// Reads `input` (and the database that goes with its format) and converts
/// every room.
pub fn import_file(
    format: Format,
    input: &Path,
    assets: Option<&Path>,
    models: &[&Path],
) -> Result<Import, ImportError> {
    let origin = input.display().to_string();
    let stem = file_stem(input);
    match format {
        Format::Procthor => {
            let db = match assets {
                Some(p) => Some(procthor::AssetDb::parse(
                    &read_text(p, MAX_DATABASE_BYTES)?,
                    &p.display().to_string(),
                )?),
                None => None,
            };
            let name = input.to_string_lossy().to_ascii_lowercase();
            if name.ends_with(".jsonl") || name.ends_with(".jsonl.gz") {
                let file = std::fs::File::open(input).map_err(placer_scene::io_at(input))?;
                let file = std::io::BufReader::new(file);
                if name.ends_with(".gz") {
                    let gz = std::io::BufReader::new(flate2::bufread::MultiGzDecoder::new(file));
                    procthor::import_lines(gz, &origin, &stem, db.as_ref())
                } else {
                    procthor::import_lines(file, &origin, &stem, db.as_ref())
                }
            } else {
                procthor::import(
                    &read_text(input, MAX_HOUSE_BYTES)?,
                    &origin,
                    &stem,
                    db.as_ref(),
                )
            }
        }
        Format::ThreeDFront => {
            let mut db: Option<threedfront::ModelDb> = None;
            for p in models {
                let text = read_text(p, MAX_DATABASE_BYTES)?;
                db.get_or_insert_default()
                    .merge(&text, &p.display().to_string())?;
            }
            threedfront::import(
                &read_text(input, MAX_HOUSE_BYTES)?,
                &origin,
                &stem,
                db.as_ref(),
            )
        }
        Format::Sh3d => {
            let xml = sh3d::read_home_xml(input)?;
            sh3d::import(&xml, &origin, &stem)
        }
    }
}

/// A UTF-8 file of at most `limit` bytes.
pub fn read_text(path: &Path, limit: u64) -> Result<String, ImportError> {
    let bytes = placer_scene::read_limited(path, limit)?;
    String::from_utf8(bytes).map_err(|e| ImportError::File {
        origin: path.display().to_string(),
        message: format!("not UTF-8 text ({})", e.utf8_error()),
    })
}
