//! JSON reading and writing of the spec formats. Parsing goes through
//! `serde_path_to_error` so a wrong type names its field
//! (`objects[2].size[0]`), then a validation pass checks what types cannot:
//! finite numbers, positive sizes, a simple floor.

use std::path::Path;

use serde::Deserialize;
use serde::de::DeserializeOwned;

use crate::categories::{Category, CategoryTable};
use crate::error::SceneError;
use crate::geometry::Polygon;
use crate::limits::{MAX_COORDINATE, MAX_FLOOR_VERTICES, MAX_HEADING, MAX_OBJECTS, MAX_SIZE};
use crate::scene::{Pair, Placement, Query, Scene, SceneObject};

#[derive(Deserialize)]
struct RawScene {
    format: Option<String>,
    #[serde(default)]
    id: Option<String>,
    #[serde(default)]
    room_type: Option<String>,
    floor: Vec<[f64; 2]>,
    objects: Vec<RawObject>,
}

#[derive(Deserialize)]
struct RawObject {
    category: String,
    size: [f64; 2],
    position: [f64; 2],
    heading: f64,
    #[serde(default)]
    holds_humans: Option<bool>,
}

#[derive(Deserialize)]
struct RawQuery {
    category: String,
    size: [f64; 2],
    #[serde(default)]
    holds_humans: Option<bool>,
}

#[derive(Deserialize)]
struct RawPlacement {
    position: [f64; 2],
    heading: f64,
}

#[derive(Deserialize)]
struct RawPair {
    format: Option<String>,
    id: String,
    scene: RawScene,
    query: RawQuery,
    original: RawPlacement,
    resolution: f64,
    mask: String,
}

#[derive(Deserialize)]
struct RawCategories {
    format: Option<String>,
    categories: Vec<Category>,
}

fn from_json<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, SceneError> {
    // Editors on some systems start UTF-8 files with a byte-order mark.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let de = &mut serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let message = if path == "." || path.is_empty() {
            inner.to_string()
        } else {
            format!("{path}: {inner}")
        };
        SceneError::Json {
            origin: origin.to_string(),
            message,
        }
    })?;
    // Anything after the first value is malformed input too.
    de.end().map_err(|e| SceneError::Json {
        origin: origin.to_string(),
        message: format!("trailing characters after the JSON value: {e}"),
    })?;
    Ok(value)
}

fn check_format(found: &Option<String>, expected: &str, origin: &str) -> Result<(), SceneError> {
    match found {
        Some(f) if f != expected => Err(SceneError::invalid(
            origin,
            "format",
            format!("expected '{expected}', got '{f}'"),
        )),
        _ => Ok(()),
    }
}

fn finite(origin: &str, field: &str, values: &[f64]) -> Result<(), SceneError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(SceneError::invalid(
            origin,
            field,
            format!("not a finite number: {v}"),
        )),
        None => Ok(()),
    }
}

/// Finite, and within `limit` in magnitude.
fn bounded(origin: &str, field: &str, values: &[f64], limit: f64) -> Result<(), SceneError> {
    finite(origin, field, values)?;
    match values.iter().find(|v| v.abs() > limit) {
        Some(v) => Err(SceneError::invalid(
            origin,
            field,
            format!("{v:e} is beyond the limit of ±{limit}"),
        )),
        None => Ok(()),
    }
}

pub(crate) fn positive_size(origin: &str, field: &str, size: [f64; 2]) -> Result<(), SceneError> {
    finite(origin, field, &size)?;
    if size[0] <= 0.0 || size[1] <= 0.0 {
        return Err(SceneError::invalid(
            origin,
            field,
            format!("sizes must be positive, got [{}, {}]", size[0], size[1]),
        ));
    }
    if size[0] > MAX_SIZE || size[1] > MAX_SIZE {
        return Err(SceneError::invalid(
            origin,
            field,
            format!(
                "[{}, {}] is larger than the limit of {MAX_SIZE} m",
                size[0], size[1]
            ),
        ));
    }
    Ok(())
}

/// At most `limit` items in `field`.
fn at_most(origin: &str, field: &str, n: usize, limit: usize) -> Result<(), SceneError> {
    if n > limit {
        return Err(SceneError::invalid(
            origin,
            field,
            format!("{n} entries, more than the limit of {limit}"),
        ));
    }
    Ok(())
}

