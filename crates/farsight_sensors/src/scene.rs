//! The ray caster that the camera and the LiDAR share, so that both see exactly the same geometry.
//!
//! The ground is the world's height field, bilinear between cell centres exactly as [`World::height_at`]
//! interpolates it. Rays skip free space with a max-height pyramid (each level stores, per block of 2^k × 2^k
//! quads, the highest corner) and, in the one quad where they cross the surface, solve the crossing in closed
//! form: along a ray a bilinear patch is a quadratic in the distance. Trees are trunk cylinders under crown
//! ellipsoids, found by walking a 2 m tree grid along the ray's 2D path (16 m blocks the ray passes above or
//! below everything in are skipped whole). The camera and the LiDAR, which cast many rays from one point,
//! turn that round: they test each trunk and crown against the few rays its bounding box projects onto,
//! nearest first, and then walk only the ground, up to the tree hit. Rays next to each other share what they
//! learnt: a ray that rises faster than the ground can slope starts its ground walk where its neighbour's
//! ended.

use crate::light::GroundLight;
use farsight_world::{Material, Tree, World};
use nalgebra::{Point3, Vector3};
use std::sync::{Arc, Mutex};

/// What a ray hit first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HitKind {
    /// Nothing within range (the camera's sky, a LiDAR non-return).
    Sky,
    Ground,
    Trunk,
    Crown,
}

/// The first surface along a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray [m].
    pub range: f64,
    /// World ENU point hit.
    pub point: Point3<f64>,
    /// Unit outward surface normal there.
    pub normal: Vector3<f64>,
    /// `Ground`, `Trunk` or `Crown` (never `Sky`).
    pub kind: HitKind,
    /// Index into `world.trees.all()` for trunk and crown hits.
    pub tree: Option<usize>,
}

/// A tree's trunk or crown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TreePart {
    pub(crate) tree: u32,
    pub(crate) crown: bool,
}

/// Bucket size of the tree grid [m]: small enough that a bucket holds one or two trunks.
const TREE_CELL_M: f64 = 2.0;

/// Tree buckets per side of a coarse block, which a ray passing it by skips in one step.
const COARSE: usize = 8;

/// Where a cast stops to see whether it is done: ground and trees are walked a stretch at a time, so that
/// neither walks far past what the other already hit (a trunk 5 m ahead, or the ground 20 m ahead).
const STRETCHES_M: [f64; 4] = [8.0, 25.0, 80.0, f64::INFINITY];

/// The pyramid level a ground walk starts at: sensors sit near the ground, so the blocks around them are
/// rarely wholly below the ray, and starting low saves the walk down from the top.
const START_LEVEL: usize = 3;

/// Vertical semi-axis of a tree's crown ellipsoid [m]: a little taller than wide, and never more than the
/// upper half of the tree, so that a trunk always shows below it.
pub fn crown_half_height(tree: &Tree) -> f64 {
    (1.25 * tree.canopy_radius)
        .min(0.45 * tree.height)
        .max(0.05)
}

/// A [`World`] prepared for ray casting. Build it once per world (it takes a few tens of milliseconds) and keep
/// it; it holds the world, so a simulator can keep it in place of the world.
pub struct Scene {
    world: Arc<World>,
    ground: HeightPyramid,
    trees: TreeGrid,
    /// Ground light per sun direction the cameras asked for (the last few).
    light: Mutex<Vec<Arc<GroundLight>>>,
}

impl Scene {
    /// Takes a `World` or an `Arc<World>` shared with others.
    pub fn new(world: impl Into<Arc<World>>) -> Self {
        let world = world.into();
        Self {
            ground: HeightPyramid::new(&world),
            trees: TreeGrid::new(&world),
            world,
            light: Mutex::new(Vec::new()),
        }
    }

    /// Sun and sky on the ground for sunlight towards `sun` (a unit vector), kept for the next frames.
    pub(crate) fn ground_light(&self, sun: &Vector3<f64>) -> Arc<GroundLight> {
        let mut cache = self.light.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(l) = cache.iter().find(|l| l.sun() == sun) {
            return l.clone();
        }
        let l = Arc::new(GroundLight::new(self, *sun));
        if cache.len() == 4 {
            cache.remove(0);
        }
        cache.push(l.clone());
        l
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The first hit along the unit ray `origin + t·dir`, `0 ≤ t ≤ max_range`.
    pub fn cast(&self, origin: &Point3<f64>, dir: &Vector3<f64>, max_range: f64) -> Option<Hit> {
        debug_assert!(
            (dir.norm() - 1.0).abs() < 1e-6,
            "cast needs a unit direction"
        );
        let inv_d = [1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z];
        let mut walk = self.ground.walk(origin, dir, &inv_d, max_range);
        let mut trees = self.trees.walk(origin, dir, &inv_d, max_range, None, false);
        for end in STRETCHES_M {
            let t1 = end.min(max_range);
            let ground = walk.until(t1);
            let tree = trees.until(ground.as_ref().map_or(t1, |h| h.range));
            if tree.is_some() || ground.is_some() || t1 >= max_range {
                return tree.or(ground);
            }
        }
        None
    }

    /// Every trunk and crown with its bounding box (lowest and highest corner): the sensors project the boxes
    /// to find the few rays each part may meet, which costs far less than walking every ray over the tree grid.
    pub(crate) fn tree_parts(&self) -> impl Iterator<Item = (TreePart, [[f64; 3]; 2])> + '_ {
        self.trees.shapes.iter().enumerate().flat_map(|(i, s)| {
            let tree = i as u32;
            let (r, c) = (s.crown_radius, s.crown_half_height);
            let t = s.trunk_radius;
            [
                (
                    TreePart { tree, crown: false },
                    [[s.x - t, s.y - t, s.base_z], [s.x + t, s.y + t, s.crown_z]],
                ),
                (
                    TreePart { tree, crown: true },
                    [
                        [s.x - r, s.y - r, s.crown_z - c],
                        [s.x + r, s.y + r, s.crown_z + c],
                    ],
                ),
            ]
        })
    }

