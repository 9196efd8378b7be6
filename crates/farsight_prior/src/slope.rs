//! Steep ground from a DEM (paper IV-B-2: cliffs do not always show in satellite imagery).
//!
//! Slopes are central differences in the interior and one-sided at the edges (numpy.gradient's scheme, so a
//! test can hold them against it), over the DEM's true cell size in metres: a geographic DEM's cells shrink
//! east–west with the cosine of the latitude, row by row. Nodata spreads to the cells whose differences use it.

use farsight_vehicle::geodesy::{EnuFrame, Geodetic, WGS84_A, WGS84_E2};
use farsight_world::dem::Raster;
use rayon::prelude::*;

use crate::PriorError;

/// Slope angles [rad] on the DEM's own grid, row 0 north; NaN where the DEM has no data.
#[derive(Debug, Clone, PartialEq)]
pub struct SlopeMap {
    pub width: usize,
    pub height: usize,
    pub radians: Vec<f32>,
}

/// The ground size [m] of one cell: (east–west, north–south) at the latitude of each row.
fn cell_size_m(dem: &Raster, row: usize) -> (f64, f64) {
    if !dem.geographic {
        return (dem.cell_x, dem.cell_y);
    }
    let lat = (dem.north - (row as f64 + 0.5) * dem.cell_y).to_radians();
    // Meridional and prime-vertical radii of curvature of the WGS84 ellipsoid.
    let w = (1.0 - WGS84_E2 * lat.sin().powi(2)).sqrt();
    let meridional = WGS84_A * (1.0 - WGS84_E2) / (w * w * w);
    let prime_vertical = WGS84_A / w;
    (
        dem.cell_x.to_radians() * prime_vertical * lat.cos(),
        dem.cell_y.to_radians() * meridional,
    )
}

/// The slope of every DEM cell.
pub fn slope(dem: &Raster) -> Result<SlopeMap, PriorError> {
    let (w, h) = (dem.width, dem.height);
    if w < 2 || h < 2 {
        return Err(PriorError::BadDem(format!(
            "{w}×{h} cells; a slope needs at least 2×2"
        )));
    }
    if !(dem.cell_x > 0.0 && dem.cell_y > 0.0) {
        return Err(PriorError::BadDem(format!(
            "cell size {}×{} is not positive",
            dem.cell_x, dem.cell_y
        )));
    }
    let z = |c: usize, r: usize| dem.get(c, r).unwrap_or(f64::NAN);
    // One-sided at the edges, central inside: the derivative along one axis from samples a..b.
    let diff = |i: usize, n: usize, at: &dyn Fn(usize) -> f64, step: f64| {
        if i == 0 {
            (at(1) - at(0)) / step
        } else if i == n - 1 {
            (at(n - 1) - at(n - 2)) / step
        } else {
            (at(i + 1) - at(i - 1)) / (2.0 * step)
        }
    };
    let mut radians = vec![f32::NAN; w * h];
    for r in 0..h {
        let (dx, dy) = cell_size_m(dem, r);
        for c in 0..w {
            let dzdx = diff(c, w, &|cc| z(cc, r), dx);
            // Rows run north to south, so north is −row.
            let dzdy = -diff(r, h, &|rr| z(c, rr), dy);
            radians[r * w + c] = dzdx.hypot(dzdy).atan() as f32;
        }
    }
    Ok(SlopeMap {
        width: w,
        height: h,
        radians,
    })
}

/// How to find a point of the Earth in the DEM's grid.
#[derive(Debug, Clone, Copy)]
pub enum DemFrame {
    /// Longitude/latitude degrees.
    Geographic,
    /// Local ENU metres around an origin (the simulator's products).
    Enu(EnuFrame),
}

impl DemFrame {
    /// The frame a raster's coordinates are in; projected rasters without an ENU sidecar (UTM and the like)
    /// need a GIS reprojection first.
    pub fn of(dem: &Raster) -> Result<Self, PriorError> {
        match (dem.geographic, dem.origin) {
            (true, _) => Ok(Self::Geographic),
            (false, Some(origin)) => Ok(Self::Enu(EnuFrame::new(origin))),
            (false, None) => Err(PriorError::BadDem(
                "a projected DEM without a local-ENU sidecar; reproject it to WGS84 longitude/latitude \
                 (e.g. gdalwarp -t_srs EPSG:4326) to use it with a satellite image"
                    .into(),
            )),
        }
    }

    /// Continuous (col, row) of a point in the DEM's grid.
    pub fn cell_of(&self, dem: &Raster, p: Geodetic) -> [f64; 2] {
        let (x, y) = match self {
            Self::Geographic => (p.longitude_deg, p.latitude_deg),
            Self::Enu(frame) => {
                let e = frame.geodetic_to_enu(p);
                (e[0], e[1])
            }
        };
        [(x - dem.west) / dem.cell_x, (dem.north - y) / dem.cell_y]
    }
}

/// For each satellite pixel, whether the DEM cell under it is steeper than `lethal_slope_rad`.
/// `pixel_to_geodetic` is the satellite image's georeference (pixel centres at +0.5); pixels off the DEM or
/// on nodata are not lethal (nothing is known there).
pub fn lethal_pixels(
    dem: &Raster,
    slopes: &SlopeMap,
    lethal_slope_rad: f64,
    width: usize,
    height: usize,
    pixel_to_geodetic: &(dyn Fn([f64; 2]) -> Geodetic + Sync),
) -> Result<Vec<bool>, PriorError> {
    let frame = DemFrame::of(dem)?;
    let mut lethal = vec![false; width * height];
    lethal.par_iter_mut().enumerate().for_each(|(i, out)| {
        let (col, row) = (i % width, i / width);
        let cell = frame.cell_of(dem, pixel_to_geodetic([col as f64 + 0.5, row as f64 + 0.5]));
        let (c, r) = (cell[0].floor(), cell[1].floor());
        if c >= 0.0 && r >= 0.0 && (c as usize) < slopes.width && (r as usize) < slopes.height {
            let s = slopes.radians[r as usize * slopes.width + c as usize];
            *out = f64::from(s) > lethal_slope_rad;
        }
    });
    Ok(lethal)
}
