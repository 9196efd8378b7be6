//! The local cost map as the critics read it: a validated copy of the CostMap message and cheap lookups by
//! position.

use farsight_msgs::{CostMap, yaw_of};

/// A cost grid in odom: cell (row, col) covers [col, col+1)·resolution along the origin's x axis and
/// [row, row+1)·resolution along its y axis, as in nav_msgs/OccupancyGrid.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub origin_x: f64,
    pub origin_y: f64,
    /// Yaw of the origin pose [rad].
    pub origin_yaw: f64,
    pub resolution: f64,
    pub width: usize,
    pub height: usize,
    /// Row-major from the origin cell, [0,1], NaN unknown.
    pub cost: Vec<f32>,
    /// ROS time of the map's evidence (`info.map_load_time`: salon_costmap's newest LiDAR scan and features
    /// behind it; 0 when it has none) [ns].
    pub evidence_ns: i64,
}

impl Grid {
    /// From a CostMap the caller has validated (sizes, values, finite origin).
    pub(crate) fn from_message(map: &CostMap) -> Self {
        let o = &map.info.origin;
        let q = &o.orientation;
        Self {
            origin_x: o.position.x,
            origin_y: o.position.y,
            origin_yaw: yaw_of(q),
            resolution: f64::from(map.info.resolution),
            width: map.info.width as usize,
            height: map.info.height as usize,
            cost: map.cost.clone(),
            evidence_ns: i64::from(map.info.map_load_time.sec) * 1_000_000_000
                + i64::from(map.info.map_load_time.nanosec),
        }
    }

    /// Lookups in coordinates relative to `(anchor_x, anchor_y)` in odom, in f32.
    pub fn view(&self, anchor_x: f64, anchor_y: f64) -> GridView<'_> {
        let (s, c) = self.origin_yaw.sin_cos();
        GridView {
            origin_x: (self.origin_x - anchor_x) as f32,
            origin_y: (self.origin_y - anchor_y) as f32,
            cos: c as f32,
            sin: s as f32,
            inv_resolution: (1.0 / self.resolution) as f32,
            width: self.width,
            height: self.height,
            cost: &self.cost,
        }
    }
}

/// A grid seen from a rollout's start point.
#[derive(Debug, Clone, Copy)]
pub struct GridView<'a> {
    origin_x: f32,
    origin_y: f32,
    cos: f32,
    sin: f32,
    inv_resolution: f32,
    width: usize,
    height: usize,
    cost: &'a [f32],
}

impl GridView<'_> {
    /// The cost of the cell under (x, y): `None` off the map, NaN where unknown.
    #[inline]
    pub fn at(&self, x: f32, y: f32) -> Option<f32> {
        let (col, row) = self.cell_coordinates(x, y);
        self.at_cell(col, row)
    }

    /// (x, y) in cell units along the grid's axes from its origin.
    #[inline]
    pub fn cell_coordinates(&self, x: f32, y: f32) -> (f32, f32) {
        let (dx, dy) = (x - self.origin_x, y - self.origin_y);
        (
            (dx * self.cos + dy * self.sin) * self.inv_resolution,
            (dy * self.cos - dx * self.sin) * self.inv_resolution,
        )
    }

    /// A metre along the heading (cos, sin), in cell units.
    #[inline]
    pub fn cell_direction(&self, cos: f32, sin: f32) -> (f32, f32) {
        (
            (cos * self.cos + sin * self.sin) * self.inv_resolution,
            (sin * self.cos - cos * self.sin) * self.inv_resolution,
        )
    }

    /// The cost at cell coordinates (col, row): `None` off the map, NaN where unknown.
    #[inline]
    pub fn at_cell(&self, col: f32, row: f32) -> Option<f32> {
        // Truncation is the floor for non-negative values, and the comparisons are false for NaN.
        if col >= 0.0 && row >= 0.0 && col < self.width as f32 && row < self.height as f32 {
            let (col, row) = (col as usize, row as usize);
            self.cost.get(row * self.width + col).copied()
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_found_from_a_rotated_origin() {
        // 4×2 cells of 0.5 m, origin at (10, 20) turned 90°: the grid's x axis is odom's y.
        let grid = Grid {
            origin_x: 10.0,
            origin_y: 20.0,
            origin_yaw: std::f64::consts::FRAC_PI_2,
            resolution: 0.5,
            width: 4,
            height: 2,
            cost: (0..8).map(|i| i as f32 / 10.0).collect(),
            evidence_ns: 0,
        };
        let view = grid.view(9.0, 19.0);
        // Odom (9.75, 21.25): 1.25 m along the grid's x (col 2), 0.25 m along its y (odom -x; row 0).
        assert_eq!(view.at(0.75, 2.25), Some(0.2));
        // Odom (9.25, 20.25): col 0, row 1.
        assert_eq!(view.at(0.25, 1.25), Some(0.4));
        assert_eq!(view.at(1.5, 1.25), None, "behind the origin");
        assert_eq!(view.at(0.75, 3.5), None, "past the last column");
        assert_eq!(view.at(f32::NAN, 1.0), None);
    }
}
