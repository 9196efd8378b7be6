//! Paths back to the source by steepest descent on the arrival times, and goals on a circle.
//!
//! Internally positions are in cells (metres / dx), so cell (col, row) is at (col, row).

use std::f64::consts::TAU;

use crate::march::FRONT;
use crate::{FmmError, Point, TravelTime};

/// Length of a gradient step in cells. At most half a cell, a step's bounding box spans at most 2×2 cells,
/// which are all checked, so no step can clip an impassable cell.
const STEP: f64 = 0.5;

/// A goal on the circle around the source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// Radians from +x towards +y.
    pub heading: f64,
    pub point: Point,
}

impl TravelTime {
    /// The optimal path from the source to `goal` (metres), as a polyline from the source (or, for a field
    /// not made from a point, the first point reached on the initial front) to the goal.
    ///
    /// From the goal it descends the gradient of the arrival times (central differences at the cells,
    /// interpolated bilinearly) in half-cell steps; where that is unusable (next to impassable or unreached
    /// cells, or a step that would not descend) it moves to the current cell and on to its lowest
    /// 8-neighbour, never cutting the corner of an impassable cell. It ends on reaching the initial front.
    pub fn trace(&self, goal: Point) -> Result<Vec<Point>, FmmError> {
        let (x, y) = (goal.x, goal.y);
        if !self.grid.contains(goal) {
            return Err(FmmError::OutsideGrid { x, y });
        }
        let dx = self.grid.cell_size;
        let mut p = Point {
            x: x / dx,
            y: y / dx,
        };
        if !self.times[self.nearest(p)].is_finite() {
            return Err(FmmError::Unreachable { x, y });
        }
        let mut path = vec![p];
        let mut level = self.time(p);
        // Every fallback move reaches a strictly earlier cell, so a path needs far fewer steps than this; the
        // bound only stops a pathological cycle between the two kinds of move.
        let steps = 4 * self.grid.cells() + 16;
        for _ in 0..steps {
            let cell = self.nearest(p);
            if self.state[cell] == FRONT {
                if let Some(source) = self.source.map(|s| Point {
                    x: s.x / dx,
                    y: s.y / dx,
                }) && self.segment_clear(p, source)
                {
                    path.push(source);
                }
                return Ok(path
                    .iter()
                    .rev()
                    .map(|q| Point {
                        x: q.x * dx,
                        y: q.y * dx,
                    })
                    .collect());
            }
            if let Some((q, t)) = level.and_then(|t| self.gradient_step(p, t)) {
                p = q;
                level = Some(t);
                path.push(p);
                continue;
            }
            let Some(next) = self.lowest_neighbour(cell) else {
                break;
            };
            let centre = self.position(cell);
            if p != centre {
                path.push(centre);
            }
            p = self.position(next);
            level = self.time(p);
            path.push(p);
        }
        Err(FmmError::NoDescent { x, y, steps })
    }

    /// `count` goals at headings `first` + 2πk/count (radians from the grid's x axis towards its y axis),
    /// `radius` metres from `center`: rays longer than the grid end on its edge; goals in impassable or
    /// unreached cells are left out. Empty if `center` is outside the grid.
    pub fn circle_goals(&self, center: Point, radius: f64, count: usize, first: f64) -> Vec<Goal> {
        if !self.grid.contains(center) {
            return Vec::new();
        }
        let (x_max, y_max) = self.grid.extent();
        // Distance along a ray from `from` with direction `dir` to the grid's edge at 0 or `max`.
        let exit = |from: f64, dir: f64, max: f64| {
            if dir > 0.0 {
                (max - from) / dir
            } else if dir < 0.0 {
                -from / dir
            } else {
                f64::INFINITY
            }
        };
        let dx = self.grid.cell_size;
        (0..count)
            .filter_map(|k| {
                let heading = first + TAU * k as f64 / count as f64;
                let (sin, cos) = heading.sin_cos();
                let reach = radius
                    .min(exit(center.x, cos, x_max))
                    .min(exit(center.y, sin, y_max));
                let point = Point {
                    x: (center.x + reach * cos).clamp(0.0, x_max),
                    y: (center.y + reach * sin).clamp(0.0, y_max),
                };
                let cell = self.nearest(Point {
                    x: point.x / dx,
                    y: point.y / dx,
                });
                self.times[cell]
                    .is_finite()
                    .then_some(Goal { heading, point })
            })
            .collect()
    }

    /// The cell whose square holds `p` (in cells, inside the grid, so never negative: casts round down).
    fn nearest(&self, p: Point) -> usize {
        let col = ((p.x + 0.5) as usize).min(self.grid.width - 1);
        let row = ((p.y + 0.5) as usize).min(self.grid.height - 1);
        row * self.grid.width + col
    }

    fn position(&self, i: usize) -> Point {
        Point {
            x: (i % self.grid.width) as f64,
            y: (i / self.grid.width) as f64,
        }
    }

    /// The time at (col, row); infinite off the grid.
    fn time_at(&self, col: isize, row: isize) -> f64 {
        let (w, h) = (self.grid.width as isize, self.grid.height as isize);
        if (0..w).contains(&col) && (0..h).contains(&row) {
            self.times[(row * w + col) as usize]
        } else {
            f64::INFINITY
        }
    }

