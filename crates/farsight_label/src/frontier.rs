//! Frontier labels from planned paths (paper IV-C).
//!
//! For each path, the frontier is its furthest point that lies inside the camera's field of view and has no
//! lethal cell on the straight line from the start; the frontier's heading bin gets P_k = 1 and C* = the mean
//! traversability of the whole path, and when several paths fall into one bin the most traversable wins (the
//! paper's optimistic rule). A*_k = P_k · C*_k (eq. 6 with both path probabilities taken as certain).

use farsight_heading::{HeadingBins, HeadingTable, Intrinsics, Mount, ProjectionError};
use farsight_msgs::sensor_msgs::msg::CameraInfo;

/// A traversability grid in metres: cell (c, r) covers x ∈ [c, c+1)·cell_m east and y ∈ [r, r+1)·cell_m
/// *south* of the north-west corner (the satellite image's orientation). 0 is lethal.
#[derive(Debug, Clone, PartialEq)]
pub struct TraversabilityGrid {
    pub width: usize,
    pub height: usize,
    pub cell_m: f64,
    pub data: Vec<f32>,
}

impl TraversabilityGrid {
    /// The value of the cell holding continuous cell coordinates `p`; `None` off the grid.
    pub fn at(&self, p: [f64; 2]) -> Option<f32> {
        let (c, r) = (p[0].floor(), p[1].floor());
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.width && (r as usize) < self.height)
            .then(|| self.data[r as usize * self.width + c as usize])
    }

    pub fn is_lethal(&self, p: [f64; 2]) -> bool {
        self.at(p).is_none_or(|t| t.is_nan() || t <= 0.0)
    }

    /// Whether every cell that the segment a → b crosses is passable (an exact grid traversal, so a wall
    /// one cell thick is never stepped over). The start cell is not checked: the vehicle stands on it.
    pub fn line_of_sight(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let d = [b[0] - a[0], b[1] - a[1]];
        let start = [a[0].floor(), a[1].floor()];
        let mut cell = start;
        let end = [b[0].floor(), b[1].floor()];
        let step = [d[0].signum(), d[1].signum()];
        // Parametric distance to the next vertical / horizontal cell boundary, and between boundaries.
        let next = |i: usize| {
            if d[i] == 0.0 {
                f64::INFINITY
            } else {
                let boundary = if d[i] > 0.0 { cell[i] + 1.0 } else { cell[i] };
                (boundary - a[i]) / d[i]
            }
        };
        let mut t_max = [next(0), next(1)];
        let t_delta = [1.0 / d[0].abs(), 1.0 / d[1].abs()];
        loop {
            if cell != start && self.is_lethal([cell[0] + 0.5, cell[1] + 0.5]) {
                return false;
            }
            if cell == end {
                return true;
            }
            let axis = if t_max[0] < t_max[1] { 0 } else { 1 };
            if t_max[axis] > 1.0 {
                return true;
            }
            cell[axis] += step[axis];
            t_max[axis] += t_delta[axis];
        }
    }
}

/// The vehicle on the grid: cell coordinates and heading (counter-clockwise from east, radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPose {
    pub position: [f64; 2],
    pub yaw: f64,
}

impl GridPose {
    /// The heading of `p` in base_link (counter-clockwise from the vehicle's x axis), in (−π, π].
    pub fn heading_to(&self, p: [f64; 2]) -> f64 {
        // Rows grow southwards, so north is −row.
        let bearing = (self.position[1] - p[1]).atan2(p[0] - self.position[0]);
        let a = (bearing - self.yaw).rem_euclid(std::f64::consts::TAU);
        if a > std::f64::consts::PI {
            a - std::f64::consts::TAU
        } else {
            a
        }
    }
}

/// One path's frontier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frontier {
    /// Cell coordinates of the frontier point.
    pub point: [f64; 2],
    pub heading: f64,
    pub bin: usize,
    /// C*: the mean traversability along the whole path.
    pub traversability: f64,
}

/// What makes a path point a frontier.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontierRule {
    pub bins: HeadingBins,
    /// The bins the camera sees (`HeadingTable::covered_bins`).
    pub visible_bins: Vec<bool>,
    /// Points nearer than this [m] are not frontiers (their heading says nothing).
    pub min_distance_m: f64,
}

