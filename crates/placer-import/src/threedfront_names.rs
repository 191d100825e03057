//! 3D-FRONT names: a piece's placer category from its model's category,
//! its own category and title, and the super-categories; room types.

use crate::models::Model;

/// 3D-FUTURE category → placer category (matched ignoring case); any other
/// becomes `other`, except [`SKIPPED`] and doors.
pub const CATEGORIES: &[(&str, &str)] = &[
    ("Double Bed", "double_bed"),
    ("King-size Bed", "double_bed"),
    ("Bed Frame", "double_bed"),
    ("Single bed", "single_bed"),
    ("Kids Bed", "single_bed"),
    ("Bunk Bed", "single_bed"),
    ("Nightstand", "nightstand"),
    ("Wardrobe", "wardrobe"),
    ("Children Cabinet", "cabinet"),
    ("Drawer Chest / Corner cabinet", "cabinet"),
    ("Shoe Cabinet", "cabinet"),
    ("Sideboard / Side Cabinet / Console", "console_table"),
    ("Sideboard / Side Cabinet / Console Table", "console_table"),
    ("Bookcase / jewelry Armoire", "bookshelf"),
    ("Shelf", "bookshelf"),
    ("Wine Cabinet", "wine_cabinet"),
    ("Wine Cooler", "wine_cabinet"),
    ("TV Stand", "tv_stand"),
    ("Desk", "desk"),
    ("Dressing Table", "dressing_table"),
    ("Dining Table", "dining_table"),
    ("Dining Chair", "dining_chair"),
    ("Coffee Table", "coffee_table"),
    ("Tea Table", "coffee_table"),
    ("Corner/Side Table", "corner_side_table"),
    ("Round End Table", "corner_side_table"),
    ("Footstool / Sofastool / Bed End Stool / Stool", "stool"),
    ("Barstool", "stool"),
    ("Dressing Chair", "chair"),
    ("Classic Chinese Chair", "chair"),
    ("Folding chair", "chair"),
    ("Lounge Chair / Cafe Chair / Office Chair", "lounge_chair"),
    ("Lounge Chair / Book-chair / Computer Chair", "chair"),
    ("Couch Bed", "multi_seat_sofa"),
    ("armchair", "armchair"),
    ("Lazy Sofa", "armchair"),
    ("Hanging Chair", "armchair"),
    ("Three-Seat / Multi-seat Sofa", "multi_seat_sofa"),
    ("Three-Seat / Multi-person sofa", "multi_seat_sofa"),
    ("Two-seat Sofa", "loveseat_sofa"),
    ("Loveseat Sofa", "loveseat_sofa"),
    ("Chaise Longue Sofa", "loveseat_sofa"),
    ("L-shaped Sofa", "l_shaped_sofa"),
    ("U-shaped Sofa", "l_shaped_sofa"),
];

/// Categories that are no floor obstacle (lights, windows): left out; so
/// is any name with one of [`SKIPPED_WORDS`] and the super-category
/// `Lighting`.
pub const SKIPPED: &[&str] = &[
    "Pendant Lamp",
    "Ceiling Lamp",
    "Wall Lamp",
    "Floor Lamp",
    "Window",
];
/// Words (of a category or title) that make a piece no floor obstacle.
pub const SKIPPED_WORDS: &[&str] = &[
    "lamp",
    "lamps",
    "light",
    "lights",
    "lighting",
    "chandelier",
    "window",
    "curtain",
];
/// Title qualifiers of pieces that stand on no floor: on other furniture,
/// on a wall, under the ceiling (`plants/plants - on top of others`).
pub const SKIPPED_PHRASES: &[&str] = &["on top of others", "wall-attached", "ceiling-attached"];

