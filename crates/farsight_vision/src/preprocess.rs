//! Frames into the model's NCHW f32 input: crop or pad, bilinear resize, normalisation.
//!
//! The resize is fast_image_resize's `Convolution(Bilinear)`: a triangle filter whose support widens with
//! the reduction factor (antialiased), computed separably with 8-bit rounding between the passes. That is
//! exactly how PIL's `Image.resize(size, Image.BILINEAR, box=...)` works, so the two agree within one grey
//! level (checked against PIL in the tests); `Interpolation(Bilinear)` would be OpenCV's `INTER_LINEAR`,
//! which samples only the 2×2 nearest pixels and aliases when shrinking 1920 px to 448.

use fast_image_resize::{
    FilterType, PixelType, ResizeAlg, ResizeOptions, Resizer,
    images::{Image as FirImage, ImageRef},
};

use crate::{Fit, Frame, Pixels, Placement};

/// Per-channel normalisation `(x/255 − mean)/std` (ImageNet's for DINOv2), or `None` for models that
/// take [0, 1] and normalise inside (C-RADIO).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalize {
    pub mean: [f32; 3],
    pub std: [f32; 3],
}

impl Normalize {
    pub const IMAGENET: Self = Self {
        mean: [0.485, 0.456, 0.406],
        std: [0.229, 0.224, 0.225],
    };

    /// The model input value of each 8-bit level, per channel (`None`: x/255).
    pub fn table(normalize: Option<Self>) -> [[f32; 256]; 3] {
        let n = normalize.unwrap_or(Self {
            mean: [0.0; 3],
            std: [1.0; 3],
        });
        std::array::from_fn(|c| {
            std::array::from_fn(|level| (level as f32 / 255.0 - n.mean[c]) / n.std[c])
        })
    }
}

/// Reusable resize buffers and lookup tables for one input size.
pub struct Preprocessor {
    input: [u32; 2],
    fit: Fit,
    /// Value of each 8-bit level, per channel, after normalisation.
    lut: [[f32; 256]; 3],
    resizer: Resizer,
    resized: Vec<u8>,
}

impl Preprocessor {
    pub fn new(input: [u32; 2], fit: Fit, normalize: Option<Normalize>) -> Self {
        Self {
            input,
            fit,
            lut: Normalize::table(normalize),
            resizer: Resizer::new(),
            resized: Vec::new(),
        }
    }

    pub fn input(&self) -> [u32; 2] {
        self.input
    }

    /// Resizes `frame` into `tensor` (1×3×H×W, RGB; grey replicated; padding zero) and says where it went.
    pub fn run(&mut self, frame: &Frame, tensor: &mut Vec<f32>) -> Placement {
        let placement = Placement::new([frame.width, frame.height], self.input, self.fit);
        let channels = frame.pixels.channels();
        let pixel_type = if channels == 3 {
            PixelType::U8x3
        } else {
            PixelType::U8
        };
        let [rw, rh] = placement.resized;
        self.resized.resize(rw as usize * rh as usize * channels, 0);
        let src = ImageRef::new(frame.width, frame.height, &frame.data, pixel_type)
            .expect("Frame holds width·height·channels bytes");
        let mut dst = FirImage::from_slice_u8(rw, rh, &mut self.resized, pixel_type)
            .expect("buffer sized above");
        let [left, top, w, h] = placement.source;
        let options = ResizeOptions::new()
            .resize_alg(ResizeAlg::Convolution(FilterType::Bilinear))
            .crop(left, top, w, h);
        self.resizer
            .resize(&src, &mut dst, &options)
            .expect("same pixel type, crop inside the image");

        let [iw, ih] = self.input.map(|v| v as usize);
        let plane = iw * ih;
        tensor.clear();
        tensor.resize(3 * plane, 0.0);
        // Source channel feeding each tensor channel (R, G, B).
        let order = match frame.pixels {
            Pixels::Rgb => [0, 1, 2],
            Pixels::Bgr => [2, 1, 0],
            Pixels::Mono => [0, 0, 0],
        };
        let [ox, oy] = placement.offset.map(|v| v as usize);
        let rw = rw as usize;
        for (y, row) in self.resized.chunks_exact(rw * channels).enumerate() {
            let start = (oy + y) * iw + ox;
            for (c, &from) in order.iter().enumerate() {
                let lut = &self.lut[c];
                let out = &mut tensor[c * plane + start..c * plane + start + rw];
                for (o, px) in out.iter_mut().zip(row.chunks_exact(channels)) {
                    *o = lut[px[from] as usize];
                }
            }
        }
        placement
    }
}