impl FrontierRule {
    /// The rule for the headings a camera sees: `camera` is the CameraInfo of the image the model sees (after
    /// radio_features' resize and crop or pad), `mount` camera_link in base_link.
    pub fn for_camera(
        camera: &CameraInfo,
        mount: &Mount,
        bins: HeadingBins,
        min_distance_m: f64,
    ) -> Result<Self, ProjectionError> {
        let intrinsics = Intrinsics::from_k(&camera.k, camera.width, camera.height);
        Ok(Self {
            bins,
            visible_bins: HeadingTable::new(intrinsics, mount, bins)?.covered_bins(),
            min_distance_m,
        })
    }

    /// Per-bin values as heading scores: kept in view, NaN outside it (as affordance_head's A_k are).
    pub fn in_view(&self, values: &[f32]) -> Vec<f32> {
        values
            .iter()
            .zip(&self.visible_bins)
            .map(|(&v, &visible)| if visible { v } else { f32::NAN })
            .collect()
    }

    /// The frontier of a path given from the start outwards, or `None` if no point of it qualifies.
    pub fn frontier(
        &self,
        grid: &TraversabilityGrid,
        pose: &GridPose,
        path: &[[f64; 2]],
    ) -> Option<Frontier> {
        let min_cells = self.min_distance_m / grid.cell_m;
        // The furthest qualifying point: search from the far end, cheap tests first.
        let point = path.iter().rev().copied().find(|&p| {
            let (dx, dy) = (p[0] - pose.position[0], p[1] - pose.position[1]);
            dx.hypot(dy) >= min_cells
                && self
                    .bins
                    .bin_of(pose.heading_to(p))
                    .is_some_and(|k| self.visible_bins[k])
                && grid.line_of_sight(pose.position, p)
        })?;
        let heading = pose.heading_to(point);
        Some(Frontier {
            point,
            heading,
            bin: self.bins.bin_of(heading)?,
            traversability: mean_traversability(grid, path),
        })
    }
}

/// The mean traversability of the cells under a path, sampled every half cell along it.
pub fn mean_traversability(grid: &TraversabilityGrid, path: &[[f64; 2]]) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    let mut add = |p: [f64; 2]| {
        if let Some(t) = grid.at(p).filter(|t| t.is_finite()) {
            sum += f64::from(t);
            n += 1;
        }
    };
    if let Some(&first) = path.first() {
        add(first);
    }
    for w in path.windows(2) {
        let len = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        let steps = (len / 0.5).ceil().max(1.0) as usize;
        for s in 1..=steps {
            let f = s as f64 / steps as f64;
            add([
                w[0][0] + f * (w[1][0] - w[0][0]),
                w[0][1] + f * (w[1][1] - w[0][1]),
            ]);
        }
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// The labels of one pose in heading space.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingLabels {
    /// A*_k = P_k · C*_k; NaN for bins outside the field of view.
    pub affordance: Vec<f32>,
    /// P_k: 1 where some path has its frontier in bin k.
    pub frontier: Vec<f32>,
    /// C*_k: the best path traversability in bin k (0 where none).
    pub traversability: Vec<f32>,
    /// The frontier of each planned path that has one, in the order given.
    pub frontiers: Vec<Frontier>,
    /// The frontier of the logged future trajectory, if it has one.
    pub demonstrated: Option<Frontier>,
}

/// Heading labels from the frontiers of the planned paths and of the demonstration.
pub fn heading_labels(
    rule: &FrontierRule,
    frontiers: Vec<Frontier>,
    demonstrated: Option<Frontier>,
) -> HeadingLabels {
    let k = rule.bins.count;
    let mut frontier = vec![0.0f32; k];
    let mut traversability = vec![0.0f32; k];
    for f in frontiers.iter().chain(demonstrated.as_ref()) {
        frontier[f.bin] = 1.0;
        traversability[f.bin] = traversability[f.bin].max(f.traversability as f32);
    }
    let affordance: Vec<f32> = frontier
        .iter()
        .zip(&traversability)
        .map(|(p, c)| p * c)
        .collect();
    HeadingLabels {
        affordance: rule.in_view(&affordance),
        frontier,
        traversability,
        frontiers,
        demonstrated,
    }
}