    /// Where the unit ray `origin + t·dir` enters `part` from outside, `0 ≤ t ≤ bound` (the test
    /// [`Scene::cast`] makes).
    #[inline]
    pub(crate) fn part_hit(
        &self,
        part: TreePart,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        bound: f64,
    ) -> Option<f64> {
        let shape = &self.trees.shapes[part.tree as usize];
        if part.crown {
            shape.crown_hit(origin, dir, bound)
        } else {
            shape.trunk_hit(origin, dir, bound)
        }
        .map(|(t, _)| t)
    }

    /// [`Scene::cast`] for a ray whose nearest tree hit the caller found by testing every part that may meet
    /// it ([`Scene::tree_parts`]), and that it knows clears the ground up to `ground_clear` (see
    /// [`Scene::clears_ground_like`]), so that only the ground is left to walk, from there; also returns how
    /// far this ray is known to clear the ground, for the next ray.
    pub(crate) fn cast_past_trees(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        max_range: f64,
        ground_clear: f64,
        tree: Option<(f64, TreePart)>,
    ) -> (Option<Hit>, f64) {
        let limit = tree.map_or(max_range, |(t, _)| t);
        let (ground, clear) = if ground_clear >= limit
            || (dir.z >= 0.0 && origin.z + dir.z * ground_clear > self.ground.zmax)
        {
            // Known clear up to the tree, or rising above the highest ground: no walk to set up.
            (None, ground_clear)
        } else {
            let inv_d = [1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z];
            let mut walk = self.ground.walk(origin, dir, &inv_d, max_range);
            walk.t = fmax(walk.t, ground_clear);
            let ground = walk.until(limit);
            let clear = ground.as_ref().map_or(walk.clear(), |h| h.range);
            (ground, clear)
        };
        let hit = match tree {
            // A tree wins a tie, as in `cast`.
            Some((t, part)) if ground.as_ref().is_none_or(|g| t <= g.range) => {
                let kind = if part.crown {
                    HitKind::Crown
                } else {
                    HitKind::Trunk
                };
                let shape = &self.trees.shapes[part.tree as usize];
                Some(shape.hit(origin, dir, t, kind, part.tree as usize))
            }
            _ => ground,
        };
        (hit, clear)
    }

    /// Whether ray `b` from the same origin clears the ground wherever ray `a` does. It does when, per metre
    /// along them, `b` rises above `a` by more than the steepest ground slope times how far it strays
    /// sideways: then `b` stays above ground that `a` passed over. Neighbouring camera pixels usually qualify,
    /// which spares most of their ground walk.
    pub(crate) fn clears_ground_like(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        let d = b - a;
        let g = self.ground.max_slope;
        d.z > 1e-9 && d.z * d.z > g * g * (d.x * d.x + d.y * d.y)
    }

    /// Whether a tree (other than `skip`) stands in the way of the unit ray from `origin` towards the sky
    /// (cheap sun shadows: the ground's own shadows are left to Lambert's cosine).
    pub fn tree_shadow(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        skip: Option<usize>,
    ) -> bool {
        self.trees
            .walk(
                origin,
                dir,
                &[1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z],
                f64::INFINITY,
                skip,
                true,
            )
            .until(f64::INFINITY)
            .is_some()
    }

    /// Whether a crown covers (x, y) seen from above.
    pub fn under_canopy(&self, x: f64, y: f64) -> bool {
        self.trees.under_canopy(x, y)
    }
}

/// `World::material_at` without its libm `floor` calls: the sensors look a material up for every ground hit.
pub(crate) fn material(world: &World, x: f64, y: f64) -> Option<Material> {
    let g = &world.materials;
    let (gx, gy) = (
        (x - g.origin[0]) / g.resolution,
        (y - g.origin[1]) / g.resolution,
    );
    (gx >= 0.0 && gy >= 0.0 && gx < g.width as f64 && gy < g.height as f64)
        .then(|| g.data[gy as usize * g.width + gx as usize])
}

/// `a.min(b)` without the NaN care that `f64::min` costs in the inner loops (no NaN reaches them).
#[inline]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

