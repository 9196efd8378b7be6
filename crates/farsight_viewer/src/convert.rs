//! Messages to what the viewer draws, as plain data: each message gives the entities it updates and the
//! ROS time it updates them at. No Rerun here (`sink` turns a [`Visual`] into its archetype), so every
//! conversion is checked in a unit test against its closed form.
//!
//! Entities follow the frame tree: `map` → `map/odom` (identity: map = odom) → `map/odom/base_link` (the
//! odometry pose) → `map/odom/base_link/camera` (the static camera mount).

use std::collections::VecDeque;

use farsight_heading::Intrinsics;
use farsight_msgs::{
    CostMap, HeadingScores,
    geometry_msgs::msg::{Point, Pose as RosPose, Quaternion},
    sensor_msgs::msg::{CameraInfo, Image},
    std_msgs::msg::Header,
};
use farsight_vision::{Frame, Pixels};

use crate::colour::cost_rgba;
use crate::input::Input;

pub const MAP: &str = "map";
pub const ODOM: &str = "map/odom";
pub const BASE_LINK: &str = "map/odom/base_link";
pub const TRAJECTORY: &str = "map/odom/trajectory";
pub const CAMERA: &str = "map/odom/base_link/camera";
pub const CAMERA_IMAGE: &str = "map/odom/base_link/camera/image";
pub const HEATMAP: &str = "map/odom/base_link/affordance/heatmap";
pub const COSTMAP: &str = "map/odom/costmap";
pub const HEADING_SCORES: &str = "map/odom/base_link/heading_scores";
pub const HEADING_BEST: &str = "map/odom/base_link/heading_scores/best";
pub const FRONTIER_VALUES: &str = "map/odom/base_link/frontier_values";
pub const FRONTIER_BEST: &str = "map/odom/base_link/frontier_values/best";
pub const WAYPOINT: &str = "map/odom/waypoint";
pub const MPPI_PATH: &str = "map/odom/mppi/path";
pub const CMD_SPEED: &str = "cmd/speed";
pub const CMD_STEERING: &str = "cmd/steering_angle";

/// A new trail point every this many metres of travel: dense enough for a curve at ATV speeds, sparse
/// enough that the whole trail can be re-logged with each new point.
pub const TRAIL_SPACING_M: f32 = 0.5;
/// The trail keeps the last 1 km.
pub const TRAIL_POINTS: usize = 2000;

const TRAJECTORY_COLOUR: [u8; 4] = [80, 140, 255, 255];
const HEADING_COLOUR: [u8; 4] = [0, 200, 255, 255];
const FRONTIER_COLOUR: [u8; 4] = [230, 60, 200, 255];
const WAYPOINT_COLOUR: [u8; 4] = [255, 220, 0, 255];
const PATH_COLOUR: [u8; 4] = [255, 255, 255, 255];

/// What the viewer needs to know beyond the messages.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewerConfig {
    /// camera_link (x forward, y left, z up) in base_link [m].
    pub camera_xyz: [f64; 3],
    /// camera_link orientation in base_link [rad], as a static transform's roll, pitch, yaw.
    pub camera_rpy: [f64; 3],
    /// Length of a heading ray whose score is 1 [m].
    pub ray_length_m: f32,
}

impl Default for ViewerConfig {
    fn default() -> Self {
        Self {
            camera_xyz: [1.5, 0.0, 1.6],
            camera_rpy: [0.0, 0.1, 0.0],
            ray_length_m: 10.0,
        }
    }
}

/// A rigid pose of an entity in its parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub translation: [f32; 3],
    pub rotation_xyzw: [f32; 4],
}

/// What one entity shows.
#[derive(Debug, Clone, PartialEq)]
pub enum Visual {
    /// The scene's up axis is +z (REP 103).
    ZUp,
    /// The entity's pose in its parent.
    Transform(Pose),
    LineStrips {
        strips: Vec<Vec<[f32; 3]>>,
        colour: [u8; 4],
    },
    Points {
        points: Vec<[f32; 3]>,
        colour: [u8; 4],
    },
    /// A pinhole camera in camera_link axes (x forward), in Rerun's pixel convention: pixel (0, 0) covers
    /// [0, 1]², so the principal point is the ROS one plus ½.
    Pinhole {
        focal: [f32; 2],
        principal: [f32; 2],
        resolution: [u32; 2],
    },
    /// Packed 8-bit pixels, `height` rows of `width · channels`.
    Image {
        width: u32,
        height: u32,
        pixels: Pixels,
        data: Vec<u8>,
    },
    /// Affordance probabilities in [0, 1], row-major.
    Heatmap {
        width: u32,
        height: u32,
        values: Vec<f32>,
    },
    /// A grid of RGBA cells, image row 0 first; `origin` is the pose of the grid's corner at its last row.
    Grid {
        width: u32,
        height: u32,
        cell_size: f32,
        origin: Pose,
        rgba: Vec<u8>,
    },
    Scalar(f64),
}

