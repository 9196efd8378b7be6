//! Worlds from real elevation data: ESRI ASCII grids and GeoTIFFs (int16/int32/uint16/float32/float64),
//! georeferenced by GeoTIFF tags or a world file, resampled onto a local ENU grid centred on the raster (or on
//! a chosen window of it), with an optional aerial RGB GeoTIFF that decides the materials.
//!
//! Heights in the world are relative to the origin's altitude, which is the elevation at the world's centre, so
//! GPS altitude = `origin.altitude_m + z`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::cover::{self, CoverInput, Forest};
use crate::noise::fbm;
use crate::products::RasterMeta;
use crate::truth::DEFAULT_LETHAL_SLOPE_RAD;
use crate::{GeoOrigin, Grid, Material, TreeIndex, World};

/// A raster as read: row 0 is the northern row; `None` is nodata.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    pub width: usize,
    pub height: usize,
    pub data: Vec<Option<f64>>,
    /// Outer west and north edges and the cell size, in the raster's own units (degrees or metres).
    pub west: f64,
    pub north: f64,
    pub cell_x: f64,
    pub cell_y: f64,
    /// Longitude/latitude degrees rather than metres.
    pub geographic: bool,
    /// The geodetic origin when the file says it (a sidecar written by `products`, or a geographic raster).
    pub origin: Option<GeoOrigin>,
}

impl Raster {
    pub fn get(&self, col: usize, row: usize) -> Option<f64> {
        self.data[row * self.width + col]
    }
}

#[derive(Debug, thiserror::Error)]
pub enum DemError {
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    #[error("{0}: {1}")]
    Format(PathBuf, String),
}

fn fmt_err(path: &Path, msg: impl Into<String>) -> DemError {
    DemError::Format(path.to_path_buf(), msg.into())
}

/// Reads an ESRI ASCII grid (ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter, cellsize, optional
/// NODATA_value; rows north to south).
pub fn read_esri_ascii(path: &Path) -> Result<Raster, DemError> {
    let text = std::fs::read_to_string(path).map_err(|e| DemError::Io(path.to_path_buf(), e))?;
    let mut tokens = text.split_whitespace().peekable();
    let mut header = std::collections::HashMap::new();
    while let Some(&t) = tokens.peek() {
        if t.parse::<f64>().is_ok() {
            break;
        }
        let key = t.to_ascii_lowercase();
        tokens.next();
        let value = tokens
            .next()
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| fmt_err(path, format!("header key {key} has no number")))?;
        header.insert(key, value);
    }
    let need = |k: &str| {
        header
            .get(k)
            .copied()
            .ok_or_else(|| fmt_err(path, format!("header lacks {k}")))
    };
    let (width, height, cell) = (
        need("ncols")? as usize,
        need("nrows")? as usize,
        need("cellsize")?,
    );
    if width == 0 || height == 0 || cell <= 0.0 {
        return Err(fmt_err(
            path,
            format!("bad size {width}×{height} or cellsize {cell}"),
        ));
    }
    let west = match header.get("xllcorner") {
        Some(&x) => x,
        None => need("xllcenter")? - 0.5 * cell,
    };
    let south = match header.get("yllcorner") {
        Some(&y) => y,
        None => need("yllcenter")? - 0.5 * cell,
    };
    let nodata = header.get("nodata_value").copied();
    let mut data = Vec::with_capacity(width * height);
    for (k, t) in tokens.enumerate() {
        let v: f64 = t
            .parse()
            .map_err(|_| fmt_err(path, format!("value {} ({t:?}) is not a number", k + 1)))?;
        data.push((Some(v) != nodata).then_some(v));
    }
    if data.len() != width * height {
        return Err(fmt_err(
            path,
            format!("{} values for {width}×{height} cells", data.len()),
        ));
    }
    let geographic = looks_geographic(west, south, cell);
    Ok(Raster {
        width,
        height,
        data,
        west,
        north: south + height as f64 * cell,
        cell_x: cell,
        cell_y: cell,
        geographic,
        origin: geographic.then(|| {
            centre_origin(
                west,
                south + height as f64 * cell,
                cell,
                cell,
                width,
                height,
            )
        }),
    })
}

fn looks_geographic(x: f64, y: f64, cell: f64) -> bool {
    x.abs() <= 180.0 && y.abs() <= 90.0 && cell < 0.05
}

