//! The privileged planner: optimal paths on the true cost map. It sees what no deployed node may see, which is
//! why it can referee the protocol: its cost-to-go field says, for every cell, what the rest of the way costs.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use farsight_world::Grid;

/// Added to every cell's cost per metre, so that on free ground the shortest path still wins: an edge costs
/// `length × (ε + mean cost of its two cells)`. With 0.1 a trail metre (0.05) costs half a short-grass metre.
pub const DEFAULT_EPSILON: f64 = 0.1;

/// Why no plan could be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("the goal ({0:.1}, {1:.1}) is outside the map")]
    GoalOutside(f64, f64),
    #[error("the goal ({0:.1}, {1:.1}) is on lethal terrain")]
    GoalLethal(f64, f64),
    #[error("the goal cannot be reached from ({0:.1}, {1:.1})")]
    Unreachable(f64, f64),
}

/// A cell is lethal at this cost or above and is never entered.
pub fn is_lethal(cost: f32) -> bool {
    cost >= 1.0
}

/// The true traversability (1 − cost; 0 where lethal, unknown or off the map) at the centres of a north-up
/// raster's `width`×`height` pixels, row-major, `pixel_to_enu` placing a pixel point in the cost map's
/// frame: what `farsight eval` judges against (`truth/traversability.npy`) and `oracle_frontiers` plans on.
pub fn true_traversability(
    cost: &Grid<f32>,
    [width, height]: [usize; 2],
    pixel_to_enu: impl Fn([f64; 2]) -> [f64; 2],
) -> Vec<f32> {
    (0..width * height)
        .map(|i| {
            let [x, y] = pixel_to_enu([(i % width) as f64 + 0.5, (i / width) as f64 + 0.5]);
            match cost.at(x, y) {
                Some(&c) if c.is_finite() && !is_lethal(c) => 1.0 - c,
                _ => 0.0,
            }
        })
        .collect()
}

/// Marks every cell whose centre lies within `radius_m` of a lethal cell's centre as lethal, so that a point
/// vehicle on the result keeps its whole footprint off lethal ground.
pub fn inflate_lethal(cost: &Grid<f32>, radius_m: f64) -> Grid<f32> {
    let reach = (radius_m / cost.resolution).floor() as isize;
    let r2 = (radius_m / cost.resolution).powi(2);
    let mut out = cost.clone();
    for row in 0..cost.height {
        for col in 0..cost.width {
            if !is_lethal(cost.data[row * cost.width + col]) {
                continue;
            }
            for dr in -reach..=reach {
                for dc in -reach..=reach {
                    let (c, r) = (col as isize + dc, row as isize + dr);
                    if (dr * dr + dc * dc) as f64 <= r2
                        && c >= 0
                        && r >= 0
                        && let Some(v) = out.get_mut(c as usize, r as usize)
                    {
                        *v = 1.0;
                    }
                }
            }
        }
    }
    out
}

/// The 8 neighbour steps (dc, dr) and their lengths in cells.
const STEPS: [(isize, isize, f64); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f64::consts::SQRT_2),
    (1, -1, std::f64::consts::SQRT_2),
    (-1, 1, std::f64::consts::SQRT_2),
    (-1, -1, std::f64::consts::SQRT_2),
];

const NONE: u32 = u32::MAX;

/// The optimal cost from every cell to one goal (8-connected Dijkstra, lethal cells impassable, no diagonal
/// squeezes between two lethal cells), with each cell's next step on its optimal path.
#[derive(Debug, Clone)]
pub struct CostToGo {
    cost: Grid<f32>,
    goal: [f64; 2],
    /// Cost-to-go; infinite where the goal cannot be reached.
    value: Grid<f64>,
    next: Vec<u32>,
}