#[cfg(test)]
mod tests {
    use std::borrow::Cow;

    use super::*;

    fn frame(
        width: u32,
        height: u32,
        pixels: Pixels,
        f: impl Fn(u32, u32, usize) -> u8,
    ) -> Frame<'static> {
        let ch = pixels.channels();
        let data = (0..height)
            .flat_map(|y| (0..width).flat_map(move |x| (0..ch).map(move |c| (x, y, c))))
            .map(|(x, y, c)| f(x, y, c))
            .collect();
        Frame {
            width,
            height,
            pixels,
            data: Cow::Owned(data),
        }
    }

    #[test]
    fn bgr_is_swapped_grey_replicated_and_padding_is_zero() {
        let bgr = frame(64, 32, Pixels::Bgr, |_, _, c| [10, 20, 30][c]);
        let mut p = Preprocessor::new([28, 28], Fit::Pad, None);
        let mut t = Vec::new();
        let placement = p.run(&bgr, &mut t);
        assert_eq!((placement.resized, placement.offset), ([28, 14], [0, 7]));
        let at = |t: &[f32], c: usize, y: usize, x: usize| t[c * 784 + y * 28 + x];
        assert_eq!(
            [at(&t, 0, 14, 3), at(&t, 1, 14, 3), at(&t, 2, 14, 3)],
            [30.0 / 255.0, 20.0 / 255.0, 10.0 / 255.0]
        );
        assert_eq!(at(&t, 0, 2, 3), 0.0, "padding");
        let grey = frame(64, 32, Pixels::Mono, |_, _, _| 255);
        let mut p = Preprocessor::new([14, 14], Fit::Crop, Some(Normalize::IMAGENET));
        p.run(&grey, &mut t);
        for c in 0..3 {
            let want = (1.0 - Normalize::IMAGENET.mean[c]) / Normalize::IMAGENET.std[c];
            assert!((t[c * 196 + 50] - want).abs() < 1e-6);
        }
    }

    /// The CameraInfo convention against the resampler itself: a smooth blob drawn at the projection of a
    /// 3D point is found, after crop or pad and resize, where the rescaled K projects the point.
    #[test]
    fn a_projected_blob_lands_where_the_rescaled_k_says() {
        use farsight_msgs::sensor_msgs::msg::CameraInfo;
        let (fx, fy, cx, cy) = (1487.752825, 1471.063437, 625.011716, 376.483801);
        let info = CameraInfo {
            width: 1280,
            height: 720,
            k: [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            ..Default::default()
        };
        let point = [0.7, -0.25, 6.0];
        let project = |k: &[f64; 9]| {
            [
                k[0] * point[0] / point[2] + k[2],
                k[4] * point[1] / point[2] + k[5],
            ]
        };
        let [u, v] = project(&info.k);
        let sigma = 9.0;
        let blob = frame(1280, 720, Pixels::Mono, |x, y, _| {
            let r2 = (f64::from(x) - u).powi(2) + (f64::from(y) - v).powi(2);
            (250.0 * (-r2 / (2.0 * sigma * sigma)).exp()).round() as u8
        });
        for (input, fit) in [
            ([448, 448], Fit::Crop),
            ([448, 448], Fit::Pad),
            ([224, 126], Fit::Crop),
        ] {
            let mut p = Preprocessor::new(input, fit, None);
            let mut t = Vec::new();
            let placement = p.run(&blob, &mut t);
            let [eu, ev] = project(&placement.camera_info(&info).k);
            let (iw, ih) = (input[0] as usize, input[1] as usize);
            let (mut sum, mut su, mut sv) = (0.0, 0.0, 0.0);
            for y in 0..ih {
                for x in 0..iw {
                    let w = f64::from(t[y * iw + x]);
                    sum += w;
                    su += w * x as f64;
                    sv += w * y as f64;
                }
            }
            let (gu, gv) = (su / sum, sv / sum);
            assert!(
                (gu - eu).abs() < 0.05 && (gv - ev).abs() < 0.05,
                "{fit:?} {input:?}: blob at ({gu:.3}, {gv:.3}), K says ({eu:.3}, {ev:.3})"
            );
        }
    }
}
