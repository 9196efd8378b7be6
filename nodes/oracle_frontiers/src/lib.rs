//! oracle_frontiers' pure core, for evaluation only (the closed loop's "true local map + true frontiers" row):
//! it stands in for affordance_head and answers every camera frame with the TRUE frontier heading scores,
//! P_k of the labels planned on the simulator's true traversability from the frame's pose, NaN outside the
//! view — what `farsight eval` calls the true frontiers (`farsight_label::sample::frontier_scores`).
//!
//! The truth is the course's world (the one viking_sim drives, whose odom is the world's ENU frame), built
//! once into a [`TrueMap`]; the pose of a frame is the newest odometry at or before its stamp, so a frame
//! waits until odometry at or after its stamp has arrived (the answer then depends only on the stamps, not
//! on which topic arrived first). `src/main.rs` is the ROS shell.

pub mod params;

use std::collections::VecDeque;
use std::path::Path;

use farsight_courses::Course;
use farsight_courses::planner::true_traversability;
use farsight_heading::{HeadingBins, Intrinsics, Mount, ProjectionError};
use farsight_label::frontier::FrontierRule;
use farsight_label::sample::{LabelParams, PriorView, frontier_scores};
use farsight_msgs::HeadingScores;
use farsight_msgs::builtin_interfaces::msg::Time;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::{CameraInfo, Image};
use farsight_msgs::std_msgs::msg::Header;
use farsight_prior::registration::{OdomSample, nanoseconds};
use farsight_satellite::Georef;
use farsight_vehicle::geodesy::EnuFrame;
use farsight_vision::{Fit, Placement};
use farsight_world::World;
use farsight_world::truth::true_cost;

pub use params::{CameraMount, OracleParams};

/// Why a course gave no truth or a message no answer; the message names what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum OracleError {
    #[error("course: {0}")]
    Course(#[from] farsight_courses::CourseError),
    #[error("odometry {field}: {problem}")]
    Odometry {
        field: &'static str,
        problem: String,
    },
    #[error("camera_info: {0}")]
    Camera(#[from] ProjectionError),
    #[error("no CameraInfo yet: the field of view is unknown")]
    NoCameraInfo,
    #[error("image frame_id `{image}` is not the CameraInfo's `{info}`")]
    CameraFrame { image: String, info: String },
    #[error(
        "no odometry at or before the frame at {stamp_s:.3} s (the oldest kept is at {oldest_s:.3} s)"
    )]
    NoPose { stamp_s: f64, oldest_s: f64 },
    #[error(
        "the newest odometry at or before the frame at {stamp_s:.3} s is {age_s:.3} s older than it (odom_max_age_s {max_s} s)"
    )]
    StalePose {
        stamp_s: f64,
        age_s: f64,
        max_s: f64,
    },
    #[error("no true frontiers at ({x:.1}, {y:.1}): {source}")]
    Labels {
        x: f64,
        y: f64,
        source: farsight_fmm::FmmError,
    },
}

/// The true traversability of a world (1 − true cost, lethal 0) on its own cells, north row first, as
/// `farsight record` writes `truth/traversability.npy` on the satellite pixels (the same pixels when the
/// satellite image has the world's resolution, as every course's has).
#[derive(Clone)]
pub struct TrueMap {
    georef: Georef,
    frame: EnuFrame,
    traversability: Vec<f32>,
}

impl TrueMap {
    pub fn new(world: &World, lethal_slope_rad: f64) -> Self {
        let cost = true_cost(world, lethal_slope_rad);
        let georef = Georef::of_grid(world.origin, &cost);
        let frame = EnuFrame::new(world.origin);
        let traversability = true_traversability(&cost, [cost.width, cost.height], |p| {
            georef.pixel_to_enu(&frame, p)
        });
        Self {
            georef,
            frame,
            traversability,
        }
    }

    /// The world of a course file, made as viking_sim makes it (seconds for a 512 m world).
    pub fn of_course(file: &Path) -> Result<Self, OracleError> {
        let course = Course::load(file)?;
        Ok(Self::new(&course.world()?, course.lethal_slope_rad()))
    }

