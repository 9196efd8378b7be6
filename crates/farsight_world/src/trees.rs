//! Trees: a trunk (a vertical cylinder, lethal to drive into, a LiDAR and camera occluder) under a canopy
//! (a sphere-ish crown that hides the ground in the satellite view and shades the camera).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tree {
    /// ENU position of the trunk axis [m].
    pub x: f64,
    pub y: f64,
    pub trunk_radius: f64,
    /// Top of the crown above the ground [m].
    pub height: f64,
    /// Crown radius [m].
    pub canopy_radius: f64,
}

/// Trees bucketed on a coarse grid, so that ray casts and cost maps query only nearby trees.
#[derive(Debug, Clone)]
pub struct TreeIndex {
    trees: Vec<Tree>,
    cell: f64,
    origin: [f64; 2],
    cols: usize,
    rows: usize,
    buckets: Vec<Vec<u32>>,
}

impl TreeIndex {
    /// Indexes `trees` over the area starting at `origin` of `size` metres, in buckets of `cell` metres
    /// (a bucket holds every tree whose crown reaches into it).
    pub fn new(trees: Vec<Tree>, origin: [f64; 2], size: [f64; 2], cell: f64) -> Self {
        let cols = (size[0] / cell).ceil().max(1.0) as usize;
        let rows = (size[1] / cell).ceil().max(1.0) as usize;
        let mut buckets = vec![Vec::new(); cols * rows];
        for (i, t) in trees.iter().enumerate() {
            let reach = t.canopy_radius.max(t.trunk_radius);
            let c0 = (((t.x - reach - origin[0]) / cell).floor().max(0.0) as usize).min(cols - 1);
            let c1 = (((t.x + reach - origin[0]) / cell).floor().max(0.0) as usize).min(cols - 1);
            let r0 = (((t.y - reach - origin[1]) / cell).floor().max(0.0) as usize).min(rows - 1);
            let r1 = (((t.y + reach - origin[1]) / cell).floor().max(0.0) as usize).min(rows - 1);
            for r in r0..=r1 {
                for c in c0..=c1 {
                    buckets[r * cols + c].push(i as u32);
                }
            }
        }
        Self {
            trees,
            cell,
            origin,
            cols,
            rows,
            buckets,
        }
    }

    pub fn all(&self) -> &[Tree] {
        &self.trees
    }

    /// Bucket size [m].
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Trees whose crown or trunk may reach the bucket holding (x, y) (empty outside the area).
    pub fn near(&self, x: f64, y: f64) -> impl Iterator<Item = &Tree> {
        let col = ((x - self.origin[0]) / self.cell).floor();
        let row = ((y - self.origin[1]) / self.cell).floor();
        let inside =
            col >= 0.0 && row >= 0.0 && (col as usize) < self.cols && (row as usize) < self.rows;
        let ids: &[u32] = if inside {
            &self.buckets[row as usize * self.cols + col as usize]
        } else {
            &[]
        };
        ids.iter().map(|&i| &self.trees[i as usize])
    }

    /// The trunk that (x, y) is inside, if any.
    pub fn trunk_at(&self, x: f64, y: f64) -> Option<&Tree> {
        self.near(x, y)
            .find(|t| (t.x - x).hypot(t.y - y) <= t.trunk_radius)
    }

    /// The crown that covers (x, y) seen from above, if any.
    pub fn canopy_at(&self, x: f64, y: f64) -> Option<&Tree> {
        self.near(x, y)
            .find(|t| (t.x - x).hypot(t.y - y) <= t.canopy_radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_trunks_and_crowns_across_bucket_edges() {
        let tree = Tree {
            x: 10.0,
            y: 10.0,
            trunk_radius: 0.3,
            height: 12.0,
            canopy_radius: 3.0,
        };
        let index = TreeIndex::new(vec![tree], [0.0, 0.0], [40.0, 40.0], 8.0);
        assert!(index.trunk_at(10.2, 10.0).is_some());
        assert!(index.trunk_at(10.5, 10.0).is_none());
        // (7.5, 10) is in another bucket than the trunk, but inside the crown.
        assert!(index.canopy_at(7.5, 10.0).is_some());
        assert!(index.canopy_at(6.9, 10.0).is_none());
        assert_eq!(index.near(-5.0, 3.0).count(), 0);
    }
}