fn scene_from_raw(raw: RawScene, origin: &str, prefix: &str) -> Result<Scene, SceneError> {
    check_format(&raw.format, "placer-scene/1", origin)?;
    at_most(
        origin,
        &format!("{prefix}floor"),
        raw.floor.len(),
        MAX_FLOOR_VERTICES,
    )?;
    at_most(
        origin,
        &format!("{prefix}objects"),
        raw.objects.len(),
        MAX_OBJECTS,
    )?;
    for (i, v) in raw.floor.iter().enumerate() {
        bounded(origin, &format!("{prefix}floor[{i}]"), v, MAX_COORDINATE)?;
    }
    let floor = Polygon::new(raw.floor)
        .map_err(|p| SceneError::invalid(origin, format!("{prefix}floor"), p.to_string()))?;
    let mut objects = Vec::with_capacity(raw.objects.len());
    for (i, o) in raw.objects.into_iter().enumerate() {
        let field = |f: &str| format!("{prefix}objects[{i}].{f}");
        positive_size(origin, &field("size"), o.size)?;
        bounded(origin, &field("position"), &o.position, MAX_COORDINATE)?;
        bounded(origin, &field("heading"), &[o.heading], MAX_HEADING)?;
        if o.category.is_empty() {
            return Err(SceneError::invalid(
                origin,
                field("category"),
                "empty category",
            ));
        }
        objects.push(SceneObject {
            category: o.category,
            size: o.size,
            position: o.position,
            heading: o.heading,
            holds_humans: o.holds_humans,
        });
    }
    Ok(Scene::new(
        raw.id.unwrap_or_else(|| "scene".to_string()),
        raw.room_type.unwrap_or_else(|| "unknown".to_string()),
        floor,
        objects,
    ))
}

/// Parses and validates a scene; `origin` names the source in errors.
pub fn parse_scene(text: &str, origin: &str) -> Result<Scene, SceneError> {
    scene_from_raw(from_json(text, origin)?, origin, "")
}

/// Parses a scene from an already-parsed JSON value (e.g. a pair's `scene`).
pub fn scene_from_value(value: serde_json::Value, origin: &str) -> Result<Scene, SceneError> {
    let raw: RawScene = serde_path_to_error::deserialize(value).map_err(|e| SceneError::Json {
        origin: origin.to_string(),
        message: format!("{}: {}", e.path(), e.inner()),
    })?;
    scene_from_raw(raw, origin, "")
}

fn read_text(path: &Path) -> Result<String, SceneError> {
    Ok(crate::files::read_document(path)?)
}

pub fn read_scene(path: &Path) -> Result<Scene, SceneError> {
    parse_scene(&read_text(path)?, &path.display().to_string())
}

/// Parses a pair; `dir` is where its mask file is looked for.
pub fn parse_pair(text: &str, origin: &str, dir: &Path) -> Result<Pair, SceneError> {
    let raw: RawPair = from_json(text, origin)?;
    check_format(&raw.format, "placer-pair/1", origin)?;
    let scene = scene_from_raw(raw.scene, origin, "scene.")?;
    positive_size(origin, "query.size", raw.query.size)?;
    bounded(
        origin,
        "original.position",
        &raw.original.position,
        MAX_COORDINATE,
    )?;
    bounded(
        origin,
        "original.heading",
        &[raw.original.heading],
        MAX_HEADING,
    )?;
    if raw.query.category == "door" {
        return Err(SceneError::invalid(
            origin,
            "query.category",
            "doors are architecture, never the object to place",
        ));
    }
    if !(raw.resolution.is_finite() && raw.resolution > 0.0) {
        return Err(SceneError::invalid(
            origin,
            "resolution",
            format!("must be positive, got {}", raw.resolution),
        ));
    }
    Ok(Pair {
        id: raw.id,
        scene,
        query: Query {
            category: raw.query.category,
            size: raw.query.size,
            holds_humans: raw.query.holds_humans,
        },
        original: Placement {
            position: raw.original.position,
            heading: raw.original.heading,
        },
        resolution: raw.resolution,
        mask: dir.join(raw.mask),
    })
}

pub fn read_pair(path: &Path) -> Result<Pair, SceneError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    parse_pair(&read_text(path)?, &path.display().to_string(), dir)
}

