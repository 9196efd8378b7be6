//! The heading projection of the paper (section IV-A, eq. 8): every pixel of the affordance heatmap I_A is
//! back-projected through the pinhole intrinsics to a ray in the camera optical frame, rotated into base_link
//! by the camera's mounting, and binned by its heading θ_p = atan2(y, x); bin k's score is the softmax-weighted
//! mean of the probabilities p of its pixels, A_k = Σ e^p·p / Σ e^p.
//!
//! The geometry depends only on the camera, the mount and the bins, so it is computed once into a
//! [`HeadingTable`] of (pixel, bin) pairs, and every frame is one pass over it ([`HeadingTable::fold`]).
//!
//! # Training
//!
//! The same table is the sparse K×N matrix M with M[bin, pixel] = 1 for each pair, so eq. 8 is
//! A = (M·(e^p ⊙ p)) ⊘ (M·e^p), which any autodiff framework expresses as two weighted scatters. With
//! `pixels = table.pixel_indices()` and `bins = table.bin_indices()` exported once (e.g. to `.npy`), PyTorch:
//!
//! ```text
//! p = torch.sigmoid(logits.flatten())                      # N = H'·W' heatmap pixels, row-major
//! w = p.exp()
//! num = torch.zeros(K).index_add_(0, bins, (w * p)[pixels])
//! den = torch.zeros(K).index_add_(0, bins, w[pixels])
//! A = num / den                                            # NaN where den == 0: bins outside the view
//! ```
//!
//! Gradients flow through `p` only; the table is a constant, exactly as here.

use nalgebra::{Rotation3, Vector3};

/// Why a camera cannot be projected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProjectionError {
    #[error("focal length fx = {fx}, fy = {fy}: both must be finite and > 0 pixels")]
    Focal { fx: f64, fy: f64 },
    #[error("principal point cx = {cx}, cy = {cy} is not finite")]
    PrincipalPoint { cx: f64, cy: f64 },
    #[error("image size {width}x{height}: both must be at least 1 pixel")]
    Size { width: u32, height: u32 },
}

/// Pinhole intrinsics of an image; pixel (u, v) has its centre at (u, v), as in ROS `CameraInfo`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub width: u32,
    pub height: u32,
}

impl Intrinsics {
    /// From a `CameraInfo`'s row-major camera matrix K and its image size.
    pub fn from_k(k: &[f64; 9], width: u32, height: u32) -> Self {
        Self {
            fx: k[0],
            fy: k[4],
            cx: k[2],
            cy: k[5],
            width,
            height,
        }
    }

    /// The same camera seen at `width`×`height` (the heatmap's size), for an image resized with half-pixel
    /// alignment (ONNX `half_pixel`, PyTorch `align_corners=False`): f' = f·s, c' = (c + ½)·s − ½.
    pub fn rescaled(&self, width: u32, height: u32) -> Self {
        let sx = f64::from(width) / f64::from(self.width);
        let sy = f64::from(height) / f64::from(self.height);
        Self {
            fx: self.fx * sx,
            fy: self.fy * sy,
            cx: (self.cx + 0.5) * sx - 0.5,
            cy: (self.cy + 0.5) * sy - 0.5,
            width,
            height,
        }
    }

    /// Finite, positive focal lengths, a finite principal point and a non-empty image.
    pub fn validate(&self) -> Result<(), ProjectionError> {
        let positive = |f: f64| f.is_finite() && f > 0.0;
        if !(positive(self.fx) && positive(self.fy)) {
            return Err(ProjectionError::Focal {
                fx: self.fx,
                fy: self.fy,
            });
        }
        if !(self.cx.is_finite() && self.cy.is_finite()) {
            return Err(ProjectionError::PrincipalPoint {
                cx: self.cx,
                cy: self.cy,
            });
        }
        if self.width == 0 || self.height == 0 {
            return Err(ProjectionError::Size {
                width: self.width,
                height: self.height,
            });
        }
        Ok(())
    }
}

/// The orientation of `camera_link` (x forward, y left, z up) in base_link. Its translation does not enter:
/// a heading is the direction of a pixel's ray, the same from wherever on the vehicle it starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// optical (z forward, x right, y down) → base_link.
    optical_to_base: Rotation3<f64>,
}

