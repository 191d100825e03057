//! How tall things are in an export. Scenes are top-down (they carry no
//! height), so each category gets a default height: typical furniture of the
//! kind, rounded; `docs/export.md` lists the same table.

/// Height of a wall, metres.
pub const WALL_HEIGHT: f64 = 2.6;
/// Thickness of a wall; it stands outside the floor polygon, so the room
/// keeps its full area.
pub const WALL_THICKNESS: f64 = 0.1;
/// Height of a door opening (the wall carries a lintel above it).
pub const DOOR_HEIGHT: f64 = 2.1;
/// Height of a piece whose category the table does not list.
pub const DEFAULT_HEIGHT: f64 = 0.75;

/// `(category, height in metres)`: the world-v1 vocabulary and the
/// categories the importers and fixtures add.
pub const HEIGHTS: &[(&str, f64)] = &[
    ("armchair", 0.85),
    ("bookshelf", 1.8),
    ("cabinet", 0.9),
    ("chair", 0.9),
    ("coffee_table", 0.45),
    ("console_table", 0.8),
    ("corner_side_table", 0.55),
    ("desk", 0.75),
    ("dining_chair", 0.9),
    ("dining_table", 0.75),
    ("double_bed", 0.6),
    ("dressing_table", 0.75),
    ("house_plant", 1.0),
    ("l_shaped_sofa", 0.85),
    ("lounge_chair", 0.8),
    ("loveseat_sofa", 0.85),
    ("multi_seat_sofa", 0.85),
    ("nightstand", 0.55),
    ("single_bed", 0.6),
    ("stool", 0.45),
    ("tv_stand", 0.5),
    ("wardrobe", 2.0),
    ("wine_cabinet", 1.8),
];

/// The height a piece of `category` is drawn with.
pub fn height_of(category: &str) -> f64 {
    HEIGHTS
        .binary_search_by(|(name, _)| name.cmp(&category))
        .map_or(DEFAULT_HEIGHT, |i| HEIGHTS[i].1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_sorted_and_covers_the_embedded_vocabulary() {
        assert!(HEIGHTS.windows(2).all(|w| w[0].0 < w[1].0));
        for c in placer_scene::CategoryTable::embedded().categories() {
            if c.name != "door" {
                assert!(
                    HEIGHTS.iter().any(|(n, _)| *n == c.name),
                    "{} has no height",
                    c.name
                );
            }
        }
        assert_eq!(height_of("wardrobe"), 2.0);
        assert_eq!(height_of("no_such_thing"), DEFAULT_HEIGHT);
        assert!(
            HEIGHTS
                .iter()
                .all(|&(_, h)| h > 0.0 && h < DOOR_HEIGHT + 0.01)
        );
    }
}
