//! How much sun and sky reach the ground, sampled once per height-grid cell centre and kept: the camera needs
//! it for every ground pixel, and many pixels share a cell, so one shadow ray per cell (computed lazily, tile by
//! tile, the first time a frame needs it) replaces one per pixel, and bilinear reads give soft shadow edges.

use crate::scene::Scene;
use nalgebra::{Point3, Vector3};
use std::sync::OnceLock;

/// Samples per tile side.
const TILE: usize = 32;

/// Per cell centre: sun visibility and sky visibility (open sky rather than canopy), 0..255.
pub(crate) struct GroundLight {
    sun: Vector3<f64>,
    cols: usize,
    rows: usize,
    tiles_x: usize,
    tiles: Vec<OnceLock<Box<[[u8; 2]]>>>,
}

impl GroundLight {
    pub(crate) fn new(scene: &Scene, sun: Vector3<f64>) -> Self {
        let g = &scene.world().heights;
        let (tiles_x, tiles_y) = (g.width.div_ceil(TILE), g.height.div_ceil(TILE));
        Self {
            sun,
            cols: g.width,
            rows: g.height,
            tiles_x,
            tiles: (0..tiles_x * tiles_y).map(|_| OnceLock::new()).collect(),
        }
    }

    pub(crate) fn sun(&self) -> &Vector3<f64> {
        &self.sun
    }

    fn sample(&self, scene: &Scene, col: usize, row: usize) -> [u8; 2] {
        let (tx, ty) = (col / TILE, row / TILE);
        let tile = self.tiles[ty * self.tiles_x + tx].get_or_init(|| {
            let g = &scene.world().heights;
            let mut out = Vec::with_capacity(TILE * TILE);
            for r in ty * TILE..ty * TILE + TILE {
                for c in tx * TILE..tx * TILE + TILE {
                    let (c, r) = (c.min(self.cols - 1), r.min(self.rows - 1));
                    let [x, y] = g.center(c, r);
                    let z = f64::from(g.data[r * g.width + c]) + 0.05;
                    let lit = !scene.tree_shadow(&Point3::new(x, y, z), &self.sun, None);
                    let open = !scene.under_canopy(x, y);
                    out.push([u8::from(lit) * 255, u8::from(open) * 255]);
                }
            }
            out.into_boxed_slice()
        });
        tile[(row % TILE) * TILE + col % TILE]
    }

    /// (sun, sky) visibility in [0, 1] at ground point (x, y), bilinear between cell centres.
    pub(crate) fn at(&self, scene: &Scene, x: f64, y: f64) -> (f32, f32) {
        let g = &scene.world().heights;
        let fx = ((x - g.origin[0]) / g.resolution - 0.5).clamp(0.0, (self.cols - 1) as f64);
        let fy = ((y - g.origin[1]) / g.resolution - 0.5).clamp(0.0, (self.rows - 1) as f64);
        let (c0, r0) = (fx as usize, fy as usize);
        let (c1, r1) = ((c0 + 1).min(self.cols - 1), (r0 + 1).min(self.rows - 1));
        let (tx, ty) = ((fx - c0 as f64) as f32, (fy - r0 as f64) as f32);
        let s = |c, r| self.sample(scene, c, r).map(|v| f32::from(v) / 255.0);
        let (a, b, c, d) = (s(c0, r0), s(c1, r0), s(c0, r1), s(c1, r1));
        let mix = |k: usize| {
            (a[k] * (1.0 - tx) + b[k] * tx) * (1.0 - ty) + (c[k] * (1.0 - tx) + d[k] * tx) * ty
        };
        (mix(0), mix(1))
    }
}
