//! One demonstration drive through the simulator core into a rosbag2 bag.

use std::path::Path;
use std::sync::Arc;

use farsight_bag::{BagError, BagWriter};
use farsight_courses::CostToGo;
use farsight_msgs::CostMap;
use farsight_msgs::FeatureMap;
use farsight_msgs::ackermann_msgs::msg::{AckermannDrive, AckermannDriveStamped};
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::{CameraInfo, Image, Imu, NavSatFix, PointCloud2};
use farsight_sensors::Camera;
use farsight_world::{Pose2, World};
use radio_features::{Input, RadioFeatures};
use salon_costmap::SalonCostmap;
use viking_sim::{Output, Scenario, Sim, SimParams};

use crate::drives::Drive;
use crate::expert::{Expert, ExpertNoise};

/// Topics of the recording (those of the live graph).
pub const IMAGE: &str = "/camera/image_raw";
pub const CAMERA_INFO: &str = "/camera/camera_info";
pub const LIDAR: &str = "/lidar/points";
pub const IMU: &str = "/imu/data";
pub const ODOM: &str = "/odom";
pub const GPS: &str = "/gps/fix";
pub const COMMAND: &str = "/viking/cmd";
pub const FEATURES: &str = "/radio/features";
pub const COSTMAP: &str = "/salon/costmap";

#[derive(Debug, Clone, PartialEq)]
pub struct RecordParams {
    /// The camera on the vehicle (intrinsics and mount).
    pub camera: Camera,
    /// Camera frames per second (each one a training image, and features for the cost map).
    pub camera_hz: u32,
    pub lidar_hz: u32,
    /// Cost maps per second written to the bag.
    pub costmap_hz: u32,
    pub speed_mps: f64,
    pub noise: ExpertNoise,
    pub seed: u64,
    pub time_limit_s: f64,
    pub goal_tolerance_m: f64,
}

impl Default for RecordParams {
    fn default() -> Self {
        Self {
            camera: Camera {
                intrinsics: farsight_sensors::Intrinsics::tartan_drive().downscaled(2),
                ..Camera::default()
            },
            camera_hz: 2,
            lidar_hz: 2,
            costmap_hz: 1,
            speed_mps: 4.0,
            noise: ExpertNoise::default(),
            seed: 1,
            time_limit_s: 200.0,
            goal_tolerance_m: 5.0,
        }
    }
}

/// The perception chain of the live graph, run in process.
pub struct Perception {
    pub radio: RadioFeatures,
    pub salon: SalonCostmap,
}

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("simulator: {0}")]
    Sim(#[from] viking_sim::SimError),
    #[error("bag: {0}")]
    Bag(#[from] BagError),
    #[error("radio_features: {0}")]
    Radio(#[from] radio_features::RadioError),
    #[error("salon_costmap: {0}")]
    Salon(String),
    #[error(
        "rates: every rate must divide the 100 Hz physics step and be at least 1 (camera {0}, LiDAR {1}, costmap {2})"
    )]
    Rates(u32, u32, u32),
}

/// How a drive ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RecordSummary {
    pub reached_goal: bool,
    pub duration_s: f64,
    pub driven_m: f64,
    pub images: usize,
    pub costmaps: usize,
}

const STEP_HZ: u32 = 100;
/// The expert decides ten times a second, as the MPPI controller of the graph does at about that rate.
const COMMAND_EVERY: u64 = 10;