#[inline]
fn fmax(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// `floor(v)` clamped to `0..n` (`n > 0`), without a libm call (through a saturating i32 conversion).
#[inline]
fn cell(v: f64, n: usize) -> usize {
    if v > 0.0 {
        (v as i32 as usize).min(n - 1)
    } else {
        0
    }
}

/// One level of the max-height pyramid.
struct Level {
    /// Quads a block spans each way (2^k), and its inverse.
    size: f64,
    scale: f64,
    cols: usize,
    rows: usize,
    max: Vec<f32>,
}

struct HeightPyramid {
    /// Cell centres per row (quads are between them).
    w: usize,
    res: f64,
    inv_res: f64,
    /// The last cell centre's column and row, in grid units.
    last: [f64; 2],
    /// World (x, y) of the centre of cell (0, 0).
    x0: f64,
    y0: f64,
    z: Vec<f32>,
    /// Unit normals at the cell centres, interpolated bilinearly for smooth shading.
    normals: Vec<[f32; 3]>,
    /// Level k holds blocks of 2^k × 2^k quads; empty when the map has fewer than 2 × 2 cells.
    levels: Vec<Level>,
    /// The highest ground (−∞ for a map without quads).
    zmax: f64,
    /// A bound on the ground's slope (|∇h|) anywhere: the steepest step along x and along y, combined.
    max_slope: f64,
}

impl HeightPyramid {
    fn new(world: &World) -> Self {
        let g = &world.heights;
        let (w, h, res) = (g.width, g.height, g.resolution);
        let z = g.data.clone();
        let at = |c: usize, r: usize| f64::from(z[r * w + c]);
        let mut normals = Vec::with_capacity(w * h);
        for r in 0..h {
            for c in 0..w {
                let (cl, cr) = (c.saturating_sub(1), (c + 1).min(w - 1));
                let (rd, ru) = (r.saturating_sub(1), (r + 1).min(h - 1));
                let dzdx = (at(cr, r) - at(cl, r)) / (((cr - cl).max(1)) as f64 * res);
                let dzdy = (at(c, ru) - at(c, rd)) / (((ru - rd).max(1)) as f64 * res);
                let n = Vector3::new(-dzdx, -dzdy, 1.0).normalize();
                normals.push([n.x as f32, n.y as f32, n.z as f32]);
            }
        }
        let (mut sx, mut sy) = (0.0f64, 0.0f64);
        for r in 0..h {
            for c in 0..w {
                if c + 1 < w {
                    sx = sx.max((at(c + 1, r) - at(c, r)).abs());
                }
                if r + 1 < h {
                    sy = sy.max((at(c, r + 1) - at(c, r)).abs());
                }
            }
        }
        let max_slope = sx.hypot(sy) / res;
        let mut levels = Vec::new();
        if w >= 2 && h >= 2 {
            let (cols, rows) = (w - 1, h - 1);
            let mut max = Vec::with_capacity(cols * rows);
            for r in 0..rows {
                for c in 0..cols {
                    let i = r * w + c;
                    max.push(z[i].max(z[i + 1]).max(z[i + w]).max(z[i + w + 1]));
                }
            }
            levels.push(Level {
                size: 1.0,
                scale: 1.0,
                cols,
                rows,
                max,
            });
            while let Some(prev) = levels.last().filter(|l| l.cols > 1 || l.rows > 1) {
                let (cols, rows) = (prev.cols.div_ceil(2), prev.rows.div_ceil(2));
                let mut max = vec![f32::NEG_INFINITY; cols * rows];
                for r in 0..prev.rows {
                    for c in 0..prev.cols {
                        let m = &mut max[(r / 2) * cols + c / 2];
                        *m = m.max(prev.max[r * prev.cols + c]);
                    }
                }
                let size = 2.0 * prev.size;
                levels.push(Level {
                    size,
                    scale: 1.0 / size,
                    cols,
                    rows,
                    max,
                });
            }
        }
        Self {
            zmax: levels
                .last()
                .map_or(f64::NEG_INFINITY, |top| f64::from(top.max[0])),
            w,
            res,
            inv_res: 1.0 / res,
            last: [(w - 1) as f64, (h - 1) as f64],
            x0: g.origin[0] + 0.5 * res,
            y0: g.origin[1] + 0.5 * res,
            z,
            normals,
            levels,
            max_slope,
        }
    }

    /// Starts a walk of the ray `o + t·d` over the ground, to be advanced stretch by stretch.
    /// `inv_d` is `1 / d` per axis (shared with the tree walk: divisions are dear).
    fn walk<'a>(
        &'a self,
        o: &'a Point3<f64>,
        d: &'a Vector3<f64>,
        inv_d: &[f64; 3],
        max_range: f64,
    ) -> GroundWalk<'a> {
        // The ray in grid units: quads span integer coordinates, corner (i, j) is cell centre (i, j).
        let inv_res = self.inv_res;
        let inv_dz = inv_d[2];
        let g0 = [(o.x - self.x0) * inv_res, (o.y - self.y0) * inv_res];
        let u = [d.x * inv_res, d.y * inv_res];
        let mut walk = GroundWalk {
            pyramid: self,
            o,
            d,
            g0,
            u,
            inv_u: [inv_d[0] * self.res, inv_d[1] * self.res],
            t: 0.0,
            t_out: max_range,
            t_map: f64::INFINITY,
            lvl: self.levels.len().saturating_sub(1).min(START_LEVEL),
        };
        let Some(top) = self.levels.last() else {
            walk.t = f64::INFINITY;
            return walk;
        };
        for (k, hi) in self.last.into_iter().enumerate() {
            if u[k] == 0.0 {
                if !(0.0..=hi).contains(&g0[k]) {
                    walk.t = f64::INFINITY;
                    walk.t_map = 0.0;
                }
            } else {
                let inv = walk.inv_u[k];
                let (a, b) = (-g0[k] * inv, (hi - g0[k]) * inv);
                let (near, far) = (fmin(a, b), fmax(a, b));
                if near > 0.0 {
                    // Starting off the map: nothing is known to clear for other rays.
                    walk.t_map = 0.0;
                }
                walk.t = fmax(walk.t, near);
                walk.t_out = fmin(walk.t_out, far);
                walk.t_map = fmin(walk.t_map, far);
            }
        }
        // Above the highest point the ray meets nothing.
        let zmax = f64::from(top.max[0]);
        if d.z >= 0.0 && o.z > zmax {
            walk.t = f64::INFINITY;
        } else if d.z > 0.0 {
            walk.t_out = walk.t_out.min((zmax - o.z) * inv_dz);
        } else if d.z < 0.0 && o.z > zmax {
            walk.t = walk.t.max((zmax - o.z) * inv_dz);
        }
        walk
    }
}

