//! Camera messages as 8-bit pixels, borrowed where the message allows it (rgb8/bgr8/mono8 with packed rows).

use std::borrow::Cow;

use farsight_msgs::sensor_msgs::msg::{CompressedImage, Image};

/// Channel order of a frame's pixels. Resizing is per channel, so a BGR frame is resized as it is and its
/// channels swapped only when the (much smaller) tensor is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pixels {
    Rgb,
    Bgr,
    Mono,
}

impl Pixels {
    pub fn channels(self) -> usize {
        match self {
            Pixels::Rgb | Pixels::Bgr => 3,
            Pixels::Mono => 1,
        }
    }
}

/// A decoded camera image: `height` rows of `width · channels` bytes, no padding.
#[derive(Debug, Clone)]
pub struct Frame<'a> {
    pub width: u32,
    pub height: u32,
    pub pixels: Pixels,
    pub data: Cow<'a, [u8]>,
}

#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error(
        "image encoding `{0}` is not supported (rgb8, bgr8, mono8; compressed: jpeg, png): frame dropped"
    )]
    Encoding(String),
    #[error("image {width}×{height} with step {step} needs {needed} bytes but carries {got}")]
    Size {
        width: u32,
        height: u32,
        step: u32,
        needed: usize,
        got: usize,
    },
    #[error("compressed image ({format}) does not decode: {error}")]
    Decode { format: String, error: String },
}

/// The largest compressed camera image decoded: 8192 px a side, 256 MiB of decoder memory (a 1920×1200
/// camera needs 7 MB).
pub const MAX_COMPRESSED_SIDE_PX: u32 = 8192;
pub const MAX_COMPRESSED_ALLOC_BYTES: u64 = 256 << 20;

impl<'a> Frame<'a> {
    /// The pixels of a raw image; rows are repacked only when `step` pads them.
    pub fn from_image(image: &'a Image) -> Result<Self, FrameError> {
        let pixels = match image.encoding.as_str() {
            "rgb8" => Pixels::Rgb,
            "bgr8" => Pixels::Bgr,
            "mono8" => Pixels::Mono,
            other => return Err(FrameError::Encoding(other.to_owned())),
        };
        let row = image.width as usize * pixels.channels();
        let step = image.step as usize;
        let needed = step * image.height.saturating_sub(1) as usize + row;
        if step < row || image.data.len() < needed || image.width == 0 || image.height == 0 {
            return Err(FrameError::Size {
                width: image.width,
                height: image.height,
                step: image.step,
                needed,
                got: image.data.len(),
            });
        }
        let data = if step == row {
            Cow::Borrowed(&image.data[..row * image.height as usize])
        } else {
            Cow::Owned(
                image
                    .data
                    .chunks(step)
                    .take(image.height as usize)
                    .flat_map(|r| &r[..row])
                    .copied()
                    .collect(),
            )
        };
        Ok(Self {
            width: image.width,
            height: image.height,
            pixels,
            data,
        })
    }

    /// The frame as an RGB image (BGR swapped, grey repeated), for files people look at.
    pub fn to_rgb_image(&self) -> image::RgbImage {
        let n = self.pixels.channels();
        image::RgbImage::from_fn(self.width, self.height, |x, y| {
            let i = (y as usize * self.width as usize + x as usize) * n;
            let p = &self.data[i..i + n];
            image::Rgb(match self.pixels {
                Pixels::Rgb => [p[0], p[1], p[2]],
                Pixels::Bgr => [p[2], p[1], p[0]],
                Pixels::Mono => [p[0]; 3],
            })
        })
    }