#[derive(PartialEq)]
struct Open(f64, u32);

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap and we pop the cheapest.
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl CostToGo {
    /// Solves the whole map from `goal` outwards.
    pub fn from_goal(cost: &Grid<f32>, goal: [f64; 2], epsilon: f64) -> Result<Self, PlanError> {
        let (gc, gr) = cost
            .cell_of(goal[0], goal[1])
            .ok_or(PlanError::GoalOutside(goal[0], goal[1]))?;
        let w = cost.width;
        if is_lethal(cost.data[gr * w + gc]) {
            return Err(PlanError::GoalLethal(goal[0], goal[1]));
        }
        let mut value = Grid::filled(w, cost.height, cost.resolution, cost.origin, f64::INFINITY);
        let mut next = vec![NONE; w * cost.height];
        let passable = |c: isize, r: isize| {
            c >= 0
                && r >= 0
                && (c as usize) < w
                && (r as usize) < cost.height
                && !is_lethal(cost.data[r as usize * w + c as usize])
        };
        let mut open = BinaryHeap::new();
        let goal_id = gr * w + gc;
        value.data[goal_id] = 0.0;
        open.push(Open(0.0, goal_id as u32));
        while let Some(Open(v, id)) = open.pop() {
            let id = id as usize;
            if v > value.data[id] {
                continue;
            }
            let (col, row) = ((id % w) as isize, (id / w) as isize);
            let here = f64::from(cost.data[id]);
            for &(dc, dr, len) in &STEPS {
                let (c, r) = (col + dc, row + dr);
                let squeezes =
                    dc != 0 && dr != 0 && !(passable(col + dc, row) && passable(col, row + dr));
                if !passable(c, r) || squeezes {
                    continue;
                }
                let nid = r as usize * w + c as usize;
                let there = f64::from(cost.data[nid]);
                let nv = v + len * cost.resolution * (epsilon + 0.5 * (here + there));
                if nv < value.data[nid] {
                    value.data[nid] = nv;
                    next[nid] = id as u32;
                    open.push(Open(nv, nid as u32));
                }
            }
        }
        Ok(Self {
            cost: cost.clone(),
            goal,
            value,
            next,
        })
    }

    /// The cost map this field was solved on.
    pub fn cost(&self) -> &Grid<f32> {
        &self.cost
    }

    /// The field itself, for figures and inspection.
    pub fn values(&self) -> &Grid<f64> {
        &self.value
    }

    /// Cost-to-go of the cell holding (x, y); infinite outside the map, on lethal ground and where cut off.
    pub fn value_at(&self, x: f64, y: f64) -> f64 {
        self.value.at(x, y).copied().unwrap_or(f64::INFINITY)
    }

    /// The optimal path from `start` to the goal: `start`, the centres of the cells after it, then the goal
    /// itself. `None` when the goal cannot be reached from there.
    pub fn path_from(&self, start: [f64; 2]) -> Option<Path> {
        let (c, r) = self.value.cell_of(start[0], start[1])?;
        let mut id = r * self.value.width + c;
        if !self.value.data[id].is_finite() {
            return None;
        }
        let mut points = vec![start];
        while self.next[id] != NONE {
            id = self.next[id] as usize;
            points.push(
                self.value
                    .center(id % self.value.width, id / self.value.width),
            );
        }
        if points.len() > 1 {
            points.pop();
        }
        points.push(self.goal);
        Some(Path::new(points, &self.cost))
    }
}

/// A polyline in ENU metres with its length and the length-weighted mean cost of the ground under it.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    pub points: Vec<[f64; 2]>,
    pub length_m: f64,
    /// Mean over the path of the cell cost, each segment weighted by its length, its two ends averaged.
    pub mean_cost: f64,
}

impl Path {
    pub fn new(points: Vec<[f64; 2]>, cost: &Grid<f32>) -> Self {
        let at = |p: &[f64; 2]| cost.at(p[0], p[1]).map_or(1.0, |&c| f64::from(c));
        let (mut length, mut weighted) = (0.0, 0.0);
        for pair in points.windows(2) {
            let len = (pair[1][0] - pair[0][0]).hypot(pair[1][1] - pair[0][1]);
            length += len;
            weighted += len * 0.5 * (at(&pair[0]) + at(&pair[1]));
        }
        let mean_cost = if length > 0.0 {
            weighted / length
        } else {
            at(&points[0])
        };
        Self {
            points,
            length_m: length,
            mean_cost,
        }
    }