/// A ray's walk down and up the pyramid: blocks the ray passes wholly above are skipped, and the next level
/// up tried; a block it may touch is split, down to single quads, where the crossing is solved.
struct GroundWalk<'a> {
    pyramid: &'a HeightPyramid,
    o: &'a Point3<f64>,
    d: &'a Vector3<f64>,
    /// The ray's start and direction in grid units.
    g0: [f64; 2],
    u: [f64; 2],
    inv_u: [f64; 2],
    /// Walked up to here, at this level.
    t: f64,
    lvl: usize,
    /// Where the ray leaves the map, the range, or the heights.
    t_out: f64,
    /// Where it leaves the map (0 if it starts off it): beyond, no height bounds the ground under other rays.
    t_map: f64,
}

impl GroundWalk<'_> {
    /// The first crossing of the ray with the bilinear patch of quad (i, j) for t in [t_a, t_b].
    fn quad_hit(&self, (i, j): (usize, usize), t_a: f64, t_b: f64) -> Option<Hit> {
        let (p, o, d) = (self.pyramid, self.o, self.d);
        let ([gx0, gy0], u) = (self.g0, self.u);
        let k = j * p.w + i;
        let h = |k: usize| f64::from(p.z[k]);
        let (h00, h10, h01, h11) = (h(k), h(k + 1), h(k + p.w), h(k + p.w + 1));
        let (b, c, e) = (h10 - h00, h01 - h00, h00 - h10 - h01 + h11);
        let (du, dv) = (u[0], u[1]);
        let u0 = gx0 + du * t_a - i as f64;
        let v0 = gy0 + dv * t_a - j as f64;
        // f(s) = ray z − ground z = a0 + a1·s + a2·s² for s = t − t_a.
        let a0 = o.z + d.z * t_a - (h00 + b * u0 + c * v0 + e * u0 * v0);
        let a1 = d.z - (b * du + c * dv + e * (u0 * dv + v0 * du));
        let a2 = -e * du * dv;
        let len = t_b - t_a;
        let s = if a0 <= 0.0 {
            0.0
        } else {
            first_root(a0, a1, a2, len)?
        };
        let (u, v) = ((u0 + du * s).clamp(0.0, 1.0), (v0 + dv * s).clamp(0.0, 1.0));
        let n = |k: usize| Vector3::from(p.normals[k].map(f64::from));
        let normal = (n(k) * (1.0 - u) * (1.0 - v)
            + n(k + 1) * u * (1.0 - v)
            + n(k + p.w) * (1.0 - u) * v
            + n(k + p.w + 1) * u * v)
            .normalize();
        let range = t_a + s;
        Some(Hit {
            range,
            point: o + d * range,
            normal,
            kind: HitKind::Ground,
            tree: None,
        })
    }

    /// How far the ray is known to clear the ground, as far as other rays may rely on it.
    fn clear(&self) -> f64 {
        fmin(self.t, self.t_map)
    }

    /// The first ground crossing before `t_end`; the walk can go on from there if there is none.
    fn until(&mut self, t_end: f64) -> Option<Hit> {
        let levels = &self.pyramid.levels;
        let top = levels.len().checked_sub(1)?;
        let t_end = fmin(t_end, self.t_out);
        let (oz, dz) = (self.o.z, self.d.z);
        let ([gx, gy], [ux, uy], [ix, iy]) = (self.g0, self.u, self.inv_u);
        // Per axis: which edge of its block the ray leaves by (the far one, +1, when moving up the axis).
        let (fx, fy) = (usize::from(ux > 0.0), usize::from(uy > 0.0));
        let (mut t, mut lvl) = (self.t, self.lvl);
        // The block holding a point just past t, so that a ray on a block edge moves on. Only a descent needs
        // it: moving on to the next block, or up to its parent, is integer arithmetic.
        let block = |lvl: usize, t: f64| {
            let level = &levels[lvl];
            let probe = t + 1e-7;
            (
                cell((gx + ux * probe) * level.scale, level.cols),
                cell((gy + uy * probe) * level.scale, level.rows),
            )
        };
        let (mut ci, mut cj) = block(lvl, t);
        let mut hit = None;
        while t < t_end {
            let level = &levels[lvl];
            let size = level.size;
            // Through i32: one instruction, where usize → f64 takes several.
            let exit = |u: f64, c: usize, g: f64, inv: f64| {
                if u == 0.0 {
                    f64::INFINITY
                } else {
                    (f64::from(c as i32) * size - g) * inv
                }
            };
            let (ex, ey) = (exit(ux, ci + fx, gx, ix), exit(uy, cj + fy, gy, iy));
            let t_exit = fmin(fmin(ex, ey), t_end);
            let block_max = f64::from(level.max[cj * level.cols + ci]);
            // The ray's lowest point over the block.
            let low = oz + dz * if dz < 0.0 { t_exit } else { t };
            if low <= block_max {
                if lvl > 0 {
                    lvl -= 1;
                    (ci, cj) = block(lvl, t);
                    continue;
                }
                hit = self.quad_hit((ci, cj), t, t_exit);
                if hit.is_some() {
                    break;
                }
            }
            t = fmax(t_exit, t + 1e-7);
            // On to the next block, across the edge the ray leaves by.
            let edge = if ex < ey {
                let edge = ci + fx;
                ci = if ux > 0.0 { ci + 1 } else { ci.wrapping_sub(1) };
                edge
            } else {
                let edge = cj + fy;
                cj = if uy > 0.0 { cj + 1 } else { cj.wrapping_sub(1) };
                edge
            };
            if ci >= level.cols || cj >= level.rows {
                // Off the map: nothing more to meet, in this stretch or later ones.
                t = fmax(t, self.t_out);
                break;
            }
            // Up a level only into a new parent block, or when rising: a falling ray would fail again the
            // parent it came down from, which it leaves no higher than before.
            if lvl < top && (dz > 0.0 || edge % 2 == 0) {
                lvl += 1;
                (ci, cj) = (ci / 2, cj / 2);
            }
        }
        (self.t, self.lvl) = (t, lvl);
        hit
    }
}

