//! The pipeline's products on disk: NumPy `.npy` arrays (what a researcher opens first) with a PNG beside each
//! for people. Every layer is in the satellite image's pixel grid, row 0 north, like the image itself.

use std::path::Path;

use farsight_world::products::cost_colour;
use image::RgbImage;
use ndarray::{Array2, Array3};
use ndarray_npy::{ReadNpyExt, WriteNpyExt};

use crate::PriorError;

/// One value per satellite pixel, row-major, row 0 north.
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    pub width: usize,
    pub height: usize,
    pub data: Vec<f32>,
}

impl Layer {
    pub fn new(width: usize, height: usize, data: Vec<f32>) -> Result<Self, PriorError> {
        if data.len() != width * height {
            return Err(PriorError::Shape(format!(
                "{} values for a {width}×{height} layer",
                data.len()
            )));
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    pub fn at(&self, col: usize, row: usize) -> f32 {
        self.data[row * self.width + col]
    }

    /// Writes `[height, width]` float32.
    pub fn write_npy(&self, path: &Path) -> Result<(), PriorError> {
        let array = Array2::from_shape_vec((self.height, self.width), self.data.clone())
            .map_err(|e| PriorError::Shape(e.to_string()))?;
        let file = create(path)?;
        array
            .write_npy(std::io::BufWriter::new(file))
            .map_err(|e| PriorError::Npy(path.to_owned(), e.to_string()))
    }

    pub fn read_npy(path: &Path) -> Result<Self, PriorError> {
        let file = open(path)?;
        let array = Array2::<f32>::read_npy(std::io::BufReader::new(file))
            .map_err(|e| PriorError::Npy(path.to_owned(), e.to_string()))?;
        let (height, width) = array.dim();
        Self::new(width, height, array.into_iter().collect())
    }

    /// Traversability in [0,1] (0 lethal) as the project's cost colours; NaN grey.
    pub fn traversability_image(&self) -> RgbImage {
        self.image(|t| cost_colour(1.0 - t))
    }

    /// Grey levels from 0 (black) to `max` (white); NaN dark red.
    pub fn grey_image(&self, max: f32) -> RgbImage {
        self.image(|v| {
            if v.is_nan() {
                image::Rgb([90, 0, 0])
            } else {
                let g = (255.0 * (v / max).clamp(0.0, 1.0)) as u8;
                image::Rgb([g, g, g])
            }
        })
    }

    fn image(&self, colour: impl Fn(f32) -> image::Rgb<u8>) -> RgbImage {
        RgbImage::from_fn(self.width as u32, self.height as u32, |c, r| {
            colour(self.at(c as usize, r as usize))
        })
    }
}

/// Per-pixel feature vectors, `[height, width, dim]` float32 on disk.
pub fn write_features(
    path: &Path,
    width: usize,
    height: usize,
    dim: usize,
    data: &[f32],
) -> Result<(), PriorError> {
    let array = Array3::from_shape_vec((height, width, dim), data.to_vec())
        .map_err(|e| PriorError::Shape(e.to_string()))?;
    array
        .write_npy(std::io::BufWriter::new(create(path)?))
        .map_err(|e| PriorError::Npy(path.to_owned(), e.to_string()))
}

/// Reads what [`write_features`] wrote: (width, height, dim, data).
pub fn read_features(path: &Path) -> Result<(usize, usize, usize, Vec<f32>), PriorError> {
    let array = Array3::<f32>::read_npy(std::io::BufReader::new(open(path)?))
        .map_err(|e| PriorError::Npy(path.to_owned(), e.to_string()))?;
    let (h, w, d) = array.dim();
    Ok((w, h, d, array.into_iter().collect()))
}

/// Writes a PNG, naming the file in the error.
pub fn write_png(path: &Path, image: &RgbImage) -> Result<(), PriorError> {
    image
        .save(path)
        .map_err(|e| PriorError::Image(path.to_owned(), e.to_string()))
}

fn create(path: &Path) -> Result<std::fs::File, PriorError> {
    std::fs::File::create(path).map_err(|e| PriorError::Io(path.to_owned(), e))
}

fn open(path: &Path) -> Result<std::fs::File, PriorError> {
    std::fs::File::open(path).map_err(|e| PriorError::Io(path.to_owned(), e))
}
