//! Scenes, categories and evaluation pairs: the `placer-scene/1`,
//! `placer-categories/1` and `placer-pair/1` formats of `shared/spec`, their
//! validation, and the geometry every later stage shares (snapped boxes,
//! walls, the mask grid, point-in-polygon), and the two things every crate
//! shares: the seeded random generator and atomic file writes.
//!
//! Everything here is plain Rust with no model dependency, so the executor and
//! the tests build fast.

mod categories;
mod error;
mod files;
mod geometry;
mod grid;
mod io;
mod limits;
mod replace;
mod rng;
mod scene;
mod staged;

pub use categories::{Category, CategoryTable};
pub use error::SceneError;
pub use files::{
    MAX_DOCUMENT_BYTES, MAX_FILE_STEM_BYTES, MAX_LINES_BYTES, PathError, bad_file_stem,
    files_under, io_at, read_document, read_limited, refuse_inputs_as_outputs,
    refuse_special_input, same_file, temp_sibling, write_all_or_nothing, write_atomically,
};
pub use geometry::{
    AxisBox, OrientedBox, Polygon, half_extents, orientation_index, point_in_polygon,
    world_direction_vector,
};
pub use grid::{DEFAULT_RESOLUTION, Grid, MAX_GRID_CELLS, MAX_GRID_SIDE};
pub use io::{
    parse_categories, parse_pair, parse_scene, read_categories, read_pair, read_scene,
    scene_from_value, scene_to_json,
};
pub use limits::{MAX_COORDINATE, MAX_FLOOR_VERTICES, MAX_HEADING, MAX_OBJECTS, MAX_SIZE};
pub use replace::{recover_replaced_dir, replace_dir_with_copy, set_aside_name};
pub use rng::Rng;
pub use scene::{Pair, Placement, Query, Scene, SceneObject, Wall};
pub use staged::StagedOutputs;