/// The smallest s in [0, len] with a0 + a1·s + a2·s² = 0, given a0 > 0.
fn first_root(a0: f64, a1: f64, a2: f64, len: f64) -> Option<f64> {
    let end = a0 + a1 * len + a2 * len * len;
    let root = if a2.abs() < 1e-12 {
        (a1 < 0.0).then(|| -a0 / a1)
    } else {
        let disc = a1 * a1 - 4.0 * a2 * a0;
        if disc < 0.0 {
            None
        } else {
            let q = -0.5 * (a1 + a1.signum() * disc.sqrt());
            let (r1, r2) = (q / a2, if q == 0.0 { f64::INFINITY } else { a0 / q });
            [r1.min(r2), r1.max(r2)]
                .into_iter()
                .find(|r| (0.0..=len).contains(r))
        }
    };
    // Rounding can lose a crossing that the end point still shows.
    root.filter(|r| *r <= len)
        .or_else(|| (end <= 0.0).then_some(len))
}

/// A tree as the caster sees it: a trunk cylinder up to the crown's centre, a crown ellipsoid.
struct TreeShape {
    x: f64,
    y: f64,
    trunk_radius: f64,
    base_z: f64,
    crown_z: f64,
    crown_radius: f64,
    crown_half_height: f64,
    /// `crown_radius / crown_half_height`: the z scale that makes the crown a sphere.
    crown_k: f64,
}

/// Per bucket, the ids of the trees whose trunk (or crown) reaches into it: `ids[start[b]..start[b + 1]]`.
struct Buckets {
    start: Vec<u32>,
    ids: Vec<u32>,
}

impl Buckets {
    fn new(lists: Vec<Vec<u32>>) -> Self {
        let mut start = Vec::with_capacity(lists.len() + 1);
        let mut ids = Vec::new();
        start.push(0);
        for l in lists {
            ids.extend(l);
            start.push(ids.len() as u32);
        }
        Self { start, ids }
    }

    fn get(&self, b: usize) -> &[u32] {
        &self.ids[self.start[b] as usize..self.start[b + 1] as usize]
    }
}

