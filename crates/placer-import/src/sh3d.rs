//! Sweet Home 3D `.sh3d` files: a zip whose `Home.xml` entry holds the plan.
//!
//! Frame: SH3D's plan is in centimetres with y pointing down (south); a
//! point (x, y) becomes placer's (x / 100, -y / 100). A piece's `angle` is
//! in radians, clockwise on the plan, and at angle 0 its front faces the
//! bottom of the plan (south): heading = 180° + angle in degrees.

use std::io::Read;
use std::path::Path;

use placer_scene::point_in_polygon;

use crate::{
    Door, Import, ImportError, MAX_HOME_XML_BYTES, Object, Room, clean_floor, id_part, scene_id,
};

/// Keyword rules on a piece's name and catalog id (lowercase words, camel
/// case split): the first rule with every one of its words present wins.
/// `bed` becomes `double_bed` from 1.3 m wide, else `single_bed`.
pub const KEYWORDS: &[(&str, &str)] = &[
    ("lamp", ""),
    ("light", ""),
    ("chandelier", ""),
    ("rug", ""),
    ("carpet", ""),
    ("painting", ""),
    ("picture", ""),
    ("poster", ""),
    ("curtain", ""),
    ("blind", ""),
    ("nightstand", "nightstand"),
    ("bedside", "nightstand"),
    ("night table", "nightstand"),
    ("sofa bed", "multi_seat_sofa"),
    ("bunk", "single_bed"),
    ("bed", "bed"),
    ("wardrobe", "wardrobe"),
    ("closet", "wardrobe"),
    ("armoire", "wardrobe"),
    ("dressing table", "dressing_table"),
    ("vanity", "dressing_table"),
    ("desk", "desk"),
    ("armchair", "armchair"),
    ("lounge chair", "lounge_chair"),
    ("deck chair", "lounge_chair"),
    ("recliner", "lounge_chair"),
    ("dining chair", "dining_chair"),
    ("stool", "stool"),
    ("chair", "chair"),
    ("corner sofa", "l_shaped_sofa"),
    ("l shaped", "l_shaped_sofa"),
    ("loveseat", "loveseat_sofa"),
    ("sofa", "multi_seat_sofa"),
    ("couch", "multi_seat_sofa"),
    ("coffee table", "coffee_table"),
    ("side table", "corner_side_table"),
    ("end table", "corner_side_table"),
    ("console", "console_table"),
    ("table", "dining_table"),
    ("bookcase", "bookshelf"),
    ("bookshelf", "bookshelf"),
    ("shelves", "bookshelf"),
    ("shelf", "bookshelf"),
    ("tv", "tv_stand"),
    ("television", "tv_stand"),
    ("wine", "wine_cabinet"),
    ("dresser", "cabinet"),
    ("cabinet", "cabinet"),
    ("cupboard", "cabinet"),
    ("chest", "cabinet"),
    ("drawers", "cabinet"),
    ("sideboard", "cabinet"),
    ("buffet", "cabinet"),
];

/// Room name keywords → placer room type; a name with none of them becomes
/// its lowercase words joined by `_` (`Kitchen` → `kitchen`), no name `room`.
pub const ROOM_NAMES: &[(&str, &str)] = &[
    ("bedroom", "bedroom"),
    ("bed", "bedroom"),
    ("living", "livingroom"),
    ("lounge", "livingroom"),
    ("dining", "diningroom"),
    ("library", "library"),
    ("study", "library"),
];

/// Pieces standing higher than this (their `elevation`) hang on a wall or
/// a ceiling and are left out, metres.
pub const ELEVATED_ABOVE: f64 = 0.5;
/// How far a door's centre may be from the room's outline, metres (the
/// door stands in the wall; the room's outline follows the wall's side).
pub const DOOR_REACH: f64 = 0.5;

/// Lowercase words of a name: non-letters split, and camel case and
/// letter–digit changes too (`eTeks#doubleBed140` → ` e teks double bed 140 `),
/// padded with spaces for whole-word matching.
pub fn words(s: &str) -> String {
    let mut out = String::from(" ");
    let mut prev: Option<char> = None;
    for c in s.chars() {
        if !c.is_alphanumeric() {
            if !out.ends_with(' ') {
                out.push(' ');
            }
            prev = None;
            continue;
        }
        if let Some(p) = prev {
            let split = (p.is_lowercase() && c.is_uppercase())
                || (p.is_alphabetic() && c.is_ascii_digit())
                || (p.is_ascii_digit() && c.is_alphabetic());
            if split && !out.ends_with(' ') {
                out.push(' ');
            }
        }
        out.extend(c.to_lowercase());
        prev = Some(c);
    }
    if !out.ends_with(' ') {
        out.push(' ');
    }
    out
}