    pub fn view(&self) -> PriorView<'_> {
        let [gx, gy] = self.georef.pixel_size_m();
        PriorView {
            width: self.georef.width as usize,
            height: self.georef.height as usize,
            pixel_m: 0.5 * (gx + gy),
            traversability: &self.traversability,
        }
    }

    /// ENU (= the simulator's odom) metres → pixel coordinates.
    pub fn pixel(&self, enu: [f64; 2]) -> [f64; 2] {
        self.georef.enu_to_pixel(&self.frame, enu)
    }

    /// The true frontiers of a pose in ENU, with `label.rule`'s bins in view.
    pub fn frontiers(
        &self,
        pose: &OdomSample,
        label: &LabelParams,
    ) -> Result<Vec<f32>, OracleError> {
        frontier_scores(
            &self.view(),
            |p| self.pixel(p),
            [pose.x, pose.y],
            pose.yaw,
            label,
        )
        .map(|(_, scores)| scores)
        .map_err(|source| OracleError::Labels {
            x: pose.x,
            y: pose.y,
            source,
        })
    }
}

/// The camera a field of view was computed for: size and K of the image (not the model input).
type CameraKey = (u32, u32, [f64; 9]);

/// Odometry older than this behind the newest is forgotten [ns].
const HISTORY_NS: i64 = 2_000_000_000;

/// The node's state: the truth, the camera's field of view, recent odometry and the frame waiting for it.
pub struct OracleFrontiers {
    truth: TrueMap,
    radius_m: f64,
    cell_m: f64,
    goals: usize,
    min_distance_m: f64,
    bins: HeadingBins,
    mount: Mount,
    model_input: [u32; 2],
    fit: Fit,
    odom_max_age_ns: i64,
    odom_frame: String,
    base_frame: String,
    /// The label parameters of the newest CameraInfo's camera, and its frame id.
    camera: Option<(CameraKey, LabelParams)>,
    camera_frame: String,
    /// Odometry by stamp, ascending.
    odometry: VecDeque<OdomSample>,
    /// A frame (its stamp) waiting for odometry at or after it, with the label parameters of its camera.
    pending: Option<(Time, LabelParams)>,
    /// The stamp of the last frame answered or pending, so a frame sent again is answered once.
    last_frame_ns: Option<i64>,
}

impl OracleFrontiers {
    pub fn new(params: &OracleParams, truth: TrueMap) -> Self {
        Self {
            truth,
            radius_m: params.radius_m,
            cell_m: params.cell_m,
            goals: params.goals as usize,
            min_distance_m: params.min_distance_m,
            bins: params.bins().expect("validated parameters"),
            mount: params.mount(),
            model_input: [params.input_width as u32, params.input_height as u32],
            fit: params.fit(),
            odom_max_age_ns: (params.odom_max_age_s * 1e9) as i64,
            odom_frame: params.odom_frame.clone(),
            base_frame: params.base_frame.clone(),
            camera: None,
            camera_frame: String::new(),
            odometry: VecDeque::new(),
            pending: None,
            last_frame_ns: None,
        }
    }

    /// Keeps the camera's field of view: the heading bins the model's input sees.
    pub fn on_camera_info(&mut self, info: &CameraInfo) -> Result<(), OracleError> {
        let key = (info.width, info.height, info.k);
        if self.camera.as_ref().is_none_or(|(k, _)| *k != key) {
            Intrinsics::from_k(&info.k, info.width, info.height).validate()?;
            let seen = Placement::new([info.width, info.height], self.model_input, self.fit)
                .camera_info(info);
            let rule =
                FrontierRule::for_camera(&seen, &self.mount, self.bins, self.min_distance_m)?;
            let label = LabelParams {
                radius_m: self.radius_m,
                cell_m: self.cell_m,
                goals: self.goals,
                rule,
            };
            self.camera = Some((key, label));
        }
        self.camera_frame.clone_from(&info.header.frame_id);
        Ok(())
    }

    /// A camera frame, to be answered by [`answer`](Self::answer) once its pose is known; one with the stamp
    /// of the last frame (the same frame sent again) is ignored.
    pub fn on_image(&mut self, image: &Image) -> Result<(), OracleError> {
        let stamp = nanoseconds(&image.header.stamp);
        if self.last_frame_ns == Some(stamp) {
            return Ok(());
        }
        let (_, label) = self.camera.as_ref().ok_or(OracleError::NoCameraInfo)?;
        if frame(&image.header.frame_id) != frame(&self.camera_frame) {
            return Err(OracleError::CameraFrame {
                image: image.header.frame_id.clone(),
                info: self.camera_frame.clone(),
            });
        }
        let label = label.clone();
        self.last_frame_ns = Some(stamp);
        // A newer frame replaces one still waiting: its odometry will not come before the newer frame's.
        self.pending = Some((image.header.stamp.clone(), label));
        Ok(())
    }

