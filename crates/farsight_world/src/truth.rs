//! The true cost map: what driving over each cell really costs. For evaluation and the expert only; nothing
//! in the deployed graph or the label pipeline may read it.

use crate::{Grid, World};

/// Slopes steeper than this are lethal by default (about 25°).
pub const DEFAULT_LETHAL_SLOPE_RAD: f64 = 0.44;

/// Cost in [0, 1] per cell of the world's grid: the material's cost, raised on slopes, 1 (lethal) on water and
/// mud, on slopes steeper than `lethal_slope_rad`, and where a trunk stands.
pub fn true_cost(world: &World, lethal_slope_rad: f64) -> Grid<f32> {
    let g = &world.materials;
    let mut cost = Grid::filled(g.width, g.height, g.resolution, g.origin, 1.0f32);
    for row in 0..g.height {
        for col in 0..g.width {
            let [x, y] = g.center(col, row);
            let material = g.data[row * g.width + col];
            let slope = world.slope_at(x, y).unwrap_or(0.0);
            let trunk = world
                .trees
                .near(x, y)
                .any(|t| (t.x - x).hypot(t.y - y) <= t.trunk_radius + 0.5 * g.resolution);
            cost.data[row * g.width + col] =
                if material.is_lethal() || slope > lethal_slope_rad || trunk {
                    1.0
                } else {
                    // Slope adds up to 0.4 on the way to the lethal threshold.
                    (material.cost() + 0.4 * (slope / lethal_slope_rad) as f32).min(0.99)
                };
        }
    }
    cost
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{GeoOrigin, Material, Tree, TreeIndex};

    fn flat(material: Material) -> World {
        let heights = Grid::filled(20, 20, 1.0, [0.0, 0.0], 0.0f32);
        let materials = Grid::filled(20, 20, 1.0, [0.0, 0.0], material);
        let trees = TreeIndex::new(
            vec![Tree {
                x: 10.5,
                y: 10.5,
                trunk_radius: 0.3,
                height: 10.0,
                canopy_radius: 3.0,
            }],
            [0.0, 0.0],
            [20.0, 20.0],
            8.0,
        );
        World {
            heights,
            materials,
            trees,
            origin: GeoOrigin {
                latitude_deg: 40.0,
                longitude_deg: -80.0,
                altitude_m: 300.0,
            },
        }
    }

    #[test]
    fn materials_trunks_and_slopes() {
        let world = flat(Material::Trail);
        let cost = true_cost(&world, DEFAULT_LETHAL_SLOPE_RAD);
        assert_eq!(*cost.get(3, 3).unwrap(), Material::Trail.cost());
        assert_eq!(*cost.get(10, 10).unwrap(), 1.0, "the trunk cell");
        assert_eq!(*cost.at(0.5, 0.5).unwrap(), 0.05);
        let water = true_cost(&flat(Material::Water), DEFAULT_LETHAL_SLOPE_RAD);
        assert!(water.data.iter().all(|&c| c == 1.0));
        // A 45° ramp is lethal everywhere.
        let mut steep = flat(Material::ShortGrass);
        for row in 0..20 {
            for col in 0..20 {
                steep.heights.data[row * 20 + col] = col as f32;
            }
        }
        let cost = true_cost(&steep, DEFAULT_LETHAL_SLOPE_RAD);
        assert_eq!(*cost.get(5, 5).unwrap(), 1.0);
    }
}