    /// The four cells (col, row) around `p` (never negative), and `p`'s offsets from the first: the bilinear
    /// weights.
    fn corners(&self, p: Point) -> ([(usize, usize); 4], f64, f64) {
        let (w, h) = (self.grid.width, self.grid.height);
        let c0 = (p.x as usize).min(w.saturating_sub(2));
        let r0 = (p.y as usize).min(h.saturating_sub(2));
        let (c1, r1) = ((c0 + 1).min(w - 1), (r0 + 1).min(h - 1));
        (
            [(c0, r0), (c1, r0), (c0, r1), (c1, r1)],
            p.x - c0 as f64,
            p.y - r0 as f64,
        )
    }

    /// The bilinear interpolation at `p` of a per-cell value, if all four corners have one.
    fn bilinear<const N: usize>(
        &self,
        p: Point,
        value: impl Fn(usize, usize) -> Option<[f64; N]>,
    ) -> Option<[f64; N]> {
        let (cells, fx, fy) = self.corners(p);
        let weights = [
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        ];
        let mut sum = [0.0; N];
        for ((col, row), weight) in cells.into_iter().zip(weights) {
            for (s, v) in sum.iter_mut().zip(value(col, row)?) {
                *s += weight * v;
            }
        }
        Some(sum)
    }

    fn time(&self, p: Point) -> Option<f64> {
        self.bilinear(p, |col, row| {
            let t = self.times[row * self.grid.width + col];
            t.is_finite().then_some([t])
        })
        .map(|[t]| t)
    }

    /// dT/dcol and dT/drow at a reached cell: central differences, one-sided next to an unreached or
    /// impassable cell.
    fn cell_gradient(&self, col: usize, row: usize) -> Option<[f64; 2]> {
        let t = self.times[row * self.grid.width + col];
        if !t.is_finite() {
            return None;
        }
        let (col, row) = (col as isize, row as isize);
        let slope = |lo: f64, hi: f64| match (lo.is_finite(), hi.is_finite()) {
            (true, true) => (hi - lo) / 2.0,
            (false, true) => hi - t,
            (true, false) => t - lo,
            (false, false) => 0.0,
        };
        Some([
            slope(self.time_at(col - 1, row), self.time_at(col + 1, row)),
            slope(self.time_at(col, row - 1), self.time_at(col, row + 1)),
        ])
    }

    /// Half a cell down the gradient from `p` (at time `t`) and the time there, if the step descends and
    /// touches only reached cells.
    fn gradient_step(&self, p: Point, t: f64) -> Option<(Point, f64)> {
        let [gx, gy] = self.bilinear(p, |col, row| self.cell_gradient(col, row))?;
        let norm = gx.hypot(gy);
        if norm == 0.0 {
            return None;
        }
        let (x_max, y_max) = ((self.grid.width - 1) as f64, (self.grid.height - 1) as f64);
        let q = Point {
            x: (p.x - STEP * gx / norm).clamp(0.0, x_max),
            y: (p.y - STEP * gy / norm).clamp(0.0, y_max),
        };
        let tq = self.time(q)?;
        (tq < t && self.step_clear(p, q)).then_some((q, tq))
    }

    /// Whether every cell in the bounding box of a step of at most [`STEP`] is reached (so passable).
    fn step_clear(&self, p: Point, q: Point) -> bool {
        let round = |v: f64| (v + 0.5) as isize;
        let (c0, c1) = (round(p.x.min(q.x)), round(p.x.max(q.x)));
        let (r0, r1) = (round(p.y.min(q.y)), round(p.y.max(q.y)));
        (r0..=r1).all(|row| (c0..=c1).all(|col| self.time_at(col, row).is_finite()))
    }

    /// Whether a straight segment of any length touches only reached cells.
    fn segment_clear(&self, p: Point, q: Point) -> bool {
        let pieces = ((q.x - p.x).hypot(q.y - p.y) / STEP).ceil().max(1.0) as usize;
        let at = |k: usize| {
            let f = k as f64 / pieces as f64;
            Point {
                x: p.x + f * (q.x - p.x),
                y: p.y + f * (q.y - p.y),
            }
        };
        (0..pieces).all(|k| self.step_clear(at(k), at(k + 1)))
    }

    /// The 8-neighbour of cell `i` with the lowest time below `i`'s; a diagonal one only if both cells
    /// beside the diagonal are reached, so the move cannot cut an impassable corner.
    fn lowest_neighbour(&self, i: usize) -> Option<usize> {
        let w = self.grid.width as isize;
        let (col, row) = (i as isize % w, i as isize / w);
        let mut best: Option<(f64, usize)> = None;
        for (dc, dr) in [
            (-1, -1),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ] {
            let t = self.time_at(col + dc, row + dr);
            let corner_free = dc == 0
                || dr == 0
                || (self.time_at(col + dc, row).is_finite()
                    && self.time_at(col, row + dr).is_finite());
            if t < self.times[i] && corner_free && best.is_none_or(|(b, _)| t < b) {
                best = Some((t, ((row + dr) * w + col + dc) as usize));
            }
        }
        best.map(|(_, n)| n)
    }
}
