//! Small hand-made worlds whose answers are known in closed form.

use farsight_world::{GeoOrigin, Grid, Material, Tree, TreeIndex, World};

/// A `size`-metre square world centred on the origin, 0.5 m cells, ground height `z(x, y)`.
pub fn world(
    size: f64,
    z: impl Fn(f64, f64) -> f64,
    material: Material,
    trees: Vec<Tree>,
) -> World {
    let res = 0.5;
    let n = (size / res) as usize;
    let origin = [-size / 2.0, -size / 2.0];
    let mut heights = Grid::filled(n, n, res, origin, 0.0f32);
    for r in 0..n {
        for c in 0..n {
            let [x, y] = heights.center(c, r);
            heights.data[r * n + c] = z(x, y) as f32;
        }
    }
    World {
        heights,
        materials: Grid::filled(n, n, res, origin, material),
        trees: TreeIndex::new(trees, origin, [size, size], 8.0),
        origin: GeoOrigin {
            latitude_deg: 40.44,
            longitude_deg: -79.94,
            altitude_m: 300.0,
        },
    }
}

pub fn flat(size: f64, trees: Vec<Tree>) -> World {
    world(size, |_, _| 0.0, Material::ShortGrass, trees)
}

pub fn tree(x: f64, y: f64) -> Tree {
    Tree {
        x,
        y,
        trunk_radius: 0.3,
        height: 15.0,
        canopy_radius: 3.0,
    }
}
