//! A spinning multi-beam LiDAR like a Velodyne VLP-32C, cast through the same [`Scene`] as the camera.

use crate::pose::Pose;
use crate::scene::{HitKind, Scene, TreePart, material};
use farsight_msgs::sensor_msgs::msg::{PointCloud2, PointField};
use farsight_msgs::std_msgs::msg::Header;
use farsight_world::Material;
use nalgebra::{Isometry3, Point3, Vector3};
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
        let (n, rings) = (cfg.columns, cfg.elevations.len());
        let pose = vehicle.isometry() * self.mount.isometry();
        let origin = Point3::from(pose.translation.vector);
        let beams: Vec<(f64, f64)> = cfg.elevations.iter().map(|e| (e.cos(), e.sin())).collect();
        let azimuths: Vec<(f64, f64)> = (0..n)
            .map(|col| (std::f64::consts::TAU * col as f64 / n as f64).sin_cos())
            .collect();
        let local = |col: usize, ring: usize| {
            let ((sa, ca), (ce, se)) = (azimuths[col], beams[ring]);
            Vector3::new(ce * ca, ce * sa, se)
        };
        let rotation = pose.rotation.to_rotation_matrix();
        let dirs: Vec<Vector3<f64>> = (0..n * rings)
            .map(|i| rotation * local(i / rings, i % rings))
            .collect();
        // Trees first: each trunk and crown is tested against the beams in its box's angular bounds.
        let spans = spans(scene, &pose, cfg);
        let mut trees: Vec<Option<(f64, TreePart)>> = vec![None; n * rings];
        trees
            .par_chunks_mut(CHUNK_COLUMNS * rings.max(1))
            .enumerate()
            .for_each(|(k, out)| {
                let c0 = (k * CHUNK_COLUMNS) as i64;
                let c1 = c0 + (out.len() / rings) as i64;
                for s in &spans {
                    // The span's columns may run past either end of the revolution.
                    for shift in [-(n as i64), 0, n as i64] {
                        for c in s.columns[0].max(c0 + shift)..=s.columns[1].min(c1 - 1 + shift) {
                            let col = (c - shift) as usize;
                            for &ring in &s.rings {
                                let i = col * rings + ring;
                                let tree = &mut out[i - c0 as usize * rings];
                                let bound = tree.map_or(cfg.max_range, |(t, _)| t);
                                // Spans come nearest first: a part farther than this beam's tree is hidden.
                                if bound < s.near {
                                    continue;
                                }
                                if let Some(t) = scene.part_hit(s.part, &origin, &dirs[i], bound) {
                                    *tree = Some((t, s.part));
                                }
                            }
                        }
                    }
                }
            });
        // Columns in parallel; collecting in order keeps the scan the same on any number of threads.
        let column = |col: usize| {
            let mut points = Vec::with_capacity(rings);
            // Beam by beam up the column, each starting its ground walk where the one below it was known to
            // clear the ground (see `Scene::clears_ground_like`).
            let mut below: Option<(Vector3<f64>, f64)> = None;
            for ring in 0..rings {
                let i = col * rings + ring;
                let dir = dirs[i];
                let clear = below
                    .filter(|(d, _)| scene.clears_ground_like(d, &dir))
                    .map_or(0.0, |(_, t)| t);
                let (hit, clear) =
                    scene.cast_past_trees(&origin, &dir, cfg.max_range, clear, trees[i]);
                below = Some((dir, clear));
                let Some(hit) = hit else {
                    continue;
                };
                if hit.range < cfg.min_range {
                    continue;
                }
                let material = (hit.kind == HitKind::Ground)
                    .then(|| material(scene.world(), hit.point.x, hit.point.y))
                    .flatten();
                let cos = hit.normal.dot(&dir).abs() as f32;
                let p = local(col, ring) * hit.range;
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

/// Columns per unit of parallel work in the tree pass.
const CHUNK_COLUMNS: usize = 64;

/// The beams (columns `columns[0]..=columns[1]`, which may run past either end of the revolution, and rings
/// `rings`) that may meet a tree part.
struct Span {
    part: TreePart,
    /// The distance from the LiDAR to the part's bounding box [m].
    near: f64,
    columns: [i64; 2],
    rings: Vec<usize>,
}

/// Each tree part within range with the beams in its bounding box's azimuth and elevation bounds, which
/// come from the disc round the box's corners seen from above, in the LiDAR's frame; nearest first.
fn spans(scene: &Scene, pose: &Isometry3<f64>, cfg: &LidarConfig) -> Vec<Span> {
    let o = pose.translation.vector;
    let n = cfg.columns as f64;
    let per_rad = n / std::f64::consts::TAU;
    let mut out: Vec<Span> = scene
        .tree_parts()
        .filter_map(|(part, [lo, hi])| {
            let gap2: f64 = (0..3)
                .map(|i| (lo[i] - o[i]).max(o[i] - hi[i]).max(0.0).powi(2))
                .sum();
            if gap2 > cfg.max_range * cfg.max_range {
                return None;
            }
            let corners: [Point3<f64>; 8] = std::array::from_fn(|i| {
                let pick = |b: usize, a: usize| if i & b == 0 { lo[a] } else { hi[a] };
                pose.inverse_transform_point(&Point3::new(pick(1, 0), pick(2, 1), pick(4, 2)))
            });
            let c = corners.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / 8.0;
            let r = corners
                .iter()
                .map(|p| (p.x - c.x).hypot(p.y - c.y))
                .fold(0.0, f64::max);
            let (z0, z1) = corners
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.z), b.max(p.z))
                });
            let rho = c.x.hypot(c.y);
            let (near, far) = ((rho - r).max(0.0), rho + r);
            // A pinch of margin for rounding.
            let eps = 1e-9;
            let e0 = z0.atan2(if z0 < 0.0 { near } else { far }) - eps;
            let e1 = z1.atan2(if z1 > 0.0 { near } else { far }) + eps;
            let rings: Vec<usize> = (0..cfg.elevations.len())
                .filter(|&k| (e0..=e1).contains(&cfg.elevations[k]))
                .collect();
            if rings.is_empty() {
                return None;
            }
            let all = [0, cfg.columns as i64 - 1];
            let columns = if rho > r {
                let (az, half) = (c.y.atan2(c.x), (r / rho).asin());
                let a = ((az - half) * per_rad).floor() as i64 - 1;
                let b = ((az + half) * per_rad).ceil() as i64 + 1;
                if b - a + 1 >= cfg.columns as i64 {
                    all
                } else {
                    [a, b]
                }
            } else {
                all
            };
            Some(Span {
                part,
                near: gap2.sqrt(),
                columns,
                rings,
            })
        })
        .collect();
    // Stable, so that ties keep tree order.
    out.sort_by(|a, b| a.near.total_cmp(&b.near));
    out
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