/// One entity and what it shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Logged {
    pub path: &'static str,
    pub visual: Visual,
}

/// What one message changes, at the ROS time of its header.
#[derive(Debug, Clone, PartialEq)]
pub struct Update {
    pub stamp_ns: i64,
    pub items: Vec<Logged>,
}

/// The viewer's pure core: messages in, [`Update`]s out. It keeps the vehicle's trail and the last camera
/// intrinsics (a pinhole is logged only when they change).
pub struct Converter {
    config: ViewerConfig,
    trail: VecDeque<[f32; 3]>,
    intrinsics: Option<Intrinsics>,
}

impl Converter {
    pub fn new(config: ViewerConfig) -> Self {
        Self {
            config,
            trail: VecDeque::new(),
            intrinsics: None,
        }
    }

    /// What holds for the whole recording: the up axis, map = odom, the camera mount.
    pub fn statics(&self) -> Vec<Logged> {
        let [x, y, z] = self.config.camera_xyz;
        let [roll, pitch, yaw] = self.config.camera_rpy;
        let q = nalgebra::UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let mount = Pose {
            translation: [x as f32, y as f32, z as f32],
            rotation_xyzw: [q.i as f32, q.j as f32, q.k as f32, q.w as f32],
        };
        vec![
            logged(MAP, Visual::ZUp),
            logged(
                ODOM,
                Visual::Transform(Pose {
                    translation: [0.0; 3],
                    rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
                }),
            ),
            logged(CAMERA, Visual::Transform(mount)),
        ]
    }

    /// The entities `input` updates, stamped with its header (or `received_ns` where the header carries
    /// no stamp); `Err` names what is wrong with a malformed message, which changes nothing.
    pub fn convert(&mut self, input: &Input, received_ns: i64) -> Result<Update, String> {
        let (header, items) = match input {
            Input::Odom(odom) => (&odom.header, self.odom(&odom.pose.pose)?),
            Input::Image(image) => (&image.header, vec![camera_image(image)?]),
            Input::CameraInfo(info) => (&info.header, self.camera_info(info)?),
            Input::Heatmap(image) => (&image.header, vec![heatmap(image)?]),
            Input::CostMap(map) => (&map.header, vec![costmap(map)?]),
            Input::HeadingScores(scores) => (
                &scores.header,
                self.headings(scores, HEADING_SCORES, HEADING_BEST, HEADING_COLOUR)?,
            ),
            Input::FrontierValues(values) => (
                &values.header,
                self.headings(values, FRONTIER_VALUES, FRONTIER_BEST, FRONTIER_COLOUR)?,
            ),
            Input::Waypoint(goal) => {
                let points = vec![position(&goal.pose.position)?];
                let visual = Visual::Points {
                    points,
                    colour: WAYPOINT_COLOUR,
                };
                (&goal.header, vec![logged(WAYPOINT, visual)])
            }
            Input::Path(path) => {
                let strip = path
                    .poses
                    .iter()
                    .map(|p| position(&p.pose.position))
                    .collect::<Result<Vec<_>, _>>()?;
                let visual = Visual::LineStrips {
                    strips: vec![strip],
                    colour: PATH_COLOUR,
                };
                (&path.header, vec![logged(MPPI_PATH, visual)])
            }
            Input::Cmd(cmd) => (
                &cmd.header,
                vec![
                    logged(CMD_SPEED, Visual::Scalar(f64::from(cmd.drive.speed))),
                    logged(
                        CMD_STEERING,
                        Visual::Scalar(f64::from(cmd.drive.steering_angle)),
                    ),
                ],
            ),
        };
        Ok(Update {
            stamp_ns: stamp_ns(header).unwrap_or(received_ns),
            items,
        })
    }

