//! Per-pixel VFM features of a satellite image (paper IV-B-2): the VFM over overlapping tiles, the tiles
//! blended back into one patch grid, PCA to a few dimensions, upsampled to the image's pixels.

use std::borrow::Cow;

use image::RgbImage;
use image::imageops::{self, FilterType};

use crate::pca::Pca;
use crate::raster::SatelliteImage;
use crate::tiles::{Blender, TileLayout};
use crate::upsample::{PixelToGrid, upsample};
use crate::vfm::{Tile, TileModel};

#[derive(Debug, thiserror::Error)]
pub enum FeatureError {
    #[error(transparent)]
    Model(#[from] farsight_vision::ModelError),
    #[error("{0}")]
    Output(String),
    #[error("feature parameters: {0}")]
    Params(String),
}

/// How to turn patch features into pixel features.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Upsample {
    Bilinear,
    /// Joint-bilateral (Kopf et al. 2007): cells weighted by a Gaussian of their distance [cells] times a
    /// Gaussian of how far their mean colour is from the pixel's [8-bit levels], so features follow the
    /// image's edges instead of bleeding across them.
    JointBilateral {
        sigma_cells: f32,
        sigma_rgb: f32,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct FeatureParams {
    /// Side of a tile and the step between tiles [pixels of the image as the model sees it]; multiples of
    /// the model's patch.
    pub tile_px: usize,
    pub stride_px: usize,
    /// Resample the image first so that one patch covers this ground size [m]; `None` keeps its pixels.
    pub patch_ground_m: Option<f64>,
    /// Dimensions kept by the PCA.
    pub dim: usize,
    /// Patch vectors the PCA is fitted on (a seeded random subset when the map has more).
    pub pca_samples: usize,
    pub seed: u64,
    pub upsample: Upsample,
}

impl Default for FeatureParams {
    fn default() -> Self {
        Self {
            tile_px: 224,
            stride_px: 112,
            patch_ground_m: None,
            dim: 16,
            pca_samples: 20_000,
            seed: 0,
            upsample: Upsample::Bilinear,
        }
    }
}

/// `dim` values per pixel (or per cell), pixel-major: `data[(row·width + col)·dim + d]`.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureMap {
    pub width: usize,
    pub height: usize,
    pub dim: usize,
    pub data: Vec<f32>,
}

impl FeatureMap {
    pub fn at(&self, col: usize, row: usize) -> &[f32] {
        let i = (row * self.width + col) * self.dim;
        &self.data[i..i + self.dim]
    }
}

/// The features of every pixel of an image and the PCA that made them.
#[derive(Debug, Clone)]
pub struct SatelliteFeatures {
    /// Same size as the image.
    pub map: FeatureMap,
    /// Its `explained_variance_ratio` says how much of the VFM's variance the `dim` channels keep.
    pub pca: Pca,
}

/// Features of every pixel of `image`; `progress(done, total)` after each tile.
pub fn satellite_features(
    image: &SatelliteImage,
    params: &FeatureParams,
    model: &mut dyn TileModel,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SatelliteFeatures, FeatureError> {
    let patch = model.patch_px();
    let bad = |what: String| Err(FeatureError::Params(what));
    if params.tile_px == 0
        || !params.tile_px.is_multiple_of(patch)
        || !params.stride_px.is_multiple_of(patch)
    {
        return bad(format!(
            "tile_px {} and stride_px {} must be positive multiples of the model's {patch}-pixel patch",
            params.tile_px, params.stride_px
        ));
    }
    if params.stride_px == 0 || params.stride_px > params.tile_px {
        return bad(format!(
            "stride_px {} must be in 1..=tile_px (tiles must overlap or touch)",
            params.stride_px
        ));
    }
    if params.dim == 0 || params.pca_samples < 2 {
        return bad(format!(
            "dim {} must be positive and pca_samples {} at least 2",
            params.dim, params.pca_samples
        ));
    }
    let seen = match params.patch_ground_m {
        None => Cow::Borrowed(&image.rgb),
        Some(m) if m > 0.0 => {
            let [gx, gy] = image.georef.pixel_size_m();
            let size = |n: u32, ground: f64| {
                ((f64::from(n) * ground * patch as f64 / m).round() as u32).max(1)
            };
            let (w, h) = (size(image.rgb.width(), gx), size(image.rgb.height(), gy));
            Cow::Owned(imageops::resize(&image.rgb, w, h, FilterType::Triangle))
        }
        Some(m) => return bad(format!("patch_ground_m {m} must be positive")),
    };
    let grid = blend_tiles(
        &seen,
        params.tile_px / patch,
        params.stride_px / patch,
        model,
        progress,
    )?;
    if params.dim > grid.dim || grid.width * grid.height < 2 {
        return bad(format!(
            "dim {} must not exceed the model's {} channels, and the image must span 2 patches ({}×{} do)",
            params.dim, grid.dim, grid.width, grid.height
        ));
    }
    // PCA before upsampling: bilinear (and joint-bilateral) upsampling is a per-channel weighted mean, so
    // it commutes with the linear projection, and the full VFM at pixel resolution would not fit (384
    // channels × 4096² pixels × 4 B = 25 GB).
    let pca = Pca::fit(
        &grid.data,
        grid.dim,
        params.dim,
        params.pca_samples,
        params.seed,
    );
    let reduced = FeatureMap {
        data: pca.project(&grid.data),
        dim: params.dim,
        ..grid
    };
    // A cell is `patch` pixels of the seen image; the seen image spans the original.
    let cells_per_px = [
        f64::from(seen.width()) / f64::from(image.rgb.width()) / patch as f64,
        f64::from(seen.height()) / f64::from(image.rgb.height()) / patch as f64,
    ];
    let map = upsample(
        &reduced,
        &image.rgb,
        PixelToGrid { cells_per_px },
        params.upsample,
    );
    Ok(SatelliteFeatures { map, pca })
}

/// The model over tiles of `tile` patches every `stride` patches, blended into one cell per patch of
/// `rgb` (the last column and row of cells may hang over its edge).
fn blend_tiles(
    rgb: &RgbImage,
    tile: usize,
    stride: usize,
    model: &mut dyn TileModel,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<FeatureMap, FeatureError> {
    let patch = model.patch_px();
    let grid = [rgb.width(), rgb.height()].map(|n| (n as usize).div_ceil(patch));
    let layout = TileLayout::new(grid, tile, stride);
    let padded = mirror_pad(rgb, layout.padded_px(patch));
    let total = layout.starts.len();
    let side = (tile * patch) as u32;
    let mut blender: Option<Blender> = None;
    for (done, &start) in layout.starts.iter().enumerate() {
        let [x, y] = start.map(|s| (s * patch) as u32);
        let pixels = imageops::crop_imm(&padded, x, y, side, side).to_image();
        let (channels, chw) = model.features(&Tile {
            rgb: &pixels,
            start,
        })?;
        if chw.len() != channels * tile * tile {
            return Err(FeatureError::Output(format!(
                "{} values for {channels} channels over {tile}×{tile} patches",
                chw.len()
            )));
        }
        let b = blender.get_or_insert_with(|| Blender::new(layout.clone(), channels));
        if b.channels() != channels {
            return Err(FeatureError::Output(format!(
                "a tile gave {channels} channels, the first gave {}",
                b.channels()
            )));
        }
        b.add(start, &chw);
        progress(done + 1, total);
    }
    let blender = blender.expect("a layout has at least one tile");
    let dim = blender.channels();
    Ok(FeatureMap {
        width: grid[0],
        height: grid[1],
        dim,
        data: blender.finish(),
    })
}

/// `rgb` extended to `[width, height]` by mirroring at its right and bottom edges (a few pixels, to whole
/// patches, or up to a tile for a small image): the model sees plausible ground rather than a black band.
fn mirror_pad(rgb: &RgbImage, [width, height]: [usize; 2]) -> RgbImage {
    let mirror = |i: u32, n: u32| {
        let k = i % (2 * n);
        if k < n { k } else { 2 * n - 1 - k }
    };
    let (w, h) = (rgb.width(), rgb.height());
    RgbImage::from_fn(width as u32, height as u32, |x, y| {
        *rgb.get_pixel(mirror(x, w), mirror(y, h))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An analytic "model": each patch's features are linear in its absolute grid position plus a term in
    /// its position inside the tile (the drift a real ViT shows towards a tile's edges).
    struct Analytic {
        drift: f32,
    }

    const TILE: usize = 16;

    impl TileModel for Analytic {
        fn patch_px(&self) -> usize {
            14
        }
        fn features(&mut self, tile: &Tile) -> Result<(usize, Vec<f32>), FeatureError> {
            let n = TILE;
            let mut chw = vec![0.0; 3 * n * n];
            for j in 0..n {
                for i in 0..n {
                    let (gx, gy) = ((tile.start[0] + i) as f32, (tile.start[1] + j) as f32);
                    chw[j * n + i] = 2.0 * gx - gy + 5.0 + self.drift * i as f32;
                    chw[(n + j) * n + i] = 0.5 * gy + self.drift * j as f32;
                    chw[(2 * n + j) * n + i] = 1.0;
                }
            }
            Ok((3, chw))
        }
    }

    fn blend(drift: f32) -> (FeatureMap, Vec<usize>) {
        // 50×30 patches minus a few pixels: the last column and row hang over the edge.
        let rgb = RgbImage::new(50 * 14 - 5, 30 * 14 - 9);
        let mut seen = Vec::new();
        let mut progress = |done: usize, total: usize| seen.push(total - done);
        let grid =
            blend_tiles(&rgb, TILE, TILE / 2, &mut Analytic { drift }, &mut progress).unwrap();
        (grid, seen)
    }

    #[test]
    fn blending_reproduces_position_independent_features() {
        let (g, left) = blend(0.0);
        assert_eq!((g.width, g.height, g.dim), (50, 30, 3));
        // 6 tiles across (0, 8, …, 32, 34), 3 down (0, 8, 14).
        assert_eq!(left.len(), 18);
        assert_eq!(left.last(), Some(&0));
        let mut worst = 0.0f32;
        for row in 0..g.height {
            for col in 0..g.width {
                let f = g.at(col, row);
                let want = [2.0 * col as f32 - row as f32 + 5.0, 0.5 * row as f32, 1.0];
                for k in 0..3 {
                    worst = worst.max((f[k] - want[k]).abs());
                }
            }
        }
        eprintln!("worst blended error {worst:.1e}");
        assert!(worst < 1e-4, "{worst}");
    }

    #[test]
    fn tile_seams_vanish() {
        // With drift, a tile's own features step by `drift` from one patch to the next; stitching tiles
        // edge to edge would jump by drift·(tile − stride) = 8·drift at each seam. Blended, the residual
        // (features minus the absolute part) never steps by more than the within-tile slope.
        let drift = 0.25;
        let (g, _) = blend(drift);
        let residual =
            |col: usize, row: usize| g.at(col, row)[0] - (2.0 * col as f32 - row as f32 + 5.0);
        let across = |col: usize, row: usize| g.at(col, row)[1] - 0.5 * row as f32;
        let mut step = 0.0f32;
        for row in 0..g.height {
            for col in 0..g.width {
                if col > 0 {
                    step = step.max((residual(col, row) - residual(col - 1, row)).abs());
                }
                if row > 0 {
                    step = step.max((across(col, row) - across(col, row - 1)).abs());
                }
            }
        }
        eprintln!(
            "largest step between neighbouring cells {step:.4} (drift {drift}, stitched seams {})",
            8.0 * drift
        );
        assert!(step <= drift * 1.01, "largest step {step} vs drift {drift}");
    }

    #[test]
    fn resampled_pixels_get_their_cells_features() {
        // 0.5 m pixels, 14 m patches: the model sees the image at half size, 26×16 cells of 14 px.
        let image = SatelliteImage {
            rgb: RgbImage::new(702, 424),
            georef: crate::Georef {
                crs: crate::Crs::LocalEnu(farsight_world::GeoOrigin {
                    latitude_deg: 40.0,
                    longitude_deg: -80.0,
                    altitude_m: 0.0,
                }),
                west: 0.0,
                north: 0.0,
                scale: [0.5, 0.5],
                width: 702,
                height: 424,
            },
        };
        let params = FeatureParams {
            patch_ground_m: Some(14.0),
            dim: 2,
            ..FeatureParams::default()
        };
        let mut tiles = 0;
        let f = satellite_features(
            &image,
            &params,
            &mut Analytic { drift: 0.0 },
            &mut |_, n| tiles = n,
        )
        .unwrap();
        assert_eq!(tiles, 3);
        assert_eq!((f.map.width, f.map.height, f.map.dim), (702, 424, 2));
        // Two of the three channels vary, so two components keep all of it; back-projected, every pixel
        // holds the analytic feature at its position in the cell grid.
        assert!((f.pca.explained_variance_ratio.iter().sum::<f64>() - 1.0).abs() < 1e-6);
        let cell = |px: usize| (px as f64 + 0.5) / 2.0 / 14.0 - 0.5;
        let mut worst = 0.0f64;
        // Inside the outer cells' centres, where bilinear interpolates rather than clamps.
        for row in (14..424 - 28).step_by(13) {
            for col in (14..702 - 28).step_by(11) {
                let y = f.map.at(col, row);
                let x0 = f.pca.mean[0]
                    + (0..2)
                        .map(|k| f.pca.components[k * 3] * f64::from(y[k]))
                        .sum::<f64>();
                worst = worst.max((x0 - (2.0 * cell(col) - cell(row) + 5.0)).abs());
            }
        }
        assert!(worst < 1e-3, "{worst}");
    }

    #[test]
    fn mirror_padding_reflects_the_edge() {
        let rgb = RgbImage::from_fn(3, 2, |x, y| image::Rgb([x as u8, y as u8, 0]));
        let p = mirror_pad(&rgb, [7, 4]);
        let xs: Vec<u8> = (0..7).map(|x| p.get_pixel(x, 0).0[0]).collect();
        assert_eq!(xs, [0, 1, 2, 2, 1, 0, 0]);
        assert_eq!(p.get_pixel(0, 3).0[1], 0);
    }
}
