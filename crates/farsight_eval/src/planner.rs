//! The local planner of the heading-space task (paper, "Heading-space Classification and Planning"): the
//! traversability map restricted to the disc of radius H around the start, Fast Marching from the start with
//! speed = traversability, and the path traced back from the point of the circle at the predicted heading.

use farsight_fmm::{FmmError, Grid, Point, TravelTime, travel_time_from_point};

use crate::path::{REACH_TOLERANCE, distance};

/// Why a local plan cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error(transparent)]
    Fmm(#[from] FmmError),
    #[error("traversability has {got} values; the grid has {expected} cells")]
    SizeMismatch { expected: usize, got: usize },
    #[error("traversability {value} at cell {index}: must be in [0, 1], or NaN for unknown")]
    Traversability { index: usize, value: f32 },
    #[error("radius {0} m: must be finite and at least two cells")]
    Radius(f64),
    #[error("heading {0}: must be finite")]
    Heading(f64),
    #[error("no point of the circle of radius H is reachable from the start")]
    NoReachableRim,
}

/// Which boundary point a plan went to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetChoice {
    /// The point of the circle at the requested heading.
    Requested,
    /// The requested point was unreachable: the point of the circle at the reachable rim cell's heading nearest
    /// in angle to it.
    NearestReachable,
}

/// A path from the start to the circle of radius H.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalPlan {
    /// From the start (or, next to a wall, the first point of Fast Marching's initial front) to `target`, in
    /// metres: the path traced from the point 1.5 cells inside the circle at the target's heading, then the
    /// straight step out to the circle.
    pub path: Vec<[f64; 2]>,
    /// The point of the circle the path ends at.
    pub target: [f64; 2],
    /// The target's heading from the start: the requested heading as given, or the rim cell's (in (−π, π]).
    pub heading: f64,
    pub choice: TargetChoice,
    /// The path's cost: Fast Marching's arrival time where the trace begins (∫ ds / traversability, in
    /// metres of fully traversable ground; the last 1.5 cells out to the circle are not counted).
    pub cost: f64,
}

/// How far inside the circle (in cells) a plan's trace begins, on the ray at its heading: the four cells around
/// that point are all within the disc (a cell diagonal is less than 1.5 cells), so the trace starts down the
/// gradient rather than along the ring of cells next to the crop.
const APPROACH_CELLS: f64 = 1.5;

/// Arrival times from one start over the disc of radius H, for plans to any number of headings.
#[derive(Debug, Clone)]
pub struct LocalPlanner {
    /// Over the disc's bounding box only: the rest of the map is impassable and need not be marched.
    times: TravelTime,
    /// The map cell (col, row) of the box's first cell.
    corner: (usize, usize),
    disc: Disc,
    /// The headings of the reached cells of the disc's outermost ring: where a plan can end.
    rim: Vec<f64>,
}

impl LocalPlanner {
    /// Marches from `start` (metres) over `traversability` (row-major on `grid`, in [0, 1]; 0 and NaN are
    /// impassable) with every cell not strictly within `radius` (at least two cells) of the start made
    /// impassable. Fails where `farsight_fmm` does (e.g. a start outside the grid or on an impassable cell), or
    /// if no cell of the disc's rim can be reached.
    pub fn new(
        grid: &Grid,
        traversability: &[f32],
        start: [f64; 2],
        radius: f64,
    ) -> Result<Self, PlanError> {
        if traversability.len() != grid.cells() {
            return Err(PlanError::SizeMismatch {
                expected: grid.cells(),
                got: traversability.len(),
            });
        }
        if let Some((index, &value)) = traversability
            .iter()
            .enumerate()
            .find(|(_, t)| !(t.is_nan() || (0.0..=1.0).contains(*t)))
        {
            return Err(PlanError::Traversability { index, value });
        }
        let dx = grid.cell_size();
        if !(radius.is_finite() && radius >= 2.0 * dx) {
            return Err(PlanError::Radius(radius));
        }
        if !grid.contains(Point {
            x: start[0],
            y: start[1],
        }) {
            return Err(FmmError::OutsideGrid {
                x: start[0],
                y: start[1],
            }
            .into());
        }
        let disc = Disc {
            start,
            radius,
            cell_size: dx,
        };
        let (width, height) = (grid.width(), grid.height());
        let span = |s: f64, n: usize| {
            let lo = ((s - radius) / dx).floor().max(0.0) as usize;
            let hi = (((s + radius) / dx).ceil() as usize).min(n - 1);
            (lo, hi)
        };
        let ((c0, c1), (r0, r1)) = (span(start[0], width), span(start[1], height));
        let crop = Grid::new(c1 - c0 + 1, r1 - r0 + 1, dx)?;
        let cell = |i: usize| (c0 + i % crop.width(), r0 + i / crop.width());
        let speed: Vec<f64> = (0..crop.cells())
            .map(|i| {
                let (col, row) = cell(i);
                let t = traversability[row * width + col];
                // NaN fails `t > 0`, so unknown cells are impassable too.
                if t > 0.0 && disc.contains(col, row) {
                    f64::from(t)
                } else {
                    0.0
                }
            })
            .collect();
        let origin = disc.position(c0, r0);
        let times = travel_time_from_point(
            &crop,
            &speed,
            Point {
                x: start[0] - origin[0],
                y: start[1] - origin[1],
            },
        )?;
        // A rim cell has a 4-neighbour on the map beyond the circle; the map's own edge is not the circle, so a
        // disc that overhangs the map has no rim there.
        let beyond = |col: Option<usize>, row: Option<usize>| match (col, row) {
            (Some(col), Some(row)) if col < width && row < height => !disc.contains(col, row),
            _ => false,
        };
        let rim: Vec<f64> = (0..crop.cells())
            .filter(|&i| times.times()[i].is_finite())
            .map(cell)
            .filter(|&(col, row)| {
                beyond(col.checked_sub(1), Some(row))
                    || beyond(Some(col + 1), Some(row))
                    || beyond(Some(col), row.checked_sub(1))
                    || beyond(Some(col), Some(row + 1))
            })
            .map(|(col, row)| {
                let p = disc.position(col, row);
                (p[1] - start[1]).atan2(p[0] - start[0])
            })
            .collect();
        if rim.is_empty() {
            return Err(PlanError::NoReachableRim);
        }
        Ok(Self {
            times,
            corner: (c0, r0),
            disc,
            rim,
        })
    }