fn centre_origin(west: f64, north: f64, cx: f64, cy: f64, w: usize, h: usize) -> GeoOrigin {
    GeoOrigin {
        latitude_deg: north - 0.5 * h as f64 * cy,
        longitude_deg: west + 0.5 * w as f64 * cx,
        altitude_m: 0.0,
    }
}

/// Reads a single-band GeoTIFF DEM; nodata from the GDAL_NODATA tag; georeference from ModelPixelScale and
/// ModelTiepoint, else from a world file (`.tfw`) beside it.
pub fn read_geotiff_dem(path: &Path) -> Result<Raster, DemError> {
    use tiff::decoder::DecodingResult as D;
    let (w, h, samples, result, mut dec) = open_tiff(path)?;
    if samples != 1 {
        return Err(fmt_err(
            path,
            format!("{samples} samples per pixel; a DEM has 1"),
        ));
    }
    let nodata = match dec.find_tag(tiff::tags::Tag::GdalNodata) {
        Ok(Some(v)) => v
            .into_string()
            .ok()
            .and_then(|s| s.trim_matches(char::from(0)).trim().parse::<f64>().ok()),
        _ => None,
    };
    let values: Vec<f64> = match result {
        D::I16(v) => v.into_iter().map(f64::from).collect(),
        D::U16(v) => v.into_iter().map(f64::from).collect(),
        D::I32(v) => v.into_iter().map(f64::from).collect(),
        D::U8(v) => v.into_iter().map(f64::from).collect(),
        D::F32(v) => v.into_iter().map(f64::from).collect(),
        D::F64(v) => v,
        _ => {
            return Err(fmt_err(
                path,
                "unsupported sample type (int8/16/32, uint16, float32/64 are)",
            ));
        }
    };
    let data = values
        .into_iter()
        .map(|v| (v.is_finite() && Some(v) != nodata).then_some(v))
        .collect();
    georeferenced(path, &mut dec, w, h, data)
}

type Opened = (
    usize,
    usize,
    u16,
    tiff::decoder::DecodingResult,
    tiff::decoder::Decoder<std::io::BufReader<std::fs::File>>,
);

fn open_tiff(path: &Path) -> Result<Opened, DemError> {
    let file = std::fs::File::open(path).map_err(|e| DemError::Io(path.to_path_buf(), e))?;
    let tiff_err = |e: tiff::TiffError| fmt_err(path, format!("not a readable TIFF: {e}"));
    let mut dec = tiff::decoder::Decoder::new(std::io::BufReader::new(file)).map_err(tiff_err)?;
    let (w, h) = dec.dimensions().map_err(tiff_err)?;
    let samples = dec
        .find_tag_unsigned::<u16>(tiff::tags::Tag::SamplesPerPixel)
        .map_err(tiff_err)?
        .unwrap_or(1);
    let result = dec.read_image().map_err(tiff_err)?;
    Ok((w as usize, h as usize, samples, result, dec))
}

fn georeferenced<R: std::io::Read + std::io::Seek>(
    path: &Path,
    dec: &mut tiff::decoder::Decoder<R>,
    width: usize,
    height: usize,
    data: Vec<Option<f64>>,
) -> Result<Raster, DemError> {
    use tiff::tags::Tag;
    let scale = dec.get_tag_f64_vec(Tag::ModelPixelScaleTag).ok();
    let tie = dec.get_tag_f64_vec(Tag::ModelTiepointTag).ok();
    let (west, north, cx, cy) = match (scale, tie) {
        (Some(s), Some(t)) if s.len() >= 2 && t.len() >= 6 => {
            (t[3] - t[0] * s[0], t[4] + t[1] * s[1], s[0], s[1])
        }
        _ => {
            let tfw = path.with_extension("tfw");
            let text = std::fs::read_to_string(&tfw).map_err(|_| {
                fmt_err(
                    path,
                    format!(
                        "no ModelPixelScale/ModelTiepoint tags and no world file {}",
                        tfw.display()
                    ),
                )
            })?;
            let v: Vec<f64> = text
                .split_whitespace()
                .filter_map(|t| t.parse().ok())
                .collect();
            if v.len() != 6 || v[1] != 0.0 || v[2] != 0.0 {
                return Err(fmt_err(&tfw, "a world file has 6 numbers and no rotation"));
            }
            // A world file names the centre of the upper-left pixel.
            (v[4] - 0.5 * v[0], v[5] - 0.5 * v[3], v[0], -v[3])
        }
    };
    // GTModelTypeGeoKey (1024) = 2 means geographic.
    let geographic = match dec.get_tag_u16_vec(Tag::GeoKeyDirectoryTag) {
        Ok(keys) => keys
            .chunks(4)
            .skip(1)
            .any(|k| k.len() == 4 && k[0] == 1024 && k[3] == 2),
        Err(_) => looks_geographic(west, north, cx),
    };
    let origin = match RasterMeta::read(path) {
        Ok(meta) => Some(meta.origin),
        Err(_) => geographic.then(|| centre_origin(west, north, cx, cy, width, height)),
    };
    Ok(Raster {
        width,
        height,
        data,
        west,
        north,
        cell_x: cx,
        cell_y: cy,
        geographic,
        origin,
    })
}