/// A category table; one that states no `tucks_under` anywhere takes the
/// embedded table's relation (see [`CategoryTable::with_tucks_from`]).
pub fn parse_categories(text: &str, origin: &str) -> Result<CategoryTable, SceneError> {
    Ok(parse_table(text, origin)?.with_tucks_from(&CategoryTable::embedded()))
}

fn parse_table(text: &str, origin: &str) -> Result<CategoryTable, SceneError> {
    let raw: RawCategories = from_json(text, origin)?;
    check_format(&raw.format, "placer-categories/1", origin)?;
    for (i, c) in raw.categories.iter().enumerate() {
        positive_size(origin, &format!("categories[{i}].mean_size"), c.mean_size)?;
        for (under, &depth) in c.tucks_under.iter().flatten() {
            if !(0.0..=MAX_SIZE).contains(&depth) {
                return Err(SceneError::invalid(
                    origin,
                    format!("categories[{i}].tucks_under.{under}"),
                    format!("must be a depth from 0 to {MAX_SIZE} m, got {depth}"),
                ));
            }
        }
    }
    Ok(CategoryTable::new(raw.categories))
}

const EMBEDDED_CATEGORIES: &str = include_str!("../../../data/default/categories.json");

impl CategoryTable {
    /// world-v1's table plus the tucking relation, compiled into the binary.
    pub fn embedded() -> CategoryTable {
        // Parsed once: every other table that states no tucking reads it.
        static TABLE: std::sync::OnceLock<CategoryTable> = std::sync::OnceLock::new();
        TABLE
            .get_or_init(|| {
                parse_table(EMBEDDED_CATEGORIES, "embedded categories.json")
                    .expect("the embedded category table is valid JSON checked by a test")
            })
            .clone()
    }
}

pub fn read_categories(path: &Path) -> Result<CategoryTable, SceneError> {
    parse_categories(&read_text(path)?, &path.display().to_string())
}