/// Drives `drive` in `world` and writes the bag at `bag`. `progress` gets the episode time [s].
pub fn record_drive(
    world: Arc<World>,
    field: &CostToGo,
    drive: &Drive,
    params: &RecordParams,
    perception: &mut Perception,
    bag: &Path,
    progress: &mut dyn FnMut(f64),
) -> Result<RecordSummary, RecordError> {
    let rates = [params.camera_hz, params.lidar_hz, params.costmap_hz];
    if rates.iter().any(|&r| r == 0 || !STEP_HZ.is_multiple_of(r)) {
        return Err(RecordError::Rates(rates[0], rates[1], rates[2]));
    }
    let sim_params = SimParams {
        camera_hz: i64::from(params.camera_hz),
        lidar_hz: i64::from(params.lidar_hz),
        noise_seed: params.seed as i64,
        ..SimParams::default()
    };
    let scenario = Scenario {
        world,
        start: drive.start,
        goal: Some(drive.goal),
        course: None,
    };
    let mut sim = Sim::new(&sim_params, &scenario)?;
    sim.set_camera(params.camera);
    let mut expert = Expert::new(field, params.speed_mps, params.noise, params.seed);
    let mut bag = Log::create(bag)?;
    let costmap_every = u64::from(STEP_HZ / params.costmap_hz);
    let mut summary = RecordSummary {
        reached_goal: false,
        duration_s: 0.0,
        driven_m: 0.0,
        images: 0,
        costmaps: 0,
    };
    let mut last = [drive.start.x, drive.start.y];
    for step in 0u64.. {
        let now = sim.time();
        let ns = now.as_nanos() as u64;
        for output in sim.outputs() {
            bag.output(output, ns, perception, &mut summary)?;
        }
        let s = *sim.state();
        let pose = Pose2 {
            x: s.x,
            y: s.y,
            yaw: s.yaw,
        };
        summary.driven_m += (s.x - last[0]).hypot(s.y - last[1]);
        last = [s.x, s.y];
        summary.duration_s = now.as_secs_f64();
        if (s.x - drive.goal[0]).hypot(s.y - drive.goal[1]) < params.goal_tolerance_m {
            summary.reached_goal = true;
            break;
        }
        if summary.duration_s >= params.time_limit_s {
            break;
        }
        if step % COMMAND_EVERY == 0 {
            let dt = COMMAND_EVERY as f64 / f64::from(STEP_HZ);
            // A drive that starts off the plannable ground ends at once.
            let Some((steering, speed)) = expert.command(pose, dt) else {
                break;
            };
            let command = AckermannDriveStamped {
                header: viking_sim::messages::header(now, "base_link"),
                drive: AckermannDrive {
                    steering_angle: steering as f32,
                    speed: speed as f32,
                    ..Default::default()
                },
            };
            sim.command(&command)?;
            bag.writer.write(COMMAND, ns, &command)?;
        }
        if step > 0 && step % costmap_every == 0 {
            let salon = &mut perception.salon;
            salon.update(ns as i64);
            bag.writer.write(COSTMAP, ns, &salon.costmap())?;
            summary.costmaps += 1;
        }
        sim.advance();
        progress(summary.duration_s);
    }
    bag.writer.finish()?;
    Ok(summary)
}

struct Log {
    writer: BagWriter,
}

impl Log {
    fn create(path: &Path) -> Result<Self, BagError> {
        let mut writer = BagWriter::create(path)?;
        writer.add_topic::<Image>(IMAGE, &[])?;
        writer.add_topic::<CameraInfo>(CAMERA_INFO, &[])?;
        writer.add_topic::<PointCloud2>(LIDAR, &[])?;
        writer.add_topic::<Imu>(IMU, &[])?;
        writer.add_topic::<Odometry>(ODOM, &[])?;
        writer.add_topic::<NavSatFix>(GPS, &[])?;
        writer.add_topic::<AckermannDriveStamped>(COMMAND, &[])?;
        writer.add_topic::<FeatureMap>(FEATURES, &[])?;
        writer.add_topic::<CostMap>(COSTMAP, &[])?;
        Ok(Self { writer })
    }

    /// Logs one simulator output and feeds it to the perception chain.
    fn output(
        &mut self,
        output: Output,
        ns: u64,
        perception: &mut Perception,
        summary: &mut RecordSummary,
    ) -> Result<(), RecordError> {
        let salon = &mut perception.salon;
        let fed = match output {
            // The oracle's map is evaluation only and off here: nothing of the truth goes into a bag.
            Output::Clock(_) | Output::TrueCostMap(_) => Ok(()),
            Output::Imu(m) => {
                self.writer.write(IMU, ns, &m)?;
                salon.on_imu(&m).map(drop)
            }
            Output::Odometry(m) => {
                self.writer.write(ODOM, ns, &*m)?;
                salon.on_odometry(&m)
            }
            Output::Gps(m) => {
                self.writer.write(GPS, ns, &m)?;
                Ok(())
            }
            Output::Lidar(m) => {
                self.writer.write(LIDAR, ns, &m)?;
                salon.on_points(&m).map(drop)
            }
            Output::Camera(image, info) => {
                self.writer.write(CAMERA_INFO, ns, &info)?;
                self.writer.write(IMAGE, ns, &image)?;
                summary.images += 1;
                perception.radio.on_camera_info(info);
                let processed = perception.radio.process(&Input::Raw(image))?;
                self.writer.write(FEATURES, ns, &processed.map)?;
                salon.on_features(&processed.map)
            }
        };
        fed.map_err(|e| RecordError::Salon(e.to_string()))
    }
}
