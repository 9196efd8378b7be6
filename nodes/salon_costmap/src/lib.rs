//! salon_costmap's pure core: SALON (Sivaprakasam et al.), a local traversability cost map learned online from
//! the vehicle's own vibration.
//!
//! - LiDAR points are moved into odom by the odometry nearest the scan's stamp, then into the camera by the
//!   odometry nearest the newest FeatureMap's stamp, and each point takes its feature cell's descriptor.
//!   Points above `clearance_height_m` (canopy) are skipped. Per BEV cell the scan's mean descriptor is blended
//!   into the map by an EMA; the cell's LiDAR height span marks it lethal when above `step_threshold_m`.
//! - Descriptors: cosine k-means centres ([`kmeans`]), fitted once from the first `kmeans_samples` features
//!   that LiDAR points land on (the centres are then frozen: the map and the GP buffer hold descriptors relative
//!   to them); each feature becomes its `clusters` residual norms.
//! - The IMU's last `imu_window_s` gives a vibration cost ([`welch`]); while driving faster than
//!   `min_label_speed`, every `label_period_s` it labels the mean descriptor of the cells under the four tyres
//!   and enters the GP buffer ([`gp`]) under the authors' replacement rule.
//! - [`SalonCostmap::update`] refits the exact GP when the buffer changed and re-predicts cells (mean +
//!   risk·std), at most `predict_budget` a call; [`SalonCostmap::costmap`] is the grid as a CostMap.
//!
//! `src/main.rs` is the ROS shell; the core knows no DDS, clock or files.

pub mod gp;
pub mod grid;
pub mod inputs;
pub mod kmeans;
pub mod latest;
pub mod params;
pub mod reorder;
pub mod welch;

use std::collections::VecDeque;

use farsight_msgs::{
    CostMap,
    geometry_msgs::msg::{Point, Pose, Quaternion},
    nav_msgs::msg::{MapMetaData, OccupancyGrid, Odometry},
    sensor_msgs::msg::{Imu, PointCloud2},
    std_msgs::msg::Header,
    time_of_ns,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

pub use gp::{Buffer, Gp, Kernel};
pub use grid::Grid;
pub use inputs::{Frame, InputError};
pub use kmeans::Centres;
pub use params::{MountParams, SalonParams};
use welch::Welch;

/// A mount as an isometry child → base_link.
pub fn mount_isometry(m: &MountParams) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(m.x, m.y, m.z),
        UnitQuaternion::from_euler_angles(m.roll, m.pitch, m.yaw),
    )
}

/// base_link → camera_optical (z forward, x right, y down) for a camera_link mount.
pub fn optical_in_base(m: &MountParams) -> Isometry3<f64> {
    let optical_to_link = UnitQuaternion::from_rotation_matrix(
        &nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        )),
    );
    let mut iso = mount_isometry(m);
    iso.rotation *= optical_to_link;
    iso
}

/// What one scan did, for logs and tests.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ScanReport {
    pub points: usize,
    /// Points that fell into a feature cell of the newest FeatureMap.
    pub with_features: usize,
    /// BEV cells whose descriptor the scan updated.
    pub cells_updated: usize,
}

/// A training sample taken from the IMU (cost and where).
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    pub stamp_ns: i64,
    pub cost: f64,
    pub cluster: usize,
}

pub struct SalonCostmap {
    params: SalonParams,
    lidar_in_base: Isometry3<f64>,
    optical_in_base: Isometry3<f64>,
    /// (stamp, odom → base_link, forward speed).
    poses: VecDeque<(i64, Isometry3<f64>, f64)>,
    frame: Option<Frame>,
    /// Descriptors of the newest frame's cells, once the centres exist (cell-major, `clusters` each).
    frame_descriptors: Option<Vec<f32>>,
    centres: Option<Centres>,
    reservoir: Vec<f32>,
    reservoir_channels: usize,
    grid: Grid,
    imu: VecDeque<(i64, [f64; 3])>,
    welch: Welch,
    last_label_ns: Option<i64>,
    buffer: Buffer,
    gp: Option<Gp>,
    gp_version: u32,
    gp_stale: bool,
    /// Round-robin cursor over the cells for re-prediction under a new GP.
    cursor: usize,
    latest_odom_ns: Option<i64>,
    /// Stamp of the newest LiDAR scan projected into the map.
    latest_scan_ns: Option<i64>,
    last_update_ns: Option<i64>,
}

