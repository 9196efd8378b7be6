//! Worlds for the tests: built through one function, so a change to `World` is fixed in one place.
#![allow(dead_code)] // Each test binary uses its own subset.

use farsight_world::{GeoOrigin, Grid, Material, TreeIndex, World};
use std::time::Duration;

pub const ORIGIN: GeoOrigin = GeoOrigin {
    latitude_deg: 45.0,
    longitude_deg: 7.0,
    altitude_m: 300.0,
};

/// `width × height` metres at 0.5 m cells from (0, 0), heights from `z(x, y)` at the cell centres, one material.
pub fn world(width: f64, height: f64, material: Material, z: impl Fn(f64, f64) -> f64) -> World {
    let res = 0.5;
    let (w, h) = ((width / res) as usize, (height / res) as usize);
    let mut heights = Grid::filled(w, h, res, [0.0, 0.0], 0.0f32);
    for row in 0..h {
        for col in 0..w {
            let [x, y] = heights.center(col, row);
            heights.data[row * w + col] = z(x, y) as f32;
        }
    }
    World {
        heights,
        materials: Grid::filled(w, h, res, [0.0, 0.0], material),
        trees: TreeIndex::new(vec![], [0.0, 0.0], [width, height], 10.0),
        origin: ORIGIN,
    }
}

pub fn flat(width: f64, height: f64, material: Material) -> World {
    world(width, height, material, |_, _| 0.0)
}

pub fn secs(s: f64) -> Duration {
    Duration::from_nanos((s * 1e9).round() as u64)
}
