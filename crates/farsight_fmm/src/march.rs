//! The march: scikit-fmm's first-order travel-time scheme on a binary heap with lazy deletion, over a padded
//! copy of the grid.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::{FmmError, Grid, Point};

// Cell states. FRONT cells are the initial front: frozen like FROZEN ones, and kept apart so that path
// tracing knows where the source is.
const FAR: u8 = 0;
const NARROW: u8 = 1;
const FROZEN: u8 = 2;
pub(crate) const FRONT: u8 = 3;
const BLOCKED: u8 = 4;
/// Far cells whose first time is held back until a neighbour freezes (see `Marcher::deferrable`).
const DEFERRED: u8 = 5;

/// Speeds below this are impassable, as in scikit-fmm (1/speed² would overflow near 0).
pub const MIN_SPEED: f64 = f64::EPSILON;

/// Arrival times over a grid, and what path tracing needs to find its way back to the source.
#[derive(Debug, Clone)]
pub struct TravelTime {
    pub(crate) grid: Grid,
    pub(crate) times: Vec<f64>,
    pub(crate) state: Vec<u8>,
    pub(crate) source: Option<Point>,
}

impl TravelTime {
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Seconds from the source to each cell, row-major; `f64::INFINITY` where impassable or unreached.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The point source, for fields made by [`travel_time_from_point`].
    pub fn source(&self) -> Option<Point> {
        self.source
    }
}

/// First-order arrival times from the zero level set of `phi` over `speed` (m/s, row-major; 0 is
/// impassable, see [`MIN_SPEED`]), equal to `skfmm.travel_time(phi, speed, dx, order=1)` with impassable
/// cells masked.
///
/// The front is every passable cell where phi is 0 or changes sign towards a passable 4-neighbour; its
/// times are its interpolated distances to the level set over its own speed, as in scikit-fmm.
pub fn travel_time(grid: &Grid, speed: &[f64], phi: &[f64]) -> Result<TravelTime, FmmError> {
    grid.check_len("speed", speed.len())?;
    grid.check_len("phi", phi.len())?;
    if let Some((index, &value)) = speed
        .iter()
        .enumerate()
        .find(|(_, s)| !(s.is_finite() && **s >= 0.0))
    {
        return Err(FmmError::Speed { index, value });
    }
    if let Some((index, &value)) = phi.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(FmmError::Phi { index, value });
    }
    let mut marcher = Marcher::new(grid, speed);
    if !marcher.init_front(grid, speed, phi) {
        return Err(FmmError::NoSource);
    }
    marcher.march(grid);
    let (times, state) = marcher.finish(grid);
    Ok(TravelTime {
        grid: *grid,
        times,
        state,
        source: None,
    })
}

/// Arrival times from a point: [`travel_time`] with [`point_source_phi`]. Times count from the edge of the
/// one-cell disc around the point (add `cell_size / speed` there for the time from the point itself).
pub fn travel_time_from_point(
    grid: &Grid,
    speed: &[f64],
    source: Point,
) -> Result<TravelTime, FmmError> {
    let phi = point_source_phi(grid, source)?;
    let mut field = travel_time(grid, speed, &phi)?;
    field.source = Some(source);
    Ok(field)
}

/// phi for a point source: distance to the point minus one cell. The first-order march cannot start from a
/// bare point between cells; a disc of one cell always holds a cell (the nearest is at most dx/√2 away) and
/// keeps the sub-cell position in the front's interpolated distances.
pub fn point_source_phi(grid: &Grid, source: Point) -> Result<Vec<f64>, FmmError> {
    if !grid.contains(source) {
        return Err(FmmError::OutsideGrid {
            x: source.x,
            y: source.y,
        });
    }
    let dx = grid.cell_size;
    Ok((0..grid.cells())
        .map(|i| {
            let (col, row) = (i % grid.width, i / grid.width);
            let (ex, ey) = (col as f64 * dx - source.x, row as f64 * dx - source.y);
            (ex * ex + ey * ey).sqrt() - dx
        })
        .collect())
}

/// Blocked cells around the padded grid.
const PAD: usize = 2;

