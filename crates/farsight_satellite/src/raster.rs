//! Reading a georeferenced RGB image: the simulator's GeoTIFF + `<file>.json` sidecar, or a real GeoTIFF in
//! EPSG:3857 or EPSG:4326 (strips or tiles; uncompressed, deflate, LZW or JPEG, RGB or JPEG's YCbCr).

use std::path::{Path, PathBuf};

use farsight_world::products::RasterMeta;
use image::RgbImage;
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::{CompressionMethod, Tag};
use tiff::{ColorType, TiffError};

use crate::georef::{Crs, Georef};

/// An RGB image (row 0 the northern row) and where its pixels are.
#[derive(Debug, Clone)]
pub struct SatelliteImage {
    pub rgb: RgbImage,
    pub georef: Georef,
}

#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    #[error("{0}: {1}")]
    Format(PathBuf, String),
    #[error("{0}: unsupported: {1}")]
    Unsupported(PathBuf, String),
}

type Tiff = Decoder<std::io::BufReader<std::fs::File>>;

impl SatelliteImage {
    /// Reads the first (full-resolution) image of a GeoTIFF. A sidecar `<file>.json` ([`RasterMeta`]) makes
    /// it a local ENU product of the simulator; otherwise the GeoKeys must say EPSG:3857 or EPSG:4326.
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let file = std::fs::File::open(path).map_err(|e| ReadError::Io(path.to_owned(), e))?;
        let tiff_err = |e| tiff_error(path, e);
        // A satellite map is a trusted input, often larger than the decoder's default 256 MiB budget.
        let mut dec = Decoder::new(std::io::BufReader::new(file))
            .map_err(tiff_err)?
            .with_limits(Limits::unlimited());
        let (width, height) = dec.dimensions().map_err(tiff_err)?;
        // Where first: a file we cannot place is refused before its pixels are decoded.
        let georef = if RasterMeta::sidecar_path(path).exists() {
            from_sidecar(path, width, height)?
        } else {
            from_geokeys(path, &mut dec, width, height)?
        };
        let rgb = read_rgb(path, &mut dec, width, height)?;
        Ok(Self { rgb, georef })
    }

    /// The `[width, height]` pixels from `[col, row]` on, with their georeference; clipped to the image.
    pub fn crop(&self, [col, row]: [u32; 2], [width, height]: [u32; 2]) -> Self {
        let view = image::imageops::crop_imm(&self.rgb, col, row, width, height);
        let (col, row) = view.offsets();
        let rgb = view.to_image();
        let [west, north] = self.georef.pixel_to_model([f64::from(col), f64::from(row)]);
        let georef = Georef {
            west,
            north,
            width: rgb.width(),
            height: rgb.height(),
            ..self.georef
        };
        Self { rgb, georef }
    }
}

/// The TIFF library's error, as unsupported when the file is valid but uses what the library lacks.
fn tiff_error(path: &Path, e: TiffError) -> ReadError {
    match e {
        TiffError::UnsupportedError(u) => {
            ReadError::Unsupported(path.to_owned(), format!("TIFF: {u}"))
        }
        e => ReadError::Format(path.to_owned(), format!("TIFF: {e}")),
    }
}

fn read_rgb(path: &Path, dec: &mut Tiff, width: u32, height: u32) -> Result<RgbImage, ReadError> {
    let tiff_err = |e| tiff_error(path, e);
    let unsupported = |what: String| ReadError::Unsupported(path.to_owned(), what);
    let color = dec.colortype().map_err(tiff_err)?;
    let compression = dec
        .find_tag_unsigned::<u16>(Tag::Compression)
        .map_err(tiff_err)?
        .map_or(
            CompressionMethod::None,
            CompressionMethod::from_u16_exhaustive,
        );
    let DecodingResult::U8(data) = dec.read_image().map_err(tiff_err)? else {
        return Err(unsupported(format!("{color:?} samples (8-bit ones are)")));
    };
    let rgb: Vec<u8> = match color {
        ColorType::RGB(8) => data,
        ColorType::RGBA(8) => data
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect(),
        ColorType::Gray(8) => data.iter().flat_map(|&v| [v; 3]).collect(),
        // The JPEG codec hands back its own YCbCr (JFIF, full range) with the chroma upsampled.
        ColorType::YCbCr(8) if compression == CompressionMethod::ModernJPEG => {
            data.chunks_exact(3).flat_map(jfif_to_rgb).collect()
        }
        other => {
            return Err(unsupported(format!(
                "{other:?} pixels with {compression:?} compression (RGB, RGBA, grey, or JPEG's YCbCr, 8-bit, are)"
            )));
        }
    };
    RgbImage::from_raw(width, height, rgb).ok_or_else(|| {
        ReadError::Format(path.to_owned(), "fewer pixels than the image size".into())
    })
}

