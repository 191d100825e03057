//! Top-down pictures (PNG) of a partial scene and a placement mask, north
//! up, and the line plot of a self-training run.
//!
//! A room picture tints each allowed mask cell over the floor with the mean
//! colour of its orientations and, where cells are large enough, adds a bar
//! per orientation on the side the query's front would point to (N top,
//! E right, S bottom, W left), so orientations stay distinguishable where
//! they overlap. Furniture is outlined at its true (unsnapped) heading,
//! named, with an arrow to its front; doors show their opening, leaf and
//! swing; walls carry their floor-edge index; a legend band below explains
//! the colours and gives a scale bar.

mod canvas;
mod legend;
mod plot;
mod room;
#[cfg(test)]
mod tests;
mod text;

pub use plot::{PLOT_COLOURS, plot_iterations};
pub use room::{MAX_GRID_PX, MAX_SIDE_PX, render_png};