/// What to do with nodata cells inside the chosen window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Nodata {
    /// Fail, naming the file and the first nodata cell.
    Error,
    /// Fill from the nearest valid cells (the fill is flat and featureless).
    #[default]
    Fill,
}

/// How to turn a DEM into a world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DemOptions {
    /// Cell size of the world [m].
    pub resolution_m: f64,
    /// World size [m]; `None` for the whole raster.
    pub size_m: Option<[f64; 2]>,
    /// Offset [m] of the world's centre from the raster's centre (east, north).
    pub center_offset_m: [f64; 2],
    /// Needed for projected rasters that carry no sidecar; geographic ones use their centre.
    pub origin: Option<GeoOrigin>,
    pub nodata: Nodata,
    /// An RGB GeoTIFF in the DEM's CRS whose colours decide the materials.
    pub aerial: Option<PathBuf>,
    /// Micro-relief added to the interpolated surface [m] (a 30 m DEM is smooth at 0.5 m).
    pub detail_m: f64,
    pub seed: u64,
    pub forest_density: f64,
    pub lethal_slope_rad: f64,
}

impl Default for DemOptions {
    fn default() -> Self {
        Self {
            resolution_m: 1.0,
            size_m: None,
            center_offset_m: [0.0, 0.0],
            origin: None,
            nodata: Nodata::Fill,
            aerial: None,
            detail_m: 0.15,
            seed: 1,
            forest_density: 0.35,
            lethal_slope_rad: DEFAULT_LETHAL_SLOPE_RAD,
        }
    }
}

/// Reads `path` (`.asc` or `.tif`/`.tiff`) and builds a world from it.
pub fn load_world(path: &Path, options: &DemOptions) -> Result<World, DemError> {
    world_from_raster(path, read_dem(path)?, options)
}

/// Reads a DEM by its file type: ESRI ASCII (`.asc`) or GeoTIFF (`.tif`, `.tiff`).
pub fn read_dem(path: &Path) -> Result<Raster, DemError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "asc" => read_esri_ascii(path),
        "tif" | "tiff" => read_geotiff_dem(path),
        _ => Err(fmt_err(path, "unknown DEM type (want .asc, .tif or .tiff)")),
    }
}

/// Metres per raster unit (x, y) at the raster's centre.
fn metres_per_unit(r: &Raster, lat: f64) -> [f64; 2] {
    if r.geographic {
        [111_320.0 * lat.to_radians().cos(), 110_574.0]
    } else {
        [1.0, 1.0]
    }
}

