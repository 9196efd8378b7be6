//! How much sun and sky reach the ground, sampled once per height-grid cell centre and kept: the camera needs
//! it for every ground pixel, and many pixels share a cell, so one shadow ray per cell (computed lazily, tile by
//! tile, the first time a frame needs it) replaces one per pixel, and bilinear reads give soft shadow edges.
//! Shadow rays find their trees through a grid seen from the sun: every point of a ray towards the sun falls
//! in the same bucket, so the ray is tested against that bucket's trunks and crowns only.

use crate::scene::{Scene, TreePart};
use nalgebra::{Point3, Vector3};
use std::sync::OnceLock;

/// Samples per tile side.
const TILE: usize = 32;

/// Bucket size of the grid seen from the sun [m].
const SUN_CELL_M: f64 = 2.0;

/// Tree parts bucketed by where they fall on a plane square to the sun.
struct SunGrid {
    /// Unit axes of the plane, and its bucket (0, 0) corner in them.
    axes: [Vector3<f64>; 2],
    origin: [f64; 2],
    cols: usize,
    rows: usize,
    /// Per bucket: `parts[start[b]..start[b + 1]]`.
    start: Vec<u32>,
    parts: Vec<TreePart>,
}

impl SunGrid {
    fn new(scene: &Scene, sun: &Vector3<f64>) -> Self {
        let a = if sun.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = sun.cross(&a).normalize();
        let axes = [e1, sun.cross(&e1)];
        let boxes: Vec<(TreePart, [f64; 4])> = scene
            .tree_parts()
            .map(|(part, [lo, hi])| {
                let mut b = [
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                ];
                for i in 0..8 {
                    let pick = |bit: usize, k: usize| if i & bit == 0 { lo[k] } else { hi[k] };
                    let c = Vector3::new(pick(1, 0), pick(2, 1), pick(4, 2));
                    let (s, t) = (c.dot(&axes[0]), c.dot(&axes[1]));
                    b = [b[0].min(s), b[1].max(s), b[2].min(t), b[3].max(t)];
                }
                (part, b)
            })
            .collect();
        let origin = boxes.iter().fold([f64::INFINITY; 2], |o, (_, b)| {
            [o[0].min(b[0]), o[1].min(b[2])]
        });
        let end = boxes.iter().fold([f64::NEG_INFINITY; 2], |e, (_, b)| {
            [e[0].max(b[1]), e[1].max(b[3])]
        });
        if boxes.is_empty() {
            return Self {
                axes,
                origin: [0.0; 2],
                cols: 0,
                rows: 0,
                start: vec![0],
                parts: Vec::new(),
            };
        }
        let cols = ((end[0] - origin[0]) / SUN_CELL_M) as usize + 1;
        let rows = ((end[1] - origin[1]) / SUN_CELL_M) as usize + 1;
        let bucket = |v: f64, o: f64, n: usize| (((v - o) / SUN_CELL_M) as usize).min(n - 1);
        let mut lists = vec![Vec::new(); cols * rows];
        for (part, b) in boxes {
            for r in bucket(b[2], origin[1], rows)..=bucket(b[3], origin[1], rows) {
                for c in bucket(b[0], origin[0], cols)..=bucket(b[1], origin[0], cols) {
                    lists[r * cols + c].push(part);
                }
            }
        }
        let mut start = vec![0];
        let mut parts = Vec::new();
        for l in lists {
            parts.extend(l);
            start.push(parts.len() as u32);
        }
        Self {
            axes,
            origin,
            cols,
            rows,
            start,
            parts,
        }
    }
}

/// Per cell centre: sun visibility and sky visibility (open sky rather than canopy), 0..255.
pub(crate) struct GroundLight {
    sun: Vector3<f64>,
    cols: usize,
    rows: usize,
    /// Cells per metre, and the last cell centre's column and row.
    inv_res: f64,
    last: [f64; 2],
    tiles_x: usize,
    tiles: Vec<OnceLock<Box<[[u8; 2]]>>>,
    trees: SunGrid,
}