/// 3D-FRONT title names (the part after the title's first `/`, without a
/// ` - ` qualifier: `table/coffee table - round` → `coffee table`) →
/// placer category, or a rule of [`SUPER_CATEGORIES`] (`chair`). Titles
/// name the pieces of the files whose furniture carries no `category`.
pub const TITLES: &[(&str, &str)] = &[
    ("king-size bed", "double_bed"),
    ("queen-size bed", "double_bed"),
    ("double bed", "double_bed"),
    ("single bed", "single_bed"),
    ("kids bed", "single_bed"),
    ("bunk bed", "single_bed"),
    ("night table", "nightstand"),
    ("armoire", "wardrobe"),
    ("wardrobe", "wardrobe"),
    ("dresser", "cabinet"),
    ("floor-based storage unit", "cabinet"),
    ("floor-based cabinet", "cabinet"),
    ("hutch&buffet", "console_table"),
    ("console table", "console_table"),
    ("side table", "corner_side_table"),
    ("coffee table", "coffee_table"),
    ("dining table", "dining_table"),
    ("dinning set", "dining_table"),
    ("desk", "desk"),
    ("dressing table", "dressing_table"),
    ("floor-based media unit", "tv_stand"),
    ("decorative shelf", "bookshelf"),
    ("bookcase", "bookshelf"),
    ("armchair", "armchair"),
    ("single seat sofa", "armchair"),
    ("double seat sofa", "loveseat_sofa"),
    ("multi seat sofa", "multi_seat_sofa"),
    ("ottoman", "stool"),
    ("stool", "stool"),
    ("chair", "chair"),
];

/// 3D-FUTURE super-category → placer category, when neither the category
/// nor the title is in [`CATEGORIES`] or [`TITLES`] (a piece's own
/// `category` may be a super-category name too: `Cabinet/Shelf/Desk`).
/// `bed`: `double_bed` from 1.3 m wide, else `single_bed`; `sofa`:
/// `multi_seat_sofa` from 1.75 m wide, else `loveseat_sofa`; `table`:
/// `desk` in a bedroom or library, else `dining_table`; `chair`: `chair`
/// there, else `dining_chair` (world-v1's rooms for each); `""`: left out.
pub const SUPER_CATEGORIES: &[(&str, &str)] = &[
    ("Bed", "bed"),
    ("Sofa", "sofa"),
    ("Table", "table"),
    ("Chair", "chair"),
    ("Pier/Stool", "stool"),
    ("Cabinet/Shelf/Desk", "cabinet"),
    ("Cabinet/Shelf", "cabinet"),
    ("Cabinet", "cabinet"),
    ("Shelf", "bookshelf"),
    ("Lighting", ""),
    ("Others", "other"),
];

/// 3D-FRONT room type → placer room type; any other becomes its lowercase
/// name (`Kitchen` → `kitchen`).
pub const ROOM_TYPES: &[(&str, &str)] = &[
    ("Bedroom", "bedroom"),
    ("MasterBedroom", "bedroom"),
    ("SecondBedroom", "bedroom"),
    ("KidsRoom", "bedroom"),
    ("ElderlyRoom", "bedroom"),
    ("LivingRoom", "livingroom"),
    ("LivingDiningRoom", "livingroom"),
    ("DiningRoom", "diningroom"),
    ("Library", "library"),
];

fn words(name: &str) -> Vec<String> {
    name.split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect()
}

/// Whether a category names a door.
pub fn is_door(name: &str) -> bool {
    words(name).iter().any(|w| w == "door" || w == "doors")
}

/// Whether a title names a door: by its first part (`door/single swing
/// door`), not by a door of a cabinet (`kitchen cabinet/cbnt door`).
pub fn title_is_door(title: &str) -> bool {
    let first = title.split('/').next().unwrap_or("");
    if title.contains('/') {
        first.trim().eq_ignore_ascii_case("door")
    } else {
        is_door(title)
    }
}

fn is_skipped(name: &str) -> bool {
    let lower = name.to_lowercase();
    SKIPPED.iter().any(|s| s.eq_ignore_ascii_case(name.trim()))
        || SKIPPED_PHRASES.iter().any(|p| lower.contains(p))
        || words(name)
            .iter()
            .any(|w| SKIPPED_WORDS.contains(&w.as_str()))
}

fn table(name: &str) -> Option<&'static str> {
    let name = name.trim();
    CATEGORIES
        .iter()
        .find(|(s, _)| s.eq_ignore_ascii_case(name))
        .map(|&(_, c)| c)
}

