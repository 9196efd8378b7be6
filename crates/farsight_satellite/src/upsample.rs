//! Patch-grid features up to image pixels: bilinear, or joint-bilateral guided by the image's colours.

use image::RgbImage;
use rayon::prelude::*;

use crate::features::{FeatureMap, Upsample};

/// Where the image's pixels fall in the patch grid: cell `(gx, gy)` holds its centre at
/// `gx = (col + ½)·cells_per_px[0] − ½` (cells are numbered from 0, centres at integers).
#[derive(Debug, Clone, Copy)]
pub struct PixelToGrid {
    pub cells_per_px: [f64; 2],
}

impl PixelToGrid {
    fn at(&self, col: usize, row: usize) -> [f64; 2] {
        [
            (col as f64 + 0.5) * self.cells_per_px[0] - 0.5,
            (row as f64 + 0.5) * self.cells_per_px[1] - 0.5,
        ]
    }
}

/// The grid's features at every pixel of `rgb`.
pub fn upsample(grid: &FeatureMap, rgb: &RgbImage, map: PixelToGrid, how: Upsample) -> FeatureMap {
    let (width, height, dim) = (rgb.width() as usize, rgb.height() as usize, grid.dim);
    let mut data = vec![0.0; width * height * dim];
    match how {
        Upsample::Bilinear => {
            data.par_chunks_mut(width * dim)
                .enumerate()
                .for_each(|(row, out)| {
                    for (col, px) in out.chunks_exact_mut(dim).enumerate() {
                        bilinear(grid, map.at(col, row), px);
                    }
                })
        }
        Upsample::JointBilateral {
            sigma_cells,
            sigma_rgb,
        } => {
            let guide = cell_colours(grid, rgb, map);
            // Three sigmas of the spatial kernel, at least the 2×2 cells bilinear would use.
            let reach = (3.0 * sigma_cells).ceil().max(1.0) as isize;
            let (ks, kr) = (
                -0.5 / f64::from(sigma_cells).powi(2),
                -0.5 / f64::from(sigma_rgb).powi(2),
            );
            data.par_chunks_mut(width * dim)
                .enumerate()
                .for_each(|(row, out)| {
                    let mut sum = vec![0.0f64; dim];
                    for (col, px) in out.chunks_exact_mut(dim).enumerate() {
                        let [gx, gy] = map.at(col, row);
                        let colour = rgb.get_pixel(col as u32, row as u32).0.map(f64::from);
                        sum.fill(0.0);
                        let mut total = 0.0;
                        let (cx, cy) = (gx.round() as isize, gy.round() as isize);
                        for qy in (cy - reach).max(0)..=(cy + reach).min(grid.height as isize - 1) {
                            for qx in
                                (cx - reach).max(0)..=(cx + reach).min(grid.width as isize - 1)
                            {
                                let q = qy as usize * grid.width + qx as usize;
                                let d2 = (qx as f64 - gx).powi(2) + (qy as f64 - gy).powi(2);
                                let c2: f64 =
                                    (0..3).map(|c| (colour[c] - guide[q][c]).powi(2)).sum();
                                let w = (ks * d2 + kr * c2).exp();
                                total += w;
                                for (s, &v) in
                                    sum.iter_mut().zip(&grid.data[q * dim..(q + 1) * dim])
                                {
                                    *s += w * f64::from(v);
                                }
                            }
                        }
                        if total > 1e-30 {
                            px.iter_mut()
                                .zip(&sum)
                                .for_each(|(p, s)| *p = (s / total) as f32);
                        } else {
                            // A colour unlike every cell around it: no guide to follow.
                            bilinear(grid, [gx, gy], px);
                        }
                    }
                });
        }
    }
    FeatureMap {
        width,
        height,
        dim,
        data,
    }
}

/// Bilinear between the four cell centres around `[gx, gy]`, clamped at the grid's edges.
fn bilinear(grid: &FeatureMap, [gx, gy]: [f64; 2], out: &mut [f32]) {
    let axis = |g: f64, n: usize| {
        let g = g.clamp(0.0, (n - 1) as f64);
        let i = (g.floor() as usize).min(n.saturating_sub(2));
        (i, (i + 1).min(n - 1), (g - i as f64) as f32)
    };
    let (x0, x1, tx) = axis(gx, grid.width);
    let (y0, y1, ty) = axis(gy, grid.height);
    let (a, b, c, d) = (
        grid.at(x0, y0),
        grid.at(x1, y0),
        grid.at(x0, y1),
        grid.at(x1, y1),
    );
    for (k, o) in out.iter_mut().enumerate() {
        let top = a[k] + tx * (b[k] - a[k]);
        let bottom = c[k] + tx * (d[k] - c[k]);
        *o = top + ty * (bottom - top);
    }
}

/// Mean colour of the pixels in each cell: the low-resolution guide the bilateral kernel compares with.
fn cell_colours(grid: &FeatureMap, rgb: &RgbImage, map: PixelToGrid) -> Vec<[f64; 3]> {
    let mut sum = vec![[0.0f64; 4]; grid.width * grid.height];
    for (col, row, p) in rgb.enumerate_pixels() {
        let [gx, gy] = map.at(col as usize, row as usize);
        let cell = |g: f64, n: usize| (g.round().max(0.0) as usize).min(n - 1);
        let s = &mut sum[cell(gy, grid.height) * grid.width + cell(gx, grid.width)];
        let [r, g, b] = p.0.map(f64::from);
        *s = [s[0] + r, s[1] + g, s[2] + b, s[3] + 1.0];
    }
    sum.iter()
        .map(|s| {
            let n = s[3].max(1.0);
            [s[0] / n, s[1] / n, s[2] / n]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4×1 grid with a step in its one channel, upsampled 8× over an image with a colour edge where
    /// the step is.
    fn step() -> (FeatureMap, RgbImage, PixelToGrid) {
        let grid = FeatureMap {
            width: 4,
            height: 1,
            dim: 1,
            data: vec![0.0, 0.0, 1.0, 1.0],
        };
        let rgb = RgbImage::from_fn(32, 8, |x, _| image::Rgb([if x < 16 { 20 } else { 220 }; 3]));
        (
            grid,
            rgb,
            PixelToGrid {
                cells_per_px: [0.125, 0.125],
            },
        )
    }

    #[test]
    fn bilinear_meets_the_cells_at_their_centres() {
        let (grid, rgb, map) = step();
        let up = upsample(&grid, &rgb, map, Upsample::Bilinear);
        // Cell 1's centre is between pixels 11 and 12; cell 2's between 19 and 20.
        let v = |col: usize| up.at(col, 3)[0];
        assert_eq!((v(0), v(31)), (0.0, 1.0));
        assert!((v(11) - 0.0).abs() < 1e-6 && (v(12) - 1.0 / 16.0).abs() < 1e-6);
        assert!((v(15) + v(16) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn joint_bilateral_keeps_the_colour_edge_sharp() {
        let (grid, rgb, map) = step();
        let how = Upsample::JointBilateral {
            sigma_cells: 1.0,
            sigma_rgb: 20.0,
        };
        let up = upsample(&grid, &rgb, map, how);
        let (left, right) = (up.at(15, 3)[0], up.at(16, 3)[0]);
        assert!(left < 0.01 && right > 0.99, "{left} {right}");
    }
}