impl GroundLight {
    pub(crate) fn new(scene: &Scene, sun: Vector3<f64>) -> Self {
        let g = &scene.world().heights;
        let (tiles_x, tiles_y) = (g.width.div_ceil(TILE), g.height.div_ceil(TILE));
        Self {
            sun,
            cols: g.width,
            rows: g.height,
            inv_res: 1.0 / g.resolution,
            last: [(g.width - 1) as f64, (g.height - 1) as f64],
            tiles_x,
            tiles: (0..tiles_x * tiles_y).map(|_| OnceLock::new()).collect(),
            trees: SunGrid::new(scene, &sun),
        }
    }

    /// [`Scene::tree_shadow`] towards this light's sun.
    pub(crate) fn shadowed(&self, scene: &Scene, p: &Point3<f64>, skip: Option<usize>) -> bool {
        let g = &self.trees;
        let (s, t) = (
            (p.coords.dot(&g.axes[0]) - g.origin[0]) / SUN_CELL_M,
            (p.coords.dot(&g.axes[1]) - g.origin[1]) / SUN_CELL_M,
        );
        if !(s >= 0.0 && t >= 0.0 && s < g.cols as f64 && t < g.rows as f64) {
            return false;
        }
        let b = t as usize * g.cols + s as usize;
        g.parts[g.start[b] as usize..g.start[b + 1] as usize]
            .iter()
            .any(|&part| {
                skip != Some(part.tree as usize)
                    && scene.part_hit(part, p, &self.sun, f64::INFINITY).is_some()
            })
    }

    pub(crate) fn sun(&self) -> &Vector3<f64> {
        &self.sun
    }

    /// Tile (tx, ty), computed the first time it is asked for.
    fn tile(&self, scene: &Scene, tx: usize, ty: usize) -> &[[u8; 2]] {
        self.tiles[ty * self.tiles_x + tx].get_or_init(|| {
            let g = &scene.world().heights;
            let mut out = Vec::with_capacity(TILE * TILE);
            for r in ty * TILE..ty * TILE + TILE {
                for c in tx * TILE..tx * TILE + TILE {
                    let (c, r) = (c.min(self.cols - 1), r.min(self.rows - 1));
                    let [x, y] = g.center(c, r);
                    let z = f64::from(g.data[r * g.width + c]) + 0.05;
                    let lit = !self.shadowed(scene, &Point3::new(x, y, z), None);
                    let open = !scene.under_canopy(x, y);
                    out.push([u8::from(lit) * 255, u8::from(open) * 255]);
                }
            }
            out.into_boxed_slice()
        })
    }

    /// (sun, sky) visibility in [0, 1] at ground point (x, y), bilinear between cell centres.
    pub(crate) fn at(&self, scene: &Scene, x: f64, y: f64) -> (f32, f32) {
        let g = &scene.world().heights;
        let fx = ((x - g.origin[0]) * self.inv_res - 0.5).clamp(0.0, self.last[0]);
        let fy = ((y - g.origin[1]) * self.inv_res - 0.5).clamp(0.0, self.last[1]);
        // Through u32, which converts to and from f64 in fewer instructions than usize.
        let (c0, r0) = (fx as u32, fy as u32);
        let (tx, ty) = ((fx - f64::from(c0)) as f32, (fy - f64::from(r0)) as f32);
        let (c0, r0) = (c0 as usize, r0 as usize);
        let (c1, r1) = ((c0 + 1).min(self.cols - 1), (r0 + 1).min(self.rows - 1));
        let at = |tile: &[[u8; 2]], c: usize, r: usize| {
            tile[(r % TILE) * TILE + c % TILE].map(|v| f32::from(v) / 255.0)
        };
        let (a, b, c, d) = if c0 / TILE == c1 / TILE && r0 / TILE == r1 / TILE {
            // Mostly all four samples lie in one tile.
            let tile = self.tile(scene, c0 / TILE, r0 / TILE);
            (
                at(tile, c0, r0),
                at(tile, c1, r0),
                at(tile, c0, r1),
                at(tile, c1, r1),
            )
        } else {
            let s = |c: usize, r: usize| at(self.tile(scene, c / TILE, r / TILE), c, r);
            (s(c0, r0), s(c1, r0), s(c0, r1), s(c1, r1))
        };
        let mix = |k: usize| {
            (a[k] * (1.0 - tx) + b[k] * tx) * (1.0 - ty) + (c[k] * (1.0 - tx) + d[k] * tx) * ty
        };
        (mix(0), mix(1))
    }
}
