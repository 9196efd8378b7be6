//! Products for the offline pipeline: the top-down "satellite" image, the DEM and the true cost map, written
//! as georeferenced files.
//!
//! Georeference convention (every raster written here): rows run north to south, pixel (0, 0) is the north-west
//! corner. The GeoTIFF carries ModelTiepoint = (0, 0, 0, west, north, 0) and ModelPixelScale = (res, res, 0) in
//! **local ENU metres** around the world's geodetic origin (a user-defined projected CRS, linear unit metre),
//! and a JSON sidecar `<file>.json` ([`RasterMeta`]) holds that origin, the resolution and the size, so a reader
//! needs no GIS library.

use std::path::{Path, PathBuf};

use image::RgbImage;
use serde::{Deserialize, Serialize};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

use crate::noise::{fbm, hash2, mix};
use crate::{GeoOrigin, Grid, Material, Tree, World};

/// How the ground looks in the prior image compared to the world the vehicle drives in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Season {
    #[default]
    Summer,
    /// Broadleaf crowns turn yellow to red, grass dries.
    Autumn,
    /// Broadleaf crowns are bare (the ground shows through), grass is straw.
    Winter,
}

/// How to render the satellite image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SatelliteParams {
    /// Ground size of a pixel [m].
    pub resolution_m: f64,
    pub season: Season,
    /// Sun azimuth, clockwise from north [deg], and elevation [deg]: hillshade and tree shadows.
    pub sun_azimuth_deg: f64,
    pub sun_elevation_deg: f64,
    /// A seeded change of appearance (colour balance, brightness) between prior and world; `None` for none.
    pub appearance_seed: Option<u64>,
    /// Fraction of trees missing from the image (cut or grown since), chosen by `appearance_seed`.
    pub canopy_change: f64,
}

impl Default for SatelliteParams {
    fn default() -> Self {
        Self {
            resolution_m: 0.5,
            season: Season::Summer,
            sun_azimuth_deg: 150.0,
            sun_elevation_deg: 50.0,
            appearance_seed: None,
            canopy_change: 0.0,
        }
    }
}

/// Colour of a material seen from above in summer.
fn top_colour(m: Material) -> [f64; 3] {
    let c = match m {
        Material::Trail => [176, 150, 112],
        Material::ShortGrass => [104, 138, 64],
        Material::TallGrass => [134, 140, 74],
        Material::Brush => [74, 96, 48],
        Material::ForestFloor => [78, 70, 48],
        Material::Water => [46, 66, 78],
        Material::Mud => [96, 80, 58],
        Material::Rock => [150, 146, 138],
    };
    c.map(f64::from)
}

/// Texture strength and feature size [m] per material.
fn texture(m: Material) -> (f64, f64) {
    match m {
        Material::Trail => (0.10, 1.5),
        Material::ShortGrass => (0.10, 3.0),
        Material::TallGrass => (0.16, 2.0),
        Material::Brush => (0.28, 1.6),
        Material::ForestFloor => (0.20, 1.5),
        Material::Water => (0.04, 6.0),
        Material::Mud => (0.12, 2.0),
        Material::Rock => (0.22, 1.2),
    }
}

/// True for conifers (dark, pointed crowns that keep their needles); a property of the tree's position.
fn is_conifer(t: &Tree) -> bool {
    tree_hash(t).is_multiple_of(3)
}

fn tree_hash(t: &Tree) -> u64 {
    mix((t.x * 100.0).round() as i64 as u64 ^ mix((t.y * 100.0).round() as i64 as u64))
}