impl Mount {
    /// From roll, pitch, yaw [rad] as in a ROS static transform (R = Rz(yaw)·Ry(pitch)·Rx(roll)).
    pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Self {
        let link_to_base = Rotation3::from_euler_angles(roll, pitch, yaw);
        // Columns: the optical axes x (right), y (down), z (forward) in camera_link.
        let optical_to_link = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        ));
        Self {
            optical_to_base: link_to_base * optical_to_link,
        }
    }

    /// Heading in base_link of the ray through pixel (u, v); `None` for a ray with no horizontal component.
    pub fn heading(&self, camera: &Intrinsics, u: f64, v: f64) -> Option<f64> {
        let ray = Vector3::new(
            (u - camera.cx) / camera.fx,
            (v - camera.cy) / camera.fy,
            1.0,
        );
        let base = self.optical_to_base * ray;
        (base.x.hypot(base.y) > 1e-12 * base.norm()).then(|| base.y.atan2(base.x))
    }
}

/// K heading bins of equal width covering [min, max) in base_link; bin k's centre is min + (k + ½)·increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingBins {
    pub count: usize,
    pub min: f64,
    pub max: f64,
}

impl HeadingBins {
    pub fn increment(&self) -> f64 {
        (self.max - self.min) / self.count as f64
    }

    /// Centre of bin k (what `HeadingScores.angle_min + k·angle_increment` says).
    pub fn centre(&self, k: usize) -> f64 {
        self.min + (k as f64 + 0.5) * self.increment()
    }

    /// The bin holding heading θ (any angle; taken modulo 2π), or `None` outside [min, max).
    pub fn bin_of(&self, theta: f64) -> Option<usize> {
        let t = (theta - self.min).rem_euclid(std::f64::consts::TAU) / self.increment();
        (t < self.count as f64).then_some(t as usize)
    }
}

/// Which heading bin each heatmap pixel falls into, for one camera, mount and set of bins.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingTable {
    bins: HeadingBins,
    camera: Intrinsics,
    /// Row-major pixel index of each pair, ascending; pixels in no bin are absent.
    pixels: Vec<u32>,
    bins_of_pixels: Vec<u32>,
}

impl HeadingTable {
    /// Projects every pixel of a `camera.width`×`camera.height` heatmap (intrinsics already at that size).
    pub fn new(
        camera: Intrinsics,
        mount: &Mount,
        bins: HeadingBins,
    ) -> Result<Self, ProjectionError> {
        camera.validate()?;
        let mut pixels = Vec::new();
        let mut bins_of_pixels = Vec::new();
        for v in 0..camera.height {
            for u in 0..camera.width {
                let bin = mount
                    .heading(&camera, f64::from(u), f64::from(v))
                    .and_then(|theta| bins.bin_of(theta));
                if let Some(bin) = bin {
                    pixels.push(v * camera.width + u);
                    bins_of_pixels.push(bin as u32);
                }
            }
        }
        Ok(Self {
            bins,
            camera,
            pixels,
            bins_of_pixels,
        })
    }

    /// The heatmap's intrinsics (its size is the heatmap's).
    pub fn camera(&self) -> &Intrinsics {
        &self.camera
    }

    /// The heading bins scores are folded into.
    pub fn bins(&self) -> &HeadingBins {
        &self.bins
    }

    /// Pixel index (row-major, v·width + u) of each (pixel, bin) pair.
    pub fn pixel_indices(&self) -> &[u32] {
        &self.pixels
    }

    /// Bin index of each (pixel, bin) pair, aligned with [`pixel_indices`](Self::pixel_indices).
    pub fn bin_indices(&self) -> &[u32] {
        &self.bins_of_pixels
    }

    /// Which bins some pixel falls into: the headings the camera sees (the label pipeline's field of view).
    pub fn covered_bins(&self) -> Vec<bool> {
        let mut covered = vec![false; self.bins.count];
        for &bin in &self.bins_of_pixels {
            covered[bin as usize] = true;
        }
        covered
    }

    /// Eq. 8 over a heatmap of probabilities p (row-major, width·height values): A_k = Σ e^p·p / Σ e^p over
    /// the pixels of bin k, NaN for a bin no pixel falls into.
    pub fn fold(&self, probabilities: &[f32]) -> Vec<f32> {
        assert_eq!(
            probabilities.len(),
            self.camera.width as usize * self.camera.height as usize,
            "heatmap size differs from the table's"
        );
        let mut num = vec![0.0f64; self.bins.count];
        let mut den = vec![0.0f64; self.bins.count];
        for (&pixel, &bin) in self.pixels.iter().zip(&self.bins_of_pixels) {
            let p = f64::from(probabilities[pixel as usize]);
            let w = p.exp();
            num[bin as usize] += w * p;
            den[bin as usize] += w;
        }
        num.iter()
            .zip(&den)
            .map(|(n, d)| if *d > 0.0 { (n / d) as f32 } else { f32::NAN })
            .collect()
    }
}
