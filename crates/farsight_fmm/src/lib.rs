//! First-order Fast Marching on 2-D grids, for the offline label pipeline of the paper ("Ground Truth Frontier
//! Computation"): arrival times from the vehicle's pose over a traversability speed map ([`travel_time`],
//! [`travel_time_from_point`]), then optimal paths traced back to it from goals on a circle
//! ([`TravelTime::circle_goals`], [`TravelTime::trace`]).
//!
//! The march is scikit-fmm's `skfmm.travel_time(phi, speed, dx, order=1)` (same front, same update, same
//! tie handling), which `tests/scikit_fmm.rs` checks cell by cell.
//!
//! # Coordinates
//!
//! Grids are row-major (`row * width + col`), i.e. numpy's `(height, width)` arrays. Positions are in metres,
//! x along columns and y along rows, with cell (col, row) centred at (col·dx, row·dx): cells are scikit-fmm's
//! grid nodes, and the grid spans [0, (width−1)·dx] × [0, (height−1)·dx].

mod march;
mod trace;

pub use march::{MIN_SPEED, TravelTime, point_source_phi, travel_time, travel_time_from_point};
pub use trace::Goal;

/// Why arrival times or a path cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FmmError {
    #[error("grid {width}x{height}: needs at least one cell and no more than usize::MAX")]
    GridSize { width: usize, height: usize },
    #[error("cell size {0} m: must be finite and > 0")]
    CellSize(f64),
    #[error("{what} has {got} values; the grid has {expected} cells")]
    SizeMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("speed {value} at cell {index}: speeds must be finite and >= 0 (0 = impassable)")]
    Speed { index: usize, value: f64 },
    #[error("phi {value} at cell {index}: phi must be finite")]
    Phi { index: usize, value: f64 },
    #[error("the source (zero level set of phi) touches no passable cell")]
    NoSource,
    #[error("point ({x}, {y}) m is outside the grid")]
    OutsideGrid { x: f64, y: f64 },
    #[error("goal ({x}, {y}) m is not reachable from the source")]
    Unreachable { x: f64, y: f64 },
    #[error("the path from ({x}, {y}) m did not reach the source in {steps} steps")]
    NoDescent { x: f64, y: f64, steps: usize },
}

/// A position in metres (see [Coordinates](crate#coordinates)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub x: f64,
    pub y: f64,
}

/// The size and cell size of a grid, checked once so that the march and the tracing can rely on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    width: usize,
    height: usize,
    cell_size: f64,
}

impl Grid {
    /// A `width`×`height` grid of square cells `cell_size` metres wide.
    pub fn new(width: usize, height: usize, cell_size: f64) -> Result<Self, FmmError> {
        if width == 0 || height == 0 || width.checked_mul(height).is_none() {
            return Err(FmmError::GridSize { width, height });
        }
        if !(cell_size.is_finite() && cell_size > 0.0) {
            return Err(FmmError::CellSize(cell_size));
        }
        Ok(Self {
            width,
            height,
            cell_size,
        })
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// Metres per cell.
    pub fn cell_size(&self) -> f64 {
        self.cell_size
    }

    /// The number of cells.
    pub fn cells(&self) -> usize {
        self.width * self.height
    }

    /// Whether `p` lies within [0, (width−1)·dx] × [0, (height−1)·dx] (false for NaN).
    pub fn contains(&self, p: Point) -> bool {
        let (x_max, y_max) = self.extent();
        (0.0..=x_max).contains(&p.x) && (0.0..=y_max).contains(&p.y)
    }

    /// The largest x and y, in metres.
    fn extent(&self) -> (f64, f64) {
        (
            (self.width - 1) as f64 * self.cell_size,
            (self.height - 1) as f64 * self.cell_size,
        )
    }

    fn check_len(&self, what: &'static str, got: usize) -> Result<(), FmmError> {
        if got == self.cells() {
            Ok(())
        } else {
            Err(FmmError::SizeMismatch {
                what,
                expected: self.cells(),
                got,
            })
        }
    }
}
