//! A spinning multi-beam LiDAR like a Velodyne VLP-32C, cast through the same [`Scene`] as the camera.

use crate::pose::Pose;
use crate::scene::{HitKind, Scene};
use farsight_msgs::sensor_msgs::msg::{PointCloud2, PointField};
use farsight_msgs::std_msgs::msg::Header;
use farsight_world::Material;
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

/// Beam layout and range limits.
#[derive(Debug, Clone, PartialEq)]
pub struct LidarConfig {
    /// Beam elevations [rad], ring 0 first (Velodyne numbers rings from the lowest beam up).
    pub elevations: Vec<f64>,
    /// Azimuth columns per revolution (one scan).
    pub columns: usize,
    pub min_range: f64,
    pub max_range: f64,
}

impl LidarConfig {
    /// What the issue asks for: 32 beams spread evenly over ±15° (a VLP-16's span at a VLP-32C's beam count;
    /// the real VLP-32C bunches its beams non-uniformly over −25°..+15°), 0.2° columns (600 rpm, a 10 Hz scan),
    /// 1–100 m.
    pub fn vlp32c() -> Self {
        Self {
            elevations: (0..32)
                .map(|i| (-15.0 + 30.0 * i as f64 / 31.0).to_radians())
                .collect(),
            columns: 1800,
            min_range: 1.0,
            max_range: 100.0,
        }
    }
}

/// One return, in the LiDAR frame (x forward, y left, z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarPoint {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    /// 0–255 like the Velodyne driver's: the surface's reflectivity times the cosine of incidence.
    pub intensity: f32,
    pub ring: u16,
    /// What the beam hit (ground truth; not in the PointCloud2).
    pub kind: HitKind,
}

/// A LiDAR on the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Lidar {
    pub config: LidarConfig,
    /// `base_link → lidar`.
    pub mount: Pose,
}

impl Default for Lidar {
    /// A VLP-32C level on the Viking's roof.
    fn default() -> Self {
        Self {
            config: LidarConfig::vlp32c(),
            mount: Pose::new(1.0, 0.0, 1.95, 0.0, 0.0, 0.0),
        }
    }
}

/// How much of the laser a surface sends back.
fn reflectivity(kind: HitKind, material: Option<Material>) -> f32 {
    match (kind, material) {
        (HitKind::Trunk, _) => 0.45,
        (HitKind::Crown, _) => 0.25,
        (_, Some(Material::Trail)) => 0.40,
        (_, Some(Material::ShortGrass)) => 0.30,
        (_, Some(Material::TallGrass)) => 0.28,
        (_, Some(Material::Brush)) => 0.22,
        (_, Some(Material::ForestFloor)) => 0.20,
        (_, Some(Material::Water)) => 0.02,
        (_, Some(Material::Mud)) => 0.10,
        (_, Some(Material::Rock)) => 0.55,
        (_, None) => 0.3,
    }
}

impl Lidar {
    /// One full revolution from the vehicle pose `vehicle`, column by column (azimuth from the LiDAR's x
    /// axis, counter-clockwise), each column ring 0 up; beams that return nothing are left out. The scan is
    /// taken at one instant (no motion skew).
    pub fn scan(&self, scene: &Scene, vehicle: &Pose) -> Vec<LidarPoint> {
        let cfg = &self.config;
        let pose = vehicle.isometry() * self.mount.isometry();
        let origin = Point3::from(pose.translation.vector);
        let beams: Vec<(f64, f64)> = cfg.elevations.iter().map(|e| (e.cos(), e.sin())).collect();
        // Columns in parallel; collecting in order keeps the scan the same on any number of threads.
        let column = |col: usize| {
            let mut points = Vec::with_capacity(beams.len());
            let az = std::f64::consts::TAU * col as f64 / cfg.columns as f64;
            let (sa, ca) = az.sin_cos();
            // Beam by beam up the column, each starting its ground walk where the one below it was known to
            // clear the ground (see `Scene::clears_ground_like`).
            let mut below: Option<(Vector3<f64>, f64)> = None;
            for (ring, &(ce, se)) in beams.iter().enumerate() {
                let local = Vector3::new(ce * ca, ce * sa, se);
                let dir = pose.rotation * local;
                let clear = below
                    .filter(|(d, _)| scene.clears_ground_like(d, &dir))
                    .map_or(0.0, |(_, t)| t);
                let (hit, clear) = scene.cast_clear(&origin, &dir, cfg.max_range, clear);
                below = Some((dir, clear));
                let Some(hit) = hit else {
                    continue;
                };
                if hit.range < cfg.min_range {
                    continue;
                }
                let material = (hit.kind == HitKind::Ground)
                    .then(|| scene.world().material_at(hit.point.x, hit.point.y))
                    .flatten();
                let cos = hit.normal.dot(&dir).abs() as f32;
                let p = local * hit.range;
                points.push(LidarPoint {
                    x: p.x as f32,
                    y: p.y as f32,
                    z: p.z as f32,
                    intensity: 255.0 * reflectivity(hit.kind, material) * (0.2 + 0.8 * cos),
                    ring: ring as u16,
                    kind: hit.kind,
                });
            }
            points
        };
        (0..cfg.columns)
            .into_par_iter()
            .flat_map_iter(column)
            .collect()
    }
}

/// Bytes per point in [`point_cloud2`]: x, y, z, intensity as float32, ring as uint16, packed.
pub const POINT_STEP: u32 = 18;

/// The scan as an unorganised sensor_msgs/PointCloud2 (height 1), little-endian, fields x, y, z, intensity
/// (float32) and ring (uint16) as the Velodyne driver names them. `header.frame_id` should name the LiDAR frame.
pub fn point_cloud2(points: &[LidarPoint], header: Header) -> PointCloud2 {
    let field = |name: &str, offset: u32, datatype: u8| PointField {
        name: name.to_string(),
        offset,
        datatype,
        count: 1,
    };
    let mut data = Vec::with_capacity(points.len() * POINT_STEP as usize);
    for p in points {
        for v in [p.x, p.y, p.z, p.intensity] {
            data.extend_from_slice(&v.to_le_bytes());
        }
        data.extend_from_slice(&p.ring.to_le_bytes());
    }
    PointCloud2 {
        header,
        height: 1,
        width: points.len() as u32,
        fields: vec![
            field("x", 0, PointField::FLOAT32),
            field("y", 4, PointField::FLOAT32),
            field("z", 8, PointField::FLOAT32),
            field("intensity", 12, PointField::FLOAT32),
            field("ring", 16, PointField::UINT16),
        ],
        is_bigendian: false,
        point_step: POINT_STEP,
        row_step: POINT_STEP * points.len() as u32,
        data,
        is_dense: true,
    }
}