fn has(words: &str, phrase: &str) -> bool {
    words.contains(&format!(" {phrase} "))
}

/// The category of a piece from its name and catalog id and width (m):
/// `None` when it is left out, `other` when no keyword matches.
pub fn category(name: &str, catalog_id: &str, width: f64) -> Option<String> {
    let w = words(&format!("{name} {catalog_id}"));
    for &(kw, cat) in KEYWORDS {
        if has(&w, kw) {
            return match cat {
                "" => None,
                "bed" => Some(
                    if width >= 1.3 {
                        "double_bed"
                    } else {
                        "single_bed"
                    }
                    .into(),
                ),
                c => Some(c.into()),
            };
        }
    }
    Some("other".into())
}

pub fn room_type(name: &str) -> String {
    let w = words(name);
    for &(kw, t) in ROOM_NAMES {
        if has(&w, kw) {
            return t.into();
        }
    }
    let joined = w.split_whitespace().collect::<Vec<_>>().join("_");
    if joined.is_empty() {
        "room".into()
    } else {
        id_part(&joined)
    }
}

/// Reads `Home.xml` out of a `.sh3d`, at most [`MAX_HOME_XML_BYTES`]
/// decompressed (a zip bomb stops there).
pub fn read_home_xml(path: &Path) -> Result<String, ImportError> {
    let origin = path.display().to_string();
    let file = std::fs::File::open(path).map_err(placer_scene::io_at(path))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| ImportError::file(&origin, format!("not a .sh3d (zip) file: {e}")))?;
    let entry = zip.by_name("Home.xml").map_err(|e| match e {
        zip::result::ZipError::FileNotFound => ImportError::file(
            &origin,
            "no Home.xml entry (saved by Sweet Home 3D before 5.3? save it again with a newer version)",
        ),
        e => ImportError::file(&origin, format!("Home.xml: {e}")),
    })?;
    let mut bytes = Vec::new();
    entry
        .take(MAX_HOME_XML_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| ImportError::file(&origin, format!("Home.xml: {e}")))?;
    if bytes.len() as u64 > MAX_HOME_XML_BYTES {
        return Err(ImportError::file(
            &origin,
            format!(
                "Home.xml: larger than the limit of {} MiB decompressed",
                MAX_HOME_XML_BYTES >> 20
            ),
        ));
    }
    String::from_utf8(bytes)
        .map_err(|e| ImportError::file(&origin, format!("Home.xml: not UTF-8 ({e})")))
}

struct Xml {
    origin: String,
}

impl Xml {
    fn err(&self, _node: roxmltree::Node, field: String, message: String) -> ImportError {
        ImportError::field(&self.origin, field, message)
    }

    fn num(&self, node: roxmltree::Node, what: &str, attr: &str) -> Result<f64, ImportError> {
        let field = format!("{what}.{attr}");
        match node.attribute(attr) {
            None => Err(self.err(node, field, "missing".into())),
            Some(s) => match s.trim().parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(self.err(node, field, format!("expected a number, got \"{s}\""))),
            },
        }
    }

    fn opt_num(
        &self,
        node: roxmltree::Node,
        what: &str,
        attr: &str,
        default: f64,
    ) -> Result<f64, ImportError> {
        if node.attribute(attr).is_some() {
            self.num(node, what, attr)
        } else {
            Ok(default)
        }
    }
}