/// Trees bucketed on a grid of [`TREE_CELL_M`], trunks and crowns apart, with the height band each bucket's
/// trunks and crowns occupy, so that a ray is tested only against the shapes of the buckets its 2D path crosses
/// at their heights: a ray under the canopy meets only trunks, one over it nothing. (`TreeIndex` buckets trees
/// too, but keeps its grid origin private, and a ray walk needs the exact bucket edges.)
struct TreeGrid {
    x0: f64,
    y0: f64,
    cols: usize,
    rows: usize,
    trunks: Buckets,
    crowns: Buckets,
    /// Per bucket: lowest and highest z of its trunks, then of its crowns (an empty band is [+inf, -inf]).
    bands: Vec<[f32; 4]>,
    /// Per block of COARSE × COARSE buckets: lowest and highest z of anything in it.
    coarse_cols: usize,
    coarse_bands: Vec<[f32; 2]>,
    shapes: Vec<TreeShape>,
    max_top: f64,
}

impl TreeGrid {
    fn new(world: &World) -> Self {
        let shapes: Vec<TreeShape> = world
            .trees
            .all()
            .iter()
            .map(|t| {
                let base_z = world.height_at(t.x, t.y).unwrap_or(0.0);
                let c = crown_half_height(t);
                TreeShape {
                    x: t.x,
                    y: t.y,
                    trunk_radius: t.trunk_radius,
                    // Sunk a little, so that a trunk on a slope meets the ground on every side.
                    base_z: base_z - 0.3,
                    crown_z: base_z + t.height - c,
                    crown_radius: t.canopy_radius,
                    crown_half_height: c,
                    crown_k: t.canopy_radius / c,
                }
            })
            .collect();
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for s in &shapes {
            let r = s.crown_radius.max(s.trunk_radius);
            (x0, y0) = (x0.min(s.x - r), y0.min(s.y - r));
            (x1, y1) = (x1.max(s.x + r), y1.max(s.y + r));
        }
        if shapes.is_empty() {
            (x0, y0, x1, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let cols = ((x1 - x0) / TREE_CELL_M) as usize + 1;
        let rows = ((y1 - y0) / TREE_CELL_M) as usize + 1;
        let mut trunks = vec![Vec::new(); cols * rows];
        let mut crowns = vec![Vec::new(); cols * rows];
        let empty = [f32::INFINITY, f32::NEG_INFINITY];
        let mut bands = vec![[empty[0], empty[1], empty[0], empty[1]]; cols * rows];
        let mut max_top = f64::NEG_INFINITY;
        for (i, s) in shapes.iter().enumerate() {
            let crown = [
                s.crown_z - s.crown_half_height,
                s.crown_z + s.crown_half_height,
            ];
            max_top = max_top.max(crown[1]);
            for (r, lists, band, z) in [
                (s.trunk_radius, &mut trunks, 0, [s.base_z, s.crown_z]),
                (s.crown_radius, &mut crowns, 2, crown),
            ] {
                let (c0, c1) = (
                    cell((s.x - r - x0) / TREE_CELL_M, cols),
                    cell((s.x + r - x0) / TREE_CELL_M, cols),
                );
                let (r0, r1) = (
                    cell((s.y - r - y0) / TREE_CELL_M, rows),
                    cell((s.y + r - y0) / TREE_CELL_M, rows),
                );
                for row in r0..=r1 {
                    for col in c0..=c1 {
                        let b = row * cols + col;
                        lists[b].push(i as u32);
                        bands[b][band] = bands[b][band].min(z[0] as f32);
                        bands[b][band + 1] = bands[b][band + 1].max(z[1] as f32);
                    }
                }
            }
        }
        let coarse_cols = cols.div_ceil(COARSE);
        let mut coarse_bands =
            vec![[f32::INFINITY, f32::NEG_INFINITY]; coarse_cols * rows.div_ceil(COARSE)];
        for (b, band) in bands.iter().enumerate() {
            let c = &mut coarse_bands[(b / cols / COARSE) * coarse_cols + (b % cols) / COARSE];
            c[0] = c[0].min(band[0]).min(band[2]);
            c[1] = c[1].max(band[1]).max(band[3]);
        }
        Self {
            x0,
            y0,
            cols,
            rows,
            coarse_cols,
            coarse_bands,
            trunks: Buckets::new(trunks),
            crowns: Buckets::new(crowns),
            bands,
            shapes,
            max_top,
        }
    }

    fn under_canopy(&self, x: f64, y: f64) -> bool {
        let (gx, gy) = ((x - self.x0) / TREE_CELL_M, (y - self.y0) / TREE_CELL_M);
        if gx < 0.0
            || gy < 0.0
            || gx >= self.cols as f64
            || gy >= self.rows as f64
            || self.shapes.is_empty()
        {
            return false;
        }
        let b = cell(gy, self.rows) * self.cols + cell(gx, self.cols);
        self.crowns.get(b).iter().any(|&i| {
            let s = &self.shapes[i as usize];
            (s.x - x).powi(2) + (s.y - y).powi(2) < s.crown_radius * s.crown_radius
        })
    }

    /// Starts a walk of the ray `o + t·d`, `t ≤ t_end`, over the buckets (the nearest hit, or any hit when
    /// `any`), skipping tree `skip`; `inv_d` is `1 / d` per axis.
    fn walk<'a>(
        &'a self,
        o: &'a Point3<f64>,
        d: &'a Vector3<f64>,
        inv_d: &[f64; 3],
        t_end: f64,
        skip: Option<usize>,
        any: bool,
    ) -> TreeWalk<'a> {
        let mut walk = TreeWalk {
            grid: self,
            o,
            d,
            skip,
            any,
            col: 0,
            row: 0,
            next: [f64::INFINITY; 2],
            step: [f64::INFINITY; 2],
            inv: [0.0; 2],
            coarse: usize::MAX,
            t_enter: 0.0,
            t_out: t_end,
            best: None,
            tested: [u32::MAX; 8],
            slot: 0,
        };
        if self.shapes.is_empty() || (d.z >= 0.0 && o.z > self.max_top) {
            walk.t_out = f64::NEG_INFINITY;
            return walk;
        }
        if d.z > 0.0 {
            walk.t_out = walk.t_out.min((self.max_top - o.z) * inv_d[2]);
        } else if d.z < 0.0 && o.z > self.max_top {
            walk.t_enter = (self.max_top - o.z) * inv_d[2];
        }
        let size = [
            self.cols as f64 * TREE_CELL_M,
            self.rows as f64 * TREE_CELL_M,
        ];
        let inv = [inv_d[0], inv_d[1]];
        for (g, u, inv, hi) in [
            (o.x - self.x0, d.x, inv[0], size[0]),
            (o.y - self.y0, d.y, inv[1], size[1]),
        ] {
            if u == 0.0 {
                if !(0.0..hi).contains(&g) {
                    walk.t_out = f64::NEG_INFINITY;
                }
            } else {
                let (a, b) = (-g * inv, (hi - g) * inv);
                walk.t_enter = walk.t_enter.max(a.min(b));
                walk.t_out = walk.t_out.min(a.max(b));
            }
        }
        walk.inv = inv;
        walk.enter(walk.t_enter);
        walk
    }
}

