//! Checks and decodes the node's inputs; every problem is an [`InputError`] naming what is wrong.

use farsight_heading::{Intrinsics, ProjectionError};
use farsight_msgs::{
    FeatureMap, FeatureMapError, builtin_interfaces::msg::Time, geometry_msgs::msg::Pose,
    sensor_msgs::msg::PointCloud2, sensor_msgs::msg::PointField,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("{0}")]
    FeatureMap(#[from] FeatureMapError),
    #[error("FeatureMap camera_info: {0}")]
    Camera(#[from] ProjectionError),
    #[error("FeatureMap: {0}")]
    Features(String),
    #[error("PointCloud2: {0}")]
    Cloud(String),
    #[error("Imu: {0}")]
    Imu(String),
    #[error("Odometry: {0}")]
    Odometry(String),
    #[error("no odometry within {gap_s} s of stamp {stamp_s:.3} s")]
    NoPose { stamp_s: f64, gap_s: f64 },
}

pub fn stamp_ns(t: &Time) -> i64 {
    i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec)
}

/// The x, y, z of every finite point. A cloud claiming `is_dense` must have no NaN point; one that does not
/// claim it may (a LiDAR's missing returns), and those points are skipped.
pub fn cloud_points(cloud: &PointCloud2) -> Result<Vec<[f32; 3]>, InputError> {
    let bad = |s: String| Err(InputError::Cloud(s));
    if cloud.is_bigendian {
        return bad("is_bigendian is true; only little-endian clouds are read".into());
    }
    let step = cloud.point_step as usize;
    let mut offsets = [0usize; 3];
    for (slot, name) in offsets.iter_mut().zip(["x", "y", "z"]) {
        let Some(field) = cloud.fields.iter().find(|f| f.name == name) else {
            let names: Vec<&str> = cloud.fields.iter().map(|f| f.name.as_str()).collect();
            return bad(format!(
                "no field `{name}` (fields are {names:?}); x, y, z float32 are needed"
            ));
        };
        if field.datatype != PointField::FLOAT32 || field.count != 1 {
            return bad(format!(
                "field `{name}` has datatype {} and count {}, expected FLOAT32 ({}) and 1",
                field.datatype,
                field.count,
                PointField::FLOAT32
            ));
        }
        if field.offset as usize + 4 > step {
            return bad(format!(
                "field `{name}` at offset {} does not fit in point_step {step}",
                field.offset
            ));
        }
        *slot = field.offset as usize;
    }
    let (width, height) = (cloud.width as usize, cloud.height as usize);
    if (cloud.row_step as usize) < width * step {
        return bad(format!(
            "row_step {} is shorter than width*point_step = {width}*{step}",
            cloud.row_step
        ));
    }
    let expected = cloud.row_step as usize * height;
    if cloud.data.len() != expected {
        return bad(format!(
            "data is {} bytes, expected row_step*height = {}*{height} = {expected}",
            cloud.data.len(),
            cloud.row_step
        ));
    }
    let mut points = Vec::with_capacity(width * height);
    for r in 0..height {
        for c in 0..width {
            let base = r * cloud.row_step as usize + c * step;
            let read = |o: usize| {
                f32::from_le_bytes(
                    cloud.data[base + o..base + o + 4]
                        .try_into()
                        .expect("4 bytes"),
                )
            };
            let p = offsets.map(read);
            if p.iter().all(|v| v.is_finite()) {
                points.push(p);
            } else if cloud.is_dense {
                return bad(format!(
                    "is_dense is true but point {} is {p:?}",
                    r * width + c
                ));
            }
        }
    }
    Ok(points)
}

/// One FeatureMap, checked: unit features per cell (zero where the feature is zero or not finite is
/// refused), the model input's intrinsics and the cell size.
#[derive(Debug, Clone)]
pub struct Frame {
    pub stamp_ns: i64,
    pub camera: Intrinsics,
    pub stride: f64,
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    /// height·width rows of `channels` unit values, cell-major (HWC), for cosine clustering.
    pub unit: Vec<f32>,
    /// Whether each cell has a usable (non-zero) feature.
    pub valid: Vec<bool>,
}

pub fn frame(map: &FeatureMap) -> Result<Frame, InputError> {
    let values = map.values()?;
    let info = &map.camera_info;
    let camera = Intrinsics::from_k(&info.k, info.width, info.height);
    camera.validate()?;
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(InputError::Features(format!(
            "value {i} is {}; features must be finite",
            values[i]
        )));
    }
    let (c, h, w) = (
        map.channels as usize,
        map.height as usize,
        map.width as usize,
    );
    let mut unit = vec![0.0f32; h * w * c];
    let mut valid = vec![false; h * w];
    let mut cell = vec![0.0f32; c];
    for p in 0..h * w {
        for (ch, v) in cell.iter_mut().enumerate() {
            *v = values[ch * h * w + p];
        }
        if let Some(n) = crate::kmeans::normalised(&cell) {
            unit[p * c..(p + 1) * c].copy_from_slice(&n);
            valid[p] = true;
        }
    }
    Ok(Frame {
        stamp_ns: stamp_ns(&map.header.stamp),
        camera,
        stride: f64::from(map.stride),
        width: w,
        height: h,
        channels: c,
        unit,
        valid,
    })
}

impl Frame {
    /// The feature cell (row-major index) a point in the optical frame falls into: pixel (u, v) by the
    /// pinhole model, cell floor((u + ½)/stride) under the pixel-centre convention.
    pub fn cell_of(&self, p: &nalgebra::Point3<f64>) -> Option<usize> {
        if p.z <= 0.0 {
            return None;
        }
        let u = self.camera.fx * p.x / p.z + self.camera.cx;
        let v = self.camera.fy * p.y / p.z + self.camera.cy;
        let col = ((u + 0.5) / self.stride).floor();
        let row = ((v + 0.5) / self.stride).floor();
        let inside =
            (0.0..self.width as f64).contains(&col) && (0.0..self.height as f64).contains(&row);
        inside.then(|| row as usize * self.width + col as usize)
    }
}

/// odom → base_link from an Odometry pose; a non-finite pose or a zero quaternion is refused.
pub fn pose(p: &Pose) -> Result<Isometry3<f64>, InputError> {
    let (t, q) = (&p.position, &p.orientation);
    let values = [t.x, t.y, t.z, q.x, q.y, q.z, q.w];
    if values.iter().any(|v| !v.is_finite()) {
        return Err(InputError::Odometry(format!(
            "pose {values:?} is not finite"
        )));
    }
    let q = Quaternion::new(q.w, q.x, q.y, q.z);
    if q.norm() < 1e-6 {
        return Err(InputError::Odometry(
            "orientation is the zero quaternion".into(),
        ));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::from_quaternion(q),
    ))
}