/// Resamples `raster` onto the world grid and paints its cover.
pub fn world_from_raster(
    path: &Path,
    mut raster: Raster,
    o: &DemOptions,
) -> Result<World, DemError> {
    if o.resolution_m.is_nan() || o.resolution_m <= 0.01 {
        return Err(fmt_err(
            path,
            format!("resolution_m {} must be > 0.01", o.resolution_m),
        ));
    }
    let centre_lat = raster.north - 0.5 * raster.height as f64 * raster.cell_y;
    let mpu = metres_per_unit(&raster, centre_lat);
    let full = [
        raster.width as f64 * raster.cell_x * mpu[0],
        raster.height as f64 * raster.cell_y * mpu[1],
    ];
    let size = o.size_m.unwrap_or(full);
    let (w, h) = (
        (size[0] / o.resolution_m).floor() as usize,
        (size[1] / o.resolution_m).floor() as usize,
    );
    if w < 2 || h < 2 || w * h > 64 << 20 {
        return Err(fmt_err(
            path,
            format!(
                "{w}×{h} cells at {} m: choose a size and resolution for 4..64 M cells",
                o.resolution_m
            ),
        ));
    }
    let mut origin = o.origin.or(raster.origin).ok_or_else(|| {
        fmt_err(
            path,
            "a projected raster without a sidecar needs DemOptions.origin",
        )
    })?;
    match o.nodata {
        Nodata::Fill => fill_nodata(path, &mut raster)?,
        Nodata::Error => {}
    }
    let grid_origin = [
        -0.5 * w as f64 * o.resolution_m,
        -0.5 * h as f64 * o.resolution_m,
    ];
    // Raster coordinates (fractional column, row between cell centres) of ENU (x, y).
    let cx = 0.5 * raster.width as f64 + o.center_offset_m[0] / (raster.cell_x * mpu[0]);
    let cy = 0.5 * raster.height as f64 - o.center_offset_m[1] / (raster.cell_y * mpu[1]);
    let to_raster = |x: f64, y: f64| {
        (
            cx + x / (raster.cell_x * mpu[0]) - 0.5,
            cy - y / (raster.cell_y * mpu[1]) - 0.5,
        )
    };
    let mut heights = Grid::filled(w, h, o.resolution_m, grid_origin, 0f32);
    let mut abs = vec![0f64; w * h];
    for row in 0..h {
        for col in 0..w {
            let [x, y] = heights.center(col, row);
            let (fc, fr) = to_raster(x, y);
            let z = bilinear(&raster, fc, fr).ok_or_else(|| {
                fmt_err(
                    path,
                    format!(
                        "nodata or outside the raster at raster cell (col {:.0}, row {:.0})",
                        fc, fr
                    ),
                )
            })?;
            abs[row * w + col] = z + o.detail_m * fbm(o.seed ^ 0xD7, x, y, 4.0, 2);
        }
    }
    let centre = abs[(h / 2) * w + w / 2];
    origin.altitude_m = centre.round();
    for (z, a) in heights.data.iter_mut().zip(&abs) {
        *z = (a - origin.altitude_m) as f32;
    }
    let mut fixed = vec![None; w * h];
    let mut forest_bias = vec![0f32; w * h];
    if let Some(aerial) = &o.aerial {
        let img = read_aerial(aerial)?;
        let (rw, rn) = (
            raster.west + cx * raster.cell_x,
            raster.north - cy * raster.cell_y,
        );
        for row in 0..h {
            for col in 0..w {
                let [x, y] = heights.center(col, row);
                let (ex, ny) = (rw + x / mpu[0], rn + y / mpu[1]);
                let pc = ((ex - img.west) / img.cell_x).floor();
                let pr = ((img.north - ny) / img.cell_y).floor();
                if pc >= 0.0 && pr >= 0.0 && (pc as usize) < img.width && (pr as usize) < img.height
                {
                    let k = pr as usize * img.width + pc as usize;
                    let m = material_from_rgb(img.rgb[k]);
                    fixed[row * w + col] = Some(m);
                    forest_bias[row * w + col] = if m == Material::ForestFloor {
                        10.0
                    } else {
                        -10.0
                    };
                }
            }
        }
    }
    let none = vec![f32::INFINITY; w * h];
    let input = CoverInput {
        heights: &heights,
        fixed: &fixed,
        trail_distance: &none,
        trail_half_width: 0.0,
        forest_bias: &forest_bias,
        forest_density: o.forest_density,
        lethal_slope_rad: o.lethal_slope_rad,
        seed: o.seed,
    };
    let (materials, forest) = cover::paint(&input);
    let forest = if o.aerial.is_some() {
        Forest {
            field: forest_bias,
            threshold: 0.0,
        }
    } else {
        forest
    };
    let trees = cover::place_trees(&materials, &forest, &none, 0.0, o.seed);
    let trees = TreeIndex::new(trees, grid_origin, heights.size_m(), 8.0);
    Ok(World {
        heights,
        materials,
        trees,
        origin,
    })
}