impl SalonCostmap {
    pub fn new(params: SalonParams) -> Self {
        let p = &params;
        Self {
            lidar_in_base: mount_isometry(&p.lidar_mount),
            optical_in_base: optical_in_base(&p.camera_mount),
            poses: VecDeque::new(),
            frame: None,
            frame_descriptors: None,
            centres: None,
            reservoir: Vec::new(),
            reservoir_channels: 0,
            grid: Grid::new(p.map_cells as usize, p.resolution, p.clusters as usize),
            imu: VecDeque::new(),
            welch: Welch::new(p.welch_nperseg as usize, p.imu_rate_hz),
            last_label_ns: None,
            buffer: Buffer::new(p.buffer_size as usize),
            gp: None,
            gp_version: 0,
            gp_stale: false,
            cursor: 0,
            latest_odom_ns: None,
            latest_scan_ns: None,
            last_update_ns: None,
            params,
        }
    }

    pub fn params(&self) -> &SalonParams {
        &self.params
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The map itself, for tools and benchmarks that seed it with descriptors.
    pub fn grid_mut(&mut self) -> &mut Grid {
        &mut self.grid
    }

    pub fn buffer(&self) -> &Buffer {
        &self.buffer
    }

    pub fn centres(&self) -> Option<&Centres> {
        self.centres.as_ref()
    }

    /// Uses these centres instead of fitting them (a replay or a test that knows its clusters).
    pub fn set_centres(&mut self, centres: Centres) {
        self.frame_descriptors = None;
        self.centres = Some(centres);
    }

    /// Stamp of the newest odometry [ns], the stamp of what the node publishes; `None` before any (a stamp
    /// of 0 is a simulator's first).
    pub fn latest_odom_ns(&self) -> Option<i64> {
        self.latest_odom_ns
    }

    /// How new the map's evidence is: the older of the newest LiDAR scan projected into it and the newest
    /// FeatureMap [ns]; `None` before it has both. A map whose evidence stops (a dead LiDAR or radio_features)
    /// keeps being published around the newest odometry, and this is what tells its readers.
    pub fn evidence_ns(&self) -> Option<i64> {
        Some(self.latest_scan_ns?.min(self.frame.as_ref()?.stamp_ns))
    }

    /// ROS time of the last [`update`](Self::update) that refitted the GP or re-predicted cells.
    pub fn last_update_ns(&self) -> Option<i64> {
        self.last_update_ns
    }

    pub fn on_odometry(&mut self, odom: &Odometry) -> Result<(), InputError> {
        let pose = inputs::pose(&odom.pose.pose)?;
        let speed = odom.twist.twist.linear.x;
        if !speed.is_finite() {
            return Err(InputError::Odometry(format!("twist.linear.x is {speed}")));
        }
        let stamp = inputs::stamp_ns(&odom.header.stamp);
        // Out-of-order stamps would break the nearest-pose search; a jump back in time (a replay) restarts.
        if self.poses.back().is_some_and(|(t, _, _)| *t > stamp) {
            self.poses.clear();
        }
        self.poses.push_back((stamp, pose, speed));
        let keep = (self.params.pose_buffer_s * 1e9) as i64;
        while self.poses.front().is_some_and(|(t, _, _)| stamp - t > keep) {
            self.poses.pop_front();
        }
        self.latest_odom_ns = Some(stamp);
        self.grid.centre_on(pose.translation.x, pose.translation.y);
        Ok(())
    }

    /// The odometry nearest `stamp`, within `max_pose_gap_s`.
    fn pose_at(&self, stamp: i64) -> Result<(Isometry3<f64>, f64), InputError> {
        let gap = (self.params.max_pose_gap_s * 1e9) as i64;
        self.poses
            .iter()
            .min_by_key(|(t, _, _)| (t - stamp).abs())
            .filter(|(t, _, _)| (t - stamp).abs() <= gap)
            .map(|(_, p, s)| (*p, *s))
            .ok_or(InputError::NoPose {
                stamp_s: stamp as f64 * 1e-9,
                gap_s: self.params.max_pose_gap_s,
            })
    }

    /// Keeps a FeatureMap for the scans that follow it.
    pub fn on_features(&mut self, map: &farsight_msgs::FeatureMap) -> Result<(), InputError> {
        let frame = inputs::frame(map)?;
        let expected = self
            .centres
            .as_ref()
            .map(|c| c.channels)
            .or((self.reservoir_channels > 0).then_some(self.reservoir_channels));
        if let Some(expected) = expected.filter(|e| *e != frame.channels) {
            return Err(InputError::Features(format!(
                "{} channels, the cluster centres have {expected}",
                frame.channels
            )));
        }
        self.frame = Some(frame);
        self.frame_descriptors = None;
        Ok(())
    }

    /// Residual descriptors of every cell of the newest frame, computed once per frame.
    fn descriptors(&mut self) -> Option<&[f32]> {
        let (frame, centres) = (self.frame.as_ref()?, self.centres.as_ref()?);
        if self.frame_descriptors.is_none() {
            let k = centres.count();
            let mut out = vec![0.0f32; frame.valid.len() * k];
            for (cell, d) in out.chunks_mut(k).enumerate() {
                if frame.valid[cell] {
                    let c = frame.channels;
                    centres.descriptor(&frame.unit[cell * c..(cell + 1) * c], d);
                }
            }
            self.frame_descriptors = Some(out);
        }
        self.frame_descriptors.as_deref()
    }

    /// Projects one scan: heights into the geometry layer, and the newest frame's descriptors (when it is
    /// recent enough) blended into the cells the points land on.
    pub fn on_points(&mut self, cloud: &PointCloud2) -> Result<ScanReport, InputError> {
        let points = inputs::cloud_points(cloud)?;
        let stamp = inputs::stamp_ns(&cloud.header.stamp);
        let (scan_pose, _) = self.pose_at(stamp)?;
        self.latest_scan_ns = Some(self.latest_scan_ns.map_or(stamp, |t| t.max(stamp)));
        let lidar_in_odom = scan_pose * self.lidar_in_base;
        // The camera at the image's time, if that image is recent and its pose is known.
        let max_age = (self.params.max_feature_age_s * 1e9) as i64;
        let camera = self
            .frame
            .as_ref()
            .filter(|f| (f.stamp_ns - stamp).abs() <= max_age)
            .map(|f| f.stamp_ns)
            .and_then(|t| self.pose_at(t).ok())
            .map(|(p, _)| (p * self.optical_in_base).inverse());
        let mut report = ScanReport {
            points: points.len(),
            ..Default::default()
        };
        // Per BEV cell hit: (cell, feature cell) pairs, then summed per cell.
        let mut hits: Vec<(usize, usize)> = Vec::new();
        for p in &points {
            let in_lidar = Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            let in_base = self.lidar_in_base * in_lidar;
            if in_base.z > self.params.clearance_height_m {
                continue;
            }
            let in_odom = lidar_in_odom * in_lidar;
            let Some(cell) = self.grid.index(in_odom.x, in_odom.y) else {
                continue;
            };
            self.grid.add_height(cell, in_odom.z as f32);
            if let (Some(to_optical), Some(frame)) = (&camera, &self.frame)
                && let Some(fc) = frame.cell_of(&(to_optical * in_odom))
                && frame.valid[fc]
            {
                hits.push((cell, fc));
            }
        }
        report.with_features = hits.len();
        if self.centres.is_none() {
            self.collect_for_clustering(&hits);
        }
        if hits.is_empty() || self.descriptors().is_none() {
            return Ok(report);
        }
        let k = self.params.clusters as usize;
        let descriptors = self.frame_descriptors.take().expect("just computed");
        hits.sort_unstable();
        let alpha = self.params.ema_alpha as f32;
        let mut mean = vec![0.0f32; k];
        let mut start = 0;
        while start < hits.len() {
            let cell = hits[start].0;
            let end = start + hits[start..].partition_point(|h| h.0 == cell);
            mean.fill(0.0);
            for &(_, fc) in &hits[start..end] {
                for (m, d) in mean.iter_mut().zip(&descriptors[fc * k..(fc + 1) * k]) {
                    *m += d;
                }
            }
            let n = (end - start) as f32;
            mean.iter_mut().for_each(|m| *m /= n);
            self.grid.blend(cell, &mean, alpha);
            report.cells_updated += 1;
            start = end;
        }
        self.frame_descriptors = Some(descriptors);
        Ok(report)
    }

    /// Gathers distinct feature cells under LiDAR points until there are enough to fit the centres.
    fn collect_for_clustering(&mut self, hits: &[(usize, usize)]) {
        let Some(frame) = &self.frame else { return };
        let c = frame.channels;
        self.reservoir_channels = c;
        let mut cells: Vec<usize> = hits.iter().map(|h| h.1).collect();
        cells.sort_unstable();
        cells.dedup();
        let wanted = self.params.kmeans_samples as usize;
        for fc in cells {
            if self.reservoir.len() / c >= wanted {
                break;
            }
            self.reservoir
                .extend_from_slice(&frame.unit[fc * c..(fc + 1) * c]);
        }
        if self.reservoir.len() / c >= wanted {
            let p = &self.params;
            self.centres = Some(Centres::fit(
                &self.reservoir,
                c,
                p.clusters as usize,
                p.kmeans_iterations as usize,
                p.kmeans_seed as u64,
            ));
            self.reservoir = Vec::new();
        }
    }

    /// Takes one IMU sample; returns the label it made, if one was due.
    pub fn on_imu(&mut self, imu: &Imu) -> Result<Option<Label>, InputError> {
        let a = &imu.linear_acceleration;
        let accel = [a.x, a.y, a.z];
        if accel.iter().any(|v| !v.is_finite()) {
            return Err(InputError::Imu(format!(
                "linear_acceleration {accel:?} is not finite"
            )));
        }
        let stamp = inputs::stamp_ns(&imu.header.stamp);
        if self.imu.back().is_some_and(|(t, _)| *t >= stamp) {
            self.imu.clear();
        }
        self.imu.push_back((stamp, accel));
        let window = (self.params.imu_window_s * self.params.imu_rate_hz).round() as usize;
        while self.imu.len() > window {
            self.imu.pop_front();
        }
        let period = (self.params.label_period_s * 1e9) as i64;
        if self.imu.len() < window || self.last_label_ns.is_some_and(|t| stamp - t < period) {
            return Ok(None);
        }
        // A window with a gap (dropped samples) is not a 1 s window at the IMU's rate.
        let span = (stamp - self.imu[0].0) as f64 * 1e-9;
        if span > 1.5 * self.params.imu_window_s {
            return Ok(None);
        }
        let middle = self.imu[window / 2].0;
        let Ok((pose, speed)) = self.pose_at(middle) else {
            return Ok(None);
        };
        if speed.abs() <= self.params.min_label_speed {
            return Ok(None);
        }
        let samples: Vec<[f64; 3]> = self.imu.iter().map(|(_, a)| *a).collect();
        let cost = welch::vibration_cost(&self.welch, &samples, self.params.vibration_scale);
        let Some((descriptor, cluster)) = self.under_tyres(&pose) else {
            return Ok(None);
        };
        self.last_label_ns = Some(stamp);
        self.buffer.insert(descriptor, cost, cluster);
        self.gp_stale = true;
        Ok(Some(Label {
            stamp_ns: stamp,
            cost,
            cluster,
        }))
    }

    /// Mean descriptor of the known cells under the four tyres (base_link at the rear axle), and the most
    /// common cluster among them (ties: the lowest).
    fn under_tyres(&self, pose: &Isometry3<f64>) -> Option<(Vec<f32>, usize)> {
        let (l, w) = (self.params.wheelbase_m, 0.5 * self.params.track_m);
        let k = self.params.clusters as usize;
        let mut sum = vec![0.0f32; k];
        let mut votes = vec![0usize; k];
        let mut n = 0;
        for (x, y) in [(0.0, w), (0.0, -w), (l, w), (l, -w)] {
            let p = pose * Point3::new(x, y, 0.0);
            let Some(cell) = self.grid.index(p.x, p.y).filter(|c| self.grid.known[*c]) else {
                continue;
            };
            let d = self.grid.descriptor(cell);
            sum.iter_mut().zip(d).for_each(|(s, v)| *s += v);
            votes[kmeans::cluster_of(d)] += 1;
            n += 1;
        }
        if n == 0 {
            return None;
        }
        sum.iter_mut().for_each(|s| *s /= n as f32);
        let cluster = (0..k).rev().max_by_key(|&c| votes[c]).unwrap_or(0);
        Some((sum, cluster))
    }

    /// Refits the GP if the buffer changed, then re-predicts at most `predict_budget` cells: first those whose
    /// descriptor changed, then those last predicted by an older GP. Returns the cells predicted.
    pub fn update(&mut self, now_ns: i64) -> usize {
        if self.gp_stale && self.buffer.len() >= self.params.gp_min_samples as usize {
            let (x, y) = self.buffer.training_set();
            let kernel = Kernel {
                lengthscale: self.params.gp_lengthscale,
                signal_variance: self.params.gp_signal_variance,
                noise_variance: self.params.gp_noise_variance,
            };
            match Gp::fit(kernel, &x, self.params.clusters as usize, &y) {
                Ok(gp) => {
                    self.gp = Some(gp);
                    self.gp_version += 1;
                }
                Err(e) => tracing::warn!("GP not refitted: {e}"),
            }
            self.gp_stale = false;
            self.last_update_ns = Some(now_ns);
        }
        let Some(gp) = &self.gp else { return 0 };
        let budget = self.params.predict_budget as usize;
        let g = &self.grid;
        let n = g.known.len();
        let mut cells: Vec<usize> = (0..n)
            .filter(|&c| g.known[c] && g.dirty[c])
            .take(budget)
            .collect();
        let mut scanned = 0;
        while cells.len() < budget && scanned < n {
            let c = (self.cursor + scanned) % n;
            scanned += 1;
            if g.known[c] && !g.dirty[c] && g.version[c] != self.gp_version {
                cells.push(c);
            }
        }
        self.cursor = (self.cursor + scanned) % n;
        if cells.is_empty() {
            return 0;
        }
        let queries: Vec<f32> = cells
            .iter()
            .flat_map(|&c| g.descriptor(c).iter().copied())
            .collect();
        let (mean, std) = gp.predict(&queries);
        let risk = self.params.risk;
        for (i, &c) in cells.iter().enumerate() {
            self.grid.cost[c] = (mean[i] + risk * std[i]).clamp(0.0, 1.0) as f32;
            self.grid.version[c] = self.gp_version;
            self.grid.dirty[c] = false;
        }
        self.last_update_ns = Some(now_ns);
        cells.len()
    }

    /// The current cost grid, stamped with the newest odometry: 1 where the LiDAR step is lethal, the GP's
    /// cost where the cell has features and a prediction, else `unknown_cost` (NaN when negative).
    pub fn costmap(&self) -> CostMap {
        let g = &self.grid;
        let unknown = if self.params.unknown_cost < 0.0 {
            f32::NAN
        } else {
            self.params.unknown_cost as f32
        };
        let threshold = self.params.step_threshold_m as f32;
        let cost = (0..g.known.len())
            .map(|c| {
                if g.step(c) > threshold {
                    1.0
                } else if g.known[c] && g.version[c] > 0 {
                    g.cost[c]
                } else {
                    unknown
                }
            })
            .collect();
        let [ox, oy] = g.origin_m();
        let stamp = time_of_ns(self.latest_odom_ns.unwrap_or(0));
        CostMap {
            header: Header {
                stamp,
                frame_id: self.params.odom_frame.clone(),
            },
            info: MapMetaData {
                // The evidence's stamp, so that a reader can tell a map that is no longer updated (0: none).
                map_load_time: time_of_ns(self.evidence_ns().unwrap_or(0)),
                resolution: g.resolution as f32,
                width: g.side as u32,
                height: g.side as u32,
                origin: Pose {
                    position: Point {
                        x: ox,
                        y: oy,
                        z: 0.0,
                    },
                    orientation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0,
                        w: 1.0,
                    },
                },
            },
            cost,
        }
    }
}

/// The OccupancyGrid mirror of a CostMap for viewers: cost·100 rounded, −1 for NaN (unknown).
pub fn occupancy(map: &CostMap) -> OccupancyGrid {
    OccupancyGrid {
        header: map.header.clone(),
        info: map.info.clone(),
        data: map
            .cost
            .iter()
            .map(|c| {
                if c.is_nan() {
                    -1
                } else {
                    (c * 100.0).round() as i8
                }
            })
            .collect(),
    }
}