    /// The point `distance_m` along the path (clamped to its ends) and the heading of the segment it is on.
    pub fn point_at(&self, distance_m: f64) -> ([f64; 2], f64) {
        let mut left = distance_m.max(0.0);
        let mut heading = 0.0;
        for pair in self.points.windows(2) {
            let (dx, dy) = (pair[1][0] - pair[0][0], pair[1][1] - pair[0][1]);
            let len = dx.hypot(dy);
            if len == 0.0 {
                continue;
            }
            heading = dy.atan2(dx);
            if left <= len {
                let t = left / len;
                return ([pair[0][0] + t * dx, pair[0][1] + t * dy], heading);
            }
            left -= len;
        }
        (*self.points.last().expect("a path has points"), heading)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(n: usize, res: f64, c: f32) -> Grid<f32> {
        Grid::filled(n, n, res, [0.0, 0.0], c)
    }

    #[test]
    fn empty_map_gives_the_octile_distance() {
        let cost = uniform(60, 0.5, 0.2);
        let goal = cost.center(50, 40);
        let ctg = CostToGo::from_goal(&cost, goal, DEFAULT_EPSILON).unwrap();
        let start = cost.center(5, 10);
        let path = ctg.path_from(start).unwrap();
        // 45 columns and 30 rows apart: 30 diagonal steps and 15 straight ones.
        let octile = 0.5 * (30.0 * std::f64::consts::SQRT_2 + 15.0);
        assert!((path.length_m - octile).abs() < 1e-9, "{}", path.length_m);
        assert!((path.mean_cost - 0.2).abs() < 1e-6);
        let v = ctg.value_at(start[0], start[1]);
        assert!((v - octile * (DEFAULT_EPSILON + 0.2)).abs() < 1e-6, "{v}");
        assert_eq!(path.points.first(), Some(&start));
        assert_eq!(path.points.last(), Some(&goal));
    }

    #[test]
    fn goes_round_a_wall_and_never_enters_lethal_cells() {
        // A wall across x = 10 m from the south edge up to y = 20 m; start and goal on either side of it.
        let mut cost = uniform(60, 0.5, 0.1);
        for row in 0..40 {
            *cost.get_mut(20, row).unwrap() = 1.0;
        }
        let ctg = CostToGo::from_goal(&cost, [15.0, 2.0], DEFAULT_EPSILON).unwrap();
        let path = ctg.path_from([5.0, 2.0]).unwrap();
        assert!(
            path.points
                .iter()
                .all(|p| !is_lethal(*cost.at(p[0], p[1]).unwrap()))
        );
        let top = path.points.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
        assert!(
            top > 20.0,
            "the path must pass the wall's end, reached y = {top}"
        );
        // Round the end of the wall: at least the two legs up to and down from y = 20 m.
        assert!(path.length_m >= 2.0 * 18.0, "{}", path.length_m);
        assert!(ctg.value_at(10.2, 5.0).is_infinite());
    }

    #[test]
    fn cost_to_go_falls_along_the_path() {
        let mut cost = uniform(40, 1.0, 0.3);
        for (i, v) in cost.data.iter_mut().enumerate() {
            *v = 0.05 + 0.9 * ((i * 7919) % 97) as f32 / 97.0;
        }
        let ctg = CostToGo::from_goal(&cost, [35.5, 30.5], DEFAULT_EPSILON).unwrap();
        let path = ctg.path_from([2.5, 3.5]).unwrap();
        let values: Vec<f64> = path
            .points
            .iter()
            .map(|p| ctg.value_at(p[0], p[1]))
            .collect();
        assert!(values.windows(2).all(|w| w[1] < w[0]), "{values:?}");
        assert_eq!(*values.last().unwrap(), 0.0);
        // Each step's drop is exactly the edge cost it pays.
        for (pair, v) in path.points.windows(2).zip(values.windows(2)) {
            let len = (pair[1][0] - pair[0][0]).hypot(pair[1][1] - pair[0][1]);
            let c = |p: [f64; 2]| f64::from(*cost.at(p[0], p[1]).unwrap());
            let edge = len * (DEFAULT_EPSILON + 0.5 * (c(pair[0]) + c(pair[1])));
            assert!((v[0] - v[1] - edge).abs() < 1e-9);
        }
    }

    #[test]
    fn no_squeeze_between_diagonal_lethal_cells_and_inflation_grows_them() {
        let mut cost = uniform(10, 1.0, 0.1);
        // A diagonal line of lethal cells splits the map; diagonal moves through it would squeeze.
        for i in 0..10 {
            *cost.get_mut(i, i).unwrap() = 1.0;
        }
        let ctg = CostToGo::from_goal(&cost, [8.5, 2.5], DEFAULT_EPSILON).unwrap();
        assert!(ctg.value_at(1.5, 7.5).is_infinite());
        let inflated = inflate_lethal(&uniform(10, 1.0, 0.1), 1.0);
        assert_eq!(inflated, uniform(10, 1.0, 0.1));
        let mut one = uniform(10, 1.0, 0.1);
        *one.get_mut(5, 5).unwrap() = 1.0;
        let inflated = inflate_lethal(&one, 1.0);
        assert_eq!(inflated.data.iter().filter(|&&c| is_lethal(c)).count(), 5);
        assert!(matches!(
            CostToGo::from_goal(&one, [5.5, 5.5], 0.1),
            Err(PlanError::GoalLethal(..))
        ));
    }
}
