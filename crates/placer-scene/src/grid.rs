//! The mask grid of `scene-format.md`: extent, cell centres and the size limit
//! that keeps a mask in memory.

use crate::error::SceneError;
use crate::geometry::Polygon;

/// Metres per mask cell where none is asked for: the datasets' grid (the
/// spec's default).
pub const DEFAULT_RESOLUTION: f64 = 0.05;

/// Largest number of rows or columns.
pub const MAX_GRID_SIDE: usize = 4096;
/// Largest `4 · H · W`: a 64 MiB byte mask, a 204 m room at 0.05 m.
pub const MAX_GRID_CELLS: usize = 1 << 26;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub xmin: f64,
    pub ymin: f64,
    pub resolution: f64,
    pub width: usize,
    pub height: usize,
}

impl Grid {
    pub fn for_floor(floor: &Polygon, resolution: f64) -> Result<Grid, SceneError> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(SceneError::Invalid {
                origin: "grid".into(),
                field: "resolution".into(),
                message: format!("must be a positive number, got {resolution}"),
            });
        }
        let (xmin, ymin, xmax, ymax) = floor.bounds();
        let w = ((xmax - xmin) / resolution - 1e-9).ceil();
        let h = ((ymax - ymin) / resolution - 1e-9).ceil();
        let too_large = |width: usize, height: usize, limit: String| SceneError::GridTooLarge {
            width,
            height,
            resolution,
            limit,
        };
        if !(w <= MAX_GRID_SIDE as f64 && h <= MAX_GRID_SIDE as f64) {
            let clamp = |v: f64| {
                if v.is_finite() && v < usize::MAX as f64 {
                    v as usize
                } else {
                    usize::MAX
                }
            };
            return Err(too_large(
                clamp(w),
                clamp(h),
                format!("{MAX_GRID_SIDE} cells a side"),
            ));
        }
        let (width, height) = (w.max(1.0) as usize, h.max(1.0) as usize);
        if 4 * width * height > MAX_GRID_CELLS {
            return Err(too_large(
                width,
                height,
                format!("{MAX_GRID_CELLS} cells over 4 orientations"),
            ));
        }
        Ok(Grid {
            xmin,
            ymin,
            resolution,
            width,
            height,
        })
    }

    /// Centre x of column j: `xmin + (j + 0.5) * r`.
    pub fn x(&self, j: usize) -> f64 {
        self.xmin + (j as f64 + 0.5) * self.resolution
    }

    /// Centre y of row i: `ymin + (i + 0.5) * r`.
    pub fn y(&self, i: usize) -> f64 {
        self.ymin + (i as f64 + 0.5) * self.resolution
    }

    pub fn cells(&self) -> usize {
        self.width * self.height
    }

    /// The cell containing a point, when it lies on the grid.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let j = ((x - self.xmin) / self.resolution).floor();
        let i = ((y - self.ymin) / self.resolution).floor();
        (j >= 0.0 && i >= 0.0 && (j as usize) < self.width && (i as usize) < self.height)
            .then_some((i as usize, j as usize))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extent_follows_the_spec() {
        let floor = Polygon::new(vec![[-1.0, -1.0], [3.2, -1.0], [3.2, 2.6], [-1.0, 2.6]]).unwrap();
        let g = Grid::for_floor(&floor, 0.05).unwrap();
        assert_eq!((g.width, g.height), (84, 72));
        assert!((g.x(0) - (-0.975)).abs() < 1e-12);
        assert_eq!(g.cell_of(-0.99, -0.99), Some((0, 0)));
        assert_eq!(g.cell_of(5.0, 0.0), None);
    }

    #[test]
    fn huge_or_bad_grids_are_refused() {
        let floor =
            Polygon::new(vec![[0.0, 0.0], [500.0, 0.0], [500.0, 500.0], [0.0, 500.0]]).unwrap();
        assert!(matches!(
            Grid::for_floor(&floor, 0.05),
            Err(SceneError::GridTooLarge { .. })
        ));
        assert!(Grid::for_floor(&floor, f64::NAN).is_err());
        assert!(Grid::for_floor(&floor, 0.0).is_err());
    }
}