struct Marcher {
    /// Width of the padded grid: the grid plus a border of two blocked cells, so that every cell has the cells
    /// two steps away to look at (scikit-fmm treats off-grid neighbours as masked ones).
    stride: usize,
    dx: f64,
    /// 1/dx², computed as scikit-fmm does (1/dx/dx) so that every update rounds the same.
    idx2: f64,
    /// 1/F² per cell, computed once as scikit-fmm computes it in every update.
    slowness2: Vec<f64>,
    /// Frozen times, infinite elsewhere: an update takes the smaller of two neighbours without asking which
    /// are frozen.
    known: Vec<f64>,
    /// Narrow-band times; a heap entry is live while it holds its cell's.
    queued: Vec<f64>,
    state: Vec<u8>,
}

impl Marcher {
    fn new(grid: &Grid, speed: &[f64]) -> Self {
        let stride = grid.width + 2 * PAD;
        let cells = stride * (grid.height + 2 * PAD);
        let mut marcher = Self {
            stride,
            dx: grid.cell_size,
            idx2: 1.0 / grid.cell_size / grid.cell_size,
            slowness2: vec![0.0; cells],
            known: vec![f64::INFINITY; cells],
            queued: vec![f64::INFINITY; cells],
            state: vec![BLOCKED; cells],
        };
        for (p, &f) in marcher.interior(grid).zip(speed) {
            if f >= MIN_SPEED {
                marcher.slowness2[p] = 1.0 / (f * f);
                marcher.state[p] = FAR;
            }
        }
        marcher
    }

    /// The padded index of each grid cell, in row-major order.
    fn interior(&self, grid: &Grid) -> impl Iterator<Item = usize> + use<> {
        let (stride, width, height) = (self.stride, grid.width, grid.height);
        (PAD..height + PAD)
            .flat_map(move |row| (PAD..width + PAD).map(move |col| row * stride + col))
    }

    /// The 4-neighbours of padded cell `p` by axis, rows first as numpy's axis 0.
    fn neighbours(&self, p: usize) -> [[usize; 2]; 2] {
        [[p - self.stride, p + self.stride], [p - 1, p + 1]]
    }

    /// Freezes scikit-fmm's initial front; false when there is none. Per axis, the distance to the level set
    /// is interpolated linearly towards the nearer sign change; the axes combine as 1/d² = Σ 1/d_axis².
    fn init_front(&mut self, grid: &Grid, speed: &[f64], phi: &[f64]) -> bool {
        let mut padded = vec![0.0; self.state.len()];
        for (p, &value) in self.interior(grid).zip(phi) {
            padded[p] = value;
        }
        let phi = padded;
        let mut any = false;
        for p in self.interior(grid) {
            if self.state[p] != BLOCKED && phi[p] == 0.0 {
                self.state[p] = FRONT;
                self.known[p] = 0.0;
                any = true;
            }
        }
        for (p, f) in self.interior(grid).zip(speed) {
            if self.state[p] != FAR {
                continue;
            }
            let mut inv_d2 = 0.0;
            let mut crosses = false;
            for axis in self.neighbours(p) {
                let mut nearest: f64 = 0.0;
                for n in axis {
                    if self.state[n] != BLOCKED && phi[p] * phi[n] < 0.0 {
                        crosses = true;
                        let d = self.dx * phi[p] / (phi[p] - phi[n]);
                        if nearest == 0.0 || nearest > d {
                            nearest = d;
                        }
                    }
                }
                if nearest > 0.0 {
                    inv_d2 += 1.0 / nearest / nearest;
                }
            }
            if crosses {
                self.state[p] = FRONT;
                self.known[p] = (1.0 / inv_d2).sqrt() / f;
                any = true;
            }
        }
        any
    }

    /// scikit-fmm's first-order update: the larger root of Σ_axis (T − v_axis)²/dx² = 1/F² over the axes
    /// with a frozen neighbour, or the roots' mean (-b/2a) when the discriminant is negative. The operations
    /// are scikit-fmm's, in its order, so results round alike and equal times tie alike.
    #[inline(always)]
    fn update(&self, p: usize) -> f64 {
        let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
        for [lo, hi] in self.neighbours(p) {
            let v = self.known[lo].min(self.known[hi]);
            if v < f64::INFINITY {
                a += self.idx2;
                b -= self.idx2 * 2.0 * v;
                c += self.idx2 * (v * v);
            }
        }
        c -= self.slowness2[p];
        let det = b * b - 4.0 * a * c;
        if det >= 0.0 {
            (-b + det.sqrt()) / 2.0 / a
        } else {
            -b / (2.0 * a)
        }
    }

