//! The labels of one pose: a crop of the prior around the vehicle at the label resolution, Fast Marching from
//! the vehicle, paths traced back from goals on a circle of radius R, and each path's frontier.

use farsight_fmm::{FmmError, Grid, Point, travel_time_from_point};

use crate::frontier::{
    Frontier, FrontierRule, GridPose, HeadingLabels, TraversabilityGrid, heading_labels,
};

/// How labels are made.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelParams {
    /// Radius of the goal circle [m] (R ≫ H, the controller's horizon).
    pub radius_m: f64,
    /// Cell size of the planning crop [m].
    pub cell_m: f64,
    /// Goals on the circle.
    pub goals: usize,
    pub rule: FrontierRule,
}

/// A traversability map in satellite pixels (row 0 north), `pixel_m` metres per pixel; 0 lethal, NaN unknown.
#[derive(Debug, Clone, Copy)]
pub struct PriorView<'a> {
    pub width: usize,
    pub height: usize,
    pub pixel_m: f64,
    pub traversability: &'a [f32],
}

impl PriorView<'_> {
    /// The square crop of side 2R (+ a margin) centred on `centre` (satellite pixels), resampled to `cell_m`:
    /// a cell is lethal if any pixel under it is lethal or unknown, else the mean of its pixels (so a thin
    /// wall survives coarser cells). Returns the crop and the pixel position of its north-west corner.
    pub fn crop(
        &self,
        centre: [f64; 2],
        radius_m: f64,
        cell_m: f64,
    ) -> (TraversabilityGrid, [f64; 2]) {
        let n = (2.0 * radius_m / cell_m).ceil() as usize + 3;
        let cell_px = cell_m / self.pixel_m;
        let corner = [
            centre[0] - n as f64 * cell_px / 2.0,
            centre[1] - n as f64 * cell_px / 2.0,
        ];
        // Sample each cell on a sub-grid no coarser than the pixels; the sample columns and rows are the same
        // for every row and column of cells, so their pixel indices are computed once.
        let sub = cell_px.ceil().max(1.0) as usize;
        let samples = |origin: f64, limit: usize| -> Vec<Option<usize>> {
            (0..n * sub)
                .map(|k| {
                    let (cell, s) = ((k / sub) as f64, (k % sub) as f64);
                    let p = (origin + (cell + (s + 0.5) / sub as f64) * cell_px).floor();
                    (p >= 0.0 && (p as usize) < limit).then_some(p as usize)
                })
                .collect()
        };
        let (cols, rows) = (
            samples(corner[0], self.width),
            samples(corner[1], self.height),
        );
        let mut data = vec![0.0f32; n * n];
        for (i, out) in data.iter_mut().enumerate() {
            let (c, r) = (i % n, i / n);
            let (mut sum, mut count) = (0.0f32, 0);
            'cell: for row in &rows[r * sub..(r + 1) * sub] {
                for col in &cols[c * sub..(c + 1) * sub] {
                    let t = match (row, col) {
                        (Some(row), Some(col)) => self.traversability[row * self.width + col],
                        _ => f32::NAN,
                    };
                    if t.is_nan() || t <= 0.0 {
                        sum = 0.0;
                        count = 1;
                        break 'cell;
                    }
                    sum += t;
                    count += 1;
                }
            }
            *out = sum / count as f32;
        }
        (
            TraversabilityGrid {
                width: n,
                height: n,
                cell_m,
                data,
            },
            corner,
        )
    }
}

/// The labels of one pose and the paths they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseLabels {
    pub labels: HeadingLabels,
    /// Every traced path, vehicle first, in crop cell coordinates.
    pub paths: Vec<Vec<[f64; 2]>>,
    pub crop: TraversabilityGrid,
    /// Satellite pixel of the crop's north-west corner, and satellite pixels per crop cell.
    pub crop_corner: [f64; 2],
    pub cell_px: f64,
    pub pose: GridPose,
}

impl PoseLabels {
    /// A crop cell coordinate in satellite pixels.
    pub fn to_pixel(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.crop_corner[0] + p[0] * self.cell_px,
            self.crop_corner[1] + p[1] * self.cell_px,
        ]
    }
}