/// A ray's walk over the tree buckets, resumable stretch by stretch like [`GroundWalk`].
struct TreeWalk<'a> {
    grid: &'a TreeGrid,
    o: &'a Point3<f64>,
    d: &'a Vector3<f64>,
    skip: Option<usize>,
    any: bool,
    /// The bucket the walk is in, entered at `t_enter`, and where the ray crosses the next x and y edges.
    col: usize,
    row: usize,
    next: [f64; 2],
    step: [f64; 2],
    inv: [f64; 2],
    /// The coarse block last checked for whether the ray passes it by.
    coarse: usize,
    t_enter: f64,
    t_out: f64,
    best: Option<Hit>,
    /// Crowns span several buckets: the last few tested.
    tested: [u32; 8],
    slot: usize,
}

impl TreeWalk<'_> {
    /// Puts the walk in the bucket the ray is in at `t` (Amanatides–Woo set-up).
    fn enter(&mut self, t: f64) {
        let g = self.grid;
        let (o, d) = (self.o, self.d);
        let p = o + d * (t + 1e-9);
        self.t_enter = t;
        self.col = cell((p.x - g.x0) / TREE_CELL_M, g.cols);
        self.row = cell((p.y - g.y0) / TREE_CELL_M, g.rows);
        for (k, (u, p0, o0, c)) in [(d.x, o.x, g.x0, self.col), (d.y, o.y, g.y0, self.row)]
            .into_iter()
            .enumerate()
        {
            if u > 0.0 {
                self.next[k] = ((c + 1) as f64 * TREE_CELL_M + o0 - p0) * self.inv[k];
                self.step[k] = TREE_CELL_M * self.inv[k];
            } else if u < 0.0 {
                self.next[k] = (c as f64 * TREE_CELL_M + o0 - p0) * self.inv[k];
                self.step[k] = -TREE_CELL_M * self.inv[k];
            }
        }
    }

    /// Where the ray leaves coarse block (cc, cr).
    fn coarse_exit(&self, cc: usize, cr: usize) -> f64 {
        let g = self.grid;
        let size = TREE_CELL_M * COARSE as f64;
        let exit = |u: f64, inv: f64, p0: f64, o0: f64, c: usize| {
            if u > 0.0 {
                ((c + 1) as f64 * size + o0 - p0) * inv
            } else if u < 0.0 {
                (c as f64 * size + o0 - p0) * inv
            } else {
                f64::INFINITY
            }
        };
        fmin(
            exit(self.d.x, self.inv[0], self.o.x, g.x0, cc),
            exit(self.d.y, self.inv[1], self.o.y, g.y0, cr),
        )
    }

    /// The nearest tree hit at or before `limit`, walking the buckets entered before it.
    fn until(&mut self, limit: f64) -> Option<Hit> {
        let g = self.grid;
        let (o, d) = (self.o, self.d);
        while self.t_enter < fmin(limit, self.t_out) {
            // Jump over coarse blocks that the ray passes above or below everything in.
            let (cc, cr) = (self.col / COARSE, self.row / COARSE);
            let cb = cr * g.coarse_cols + cc;
            if cb != self.coarse {
                self.coarse = cb;
                let t_cexit = fmin(self.coarse_exit(cc, cr), self.t_out);
                let (za, zb) = (o.z + d.z * self.t_enter, o.z + d.z * t_cexit);
                let [lo, hi] = g.coarse_bands[cb];
                if (fmax(za, zb) as f32) < lo || (fmin(za, zb) as f32) > hi {
                    if t_cexit >= self.t_out {
                        self.t_enter = t_cexit;
                        break;
                    }
                    self.enter(t_cexit);
                    if self.col >= g.cols || self.row >= g.rows {
                        self.t_out = f64::NEG_INFINITY;
                    }
                    continue;
                }
            }
            let t_exit = fmin(fmin(self.next[0], self.next[1]), self.t_out);
            let b = self.row * g.cols + self.col;
            let (za, zb) = (o.z + d.z * self.t_enter, o.z + d.z * t_exit);
            let (z_lo, z_hi) = (fmin(za, zb) as f32, fmax(za, zb) as f32);
            let band = g.bands[b];
            for (lists, lo, hi, crown) in [
                (&g.trunks, band[0], band[1], false),
                (&g.crowns, band[2], band[3], true),
            ] {
                if z_lo > hi || z_hi < lo {
                    continue;
                }
                for &id in lists.get(b) {
                    if self.skip == Some(id as usize) || (crown && self.tested.contains(&id)) {
                        continue;
                    }
                    if crown {
                        self.tested[self.slot] = id;
                        self.slot = (self.slot + 1) % self.tested.len();
                    }
                    let bound = self.best.as_ref().map_or(self.t_out, |h| h.range);
                    let shape = &g.shapes[id as usize];
                    let hit = if crown {
                        shape.crown_hit(o, d, bound)
                    } else {
                        shape.trunk_hit(o, d, bound)
                    };
                    if let Some((t, kind)) = hit {
                        self.best = Some(shape.hit(o, d, t, kind, id as usize));
                        if self.any {
                            self.t_out = f64::NEG_INFINITY;
                            return self.best;
                        }
                    }
                }
            }
            // Every shape reaching a point before t_exit was in a bucket already walked.
            if self.best.as_ref().is_some_and(|h| h.range <= t_exit) {
                self.t_out = f64::NEG_INFINITY;
                break;
            }
            let k = usize::from(self.next[0] >= self.next[1]);
            self.next[k] += self.step[k];
            let (c, u) = if k == 0 {
                (&mut self.col, d.x)
            } else {
                (&mut self.row, d.y)
            };
            *c = if u > 0.0 { *c + 1 } else { c.wrapping_sub(1) };
            if self.col >= g.cols || self.row >= g.rows {
                self.t_out = f64::NEG_INFINITY;
            }
            self.t_enter = t_exit;
        }
        self.best.filter(|h| h.range <= limit)
    }
}