    /// Recomputes a far, narrow or deferred cell from its frozen neighbours and queues it. Like scikit-fmm, the
    /// new value replaces the old even if larger; the heap entry holding the old one becomes stale.
    #[inline(always)]
    fn relax(&mut self, heap: &mut BinaryHeap<Entry>, p: usize) {
        let s = self.state[p];
        if s != FAR && s != NARROW && s != DEFERRED {
            return;
        }
        let d = self.update(p);
        if s == NARROW && d == self.queued[p] {
            return;
        }
        if s == NARROW && d > self.queued[p] {
            // Cells deferred on p counted on it freezing before them.
            for n in self.neighbours(p).into_iter().flatten() {
                if self.state[n] == DEFERRED {
                    self.push(heap, n);
                }
            }
        }
        self.queued[p] = d;
        if s == FAR && self.deferrable(p, d) {
            self.state[p] = DEFERRED;
        } else {
            self.push(heap, p);
        }
    }

    fn push(&mut self, heap: &mut BinaryHeap<Entry>, p: usize) {
        self.state[p] = NARROW;
        // Non-negative finite f64s order as their bit patterns.
        heap.push(Entry {
            key: self.queued[p].to_bits(),
            cell: p,
        });
    }

    /// Whether a far cell reached along one axis only has, on the other, a queued neighbour due before time
    /// `d`: that neighbour will freeze first and recompute the cell (strictly lower), so queuing `d` now
    /// would only add a stale entry.
    fn deferrable(&self, p: usize, d: f64) -> bool {
        self.neighbours(p).into_iter().any(|axis| {
            axis.iter().all(|&n| self.known[n] == f64::INFINITY)
                && axis
                    .iter()
                    .any(|&n| self.state[n] == NARROW && self.queued[n] < d)
        })
    }

    fn live(&self, entry: Entry) -> bool {
        self.state[entry.cell] == NARROW && self.queued[entry.cell].to_bits() == entry.key
    }

    fn freeze(&mut self, p: usize) {
        self.state[p] = FROZEN;
        self.known[p] = self.queued[p];
    }

    fn march(&mut self, grid: &Grid) {
        let mut heap = BinaryHeap::new();
        for p in self.interior(grid) {
            let touches_front = self
                .neighbours(p)
                .as_flattened()
                .iter()
                .any(|&n| self.state[n] == FRONT);
            if self.state[p] == FAR && touches_front {
                self.relax(&mut heap, p);
            }
        }
        // scikit-fmm freezes all cells of equal time before updating any neighbour; doing the same keeps ties
        // (common under constant speed) from changing the result.
        let mut batch = Vec::new();
        while let Some(entry) = heap.pop() {
            if !self.live(entry) {
                continue;
            }
            batch.clear();
            batch.push(entry.cell);
            self.freeze(entry.cell);
            while let Some(&next) = heap.peek() {
                if self.live(next) {
                    if next.key != entry.key {
                        break;
                    }
                    batch.push(next.cell);
                    self.freeze(next.cell);
                }
                heap.pop();
            }
            for &p in &batch {
                // A neighbour's update changes only if p is (one of) the smaller frozen cells on that axis.
                let t = self.known[p];
                let s = self.stride;
                for (n, beyond) in [
                    (p - s, p - 2 * s),
                    (p + s, p + 2 * s),
                    (p - 1, p - 2),
                    (p + 1, p + 2),
                ] {
                    if t <= self.known[beyond] {
                        self.relax(&mut heap, n);
                    }
                }
            }
        }
    }

    /// The times and states in the caller's (unpadded) layout.
    fn finish(self, grid: &Grid) -> (Vec<f64>, Vec<u8>) {
        debug_assert!(
            !self.state.contains(&DEFERRED),
            "a deferred cell was never queued"
        );
        self.interior(grid)
            .map(|p| (self.known[p], self.state[p]))
            .unzip()
    }
}

/// A queued time (its bits) and cell; the heap pops the smallest time first. Equal times are frozen together,
/// so their order does not matter.
#[derive(Clone, Copy)]
struct Entry {
    key: u64,
    cell: usize,
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.key.cmp(&self.key)
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
    }
}

impl Eq for Entry {}