/// Labels one pose. `position` is in satellite pixels, `yaw` counter-clockwise from east [rad], `future` the
/// logged trajectory after this pose in satellite pixels (empty if none).
pub fn label_pose(
    prior: &PriorView,
    position: [f64; 2],
    yaw: f64,
    future: &[[f64; 2]],
    params: &LabelParams,
) -> Result<PoseLabels, FmmError> {
    let (crop, corner) = prior.crop(position, params.radius_m, params.cell_m);
    let cell_px = params.cell_m / prior.pixel_m;
    let to_cell = |p: [f64; 2]| [(p[0] - corner[0]) / cell_px, (p[1] - corner[1]) / cell_px];
    let pose = GridPose {
        position: to_cell(position),
        yaw,
    };
    let grid = Grid::new(crop.width, crop.height, crop.cell_m)?;
    let mut speed: Vec<f64> = crop.data.iter().map(|&t| f64::from(t.max(0.0))).collect();
    // The vehicle stands where it stands, whatever the prior says of that cell.
    let here = pose.position[1].floor() as usize * crop.width + pose.position[0].floor() as usize;
    speed[here] = speed[here].max(0.05);
    // farsight_fmm's nodes are cell centres at (col·dx, row·dx); crop cells span [c, c+1).
    let to_fmm = |p: [f64; 2]| Point {
        x: (p[0] - 0.5) * crop.cell_m,
        y: (p[1] - 0.5) * crop.cell_m,
    };
    let from_fmm = |p: &Point| [p.x / crop.cell_m + 0.5, p.y / crop.cell_m + 0.5];
    let source = to_fmm(pose.position);
    let times = travel_time_from_point(&grid, &speed, source)?;
    let mut paths = Vec::new();
    let mut frontiers = Vec::new();
    // Goals at fixed angles from the vehicle's heading (the grid's y runs south, so the heading is −yaw
    // there): which bin a straight path lands in must not depend on the yaw modulo the goals' spacing.
    for goal in times.circle_goals(source, params.radius_m, params.goals, -yaw) {
        // Goals the vehicle cannot reach have no path, which is itself a label (no frontier that way).
        let Ok(path) = times.trace(goal.point) else {
            continue;
        };
        let path: Vec<[f64; 2]> = path.iter().map(from_fmm).collect();
        frontiers.extend(params.rule.frontier(&crop, &pose, &path));
        paths.push(path);
    }
    let demonstrated = demonstration(&crop, &pose, future.iter().map(|&p| to_cell(p)), params);
    Ok(PoseLabels {
        labels: heading_labels(&params.rule, frontiers, demonstrated),
        paths,
        crop,
        crop_corner: corner,
        cell_px,
        pose,
    })
}

/// A pose given in metres (ENU or odom: x east, y north, yaw counter-clockwise from x) on the prior's pixels,
/// as [`label_pose`] takes it: `to_pixel` places a point; the yaw is that of the pixel step one metre ahead
/// (pixel rows grow southwards).
pub fn pixel_pose(
    to_pixel: impl Fn([f64; 2]) -> [f64; 2],
    [x, y]: [f64; 2],
    yaw: f64,
) -> ([f64; 2], f64) {
    let here = to_pixel([x, y]);
    let (s, c) = yaw.sin_cos();
    let ahead = to_pixel([x + c, y + s]);
    (here, (here[1] - ahead[1]).atan2(ahead[0] - here[0]))
}

/// The frontier labels of a pose given in metres (see [`pixel_pose`]), with no logged future, and P_k as
/// heading scores: 1 where a path's frontier falls, 0 elsewhere in view, NaN outside it. On the true map
/// these are the true frontiers (`farsight eval`'s, and the closed loop's oracle row, `oracle_frontiers`).
pub fn frontier_scores(
    prior: &PriorView,
    to_pixel: impl Fn([f64; 2]) -> [f64; 2],
    position: [f64; 2],
    yaw: f64,
    params: &LabelParams,
) -> Result<(PoseLabels, Vec<f32>), FmmError> {
    let (here, yaw) = pixel_pose(to_pixel, position, yaw);
    let labels = label_pose(prior, here, yaw, &[], params)?;
    let scores = params.rule.in_view(&labels.labels.frontier);
    Ok((labels, scores))
}

/// The frontier of the logged future trajectory, cut where it leaves the goal circle.
fn demonstration(
    crop: &TraversabilityGrid,
    pose: &GridPose,
    future: impl Iterator<Item = [f64; 2]>,
    params: &LabelParams,
) -> Option<Frontier> {
    let radius = params.radius_m / crop.cell_m;
    let path: Vec<[f64; 2]> = std::iter::once(pose.position)
        .chain(
            future
                .take_while(|p| (p[0] - pose.position[0]).hypot(p[1] - pose.position[1]) <= radius),
        )
        .collect();
    (path.len() > 1)
        .then(|| params.rule.frontier(crop, pose, &path))
        .flatten()
}