impl TreeShape {
    /// Where the ray enters the trunk from outside, t in [t0, bound].
    fn trunk_hit(&self, o: &Point3<f64>, d: &Vector3<f64>, bound: f64) -> Option<(f64, HitKind)> {
        let (qx, qy) = (o.x - self.x, o.y - self.y);
        let a = d.x * d.x + d.y * d.y;
        let b = qx * d.x + qy * d.y;
        let c = qx * qx + qy * qy - self.trunk_radius * self.trunk_radius;
        let disc = b * b - a * c;
        if a < 1e-12 || c <= 0.0 || disc < 0.0 {
            return None;
        }
        let t = (-b - disc.sqrt()) / a;
        let z = o.z + d.z * t;
        ((0.0..=bound).contains(&t) && (self.base_z..=self.crown_z).contains(&z))
            .then_some((t, HitKind::Trunk))
    }

    /// Where the ray enters the crown from outside, t in [t0, bound]: the ellipsoid made a sphere by scaling z.
    fn crown_hit(&self, o: &Point3<f64>, d: &Vector3<f64>, bound: f64) -> Option<(f64, HitKind)> {
        let k = self.crown_k;
        let (qx, qy, qz) = (o.x - self.x, o.y - self.y, (o.z - self.crown_z) * k);
        let dz = d.z * k;
        let a = d.x * d.x + d.y * d.y + dz * dz;
        let b = qx * d.x + qy * d.y + qz * dz;
        let c = qx * qx + qy * qy + qz * qz - self.crown_radius * self.crown_radius;
        let disc = b * b - a * c;
        if c <= 0.0 || disc < 0.0 {
            return None;
        }
        let t = (-b - disc.sqrt()) / a;
        (0.0..=bound).contains(&t).then_some((t, HitKind::Crown))
    }

    fn hit(&self, o: &Point3<f64>, d: &Vector3<f64>, t: f64, kind: HitKind, id: usize) -> Hit {
        let p = o + d * t;
        let k = self.crown_k;
        let normal = match kind {
            HitKind::Trunk => Vector3::new(p.x - self.x, p.y - self.y, 0.0),
            _ => Vector3::new(p.x - self.x, p.y - self.y, (p.z - self.crown_z) * k * k),
        };
        Hit {
            range: t,
            point: p,
            normal: normal.normalize(),
            kind,
            tree: Some(id),
        }
    }
}