fn elements<'a, 'i>(
    doc: &'a roxmltree::Document<'i>,
    tag: &'a str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> + 'a {
    doc.descendants()
        .filter(move |n| n.is_element() && n.tag_name().name() == tag)
}

type Floor = Vec<[f64; 2]>;

/// Converts a `Home.xml` (the text); `origin` names the `.sh3d` file.
pub fn import(xml: &str, origin: &str, stem: &str) -> Result<Import, ImportError> {
    let xml_origin = format!("{origin}: Home.xml");
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        nodes_limit: 4_000_000,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(xml, options)
        .map_err(|e| ImportError::file(&xml_origin, format!("not valid XML: {e}")))?;
    let x = Xml {
        origin: xml_origin.clone(),
    };
    if doc.root_element().tag_name().name() != "home" {
        return Err(ImportError::file(
            &xml_origin,
            format!(
                "the root element is <{}>, expected <home>",
                doc.root_element().tag_name().name()
            ),
        ));
    }
    let file = Path::new(origin)
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Each room with its level and its cleaned floor (if it has one).
    let mut rooms: Vec<(Room, Option<String>, Option<Floor>)> = Vec::new();
    for (i, r) in elements(&doc, "room").enumerate() {
        let what = format!("room[{i}]");
        let mut floor = Vec::new();
        for (k, p) in r
            .children()
            .filter(|n| n.is_element() && n.tag_name().name() == "point")
            .enumerate()
        {
            let pw = format!("{what}.point[{k}]");
            floor.push([x.num(p, &pw, "x")? / 100.0, -x.num(p, &pw, "y")? / 100.0]);
        }
        if floor.len() < 3 {
            return Err(x.err(
                r,
                format!("{what}.point"),
                format!("expected at least 3 points, got {}", floor.len()),
            ));
        }
        let name = r.attribute("name").unwrap_or("");
        let part = match r.attribute("id") {
            Some(id) if !id_part(id).is_empty() => id.to_string(),
            _ => format!("room{i}"),
        };
        let clean = clean_floor(&floor).ok();
        rooms.push((
            Room {
                id: scene_id(stem, &part),
                room_type: room_type(name),
                source: format!("{file}, room {i} \"{name}\""),
                floor,
                ..Room::default()
            },
            r.attribute("level").map(str::to_string),
            clean,
        ));
    }
    let mut notes = Vec::new();
    for (tag, is_door_tag) in [("doorOrWindow", true), ("pieceOfFurniture", false)] {
        for (i, p) in elements(&doc, tag).enumerate() {
            let what = format!("{tag}[{i}]");
            let name = p.attribute("name").unwrap_or("");
            let catalog = p.attribute("catalogId").unwrap_or("");
            let (cx, cy) = (
                x.num(p, &what, "x")? / 100.0,
                -x.num(p, &what, "y")? / 100.0,
            );
            let width = x.num(p, &what, "width")? / 100.0;
            let depth = x.num(p, &what, "depth")? / 100.0;
            let angle = x.opt_num(p, &what, "angle", 0.0)?;
            let elevation = x.opt_num(p, &what, "elevation", 0.0)? / 100.0;
            let level = p.attribute("level");
            let label = if name.is_empty() { catalog } else { name };
            let same_level = |l: &Option<String>| l.as_deref() == level;
            if is_door_tag {
                let w = words(&format!("{name} {catalog}"));
                if !has(&w, "door") || has(&w, "window") {
                    continue;
                }
                for (room, l, _) in rooms.iter_mut() {
                    if same_level(l) {
                        room.doors.push(Door {
                            center: [cx, cy],
                            width,
                            orig: label.to_string(),
                            reach: DOOR_REACH.max(depth),
                            axis: Some([angle.cos(), -angle.sin()]),
                        });
                    }
                }
                continue;
            }
            let Some(cat) = category(name, catalog, width) else {
                continue;
            };
            if elevation > ELEVATED_ABOVE {
                continue;
            }
            if !(width > 0.0 && depth > 0.0) {
                notes.push(format!("{origin}: skipped {what} \"{label}\": no size"));
                continue;
            }
            let home = rooms.iter_mut().find(|(_, l, f)| {
                same_level(l) && f.as_ref().is_some_and(|f| point_in_polygon(f, cx, cy))
            });
            let Some((room, _, _)) = home else {
                notes.push(format!(
                    "{origin}: skipped {what} \"{label}\": its centre is in no room"
                ));
                continue;
            };
            room.furniture.push(Object {
                category: cat,
                size: [width, depth],
                position: [cx, cy],
                heading: 180.0 + angle.to_degrees(),
                orig: label.to_string(),
            });
        }
    }
    let mut out = Import {
        scenes: Vec::new(),
        notes,
    };
    for (mut room, _, _) in rooms {
        // A door reaches every room with a wall near it; in the others it
        // is no note, just not theirs.
        if let Ok(floor) = clean_floor(&room.floor) {
            room.doors
                .retain(|d| crate::door_against_wall(&floor, d.center, d.width, d.reach).is_some());
        }
        out.add(room);
    }
    out.done(origin)
}
