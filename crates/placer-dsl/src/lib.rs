//! The placement DSL of the paper's §4: programs are CSG trees whose leaves
//! constrain the query object against a reference (a wall, a door or a piece
//! of furniture); executing one on a partial scene gives a `[4, H, W]` mask of
//! where the query's centre may go in each orientation.
//!
//! `docs/dsl.md` is the exact semantics; the NumPy reference in
//! `python_tests/` implements the same page independently. No model code
//! lives here, so this crate builds and tests in seconds.

pub mod bench;
mod exec;
mod grammar;
mod mask;
mod npy;
mod program;
pub mod report;
mod text;

pub use exec::{
    DEFAULT_TOLERANCE, ExecContext, ExecError, Executor, ValidityConfig, allowed_directions,
    deadline,
};
pub use grammar::{LeafGrammar, LeafKind};
pub use mask::Mask;
pub use npy::{NpyError, mask_to_npy_bytes, read_mask_npy, read_mask_npy_bytes, write_mask_npy};
pub use program::{Constraint, ConstraintKind, Direction, GapBand, Program, Reference};
pub use text::{ParseError, parse_program};

/// Attach distance: the query's near face is within this of the named side.
pub const ATTACH_DISTANCE: f64 = 0.15;
/// Attach bands sink this fraction of the query's half-extent into the side.
pub const ATTACH_SINK: f64 = 0.15;
/// Reach band of `reachable_by_arm`, metres from the named side.
pub const REACH_MIN: f64 = 0.15;
pub const REACH_MAX: f64 = 0.60;
/// `centred`: the query's centre within this of the reference's centre line.
pub const CENTRED_DISTANCE: f64 = 0.10;
/// `near`: the gap to the reference is over this and at most [`NEAR_MAX`].
pub const NEAR_MIN: f64 = 0.15;
/// `near`'s largest gap, and `far`'s smallest (exclusive).
pub const NEAR_MAX: f64 = 1.0;
