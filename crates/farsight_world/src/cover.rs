//! Ground cover shared by the procedural and the DEM worlds: meadows of short and tall grass with brush, forest
//! stands with their trees, rock on steep ground. Cells that the caller already decided (trail, water, mud,
//! outcrops, or an aerial image's reading) are kept.

use crate::noise::{Rng, fbm, smoothstep};
use crate::{Grid, Material, Tree};

/// What the cover painter may not change and how it may lean.
pub(crate) struct CoverInput<'a> {
    pub heights: &'a Grid<f32>,
    /// A material already decided per cell (kept as is).
    pub fixed: &'a [Option<Material>],
    /// Distance [m] from each cell to the nearest trail centreline (`f32::INFINITY` where there is none).
    pub trail_distance: &'a [f32],
    pub trail_half_width: f64,
    /// Added to the forest field per cell: positive forces forest, negative clears it.
    pub forest_bias: &'a [f32],
    pub forest_density: f64,
    pub lethal_slope_rad: f64,
    pub seed: u64,
}

/// Forest field and its threshold: a cell is forest where `field > threshold`.
pub(crate) struct Forest {
    pub field: Vec<f32>,
    pub threshold: f32,
}

/// Paints every undecided cell, and returns the materials with the forest field the trees are placed from.
pub(crate) fn paint(input: &CoverInput) -> (Grid<Material>, Forest) {
    let h = input.heights;
    let n = h.width * h.height;
    let seed = input.seed;
    let mut field = vec![0f32; n];
    for row in 0..h.height {
        for col in 0..h.width {
            let [x, y] = h.center(col, row);
            let i = row * h.width + col;
            // Stands of about 150 m with ragged edges.
            field[i] = (fbm(seed ^ 0xF0, x, y, 150.0, 3) + 0.2 * fbm(seed ^ 0xF1, x, y, 25.0, 2))
                as f32
                + input.forest_bias[i];
        }
    }
    let threshold = quantile_threshold(&field, input.forest_density);
    let mut materials = Grid::filled(
        h.width,
        h.height,
        h.resolution,
        h.origin,
        Material::ShortGrass,
    );
    for row in 0..h.height {
        for col in 0..h.width {
            let i = row * h.width + col;
            let [x, y] = h.center(col, row);
            materials.data[i] = if let Some(m) = input.fixed[i] {
                m
            } else {
                let slope = slope_at(h, col, row);
                let f = f64::from(field[i] - threshold);
                let shoulder = f64::from(input.trail_distance[i]) - input.trail_half_width;
                let patch = fbm(seed ^ 0xB1, x, y, 22.0, 3);
                let tall = fbm(seed ^ 0x7A, x, y, 70.0, 3) + 0.25 * fbm(seed ^ 0x7B, x, y, 9.0, 2);
                if slope > 0.8 * input.lethal_slope_rad {
                    Material::Rock
                } else if f > 0.0 {
                    Material::ForestFloor
                } else if shoulder < 2.0 {
                    // Trail shoulders are kept short by traffic.
                    Material::ShortGrass
                } else if f > -0.05 || patch > 0.42 {
                    // Brush at forest edges and in patches in the meadows.
                    Material::Brush
                } else if tall > 0.05 {
                    Material::TallGrass
                } else {
                    Material::ShortGrass
                }
            };
        }
    }
    (materials, Forest { field, threshold })
}

/// The value above which `fraction` of `field` lies (sampled, so it costs little).
fn quantile_threshold(field: &[f32], fraction: f64) -> f32 {
    if fraction <= 0.0 {
        return f32::INFINITY;
    }
    let mut sample: Vec<f32> = field.iter().step_by(7).copied().collect();
    sample.sort_by(f32::total_cmp);
    let k = ((1.0 - fraction.min(1.0)) * (sample.len() - 1) as f64).round() as usize;
    sample[k]
}

/// Slope [rad] at a cell from central differences on the grid.
pub(crate) fn slope_at(h: &Grid<f32>, col: usize, row: usize) -> f64 {
    let v = |c: usize, r: usize| f64::from(h.data[r * h.width + c]);
    let (c0, c1) = (col.saturating_sub(1), (col + 1).min(h.width - 1));
    let (r0, r1) = (row.saturating_sub(1), (row + 1).min(h.height - 1));
    let dx = (v(c1, row) - v(c0, row)) / (((c1 - c0).max(1)) as f64 * h.resolution);
    let dy = (v(col, r1) - v(col, r0)) / (((r1 - r0).max(1)) as f64 * h.resolution);
    dx.hypot(dy).atan()
}

/// A tree of a random size; taller trees have wider crowns and thicker trunks.
pub(crate) fn random_tree(rng: &mut Rng, x: f64, y: f64, vigour: f64) -> Tree {
    let g = (rng.f64() * (0.5 + 0.5 * vigour)).clamp(0.0, 1.0);
    let height = 8.0 + 17.0 * g;
    Tree {
        x,
        y,
        trunk_radius: (0.15 + 0.25 * g + rng.range(-0.03, 0.03)).clamp(0.15, 0.4),
        height,
        canopy_radius: (2.0 + 3.0 * g + rng.range(-0.5, 0.5)).clamp(2.0, 5.0),
    }
}

/// Trees on a jittered 3.2 m lattice inside the forest (denser deeper in a stand) and a few lone trees in the
/// meadows; never on a trail (trunk clear of the trail edge by `clearance` m), water, mud or rock.
pub(crate) fn place_trees(
    materials: &Grid<Material>,
    forest: &Forest,
    trail_distance: &[f32],
    trail_half_width: f64,
    seed: u64,
) -> Vec<Tree> {
    const SPACING: f64 = 3.2;
    let mut rng = Rng::stream(seed, 0x7EE5);
    let [w, h] = materials.size_m();
    let (nx, ny) = ((w / SPACING) as usize, (h / SPACING) as usize);
    let mut trees = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let x = materials.origin[0] + (i as f64 + rng.range(0.15, 0.85)) * SPACING;
            let y = materials.origin[1] + (j as f64 + rng.range(0.15, 0.85)) * SPACING;
            let roll = rng.f64();
            let Some((col, row)) = materials.cell_of(x, y) else {
                continue;
            };
            let k = row * materials.width + col;
            let depth = f64::from(forest.field[k] - forest.threshold);
            let p = match materials.data[k] {
                Material::ForestFloor => 0.45 + 0.45 * smoothstep(0.0, 0.15, depth),
                Material::ShortGrass | Material::TallGrass => 0.004,
                Material::Brush => 0.03,
                _ => 0.0,
            };
            if roll >= p {
                continue;
            }
            let tree = random_tree(&mut rng, x, y, smoothstep(-0.05, 0.2, depth));
            if f64::from(trail_distance[k]) >= trail_half_width + tree.trunk_radius + CLEARANCE_M
                && clear_of_lethal_ground(materials, x, y, tree.trunk_radius)
            {
                trees.push(tree);
            }
        }
    }
    trees
}

/// Gap kept between a trunk and the trail edge [m].
pub(crate) const CLEARANCE_M: f64 = 0.6;

/// True when no water, mud or rock lies under the trunk.
pub(crate) fn clear_of_lethal_ground(materials: &Grid<Material>, x: f64, y: f64, r: f64) -> bool {
    [(0.0, 0.0), (r, 0.0), (-r, 0.0), (0.0, r), (0.0, -r)]
        .iter()
        .all(|(dx, dy)| {
            matches!(
                materials.at(x + dx, y + dy),
                Some(
                    Material::ForestFloor
                        | Material::ShortGrass
                        | Material::TallGrass
                        | Material::Brush
                )
            )
        })
}