/// The satellite image of `world`, north up, `resolution_m` per pixel.
pub fn satellite_image(world: &World, params: &SatelliteParams) -> RgbImage {
    let g = &world.heights;
    let [sx, sy] = g.size_m();
    let res = params.resolution_m;
    let (w, h) = ((sx / res).round() as u32, (sy / res).round() as u32);
    let (west, north) = (g.origin[0], g.origin[1] + sy);
    let az = params.sun_azimuth_deg.to_radians();
    let el = params.sun_elevation_deg.to_radians().clamp(0.1, 1.5);
    // Unit vector towards the sun in ENU.
    let sun = [az.sin() * el.cos(), az.cos() * el.cos(), el.sin()];
    let season = params.season;
    let shift = params.appearance_seed.map(|s| {
        let u = |k: u64| (mix(s ^ k) >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        (
            [1.0 + 0.2 * u(1), 1.0 + 0.2 * u(2), 1.0 + 0.2 * u(3)],
            1.0 + 0.3 * u(4),
        )
    });
    let dropped = |t: &Tree| {
        params.appearance_seed.is_some_and(|s| {
            (mix(tree_hash(t) ^ s) >> 11) as f64 / ((1u64 << 53) as f64) < params.canopy_change
        })
    };

    // Ground with hillshade.
    let mut rgb = vec![[0f64; 3]; (w * h) as usize];
    for py in 0..h {
        for px in 0..w {
            let x = west + (px as f64 + 0.5) * res;
            let y = north - (py as f64 + 0.5) * res;
            let m = world.material_at(x, y).unwrap_or(Material::ShortGrass);
            let n = if m == Material::Water {
                [0.0, 0.0, 1.0]
            } else {
                world.normal_at(x, y).unwrap_or([0.0, 0.0, 1.0])
            };
            let lambert = (n[0] * sun[0] + n[1] * sun[1] + n[2] * sun[2]).max(0.0);
            let shade = 0.45 + 0.65 * lambert / sun[2];
            let (amp, size) = texture(m);
            let tex =
                1.0 + amp * (0.7 * fbm(0xA1, x, y, size, 2) + 0.3 * fbm(0xA2, x, y, size * 6.0, 2));
            let base = seasonal_ground(top_colour(m), m, season);
            rgb[(py * w + px) as usize] = base.map(|c| c * shade * tex);
        }
    }

    // Crown shadows, then crowns from the lowest to the tallest.
    let canvas = Canvas {
        w,
        h,
        west,
        north,
        res,
    };
    let reach = |t: &Tree| t.canopy_radius * 1.15;
    let shadow_len = 1.0 / el.tan();
    let mut shadow = vec![false; (w * h) as usize];
    let mut trees: Vec<&Tree> = world.trees.all().iter().filter(|t| !dropped(t)).collect();
    for t in &trees {
        let bare = season == Season::Winter && !is_conifer(t);
        // The crown's centre, (height - radius) up, casts its shadow away from the sun.
        let len = (t.height - t.canopy_radius) * shadow_len;
        let (cx, cy) = (t.x - az.sin() * len, t.y - az.cos() * len);
        let r = reach(t) * if bare { 0.6 } else { 1.0 };
        canvas.stamp([cx, cy], r, |i, dx, dy| {
            if dx.hypot(dy) < r * (0.85 + 0.15 * wobble(t, i)) && (!bare || (i % 3) != 0) {
                shadow[i] = true;
            }
        });
    }
    for (c, s) in rgb.iter_mut().zip(&shadow) {
        if *s {
            *c = c.map(|v| v * 0.5);
        }
    }
    trees.sort_by(|a, b| a.height.total_cmp(&b.height));
    for t in &trees {
        let conifer = is_conifer(t);
        let hsh = tree_hash(t);
        let bare = season == Season::Winter && !conifer;
        let hue = ((hsh >> 8) % 1000) as f64 / 1000.0;
        let crown = crown_colour(conifer, hue, season);
        let r = t.canopy_radius;
        canvas.stamp([t.x, t.y], reach(t), |i, x, y| {
            let d = x.hypot(y);
            let edge = r * (0.97 + 0.18 * wobble(t, (y.atan2(x) * 5.0).round() as usize));
            if d > edge {
                return;
            }
            let leaf = fbm(hsh, x + t.x, y + t.y, 0.9, 2);
            if bare && leaf < 0.25 {
                // Bare twigs: the ground shows through most of a leafless crown.
                return;
            }
            // Sphere (broadleaf) or cone (conifer) normal for the sun.
            let q = d / edge;
            let nz = if conifer {
                0.55
            } else {
                (1.0 - q * q).max(0.0).sqrt()
            };
            let nh = (1.0 - nz * nz).max(0.0).sqrt();
            let (nx, ny) = if d > 1e-6 {
                (nh * x / d, nh * y / d)
            } else {
                (0.0, 0.0)
            };
            let lambert = (nx * sun[0] + ny * sun[1] + nz * sun[2]).max(0.0);
            let light = 0.35 + 0.85 * lambert + 0.25 * leaf;
            let c = if bare { [96.0, 84.0, 72.0] } else { crown };
            rgb[i] = c.map(|v| v * light);
        });
    }

    let mut img = RgbImage::new(w, h);
    for (i, p) in img.pixels_mut().enumerate() {
        let mut c = rgb[i];
        if let Some((balance, gain)) = shift {
            c = [
                c[0] * balance[0] * gain,
                c[1] * balance[1] * gain,
                c[2] * balance[2] * gain,
            ];
        }
        p.0 = c.map(|v| v.round().clamp(0.0, 255.0) as u8);
    }
    img
}

/// 0..1 noise per tree and index, for ragged crown outlines.
fn wobble(t: &Tree, k: usize) -> f64 {
    (hash2(tree_hash(t), k as i64 % 31, 7) >> 11) as f64 / (1u64 << 53) as f64
}

fn seasonal_ground(c: [f64; 3], m: Material, season: Season) -> [f64; 3] {
    let grassy = matches!(
        m,
        Material::ShortGrass | Material::TallGrass | Material::Brush
    );
    match (season, grassy) {
        (Season::Autumn, true) => [c[0] * 1.25, c[1] * 1.0, c[2] * 0.85],
        (Season::Winter, true) => [c[0] * 1.45, c[1] * 1.05, c[2] * 1.15],
        (Season::Winter, false) if m == Material::ForestFloor => {
            [c[0] * 1.3, c[1] * 1.2, c[2] * 1.2]
        }
        _ => c,
    }
}

fn crown_colour(conifer: bool, hue: f64, season: Season) -> [f64; 3] {
    if conifer {
        return [34.0 + 10.0 * hue, 58.0 + 12.0 * hue, 36.0];
    }
    match season {
        Season::Autumn => [150.0 + 80.0 * hue, 70.0 + 70.0 * (1.0 - hue), 30.0],
        _ => [52.0 + 24.0 * hue, 88.0 + 22.0 * hue, 40.0 + 8.0 * hue],
    }
}

/// The pixel raster of an image: `w × h` pixels of `res` m, the north-west corner at (west, north).
struct Canvas {
    w: u32,
    h: u32,
    west: f64,
    north: f64,
    res: f64,
}

impl Canvas {
    /// Calls `f(pixel index, dx, dy)` for every pixel whose centre is within `r` of `c`, (dx, dy) from `c`.
    fn stamp(&self, c: [f64; 2], r: f64, mut f: impl FnMut(usize, f64, f64)) {
        let px0 = ((c[0] - r - self.west) / self.res).floor().max(0.0) as u32;
        let px1 = (((c[0] + r - self.west) / self.res).ceil().max(0.0) as u32).min(self.w);
        let py0 = ((self.north - c[1] - r) / self.res).floor().max(0.0) as u32;
        let py1 = (((self.north - c[1] + r) / self.res).ceil().max(0.0) as u32).min(self.h);
        for py in py0..py1 {
            for px in px0..px1 {
                let dx = self.west + (f64::from(px) + 0.5) * self.res - c[0];
                let dy = self.north - (f64::from(py) + 0.5) * self.res - c[1];
                if dx.hypot(dy) <= r {
                    f((py * self.w + px) as usize, dx, dy);
                }
            }
        }
    }
}

/// The JSON sidecar of a written raster.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RasterMeta {
    /// Always "local ENU metres: x east, y north; rows north to south; pixel (0,0) at the north-west corner".
    pub convention: String,
    pub origin: GeoOrigin,
    pub resolution_m: f64,
    pub width: u32,
    pub height: u32,
    /// ENU extent [m] of the raster's outer edges.
    pub west_m: f64,
    pub south_m: f64,
    pub east_m: f64,
    pub north_m: f64,
    /// What the pixels hold ("rgb8", "height_m", "true_cost").
    pub content: String,
}