    /// Odometry, kept for the frames' poses.
    pub fn on_odometry(&mut self, odom: &Odometry) -> Result<(), OracleError> {
        let sample = self.checked(odom)?;
        // Older than all that is kept: the clock jumped back (a simulator started again, a bag played
        // again), and the other run's poses, newer than this one, would have it dropped at once.
        if self
            .odometry
            .back()
            .is_some_and(|newest| sample.stamp_ns < newest.stamp_ns - HISTORY_NS)
        {
            self.odometry.clear();
        }
        let at = self
            .odometry
            .partition_point(|s| s.stamp_ns <= sample.stamp_ns);
        self.odometry.insert(at, sample);
        let newest = self.odometry.back().expect("just inserted").stamp_ns;
        while self
            .odometry
            .front()
            .is_some_and(|s| s.stamp_ns < newest - HISTORY_NS)
        {
            self.odometry.pop_front();
        }
        Ok(())
    }

    /// The waiting frame's true frontiers (or why it has none) once odometry at or after its stamp has
    /// arrived; `None` while no frame waits or its pose is still open.
    pub fn answer(&mut self) -> Option<Result<HeadingScores, OracleError>> {
        let stamp_ns = nanoseconds(&self.pending.as_ref()?.0);
        if self.odometry.back()?.stamp_ns < stamp_ns {
            return None;
        }
        let (stamp, label) = self.pending.take()?;
        Some(self.scores(stamp, &label))
    }

    fn scores(&self, stamp: Time, label: &LabelParams) -> Result<HeadingScores, OracleError> {
        let stamp_ns = nanoseconds(&stamp);
        let stamp_s = stamp_ns as f64 * 1e-9;
        let before = self.odometry.partition_point(|s| s.stamp_ns <= stamp_ns);
        let Some(pose) = before.checked_sub(1).map(|i| self.odometry[i]) else {
            return Err(OracleError::NoPose {
                stamp_s,
                oldest_s: self.odometry[0].stamp_ns as f64 * 1e-9,
            });
        };
        let age_ns = stamp_ns - pose.stamp_ns;
        if age_ns > self.odom_max_age_ns {
            return Err(OracleError::StalePose {
                stamp_s,
                age_s: age_ns as f64 * 1e-9,
                max_s: self.odom_max_age_ns as f64 * 1e-9,
            });
        }
        let scores = self.truth.frontiers(&pose, label)?;
        Ok(HeadingScores {
            header: Header {
                stamp,
                frame_id: self.base_frame.clone(),
            },
            angle_min: self.bins.centre(0) as f32,
            angle_increment: self.bins.increment() as f32,
            scores,
        })
    }

    fn checked(&self, odom: &Odometry) -> Result<OdomSample, OracleError> {
        let refuse = |field, problem: String| OracleError::Odometry { field, problem };
        for (field, got, expected) in [
            ("header.frame_id", &odom.header.frame_id, &self.odom_frame),
            ("child_frame_id", &odom.child_frame_id, &self.base_frame),
        ] {
            if frame(got) != frame(expected) {
                return Err(refuse(field, format!("is `{got}`, expected `{expected}`")));
            }
        }
        let p = &odom.pose.pose;
        let q = &p.orientation;
        for (field, value) in [
            ("pose.pose.position.x", p.position.x),
            ("pose.pose.position.y", p.position.y),
            ("pose.pose.orientation.x", q.x),
            ("pose.pose.orientation.y", q.y),
            ("pose.pose.orientation.z", q.z),
            ("pose.pose.orientation.w", q.w),
        ] {
            if !value.is_finite() {
                return Err(refuse(
                    field,
                    format!("is {value}, expected a finite number"),
                ));
            }
        }
        let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(refuse(
                "pose.pose.orientation",
                format!("has norm {norm}, expected a unit quaternion"),
            ));
        }
        Ok(OdomSample::from_msg(odom))
    }
}

/// A frame id as tf2 compares them: without a leading slash.
fn frame(id: &str) -> &str {
    id.trim_start_matches('/')
}