    fn odom(&mut self, pose: &RosPose) -> Result<Vec<Logged>, String> {
        let pose = rigid(pose)?;
        let mut items = vec![logged(BASE_LINK, Visual::Transform(pose))];
        let here = pose.translation;
        let moved = self.trail.back().is_none_or(|last| {
            let d: f32 = (0..3).map(|i| (here[i] - last[i]).powi(2)).sum();
            d >= TRAIL_SPACING_M * TRAIL_SPACING_M
        });
        if moved {
            if self.trail.len() == TRAIL_POINTS {
                self.trail.pop_front();
            }
            self.trail.push_back(here);
            let strip = self.trail.iter().copied().collect();
            let visual = Visual::LineStrips {
                strips: vec![strip],
                colour: TRAJECTORY_COLOUR,
            };
            items.push(logged(TRAJECTORY, visual));
        }
        Ok(items)
    }

    fn camera_info(&mut self, info: &CameraInfo) -> Result<Vec<Logged>, String> {
        let camera = Intrinsics::from_k(&info.k, info.width, info.height);
        camera.validate().map_err(|e| format!("CameraInfo: {e}"))?;
        if self.intrinsics == Some(camera) {
            return Ok(Vec::new());
        }
        self.intrinsics = Some(camera);
        let visual = Visual::Pinhole {
            focal: [camera.fx as f32, camera.fy as f32],
            principal: [(camera.cx + 0.5) as f32, (camera.cy + 0.5) as f32],
            resolution: [camera.width, camera.height],
        };
        Ok(vec![logged(CAMERA_IMAGE, visual)])
    }

    fn headings(
        &self,
        scores: &HeadingScores,
        rays_path: &'static str,
        best_path: &'static str,
        colour: [u8; 4],
    ) -> Result<Vec<Logged>, String> {
        scores.validate().map_err(|e| e.to_string())?;
        let strips = rays(scores, self.config.ray_length_m);
        let mut items = vec![logged(rays_path, Visual::LineStrips { strips, colour })];
        if let Some(best) = best_heading(scores) {
            items.push(logged(best_path, Visual::Scalar(f64::from(best))));
        }
        Ok(items)
    }
}

fn logged(path: &'static str, visual: Visual) -> Logged {
    Logged { path, visual }
}

/// The header's stamp in ns; `None` for a zero stamp (a publisher that does not stamp).
fn stamp_ns(header: &Header) -> Option<i64> {
    let ns = farsight_msgs::ns_of_time(&header.stamp);
    (ns != 0).then_some(ns)
}

fn position(p: &Point) -> Result<[f32; 3], String> {
    let xyz = [p.x, p.y, p.z];
    if xyz.iter().all(|v| v.is_finite()) {
        Ok(xyz.map(|v| v as f32))
    } else {
        Err(format!("position {xyz:?} is not finite"))
    }
}

/// A pose with a finite position and a unit quaternion (normalised; a zero quaternion is refused).
fn rigid(pose: &RosPose) -> Result<Pose, String> {
    let Quaternion { x, y, z, w } = pose.orientation;
    let norm = (x * x + y * y + z * z + w * w).sqrt();
    if !(norm.is_finite() && norm > 1e-6) {
        return Err(format!(
            "orientation ({x}, {y}, {z}, {w}) is not a rotation"
        ));
    }
    Ok(Pose {
        translation: position(&pose.position)?,
        rotation_xyzw: [x, y, z, w].map(|v| (v / norm) as f32),
    })
}

fn camera_image(image: &Image) -> Result<Logged, String> {
    let frame = Frame::from_image(image).map_err(|e| e.to_string())?;
    let visual = Visual::Image {
        width: frame.width,
        height: frame.height,
        pixels: frame.pixels,
        data: frame.data.into_owned(),
    };
    Ok(logged(CAMERA_IMAGE, visual))
}

/// A 32FC1 little-endian image (rows may be padded) as its values.
fn heatmap(image: &Image) -> Result<Logged, String> {
    if image.encoding != "32FC1" || image.is_bigendian != 0 {
        return Err(format!(
            "heatmap encoding `{}`{} is not 32FC1 little-endian",
            image.encoding,
            if image.is_bigendian != 0 {
                " big-endian"
            } else {
                ""
            }
        ));
    }
    let (width, height) = (image.width as usize, image.height as usize);
    let (row, step) = (width * 4, image.step as usize);
    let needed = step * height.saturating_sub(1) + row;
    if width == 0 || height == 0 || step < row || image.data.len() < needed {
        return Err(format!(
            "heatmap {width}×{height} with step {step} needs {needed} bytes but carries {}",
            image.data.len()
        ));
    }
    let values = (0..height)
        .flat_map(|r| image.data[r * step..r * step + row].chunks_exact(4))
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    let visual = Visual::Heatmap {
        width: image.width,
        height: image.height,
        values,
    };
    Ok(logged(HEATMAP, visual))
}