/// A title's category: the whole title or what follows a `/` in
/// [`CATEGORIES`] (`bed/king-size bed` → King-size Bed); `None` when no
/// part is there.
pub fn title_category(title: &str) -> Option<&'static str> {
    std::iter::once(0)
        .chain(title.match_indices('/').map(|(i, _)| i + 1))
        .find_map(|i| table(&title[i..]))
}

/// A title's category or rule by its name in [`TITLES`]: what follows
/// its first `/`, without a ` - ` qualifier (`table/coffee table -
/// round` → `coffee table`).
pub fn title_name(title: &str) -> Option<&'static str> {
    let name = title.split_once('/').map_or(title, |(_, rest)| rest);
    let name = name.split(" - ").next().unwrap_or(name).trim();
    TITLES
        .iter()
        .find(|(t, _)| t.eq_ignore_ascii_case(name))
        .map(|&(_, c)| c)
}

/// A rule of [`SUPER_CATEGORIES`] (or a category, returned as it is) for a
/// piece `width` metres wide in a room of `room_type`; `None`: left out.
fn resolve(rule: &'static str, width: f64, room_type: &str) -> Option<&'static str> {
    let quiet_room = matches!(room_type, "bedroom" | "library");
    Some(match rule {
        "" => return None,
        "bed" if width >= 1.3 => "double_bed",
        "bed" => "single_bed",
        "sofa" if width >= 1.75 => "multi_seat_sofa",
        "sofa" => "loveseat_sofa",
        "table" if quiet_room => "desk",
        "table" => "dining_table",
        "chair" if quiet_room => "chair",
        "chair" => "dining_chair",
        c => c,
    })
}

/// The names a piece is known by, best first: the model table's category,
/// the piece's own `category`, its `title`; and the super-categories (the
/// table's, the piece's, the title's first part).
#[derive(Clone, Debug, Default)]
pub struct Names<'a> {
    pub model: Option<&'a Model>,
    pub category: Option<&'a str>,
    pub super_category: Option<&'a str>,
    pub title: Option<&'a str>,
}

/// How a piece is taken.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    Door,
    Skip,
    /// A placer category and the source name that gave it.
    Category(&'static str, String),
}

fn nonempty(s: Option<&str>) -> Option<&str> {
    s.map(str::trim).filter(|s| !s.is_empty())
}

impl Names<'_> {
    /// The piece's kind; `width` (m) and `room_type` (placer's) settle the
    /// rules that need them.
    pub fn kind(&self, width: f64, room_type: &str) -> Kind {
        let model_cat = nonempty(self.model.map(|m| m.category.as_str()));
        let model_sup = nonempty(self.model.map(|m| m.super_category.as_str()));
        let own = nonempty(self.category);
        let title = nonempty(self.title);
        let title_sup = title.and_then(|t| t.split('/').next());
        let categories = [model_cat, own];
        if categories.iter().flatten().any(|n| is_door(n)) || title.is_some_and(title_is_door) {
            return Kind::Door;
        }
        let found = |rule: &'static str, orig: &str| match resolve(rule, width, room_type) {
            Some(c) => Kind::Category(c, orig.to_string()),
            None => Kind::Skip,
        };
        for n in categories.iter().flatten() {
            if let Some(c) = table(n) {
                return Kind::Category(c, n.to_string());
            }
            if is_skipped(n) {
                return Kind::Skip;
            }
        }
        if let Some(t) = title {
            if is_skipped(t) {
                return Kind::Skip;
            }
            if let Some(c) = title_category(t) {
                return Kind::Category(c, t.to_string());
            }
            if let Some(rule) = title_name(t) {
                return found(rule, t);
            }
        }
        let orig = [model_cat, own, title].into_iter().flatten().next();
        for s in [model_sup, nonempty(self.super_category), own, title_sup]
            .iter()
            .flatten()
        {
            if let Some(&(_, rule)) = SUPER_CATEGORIES
                .iter()
                .find(|(k, _)| k.eq_ignore_ascii_case(s))
            {
                return found(rule, orig.unwrap_or(s));
            }
        }
        Kind::Category("other", orig.unwrap_or("").to_string())
    }
}

pub fn room_type(t: &str) -> String {
    crate::room_type(ROOM_TYPES, t)
}