/// JFIF's YCbCr → RGB (ITU-R BT.601, full range), as libjpeg converts.
fn jfif_to_rgb(p: &[u8]) -> [u8; 3] {
    let (y, cb, cr) = (
        f32::from(p[0]),
        f32::from(p[1]) - 128.0,
        f32::from(p[2]) - 128.0,
    );
    [
        y + 1.402 * cr,
        y - 0.344_136 * cb - 0.714_136 * cr,
        y + 1.772 * cb,
    ]
    .map(|v| v.round().clamp(0.0, 255.0) as u8)
}

fn from_sidecar(path: &Path, width: u32, height: u32) -> Result<Georef, ReadError> {
    let meta =
        RasterMeta::read(path).map_err(|e| ReadError::Format(path.to_owned(), e.to_string()))?;
    if [meta.width, meta.height] != [width, height] {
        return Err(ReadError::Format(
            path.to_owned(),
            format!(
                "sidecar says {}×{} pixels, the image has {width}×{height}",
                meta.width, meta.height
            ),
        ));
    }
    Ok(Georef {
        crs: Crs::LocalEnu(meta.origin),
        west: meta.west_m,
        north: meta.north_m,
        scale: [meta.resolution_m; 2],
        width,
        height,
    })
}

/// GeoKey ids (GeoTIFF 1.1 §7) and the values this reader understands.
mod key {
    pub const MODEL_TYPE: u16 = 1024;
    pub const RASTER_TYPE: u16 = 1025;
    pub const GEOGRAPHIC_TYPE: u16 = 2048;
    pub const PROJECTED_TYPE: u16 = 3072;
    pub const MODEL_PROJECTED: u16 = 1;
    pub const MODEL_GEOGRAPHIC: u16 = 2;
    pub const PIXEL_IS_POINT: u16 = 2;
    pub const USER_DEFINED: u16 = 32767;
}

fn from_geokeys(path: &Path, dec: &mut Tiff, width: u32, height: u32) -> Result<Georef, ReadError> {
    let unsupported = |what: String| ReadError::Unsupported(path.to_owned(), what);
    let keys = dec.get_tag_u16_vec(Tag::GeoKeyDirectoryTag).map_err(|_| {
        unsupported("no GeoKeyDirectory tag and no sidecar: not georeferenced".into())
    })?;
    // Header (version, revision, minor, count), then (id, location, count, value); location 0 holds the
    // value itself, which is where every key read here lives.
    let short = |id: u16| {
        keys.chunks_exact(4)
            .skip(1)
            .find(|k| k[0] == id && k[1] == 0)
            .map(|k| k[3])
    };
    let crs = match short(key::MODEL_TYPE) {
        Some(key::MODEL_PROJECTED) => match short(key::PROJECTED_TYPE) {
            Some(3857) => Crs::WebMercator,
            Some(key::USER_DEFINED) => {
                return Err(unsupported(format!(
                    "a user-defined projected CRS needs the simulator's sidecar {}",
                    RasterMeta::sidecar_path(path).display()
                )));
            }
            other => {
                return Err(unsupported(format!(
                    "projected CRS {} (EPSG:3857 and EPSG:4326 are)",
                    epsg(other)
                )));
            }
        },
        Some(key::MODEL_GEOGRAPHIC) => match short(key::GEOGRAPHIC_TYPE) {
            Some(4326) => Crs::Geographic,
            other => {
                return Err(unsupported(format!(
                    "geographic CRS {} (EPSG:4326 and EPSG:3857 are)",
                    epsg(other)
                )));
            }
        },
        other => {
            return Err(unsupported(format!(
                "GTModelTypeGeoKey {other:?} (1 projected or 2 geographic are)"
            )));
        }
    };
    let scale = dec.get_tag_f64_vec(Tag::ModelPixelScaleTag).ok();
    let tie = dec.get_tag_f64_vec(Tag::ModelTiepointTag).ok();
    let (scale, tie) = match (scale, tie) {
        (Some(s), Some(t)) if s.len() >= 2 && t.len() == 6 && s[0] > 0.0 && s[1] > 0.0 => (s, t),
        (_, Some(t)) if t.len() > 6 => {
            return Err(unsupported(format!(
                "{} tiepoints (a raster warped by control points; one tiepoint and a pixel scale are)",
                t.len() / 6
            )));
        }
        (s, t) => {
            let transform = dec.find_tag(Tag::ModelTransformationTag).ok().flatten();
            return Err(unsupported(format!(
                "ModelPixelScale {s:?} and ModelTiepoint {t:?}{} (one tiepoint and a positive pixel scale are)",
                if transform.is_some() {
                    " with a ModelTransformation"
                } else {
                    ""
                }
            )));
        }
    };
    // A PixelIsPoint tiepoint names the centre of its pixel, not the pixel's corner.
    let shift = if short(key::RASTER_TYPE) == Some(key::PIXEL_IS_POINT) {
        0.5
    } else {
        0.0
    };
    Ok(Georef {
        crs,
        west: tie[3] - (tie[0] + shift) * scale[0],
        north: tie[4] + (tie[1] + shift) * scale[1],
        scale: [scale[0], scale[1]],
        width,
        height,
    })
}

fn epsg(code: Option<u16>) -> String {
    code.map_or_else(|| "not given".into(), |c| format!("EPSG:{c}"))
}