/// The costmap coloured cell by cell. ROS puts row 0 at the origin; Rerun's GridMap draws image row 0 at the
/// far edge (+y of the grid, as an image is viewed), so the rows go in reverse.
fn costmap(map: &CostMap) -> Result<Logged, String> {
    map.validate().map_err(|e| e.to_string())?;
    let width = map.info.width as usize;
    let mut rgba = Vec::with_capacity(map.cost.len() * 4);
    for row in map.cost.chunks_exact(width).rev() {
        for &c in row {
            rgba.extend_from_slice(&cost_rgba(c));
        }
    }
    let visual = Visual::Grid {
        width: map.info.width,
        height: map.info.height,
        cell_size: map.info.resolution,
        origin: rigid(&map.info.origin).map_err(|e| format!("CostMap info.origin: {e}"))?,
        rgba,
    };
    Ok(logged(COSTMAP, visual))
}

/// One ray per bin with a score, from base_link's origin along the bin's heading, `score · length` long
/// (negative scores give no length); bins without data (NaN) have no ray.
fn rays(scores: &HeadingScores, length: f32) -> Vec<Vec<[f32; 3]>> {
    scores
        .scores
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.is_nan())
        .map(|(k, s)| {
            let (sin, cos) = scores.bin_heading(k).sin_cos();
            let l = s.max(0.0) * length;
            vec![[0.0; 3], [l * cos, l * sin, 0.0]]
        })
        .collect()
}

