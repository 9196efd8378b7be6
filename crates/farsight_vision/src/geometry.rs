//! Where the model's input lies in the camera image, and the CameraInfo of what the model saw.
//!
//! Pixel coordinates follow ROS (and OpenCV): the centre of pixel (0, 0) is at (0, 0), so a pixel spans
//! [u − ½, u + ½]. Resizing the source region [left, left + w] onto [0, w'] maps a point u to
//! u' = (u + ½ − left)·w'/w − ½ (+ the pad offset): an affine map A, and the rescaled intrinsics are A·K and
//! A·P. (Scaling cx alone, cx·w'/w, is off by (w'/w − 1)/2 pixels.)

use farsight_msgs::sensor_msgs::msg::{CameraInfo, RegionOfInterest};

/// How an image of another aspect is brought to the model's input size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fit {
    /// The largest centred region of the model's aspect is resized to fill the input (edges are lost).
    Crop,
    /// The whole image is resized to fit inside the input, centred; the rest is zero in the tensor.
    Pad,
}

impl std::str::FromStr for Fit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "crop" => Ok(Fit::Crop),
            "pad" => Ok(Fit::Pad),
            other => Err(format!("`{other}`: crop or pad")),
        }
    }
}

/// The source region that is resized, the size it is resized to and its offset in the model's input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// The source image [width, height].
    pub image: [u32; 2],
    /// Source region [left, top, width, height] in source pixels (fractional for crops).
    pub source: [f64; 4],
    /// Size of the resized region [width, height].
    pub resized: [u32; 2],
    /// Offset of the resized region in the input [x, y] (non-zero only when padding).
    pub offset: [u32; 2],
    /// The model's input [width, height].
    pub input: [u32; 2],
}

impl Placement {
    pub fn new(image: [u32; 2], input: [u32; 2], fit: Fit) -> Self {
        let [w, h] = image.map(f64::from);
        let [iw, ih] = input.map(f64::from);
        match fit {
            Fit::Crop => {
                // The region of the input's aspect: full height when the image is wider, else full width.
                let (cw, ch) = if w * ih > h * iw {
                    (h * iw / ih, h)
                } else {
                    (w, w * ih / iw)
                };
                Self {
                    image,
                    source: [(w - cw) / 2.0, (h - ch) / 2.0, cw, ch],
                    resized: input,
                    offset: [0, 0],
                    input,
                }
            }
            Fit::Pad => {
                let s = (iw / w).min(ih / h);
                let resized = [
                    ((w * s).round() as u32).clamp(1, input[0]),
                    ((h * s).round() as u32).clamp(1, input[1]),
                ];
                Self {
                    image,
                    source: [0.0, 0.0, w, h],
                    resized,
                    offset: [(input[0] - resized[0]) / 2, (input[1] - resized[1]) / 2],
                    input,
                }
            }
        }
    }

    /// The affine map from source to input pixel coordinates, u' = sx·u + tx, v' = sy·v + ty, as
    /// [sx, tx, sy, ty].
    pub fn affine(&self) -> [f64; 4] {
        let [left, top, w, h] = self.source;
        let sx = f64::from(self.resized[0]) / w;
        let sy = f64::from(self.resized[1]) / h;
        [
            sx,
            (0.5 - left) * sx - 0.5 + f64::from(self.offset[0]),
            sy,
            (0.5 - top) * sy - 0.5 + f64::from(self.offset[1]),
        ]
    }

    /// The CameraInfo of the model's input: K and P through the affine map, size set, region of interest
    /// cleared and binning reset; distortion, R and the frame kept. The map is exact for the pinhole part;
    /// distortion coefficients are in normalised coordinates, so they stay valid for the rescaled K.
    pub fn camera_info(&self, info: &CameraInfo) -> CameraInfo {
        let [sx, tx, sy, ty] = self.affine();
        let mut out = info.clone();
        for (row, (s, t)) in [(0, (sx, tx)), (1, (sy, ty))] {
            for c in 0..3 {
                out.k[row * 3 + c] = s * info.k[row * 3 + c] + t * info.k[6 + c];
            }
            for c in 0..4 {
                out.p[row * 4 + c] = s * info.p[row * 4 + c] + t * info.p[8 + c];
            }
        }
        out.width = self.input[0];
        out.height = self.input[1];
        out.binning_x = 0;
        out.binning_y = 0;
        out.roi = RegionOfInterest::default();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn orfd_info() -> CameraInfo {
        let (fx, fy, cx, cy) = (1487.752825, 1471.063437, 625.011716, 376.483801);
        CameraInfo {
            width: 1280,
            height: 720,
            distortion_model: "plumb_bob".into(),
            d: vec![0.1, -0.2, 0.0, 0.0, 0.0],
            k: [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
            ..Default::default()
        }
    }

    fn project(k: &[f64; 9], x: [f64; 3]) -> [f64; 2] {
        [
            (k[0] * x[0] + k[1] * x[1] + k[2] * x[2]) / x[2],
            (k[4] * x[1] + k[5] * x[2]) / x[2],
        ]
    }

    #[test]
    fn crop_and_pad_regions_have_the_inputs_aspect() {
        let crop = Placement::new([1280, 720], [448, 448], Fit::Crop);
        assert_eq!(crop.source, [280.0, 0.0, 720.0, 720.0]);
        let tall = Placement::new([720, 1280], [448, 252], Fit::Crop);
        assert_eq!(tall.source, [0.0, 437.5, 720.0, 405.0]);
        let pad = Placement::new([1280, 720], [448, 448], Fit::Pad);
        assert_eq!((pad.resized, pad.offset), ([448, 252], [0, 98]));
    }

    /// Closed form: a 3D point projected with the original K, carried through the resize (pixel (i, j) of
    /// the input covers source [left + i·w/w', left + (i+1)·w/w']), lands where the rescaled K projects it.
    #[test]
    fn rescaled_k_projects_points_where_the_resize_puts_them() {
        let info = orfd_info();
        for (input, fit) in [
            ([448, 448], Fit::Crop),
            ([448, 252], Fit::Crop),
            ([448, 448], Fit::Pad),
            ([224, 308], Fit::Pad),
        ] {
            let placement = Placement::new([1280, 720], input, fit);
            let out = placement.camera_info(&info);
            let [left, top, w, h] = placement.source;
            for point in [[0.0, 0.0, 5.0], [1.2, -0.4, 7.5], [-2.0, 0.9, 3.0]] {
                let [u, v] = project(&info.k, point);
                // The edge of the source pixel grid at u - 1/2 maps to the edge of the input grid.
                let expected = [
                    (u + 0.5 - left) / w * f64::from(placement.resized[0]) - 0.5
                        + f64::from(placement.offset[0]),
                    (v + 0.5 - top) / h * f64::from(placement.resized[1]) - 0.5
                        + f64::from(placement.offset[1]),
                ];
                let got = project(&out.k, point);
                for a in 0..2 {
                    assert!((got[a] - expected[a]).abs() < 1e-9, "{fit:?} {input:?}");
                }
                let p = &out.p;
                let pu = (p[0] * point[0] + p[1] * point[1] + p[2] * point[2] + p[3]) / point[2];
                assert!((pu - expected[0]).abs() < 1e-9);
            }
            assert_eq!((out.width, out.height), (input[0], input[1]));
            assert_eq!((out.d.clone(), out.r), (info.d.clone(), info.r));
        }
    }
}