    /// The path to the point of the circle at `heading` (radians from +x towards +y). That point is reachable
    /// when every cell of the disc along the ray's last 1.5 cells is reached; otherwise the plan
    /// goes to the reachable heading of a rim cell nearest in angle to it, and says so in
    /// [`LocalPlan::choice`].
    pub fn plan(&self, heading: f64) -> Result<LocalPlan, PlanError> {
        if !heading.is_finite() {
            return Err(PlanError::Heading(heading));
        }
        let mut others = self.rim.clone();
        others.sort_by(|&a, &b| angle_between(a, heading).total_cmp(&angle_between(b, heading)));
        let (heading, approach, choice) = std::iter::once((heading, TargetChoice::Requested))
            .chain(
                others
                    .into_iter()
                    .map(|h| (h, TargetChoice::NearestReachable)),
            )
            .find_map(|(h, choice)| self.approach(h).map(|q| (h, q, choice)))
            .ok_or(PlanError::NoReachableRim)?;
        let origin = self.disc.position(self.corner.0, self.corner.1);
        let traced = self.times.trace(Point {
            x: approach[0] - origin[0],
            y: approach[1] - origin[1],
        })?;
        let target = self.disc.on_circle(heading);
        let cost = self.time_at(approach).unwrap_or(f64::INFINITY);
        let mut path: Vec<[f64; 2]> = traced
            .iter()
            .map(|p| [p.x + origin[0], p.y + origin[1]])
            .collect();
        path.push(target);
        Ok(LocalPlan {
            path,
            target,
            heading,
            choice,
            cost,
        })
    }

    /// The point [`APPROACH_CELLS`] inside the circle on the ray at `heading`, if every cell of the disc nearest
    /// to the ray from there out to the circle (sampled every quarter cell) is reached.
    fn approach(&self, heading: f64) -> Option<[f64; 2]> {
        let steps = (4.0 * APPROACH_CELLS) as usize;
        let depth = APPROACH_CELLS * self.disc.cell_size;
        let at = |k: usize| {
            let r = self.disc.radius - depth * k as f64 / steps as f64;
            let (sin, cos) = heading.sin_cos();
            [self.disc.start[0] + r * cos, self.disc.start[1] + r * sin]
        };
        let clear = (0..steps).all(|k| self.reached(at(k)) != Some(false));
        (clear && self.reached(at(steps)) == Some(true)).then(|| at(steps))
    }

    /// Whether the cell nearest to `p` (metres) is reached; `None` if that cell is not in the disc.
    fn reached(&self, p: [f64; 2]) -> Option<bool> {
        self.time_at(p).map(f64::is_finite)
    }

    /// The arrival time at the cell nearest to `p` (metres; infinite where not reached); `None` if that cell is
    /// not in the disc.
    fn time_at(&self, p: [f64; 2]) -> Option<f64> {
        let dx = self.disc.cell_size;
        let (col, row) = ((p[0] / dx).round(), (p[1] / dx).round());
        if col < 0.0 || row < 0.0 {
            return None;
        }
        let (col, row) = (col as usize, row as usize);
        let grid = self.times.grid();
        let (c, r) = (
            col.checked_sub(self.corner.0)?,
            row.checked_sub(self.corner.1)?,
        );
        (c < grid.width() && r < grid.height() && self.disc.contains(col, row))
            .then(|| self.times.times()[r * grid.width() + c])
    }
}

/// The circle of radius H around the start, on the map's cells.
#[derive(Debug, Clone, Copy)]
struct Disc {
    start: [f64; 2],
    radius: f64,
    cell_size: f64,
}

impl Disc {
    fn position(&self, col: usize, row: usize) -> [f64; 2] {
        [col as f64 * self.cell_size, row as f64 * self.cell_size]
    }

    /// Whether map cell (col, row) is strictly within reach (see [`REACH_TOLERANCE`]) of the start, so that a
    /// path reaches the circle at its target only.
    fn contains(&self, col: usize, row: usize) -> bool {
        distance(self.position(col, row), self.start) < self.radius * (1.0 - REACH_TOLERANCE)
    }

    fn on_circle(&self, heading: f64) -> [f64; 2] {
        let (sin, cos) = heading.sin_cos();
        [
            self.start[0] + self.radius * cos,
            self.start[1] + self.radius * sin,
        ]
    }
}

/// The unsigned angle between two headings, in [0, π].
fn angle_between(a: f64, b: f64) -> f64 {
    let d = a - b;
    d.sin().atan2(d.cos()).abs()
}