/// Heading of the highest score (the first of equals); `None` when no bin has data.
fn best_heading(scores: &HeadingScores) -> Option<f32> {
    let mut best: Option<(usize, f32)> = None;
    for (k, &s) in scores.scores.iter().enumerate() {
        if !s.is_nan() && best.is_none_or(|(_, b)| s > b) {
            best = Some((k, s));
        }
    }
    best.map(|(k, _)| scores.bin_heading(k))
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_msgs::{
        builtin_interfaces::msg::Time,
        nav_msgs::msg::{MapMetaData, Odometry},
    };

    fn header(sec: i32, nanosec: u32) -> Header {
        Header {
            stamp: Time { sec, nanosec },
            frame_id: "odom".into(),
        }
    }

    fn converter() -> Converter {
        Converter::new(ViewerConfig::default())
    }

    fn only(update: Update) -> Visual {
        assert_eq!(update.items.len(), 1, "{update:?}");
        update.items.into_iter().next().unwrap().visual
    }

    fn scores(values: Vec<f32>) -> HeadingScores {
        HeadingScores {
            header: header(3, 0),
            angle_min: -0.5,
            angle_increment: 0.25,
            scores: values,
        }
    }

    #[test]
    fn rays_are_score_times_length_along_each_bin() {
        let msg = scores(vec![0.5, f32::NAN, 1.0, 0.0, 0.8]);
        let update = converter()
            .convert(&Input::HeadingScores(msg.clone()), 0)
            .unwrap();
        assert_eq!(update.stamp_ns, 3_000_000_000);
        let Visual::LineStrips { strips, .. } = &update.items[0].visual else {
            panic!("{update:?}");
        };
        assert_eq!(update.items[0].path, HEADING_SCORES);
        // The NaN bin has no ray; the others keep their bin's heading.
        let bins = [0usize, 2, 3, 4];
        assert_eq!(strips.len(), bins.len());
        for (strip, &k) in strips.iter().zip(&bins) {
            let [start, end] = [strip[0], strip[1]];
            assert_eq!(start, [0.0; 3]);
            let length = end[0].hypot(end[1]);
            assert!(
                (length - msg.scores[k] * 10.0).abs() < 1e-5,
                "bin {k}: {length}"
            );
            if length > 0.0 {
                let heading = -0.5 + 0.25 * k as f32;
                assert!((end[1].atan2(end[0]) - heading).abs() < 1e-6, "bin {k}");
            }
        }
        // The best heading is bin 2's (score 1.0).
        assert_eq!(update.items[1].path, HEADING_BEST);
        assert_eq!(update.items[1].visual, Visual::Scalar(0.0));
    }

    #[test]
    fn scores_without_data_give_no_rays_and_no_best_heading() {
        let update = converter()
            .convert(&Input::FrontierValues(scores(vec![f32::NAN; 3])), 0)
            .unwrap();
        assert_eq!(update.items[0].path, FRONTIER_VALUES);
        assert_eq!(
            only(update),
            Visual::LineStrips {
                strips: vec![],
                colour: FRONTIER_COLOUR
            }
        );
        let mut bad = scores(vec![1.0]);
        bad.angle_increment = 0.0;
        let err = converter().convert(&Input::HeadingScores(bad), 0);
        assert!(err.unwrap_err().contains("angle_increment"));
    }

    fn costmap_msg(width: u32, height: u32, cost: Vec<f32>) -> CostMap {
        let mut info = MapMetaData {
            width,
            height,
            resolution: 0.25,
            ..Default::default()
        };
        info.origin.position = Point {
            x: -10.0,
            y: 5.0,
            z: 0.0,
        };
        info.origin.orientation.w = 1.0;
        CostMap {
            header: header(1, 5),
            info,
            cost,
        }
    }

    #[test]
    fn costmap_cells_are_coloured_and_rows_flipped_for_the_grid() {
        // Row 0 (at the origin): free, lethal, unknown; row 1: 0.5 three times.
        let map = costmap_msg(3, 2, vec![0.0, 1.0, f32::NAN, 0.5, 0.5, 0.5]);
        let Visual::Grid {
            width,
            height,
            cell_size,
            origin,
            rgba,
        } = only(converter().convert(&Input::CostMap(map), 0).unwrap())
        else {
            panic!()
        };
        assert_eq!((width, height, cell_size), (3, 2, 0.25));
        assert_eq!(origin.translation, [-10.0, 5.0, 0.0]);
        let cells: Vec<[u8; 4]> = rgba.chunks(4).map(|c| c.try_into().unwrap()).collect();
        // Image row 0 is the costmap's last row.
        assert_eq!(cells[..3], [cost_rgba(0.5); 3]);
        assert_eq!(cells[3], cost_rgba(0.0));
        assert_eq!(cells[4], [255, 0, 0, 255], "lethal is red");
        assert_eq!(cells[5][3], 0, "unknown is transparent");
        let [r, g, b, _] = cells[3];
        assert!(g > r && g > b, "free is green-ish: {:?}", cells[3]);
    }

    #[test]
    fn malformed_costmaps_are_refused_with_the_field() {
        let short = costmap_msg(3, 2, vec![0.0; 5]);
        let err = converter().convert(&Input::CostMap(short), 0).unwrap_err();
        assert!(err.contains("cost"), "{err}");
        let mut flat = costmap_msg(1, 1, vec![0.0]);
        flat.info.origin.orientation.w = 0.0;
        let err = converter().convert(&Input::CostMap(flat), 0).unwrap_err();
        assert!(err.contains("origin"), "{err}");
    }

    fn odom_at(x: f64, y: f64, yaw: f64) -> Input {
        let mut odom = Odometry {
            header: header(0, 0),
            ..Default::default()
        };
        odom.pose.pose.position = Point { x, y, z: 0.0 };
        odom.pose.pose.orientation.z = (yaw / 2.0).sin();
        odom.pose.pose.orientation.w = (yaw / 2.0).cos();
        Input::Odom(Box::new(odom))
    }

    #[test]
    fn odometry_moves_base_link_and_grows_the_trail_every_half_metre() {
        let mut c = converter();
        let first = c.convert(&odom_at(1.0, 2.0, 0.6), 42).unwrap();
        // An unstamped message takes the time it was received.
        assert_eq!(first.stamp_ns, 42);
        let Visual::Transform(pose) = first.items[0].visual else {
            panic!("{first:?}")
        };
        assert_eq!(pose.translation, [1.0, 2.0, 0.0]);
        let expected = [0.0, 0.0, 0.3f32.sin(), 0.3f32.cos()];
        for (got, want) in pose.rotation_xyzw.iter().zip(expected) {
            assert!((got - want).abs() < 1e-6, "{pose:?}");
        }
        assert_eq!(first.items[1].path, TRAJECTORY);
        // 0.3 m on: no new trail point; 0.6 m on: one, and the trail holds both.
        assert_eq!(
            c.convert(&odom_at(1.3, 2.0, 0.0), 0).unwrap().items.len(),
            1
        );
        let grown = c.convert(&odom_at(1.6, 2.0, 0.0), 0).unwrap();
        assert_eq!(
            grown.items[1].visual,
            Visual::LineStrips {
                strips: vec![vec![[1.0, 2.0, 0.0], [1.6, 2.0, 0.0]]],
                colour: TRAJECTORY_COLOUR
            }
        );
    }

    #[test]
    fn camera_info_gives_a_pinhole_once_per_camera() {
        let mut info = CameraInfo {
            header: header(2, 0),
            width: 640,
            height: 480,
            ..Default::default()
        };
        info.k = [500.0, 0.0, 319.5, 0.0, 510.0, 239.5, 0.0, 0.0, 1.0];
        let mut c = converter();
        let pinhole = only(
            c.convert(&Input::CameraInfo(Box::new(info.clone())), 0)
                .unwrap(),
        );
        // The centre of a 640×480 image is ROS (319.5, 239.5) and Rerun (320, 240).
        assert_eq!(
            pinhole,
            Visual::Pinhole {
                focal: [500.0, 510.0],
                principal: [320.0, 240.0],
                resolution: [640, 480]
            }
        );
        let again = c
            .convert(&Input::CameraInfo(Box::new(info.clone())), 0)
            .unwrap();
        assert!(again.items.is_empty());
        info.k[0] = 0.0;
        let err = c
            .convert(&Input::CameraInfo(Box::new(info)), 0)
            .unwrap_err();
        assert!(err.contains("focal"), "{err}");
    }

    #[test]
    fn images_are_unpadded_and_unknown_encodings_refused() {
        let image = Image {
            header: header(1, 0),
            height: 2,
            width: 2,
            encoding: "bgr8".into(),
            step: 8,
            data: (0..16).collect(),
            ..Default::default()
        };
        let Visual::Image { pixels, data, .. } = only(
            converter()
                .convert(&Input::Image(image.clone()), 0)
                .unwrap(),
        ) else {
            panic!()
        };
        assert_eq!(pixels, Pixels::Bgr);
        assert_eq!(data, [0, 1, 2, 3, 4, 5, 8, 9, 10, 11, 12, 13]);
        let yuv = Image {
            encoding: "yuv422".into(),
            ..image
        };
        let err = converter().convert(&Input::Image(yuv), 0).unwrap_err();
        assert!(err.contains("yuv422"), "{err}");
    }

    #[test]
    fn heatmaps_decode_little_endian_floats_row_by_row() {
        let values = [0.0f32, 0.25, 0.5, 1.0];
        let mut data = Vec::new();
        for row in values.chunks(2) {
            row.iter().for_each(|v| data.extend(v.to_le_bytes()));
            data.extend([0xff; 4]); // row padding
        }
        let image = Image {
            header: header(1, 0),
            height: 2,
            width: 2,
            encoding: "32FC1".into(),
            step: 12,
            data,
            ..Default::default()
        };
        let visual = only(
            converter()
                .convert(&Input::Heatmap(image.clone()), 0)
                .unwrap(),
        );
        assert_eq!(
            visual,
            Visual::Heatmap {
                width: 2,
                height: 2,
                values: values.to_vec()
            }
        );
        // The last row needs no padding: 12 + 8 bytes suffice, 19 do not.
        let short = Image {
            data: vec![0; 19],
            ..image.clone()
        };
        let err = converter().convert(&Input::Heatmap(short), 0).unwrap_err();
        assert!(err.contains("needs 20 bytes but carries 19"), "{err}");
        let mono = Image {
            encoding: "mono8".into(),
            ..image
        };
        let err = converter().convert(&Input::Heatmap(mono), 0).unwrap_err();
        assert!(err.contains("mono8"), "{err}");
    }

    #[test]
    fn the_camera_mount_is_the_rpy_rotation() {
        let statics = Converter::new(ViewerConfig {
            camera_rpy: [0.0, 0.1, 0.0],
            ..Default::default()
        })
        .statics();
        let mount = statics.iter().find(|l| l.path == CAMERA).unwrap();
        let Visual::Transform(pose) = mount.visual else {
            panic!()
        };
        assert_eq!(pose.translation, [1.5, 0.0, 1.6]);
        // A pitch of 0.1 rad about y: q = (0, sin 0.05, 0, cos 0.05).
        let expected = [0.0, 0.05f32.sin(), 0.0, 0.05f32.cos()];
        for (got, want) in pose.rotation_xyzw.iter().zip(expected) {
            assert!((got - want).abs() < 1e-7, "{pose:?}");
        }
    }
}
