//! Limits no real room meets and a hostile input always does, checked once
//! where a scene, pair, category table or query is read, so that no input
//! can make a later stage take more than seconds or hundreds of MB (walls
//! and objects become model tokens, whose attention costs grow with their
//! square). The grid's own limits are `MAX_GRID_SIDE` / `MAX_GRID_CELLS`.

/// Objects (furniture and doors) in one scene.
pub const MAX_OBJECTS: usize = 256;
/// Vertices of one floor polygon (each becomes a wall).
pub const MAX_FLOOR_VERTICES: usize = 256;
/// Largest |x| or |y| of a floor vertex or an object's position, metres.
pub const MAX_COORDINATE: f64 = 10_000.0;
/// Largest width or depth of an object or a query, metres.
pub const MAX_SIZE: f64 = 1_000.0;
/// Largest |heading|, degrees (headings are taken modulo 360).
pub const MAX_HEADING: f64 = 1.0e6;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limits_leave_ten_times_the_room_the_embedded_rooms_need() {
        let text = include_str!("../../../data/default/scenes/train.jsonl");
        let (mut objects, mut vertices, mut coordinate, mut size) = (0, 0, 0.0f64, 0.0f64);
        for line in text.lines() {
            let v: serde_json::Value = serde_json::from_str(line).unwrap();
            let numbers = |x: &serde_json::Value| -> Vec<f64> {
                x.as_array()
                    .unwrap()
                    .iter()
                    .map(|n| n.as_f64().unwrap())
                    .collect()
            };
            let floor = v["floor"].as_array().unwrap();
            vertices = vertices.max(floor.len());
            for p in floor {
                coordinate = numbers(p)
                    .into_iter()
                    .fold(coordinate, |m, c| m.max(c.abs()));
            }
            let objs = v["objects"].as_array().unwrap();
            objects = objects.max(objs.len());
            for o in objs {
                coordinate = numbers(&o["position"])
                    .into_iter()
                    .fold(coordinate, |m, c| m.max(c.abs()));
                size = numbers(&o["size"]).into_iter().fold(size, f64::max);
            }
        }
        assert!(objects > 0 && 10 * objects <= MAX_OBJECTS, "{objects}");
        assert!(10 * vertices <= MAX_FLOOR_VERTICES, "{vertices}");
        assert!(10.0 * coordinate <= MAX_COORDINATE, "{coordinate}");
        assert!(10.0 * size <= MAX_SIZE, "{size}");
    }
}
