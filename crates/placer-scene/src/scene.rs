//! The validated in-memory scene: floor, walls derived from it, objects in
//! placement order; and the evaluation pair built on it.

use crate::categories::CategoryTable;
use crate::geometry::{AxisBox, OrientedBox, Polygon, orientation_index};

/// One piece of furniture or a door, as the scene file gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    pub category: String,
    /// `[width, depth]` in metres, both positive.
    pub size: [f64; 2],
    pub position: [f64; 2],
    /// Raw heading in degrees, clockwise from north; the DSL snaps it.
    pub heading: f64,
    /// Overrides the category table when present.
    pub holds_humans: Option<bool>,
}

impl SceneObject {
    pub fn is_door(&self) -> bool {
        self.category == "door"
    }

    /// Orientation index k of the snapped heading.
    pub fn orientation(&self) -> usize {
        orientation_index(self.heading)
    }

    /// The axis-aligned footprint at the snapped heading.
    pub fn snapped_box(&self) -> AxisBox {
        AxisBox::snapped(self.position, self.size, self.orientation())
    }

    /// The true footprint when the heading is off the axes.
    pub fn oriented_box(&self) -> Option<OrientedBox> {
        OrientedBox::off_axis(self.position, self.size, self.heading)
    }

    /// This object as the query of a placement (category, size, flag).
    pub fn as_query(&self) -> Query {
        Query {
            category: self.category.clone(),
            size: self.size,
            holds_humans: self.holds_humans,
        }
    }

    /// Where this object stands.
    pub fn placement(&self) -> Placement {
        Placement {
            position: self.position,
            heading: self.heading,
        }
    }

    /// The object's own flag, else its category's; doors never hold humans.
    pub fn holds_humans(&self, categories: &CategoryTable) -> bool {
        !self.is_door()
            && self
                .holds_humans
                .unwrap_or_else(|| categories.holds_humans(&self.category))
    }
}

/// Wall i: the floor edge from vertex i to vertex i + 1, facing into the room.
#[derive(Clone, Debug, PartialEq)]
pub struct Wall {
    pub start: [f64; 2],
    pub end: [f64; 2],
    pub center: [f64; 2],
    pub length: f64,
    /// Degrees clockwise from north of the edge's left (inward) normal.
    pub heading: f64,
}

impl Wall {
    fn from_edge(start: [f64; 2], end: [f64; 2]) -> Wall {
        let (dx, dy) = (end[0] - start[0], end[1] - start[1]);
        let (nx, ny) = (-dy, dx);
        Wall {
            start,
            end,
            center: [(start[0] + end[0]) * 0.5, (start[1] + end[1]) * 0.5],
            length: dx.hypot(dy),
            heading: nx.atan2(ny).to_degrees(),
        }
    }

    pub fn orientation(&self) -> usize {
        orientation_index(self.heading)
    }

    /// `size = [length, 0]` as an object.
    pub fn size(&self) -> [f64; 2] {
        [self.length, 0.0]
    }

    /// The edge's bounding box when axis-aligned, else the snapped box.
    pub fn snapped_box(&self) -> AxisBox {
        if self.start[0] == self.end[0] || self.start[1] == self.end[1] {
            AxisBox {
                x0: self.start[0].min(self.end[0]),
                x1: self.start[0].max(self.end[0]),
                y0: self.start[1].min(self.end[1]),
                y1: self.start[1].max(self.end[1]),
            }
        } else {
            AxisBox::snapped(self.center, self.size(), self.orientation())
        }
    }
}

/// A validated scene (`placer-scene/1`).
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub id: String,
    pub room_type: String,
    floor: Polygon,
    walls: Vec<Wall>,
    pub objects: Vec<SceneObject>,
}

impl Scene {
    pub fn new(id: String, room_type: String, floor: Polygon, objects: Vec<SceneObject>) -> Scene {
        let v = floor.vertices();
        let walls = (0..v.len())
            .map(|i| Wall::from_edge(v[i], v[(i + 1) % v.len()]))
            .collect();
        Scene {
            id,
            room_type,
            floor,
            walls,
            objects,
        }
    }

    pub fn floor(&self) -> &Polygon {
        &self.floor
    }

    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// The scene holding only the first `n` objects (a partial scene).
    pub fn prefix(&self, n: usize) -> Scene {
        Scene {
            objects: self.objects[..n.min(self.objects.len())].to_vec(),
            ..self.clone()
        }
    }
}

/// The object to place: category, size and (optionally) the human flag.
#[derive(Clone, Debug, PartialEq)]
pub struct Query {
    pub category: String,
    pub size: [f64; 2],
    pub holds_humans: Option<bool>,
}

impl Query {
    /// A query of `category` and `size` that takes its human flag from the table.
    pub fn new(category: &str, size: [f64; 2]) -> Query {
        Query {
            category: category.to_string(),
            size,
            holds_humans: None,
        }
    }
}

/// Where an object stands: centre and raw heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub position: [f64; 2],
    pub heading: f64,
}

impl Placement {
    pub fn orientation(&self) -> usize {
        orientation_index(self.heading)
    }
}

/// An evaluation pair (`placer-pair/1`): partial scene, query, the original
/// placement and the file of the exhaustive ground-truth mask.
#[derive(Clone, Debug, PartialEq)]
pub struct Pair {
    pub id: String,
    pub scene: Scene,
    pub query: Query,
    pub original: Placement,
    pub resolution: f64,
    /// Path of the `.npy` mask, resolved against the pair file's folder.
    pub mask: std::path::PathBuf,
}
