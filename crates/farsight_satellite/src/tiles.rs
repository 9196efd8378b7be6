//! Overlapping square tiles over a map's patch grid, and their features blended back into one grid.
//!
//! Tiles start on patch boundaries, so every tile's output cells coincide with cells of the one global grid
//! and blending needs no resampling. A ViT's features drift towards a tile's edges (less context, padding in
//! the attention), so each tile's cells are weighted by a separable Hann window that falls towards its edge;
//! at stride = half a tile the shifted windows sum to one, a smooth cross-fade with no seam.

use std::f64::consts::PI;

/// Where the tiles go, in patch units.
#[derive(Debug, Clone, PartialEq)]
pub struct TileLayout {
    /// Patch grid of the map: `[cols, rows]` (the last column or row may hang over the image's edge).
    pub grid: [usize; 2],
    /// Side of a tile in patches.
    pub tile: usize,
    /// Top-left patch of each tile, `[col, row]`, row by row.
    pub starts: Vec<[usize; 2]>,
}

impl TileLayout {
    /// Tiles of `tile` patches every `stride` patches over a `[cols, rows]` grid, the last one in each
    /// direction moved back to end on the grid's edge. A grid smaller than a tile gets one tile that hangs
    /// over it.
    pub fn new(grid: [usize; 2], tile: usize, stride: usize) -> Self {
        let axis = |n: usize| {
            let last = n.saturating_sub(tile);
            let mut starts: Vec<usize> = (0..last).step_by(stride).collect();
            starts.push(last);
            starts
        };
        let (xs, ys) = (axis(grid[0]), axis(grid[1]));
        let starts = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| [x, y]))
            .collect();
        Self { grid, tile, starts }
    }

    /// Pixels the tiles span, `[width, height]`, for `patch` pixels per patch: at least the grid, at least a
    /// tile.
    pub fn padded_px(&self, patch: usize) -> [usize; 2] {
        self.grid.map(|n| n.max(self.tile) * patch)
    }
}

/// The blending weight of a tile's cell `i` of `n`: `sin²(π(i + ½)/n)`, positive everywhere (so the edge
/// of the map, seen by one tile only, is still covered) and largest at the tile's centre.
pub fn window(n: usize) -> Vec<f32> {
    (0..n)
        .map(|i| (PI * (i as f64 + 0.5) / n as f64).sin().powi(2) as f32)
        .collect()
}

/// Sums of window-weighted tile features over the grid, divided out at the end.
pub struct Blender {
    layout: TileLayout,
    window: Vec<f32>,
    channels: usize,
    /// Cell-major: `sum[(row·cols + col)·channels + c]`.
    sum: Vec<f32>,
    weight: Vec<f32>,
}

impl Blender {
    pub fn new(layout: TileLayout, channels: usize) -> Self {
        let cells = layout.grid[0] * layout.grid[1];
        Self {
            window: window(layout.tile),
            sum: vec![0.0; cells * channels],
            weight: vec![0.0; cells],
            layout,
            channels,
        }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Adds the features of the tile at `start` (channel-major, `[channels][tile][tile]`); cells outside the
    /// grid (a tile hanging over a small map) are dropped.
    pub fn add(&mut self, start: [usize; 2], chw: &[f32]) {
        let (n, c, [cols, rows]) = (self.layout.tile, self.channels, self.layout.grid);
        debug_assert_eq!(chw.len(), c * n * n);
        for j in 0..n.min(rows - start[1]) {
            for i in 0..n.min(cols - start[0]) {
                let w = self.window[i] * self.window[j];
                let cell = (start[1] + j) * cols + start[0] + i;
                self.weight[cell] += w;
                let sum = &mut self.sum[cell * c..(cell + 1) * c];
                for (ch, s) in sum.iter_mut().enumerate() {
                    *s += w * chw[(ch * n + j) * n + i];
                }
            }
        }
    }

    /// The blended grid, cell-major (`[(row·cols + col)·channels + c]`).
    pub fn finish(self) -> Vec<f32> {
        let mut sum = self.sum;
        for (cell, &w) in sum.chunks_exact_mut(self.channels).zip(&self.weight) {
            cell.iter_mut().for_each(|v| *v /= w);
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_grid_and_end_on_its_edge() {
        let l = TileLayout::new([37, 16], 16, 8);
        let xs: Vec<usize> = l
            .starts
            .iter()
            .filter(|s| s[1] == 0)
            .map(|s| s[0])
            .collect();
        assert_eq!(xs, [0, 8, 16, 21]);
        assert_eq!(l.starts.len(), 4);
        assert_eq!(l.padded_px(14), [37 * 14, 16 * 14]);
        let small = TileLayout::new([5, 3], 16, 8);
        assert_eq!(small.starts, [[0, 0]]);
        assert_eq!(small.padded_px(14), [224, 224]);
    }

    #[test]
    fn every_cell_gets_weight() {
        let layout = TileLayout::new([50, 30], 16, 8);
        let mut b = Blender::new(layout.clone(), 1);
        for &s in &layout.starts {
            b.add(s, &[1.0; 256]);
        }
        let least = b.weight.iter().copied().fold(f32::INFINITY, f32::min);
        assert!(least > 0.0, "{least}");
        assert!(b.finish().iter().all(|&v| (v - 1.0).abs() < 1e-6));
    }

    #[test]
    fn half_overlapping_windows_sum_to_one() {
        let w = window(16);
        for i in 0..8 {
            assert!((w[i] + w[i + 8] - 1.0).abs() < 1e-6);
        }
        assert!(w[0] > 0.0 && w[0] == w[15]);
    }
}