fn bilinear(r: &Raster, fc: f64, fr: f64) -> Option<f64> {
    let fc = fc.clamp(0.0, (r.width - 1) as f64);
    let fr = fr.clamp(0.0, (r.height - 1) as f64);
    let (c0, r0) = (fc.floor() as usize, fr.floor() as usize);
    let (c1, r1) = ((c0 + 1).min(r.width - 1), (r0 + 1).min(r.height - 1));
    let (tx, ty) = (fc - c0 as f64, fr - r0 as f64);
    let top = r.get(c0, r0)? * (1.0 - tx) + r.get(c1, r0)? * tx;
    let bottom = r.get(c0, r1)? * (1.0 - tx) + r.get(c1, r1)? * tx;
    Some(top * (1.0 - ty) + bottom * ty)
}

/// Fills nodata cells breadth-first with the mean of their already-valid neighbours.
fn fill_nodata(path: &Path, r: &mut Raster) -> Result<(), DemError> {
    let (w, h) = (r.width, r.height);
    let mut queue: std::collections::VecDeque<usize> = (0..w * h)
        .filter(|&i| r.data[i].is_none() && neighbours(i, w, h).any(|j| r.data[j].is_some()))
        .collect();
    if r.data.iter().all(Option::is_none) {
        return Err(fmt_err(path, "every cell is nodata"));
    }
    let mut queued: Vec<bool> = vec![false; w * h];
    for &i in &queue {
        queued[i] = true;
    }
    while let Some(i) = queue.pop_front() {
        let (sum, n) = neighbours(i, w, h)
            .filter_map(|j| r.data[j])
            .fold((0.0, 0), |(s, n), v| (s + v, n + 1));
        r.data[i] = Some(sum / f64::from(n.max(1)));
        for j in neighbours(i, w, h) {
            if r.data[j].is_none() && !queued[j] {
                queued[j] = true;
                queue.push_back(j);
            }
        }
    }
    Ok(())
}

fn neighbours(i: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (c, r) = (i % w, i / w);
    [
        (c > 0).then(|| i - 1),
        (c + 1 < w).then(|| i + 1),
        (r > 0).then(|| i - w),
        (r + 1 < h).then(|| i + w),
    ]
    .into_iter()
    .flatten()
}

/// An RGB raster in the DEM's CRS, row 0 north.
struct Aerial {
    width: usize,
    height: usize,
    rgb: Vec<[u8; 3]>,
    west: f64,
    north: f64,
    cell_x: f64,
    cell_y: f64,
}

fn read_aerial(path: &Path) -> Result<Aerial, DemError> {
    let (w, h, samples, result, mut dec) = open_tiff(path)?;
    let tiff::decoder::DecodingResult::U8(bytes) = result else {
        return Err(fmt_err(path, "an aerial image must be 8-bit RGB"));
    };
    if samples < 3 {
        return Err(fmt_err(
            path,
            format!("{samples} samples per pixel; an aerial image is RGB"),
        ));
    }
    let s = samples as usize;
    let rgb = bytes.chunks_exact(s).map(|p| [p[0], p[1], p[2]]).collect();
    let geo = georeferenced(path, &mut dec, w, h, Vec::new())?;
    Ok(Aerial {
        width: w,
        height: h,
        rgb,
        west: geo.west,
        north: geo.north,
        cell_x: geo.cell_x,
        cell_y: geo.cell_y,
    })
}

/// The ground a colour most likely shows: a simple rule on brightness, greenness and blueness.
pub fn material_from_rgb([r, g, b]: [u8; 3]) -> Material {
    let (r, g, b) = (f64::from(r), f64::from(g), f64::from(b));
    let bright = (r + g + b) / 3.0;
    let sat = r.max(g).max(b) - r.min(g).min(b);
    if b > r && b >= g - 5.0 && bright < 110.0 {
        Material::Water
    } else if sat < 22.0 && bright > 110.0 {
        Material::Rock
    } else if r > g && bright > 105.0 {
        Material::Trail
    } else if g > r && bright < 75.0 {
        Material::ForestFloor
    } else if r > g {
        Material::Mud
    } else if g - r < 20.0 {
        Material::TallGrass
    } else {
        Material::ShortGrass
    }
}