/// Writes a scene back in `placer-scene/1` (walls are derived, not stored).
pub fn scene_to_json(scene: &Scene) -> serde_json::Value {
    let objects: Vec<serde_json::Value> = scene
        .objects
        .iter()
        .map(|o| {
            let mut v = serde_json::json!({
                "category": o.category, "size": o.size, "position": o.position, "heading": o.heading,
            });
            if let Some(h) = o.holds_humans {
                v["holds_humans"] = serde_json::Value::Bool(h);
            }
            v
        })
        .collect();
    serde_json::json!({
        "format": "placer-scene/1",
        "id": scene.id,
        "room_type": scene.room_type,
        "floor": scene.floor().vertices(),
        "objects": objects,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROOM: &str = r#"{"format": "placer-scene/1", "id": "t", "room_type": "bedroom",
        "floor": [[0,0],[4,0],[4,3],[0,3]], "extra": {"ignored": true},
        "objects": [{"category": "door", "size": [0.9, 0.9], "position": [0.6, 0.45], "heading": 0, "orig": "x"}]}"#;

    #[test]
    fn parses_with_unknown_fields_and_derives_walls() {
        let s = parse_scene(ROOM, "room.json").unwrap();
        assert_eq!(s.walls().len(), 4);
        // Wall 0 is the south edge; its inward normal points north.
        assert_eq!(s.walls()[0].orientation(), 0);
        assert_eq!(s.walls()[1].orientation(), 3);
        assert_eq!(s.walls()[2].orientation(), 2);
        assert_eq!(s.walls()[3].orientation(), 1);
        let round = parse_scene(&scene_to_json(&s).to_string(), "again").unwrap();
        assert_eq!(round, s);
    }

    #[test]
    fn tucking_is_stated_or_inherited_and_checked() {
        let table = |tucks: &str| {
            format!(
                r#"{{"format": "placer-categories/1", "categories": [
                {{"name": "chair", "holds_humans": true, "mean_size": [0.5, 0.5]{tucks}}},
                {{"name": "desk", "holds_humans": false, "mean_size": [1.2, 0.6]}}]}}"#
            )
        };
        // States nothing: the embedded relation for the names it shares.
        let inherited = parse_categories(&table(""), "c.json").unwrap();
        let embedded = CategoryTable::embedded().tuck_depth("chair", "desk");
        assert!(embedded.is_some());
        assert_eq!(inherited.tuck_depth("chair", "desk"), embedded);
        // States its own: exactly that, and nothing for the others.
        let own = parse_categories(&table(r#", "tucks_under": {"desk": 0.1}"#), "c.json").unwrap();
        assert_eq!(own.tuck_depth("chair", "desk"), Some(0.1));
        assert_eq!(own.tuck_depth("desk", "chair"), None);
        let e = parse_categories(&table(r#", "tucks_under": {"desk": -1}"#), "c.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("categories[0].tucks_under.desk"), "{e}");
    }

    #[test]
    fn errors_name_the_field() {
        let bad_type = ROOM.replace("[0.9, 0.9]", "[0.9, \"wide\"]");
        let e = parse_scene(&bad_type, "room.json").unwrap_err().to_string();
        assert!(
            e.contains("room.json") && e.contains("objects[0].size"),
            "{e}"
        );
        let negative = ROOM.replace("[0.9, 0.9]", "[0.9, -1]");
        let e = parse_scene(&negative, "room.json").unwrap_err().to_string();
        assert!(
            e.contains("objects[0].size") && e.contains("positive"),
            "{e}"
        );
        let missing = ROOM.replace("\"heading\": 0,", "");
        let e = parse_scene(&missing, "room.json").unwrap_err().to_string();
        assert!(e.contains("heading"), "{e}");
        let nan = ROOM.replace("0.45]", "NaN]");
        assert!(parse_scene(&nan, "room.json").is_err());
        let inf = ROOM.replace("0.45]", "1e999]");
        assert!(parse_scene(&inf, "room.json").is_err());
        let bowtie = ROOM.replace("[[0,0],[4,0],[4,3],[0,3]]", "[[0,0],[4,3],[4,0],[0,3]]");
        let e = parse_scene(&bowtie, "room.json").unwrap_err().to_string();
        assert!(e.contains("floor") && e.contains("not simple"), "{e}");
        assert!(parse_scene(&format!("{ROOM} }}"), "room.json").is_err());
        let wrong = ROOM.replace("placer-scene/1", "placer-scene/9");
        assert!(
            parse_scene(&wrong, "room.json")
                .unwrap_err()
                .to_string()
                .contains("format")
        );
    }

    #[test]
    fn sizes_and_counts_beyond_the_limits_are_refused_by_name() {
        let cases = [
            (ROOM.replace("[0.9, 0.9]", "[0.5, 1e6]"), "objects[0].size"),
            (ROOM.replace("[0.9, 0.9]", "[1e39, 1]"), "objects[0].size"),
            (ROOM.replace("0.45]", "1e30]"), "objects[0].position"),
            (
                ROOM.replace("\"heading\": 0,", "\"heading\": 2e40,"),
                "objects[0].heading",
            ),
            (ROOM.replace("[[0,0],[4,0]", "[[0,0],[4e155,0]"), "floor[1]"),
        ];
        for (text, field) in cases {
            let e = parse_scene(&text, "room.json").unwrap_err().to_string();
            assert!(e.contains(field) && e.contains("limit"), "{field}: {e}");
        }
        let circle: Vec<String> = (0..MAX_FLOOR_VERTICES + 1)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / (MAX_FLOOR_VERTICES + 1) as f64;
                format!("[{},{}]", 5.0 + 4.0 * a.cos(), 5.0 + 4.0 * a.sin())
            })
            .collect();
        let big = ROOM.replace(
            "[[0,0],[4,0],[4,3],[0,3]]",
            &format!("[{}]", circle.join(",")),
        );
        let e = parse_scene(&big, "room.json").unwrap_err().to_string();
        assert!(e.contains("floor") && e.contains("limit of 256"), "{e}");
        let chair =
            r#"{"category": "chair", "size": [0.1, 0.1], "position": [1, 1], "heading": 0}"#;
        let many = format!(
            r#"{{"floor": [[0,0],[4,0],[4,3],[0,3]], "objects": [{}]}}"#,
            vec![chair; MAX_OBJECTS + 1].join(",")
        );
        let e = parse_scene(&many, "room.json").unwrap_err().to_string();
        assert!(e.contains("objects") && e.contains("limit"), "{e}");
    }

    #[test]
    fn a_leading_byte_order_mark_is_accepted() {
        let with_bom = format!("\u{feff}{ROOM}");
        assert_eq!(
            parse_scene(&with_bom, "room.json").unwrap().objects.len(),
            parse_scene(ROOM, "room.json").unwrap().objects.len()
        );
    }
}