const CONVENTION: &str =
    "local ENU metres: x east, y north; rows north to south; pixel (0,0) at the north-west corner";

impl RasterMeta {
    fn new(
        origin: GeoOrigin,
        west: f64,
        north: f64,
        res: f64,
        width: u32,
        height: u32,
        content: &str,
    ) -> Self {
        Self {
            convention: CONVENTION.to_string(),
            origin,
            resolution_m: res,
            width,
            height,
            west_m: west,
            south_m: north - height as f64 * res,
            east_m: west + width as f64 * res,
            north_m: north,
            content: content.to_string(),
        }
    }

    /// The sidecar path of a raster: `name.tif` → `name.tif.json`.
    pub fn sidecar_path(raster: &Path) -> PathBuf {
        let mut s = raster.as_os_str().to_owned();
        s.push(".json");
        PathBuf::from(s)
    }

    pub fn read(raster: &Path) -> Result<Self, ProductError> {
        let path = Self::sidecar_path(raster);
        let text = std::fs::read_to_string(&path).map_err(|e| ProductError::io(&path, e))?;
        serde_json::from_str(&text).map_err(|e| ProductError::Format(path, e.to_string()))
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ProductError {
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    #[error("{0}: {1}")]
    Format(PathBuf, String),
}

impl ProductError {
    fn io(path: &Path, e: std::io::Error) -> Self {
        Self::Io(path.to_path_buf(), e)
    }
}

/// GeoKeys: a projected, user-defined CRS in metres, pixels as areas.
const GEO_KEYS: [u16; 20] = [
    1, 1, 0, 4, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, 32767, 3076, 0, 1, 9001,
];

fn write_geotiff<C: colortype::ColorType>(
    path: &Path,
    meta: &RasterMeta,
    data: &[C::Inner],
) -> Result<(), ProductError>
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    let fmt = |e: tiff::TiffError| ProductError::Format(path.to_path_buf(), e.to_string());
    let file = std::fs::File::create(path).map_err(|e| ProductError::io(path, e))?;
    let mut enc = TiffEncoder::new(std::io::BufWriter::new(file)).map_err(fmt)?;
    let mut img = enc.new_image::<C>(meta.width, meta.height).map_err(fmt)?;
    let e = img.encoder();
    e.write_tag(
        Tag::ModelPixelScaleTag,
        &[meta.resolution_m, meta.resolution_m, 0.0][..],
    )
    .map_err(fmt)?;
    e.write_tag(
        Tag::ModelTiepointTag,
        &[0.0, 0.0, 0.0, meta.west_m, meta.north_m, 0.0][..],
    )
    .map_err(fmt)?;
    e.write_tag(Tag::GeoKeyDirectoryTag, &GEO_KEYS[..])
        .map_err(fmt)?;
    img.write_data(data).map_err(fmt)?;
    let sidecar = RasterMeta::sidecar_path(path);
    let json = serde_json::to_string_pretty(meta).expect("plain data serialises");
    std::fs::write(&sidecar, json).map_err(|e| ProductError::io(&sidecar, e))
}

/// Writes the satellite image as an RGB GeoTIFF with its sidecar.
pub fn write_satellite_geotiff(
    path: &Path,
    world: &World,
    image: &RgbImage,
) -> Result<RasterMeta, ProductError> {
    let g = &world.heights;
    let res = g.size_m()[0] / f64::from(image.width());
    let meta = RasterMeta::new(
        world.origin,
        g.origin[0],
        g.origin[1] + g.size_m()[1],
        res,
        image.width(),
        image.height(),
        "rgb8",
    );
    write_geotiff::<colortype::RGB8>(path, &meta, image.as_raw())?;
    Ok(meta)
}

/// Writes a float grid (heights, costs) as a float32 GeoTIFF, north row first, with its sidecar.
pub fn write_grid_geotiff(
    path: &Path,
    grid: &Grid<f32>,
    origin: GeoOrigin,
    content: &str,
) -> Result<RasterMeta, ProductError> {
    let north = grid.origin[1] + grid.size_m()[1];
    let meta = RasterMeta::new(
        origin,
        grid.origin[0],
        north,
        grid.resolution,
        grid.width as u32,
        grid.height as u32,
        content,
    );
    let flipped: Vec<f32> = (0..grid.height)
        .rev()
        .flat_map(|r| {
            grid.data[r * grid.width..(r + 1) * grid.width]
                .iter()
                .copied()
        })
        .collect();
    write_geotiff::<colortype::Gray32Float>(path, &meta, &flipped)?;
    Ok(meta)
}

/// Writes heights as an ESRI ASCII grid in local ENU metres (xllcorner/yllcorner = the south-west corner).
pub fn write_esri_ascii(path: &Path, grid: &Grid<f32>) -> Result<(), ProductError> {
    use std::fmt::Write;
    let mut s = format!(
        "ncols {}\nnrows {}\nxllcorner {}\nyllcorner {}\ncellsize {}\nNODATA_value -9999\n",
        grid.width, grid.height, grid.origin[0], grid.origin[1], grid.resolution
    );
    for r in (0..grid.height).rev() {
        for (c, v) in grid.data[r * grid.width..(r + 1) * grid.width]
            .iter()
            .enumerate()
        {
            let sep = if c == 0 { "" } else { " " };
            write!(s, "{sep}{v:.3}").expect("writing to a String");
        }
        s.push('\n');
    }
    std::fs::write(path, s).map_err(|e| ProductError::io(path, e))
}

/// Colour PNG of a cost grid for people (see [`cost_colour`]).
pub fn cost_image(cost: &Grid<f32>) -> RgbImage {
    RgbImage::from_fn(cost.width as u32, cost.height as u32, |px, py| {
        cost_colour(cost.data[(cost.height - 1 - py as usize) * cost.width + px as usize])
    })
}

/// The colour of a cost for people: green (cheap) through yellow to red, lethal in near black, unknown (NaN)
/// in grey.
pub fn cost_colour(c: f32) -> image::Rgb<u8> {
    let rgb = if c.is_nan() {
        [128.0, 128.0, 128.0]
    } else if c >= 1.0 {
        [30.0, 20.0, 30.0]
    } else {
        let t = f64::from(c).clamp(0.0, 1.0);
        let (a, b, f) = if t < 0.4 {
            ([40.0, 170.0, 60.0], [235.0, 220.0, 60.0], t / 0.4)
        } else {
            ([235.0, 220.0, 60.0], [200.0, 40.0, 30.0], (t - 0.4) / 0.6)
        };
        [
            a[0] + f * (b[0] - a[0]),
            a[1] + f * (b[1] - a[1]),
            a[2] + f * (b[2] - a[2]),
        ]
    };
    image::Rgb(rgb.map(|v: f64| v as u8))
}

/// Writes a PNG, naming the file in the error.
pub fn write_png(path: &Path, image: &RgbImage) -> Result<(), ProductError> {
    image
        .save(path)
        .map_err(|e| ProductError::Format(path.to_path_buf(), e.to_string()))
}