    /// Decodes a jpeg or png (the `format` field as image_transport writes it, e.g. `rgb8; jpeg compressed
    /// bgr8`, or just `jpeg`); grey images stay one channel, everything else becomes RGB.
    pub fn from_compressed(image: &CompressedImage) -> Result<Frame<'static>, FrameError> {
        let format = image.format.to_ascii_lowercase();
        let kind = if format.contains("jpeg") || format.contains("jpg") {
            image::ImageFormat::Jpeg
        } else if format.contains("png") {
            image::ImageFormat::Png
        } else {
            return Err(FrameError::Encoding(image.format.clone()));
        };
        // A few bytes of header can promise gigapixels: bound the size before anything is allocated.
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_COMPRESSED_SIDE_PX);
        limits.max_image_height = Some(MAX_COMPRESSED_SIDE_PX);
        limits.max_alloc = Some(MAX_COMPRESSED_ALLOC_BYTES);
        let mut reader = image::ImageReader::with_format(std::io::Cursor::new(&image.data), kind);
        reader.limits(limits);
        let decoded = reader.decode().map_err(|e| FrameError::Decode {
            format: image.format.clone(),
            error: e.to_string(),
        })?;
        let (width, height) = (decoded.width(), decoded.height());
        let (pixels, data) = match decoded {
            image::DynamicImage::ImageLuma8(grey) => (Pixels::Mono, grey.into_raw()),
            other => (Pixels::Rgb, other.into_rgb8().into_raw()),
        };
        Ok(Frame {
            width,
            height,
            pixels,
            data: Cow::Owned(data),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(encoding: &str, width: u32, height: u32, step: u32) -> Image {
        Image {
            encoding: encoding.into(),
            width,
            height,
            step,
            data: (0..step * height).map(|i| i as u8).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn packed_rows_are_borrowed_padded_rows_repacked() {
        let packed = image("rgb8", 4, 2, 12);
        let frame = Frame::from_image(&packed).unwrap();
        assert!(matches!(frame.data, Cow::Borrowed(_)));
        let padded = image("mono8", 3, 2, 5);
        let frame = Frame::from_image(&padded).unwrap();
        assert_eq!(&*frame.data, &[0, 1, 2, 5, 6, 7]);
    }

    #[test]
    fn unsupported_encodings_and_short_data_are_named() {
        let err = Frame::from_image(&image("16UC1", 4, 2, 8)).unwrap_err();
        assert!(err.to_string().contains("`16UC1`"), "{err}");
        let mut short = image("bgr8", 4, 2, 12);
        short.data.truncate(20);
        assert!(matches!(
            Frame::from_image(&short),
            Err(FrameError::Size { needed: 24, .. })
        ));
        let tiff = CompressedImage {
            format: "tiff".into(),
            ..Default::default()
        };
        assert!(matches!(
            Frame::from_compressed(&tiff),
            Err(FrameError::Encoding(f)) if f == "tiff"
        ));
    }

    /// A 9000 px wide PNG is a few hundred bytes, and it is refused before it is decoded.
    #[test]
    fn an_oversized_compressed_image_is_refused() {
        let wide = image::GrayImage::new(MAX_COMPRESSED_SIDE_PX + 808, 1);
        let mut bytes = std::io::Cursor::new(Vec::new());
        wide.write_to(&mut bytes, image::ImageFormat::Png).unwrap();
        let msg = CompressedImage {
            format: "png".into(),
            data: bytes.into_inner(),
            ..Default::default()
        };
        match Frame::from_compressed(&msg) {
            Err(FrameError::Decode { format, error }) => {
                assert_eq!(format, "png");
                assert!(error.to_lowercase().contains("limit"), "{error}");
            }
            other => panic!("{:?}", other.map(|f| (f.width, f.height))),
        }
    }

    #[test]
    fn png_and_jpeg_decode() {
        let rgb =
            image::RgbImage::from_fn(8, 6, |x, y| image::Rgb([x as u8 * 30, y as u8 * 40, 7]));
        for (kind, format) in [
            (image::ImageFormat::Png, "png"),
            (image::ImageFormat::Jpeg, "rgb8; jpeg compressed bgr8"),
        ] {
            let mut bytes = std::io::Cursor::new(Vec::new());
            rgb.write_to(&mut bytes, kind).unwrap();
            let msg = CompressedImage {
                format: format.into(),
                data: bytes.into_inner(),
                ..Default::default()
            };
            let frame = Frame::from_compressed(&msg).unwrap();
            assert_eq!(
                (frame.width, frame.height, frame.pixels),
                (8, 6, Pixels::Rgb)
            );
            let err = frame
                .data
                .iter()
                .zip(rgb.as_raw())
                .map(|(a, b)| a.abs_diff(*b))
                .max()
                .unwrap();
            assert!(err <= 12, "{format}: {err}");
        }
    }
}
