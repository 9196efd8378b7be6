//! The seeds: four seconds of the simulated Viking driving, run through the nodes' own cores, so every
//! message a fuzzed node subscribes is one the graph really makes (viking_sim's sensors, salon_costmap's
//! maps, frontier_selector's waypoints, mppi_controller's commands), in stamp order.
//!
//! The camera is TartanDrive's binned 16× (64×34) and the LiDAR 8 beams × 90 columns, so that a seed is a few
//! kilobytes and a million inputs fit in minutes. The FeatureMaps (16 channels of a 224×126 model input,
//! f32 and f16 in turn) and heading scores carry seeded values: no VFM runs here.

use std::io::Cursor;
use std::time::Duration;

use farsight_msgs::{
    FeatureMap, HeadingScores,
    ackermann_msgs::msg::{AckermannDrive, AckermannDriveStamped},
    nav_msgs::msg::Odometry,
    sensor_msgs::msg::{CameraInfo, CompressedImage, Image, NavSatFix},
    std_msgs::msg::Header,
};
use farsight_sensors::{Camera, Intrinsics, Lidar, LidarConfig, Pose, Scene, point_cloud2};
use farsight_vision::{Fit, Frame, Placement};
use frontier_selector::{FrontierSelector, SelectorParams};
use mppi_controller::Controller;
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};
use salon_costmap::SalonCostmap;
use viking_sim::{Output, Scenario, Sim, SimParams, messages};

use crate::targets::{mppi, salon};
use crate::topics::{Msg, Topic};

/// viking_sim's default procedural world.
const WORLD_SEED: u64 = 7;
/// Four seconds at viking_sim's 100 Hz step.
const STEPS: u64 = 400;
/// The FeatureMaps' model input [px] and patch (DINOv2-S/14 at 224×126, as the trained decoder's).
const MODEL_INPUT: [u32; 2] = [224, 126];
const PATCH: u32 = 14;
const CHANNELS: u32 = 16;
/// The wall clock of the drive: ROS (simulation) time plus this, 2026-12-21 00:00 UTC [ns].
const WALL_EPOCH_NS: i64 = 1_798_243_200_000_000_000;

pub fn wall_ns(ros_ns: i64) -> i64 {
    ros_ns + WALL_EPOCH_NS
}

/// One recorded message, decoded and as bytes.
#[derive(Debug, Clone)]
pub struct Event {
    /// ROS time it was published at [ns].
    pub stamp_ns: i64,
    pub msg: Msg,
    pub cdr: Vec<u8>,
}

/// The drive: its world and every message, in stamp order.
pub struct Recording {
    pub scenario: Scenario,
    pub events: Vec<Event>,
}

fn ns(t: Duration) -> i64 {
    t.as_nanos() as i64
}

impl Recording {
    /// Drives the simulated Viking straight along its trail at 3 m/s (a few seconds of CPU).
    pub fn drive() -> Self {
        let scenario = Scenario::procedural(WORLD_SEED).expect("viking_sim's default world");
        // The LiDAR is scanned here instead, smaller.
        let params = SimParams {
            lidar_hz: 0,
            ..SimParams::default()
        };
        let mut sim = Sim::new(&params, &scenario).expect("a valid simulator");
        sim.set_camera(Camera {
            intrinsics: Intrinsics::tartan_drive().downscaled(16),
            ..Camera::default()
        });
        let scene = Scene::new(scenario.world.clone());
        let vlp32c = LidarConfig::vlp32c();
        let lidar = Lidar {
            config: LidarConfig {
                elevations: vlp32c.elevations.iter().step_by(4).copied().collect(),
                columns: 90,
                ..vlp32c
            },
            ..Lidar::default()
        };
        let start = scenario.start;
        let goal = [
            start.x + 60.0 * start.yaw.cos(),
            start.y + 60.0 * start.yaw.sin(),
        ];
        let mut drive = Drive {
            salon: SalonCostmap::new(salon::params()),
            frontier: FrontierSelector::new(&SelectorParams::default()),
            mppi: Controller::new(&mppi::params()),
            values: ChaCha8Rng::seed_from_u64(WORLD_SEED),
            frames: 0,
            events: Vec::new(),
        };
        let mut fix: Option<NavSatFix> = None;
        for step in 0..STEPS {
            let now = sim.time();
            if step % 100 == 0 {
                drive.goal_pose(messages::goal_pose(goal, now), ns(now));
            }
            // An operator's GPS goal, half a second later: ~55 m north of the vehicle.
            if step % 100 == 50
                && let Some(mut fix) = fix.clone()
            {
                fix.latitude += 0.0005;
                drive.push(ns(now), Msg::GoalFix(fix));
            }
            for output in sim.outputs() {
                match output {
                    Output::Imu(m) => drive.imu(m, ns(now)),
                    Output::Odometry(m) => drive.odometry(m, ns(now)),
                    Output::Gps(m) => fix = Some(m),
                    Output::Camera(image, info) => {
                        let s = sim.state();
                        let pose = Pose::new(s.x, s.y, s.z, s.roll, s.pitch, s.yaw);
                        let header = messages::header(now, messages::LIDAR_LINK);
                        let cloud = point_cloud2(&lidar.scan(&scene, &pose), header);
                        drive.push(ns(now), Msg::Points(cloud.clone()));
                        // Refused while no odometry is near the scan, as in the graph.
                        let _ = drive.salon.on_points(&cloud);
                        drive.frame(image, info, ns(now));
                        sim.command(&forward(now)).expect("a finite command");
                    }
                    Output::Clock(_) | Output::Lidar(_) | Output::TrueCostMap(_) => {}
                }
            }
            sim.advance();
        }
        let mut events = drive.events;
        events.sort_by_key(|e| e.stamp_ns);
        Self { scenario, events }
    }

    /// The recorded messages of one topic.
    pub fn of(&self, topic: Topic) -> impl Iterator<Item = &Event> {
        self.events.iter().filter(move |e| e.msg.topic() == topic)
    }
}

/// The scripted drive: straight on at 3 m/s (the vehicle's watchdog wants one every 0.25 s).
fn forward(now: Duration) -> AckermannDriveStamped {
    AckermannDriveStamped {
        header: messages::header(now, messages::BASE_LINK),
        drive: AckermannDrive {
            speed: 3.0,
            ..Default::default()
        },
    }
}

/// The cores downstream of the simulator, fed as the graph would, and what they all sent.
struct Drive {
    salon: SalonCostmap,
    frontier: FrontierSelector,
    mppi: Controller,
    values: ChaCha8Rng,
    frames: u64,
    events: Vec<Event>,
}

impl Drive {
    fn push(&mut self, stamp_ns: i64, msg: Msg) {
        let cdr = msg.to_cdr();
        self.events.push(Event { stamp_ns, msg, cdr });
    }

    fn goal_pose(&mut self, goal: farsight_msgs::geometry_msgs::msg::PoseStamped, now_ns: i64) {
        self.frontier
            .on_goal_pose(&goal)
            .expect("viking_sim's goal");
        self.push(now_ns, Msg::GoalPose(goal));
    }

    fn imu(&mut self, imu: farsight_msgs::sensor_msgs::msg::Imu, now_ns: i64) {
        self.salon.on_imu(&imu).expect("viking_sim's IMU");
        self.push(now_ns, Msg::Imu(imu));
    }

    fn odometry(&mut self, odom: Box<Odometry>, now_ns: i64) {
        let wall = wall_ns(now_ns);
        self.salon
            .on_odometry(&odom)
            .expect("viking_sim's odometry");
        self.mppi
            .on_odometry(&odom, wall)
            .expect("viking_sim's odometry");
        if let Ok(Some(out)) = self.frontier.on_odometry(&odom, now_ns) {
            self.mppi
                .on_waypoint(&out.waypoint, wall)
                .expect("frontier_selector's waypoint");
            self.push(now_ns, Msg::Waypoint(out.waypoint));
        }
        self.push(now_ns, Msg::Odometry(odom));
    }

    /// A camera frame: the image (raw and compressed), its features and heading scores, the cost map
    /// salon_costmap publishes for it and mppi_controller's command.
    fn frame(&mut self, image: Image, info: CameraInfo, now_ns: i64) {
        let features = self.features(&info);
        self.salon
            .on_features(&features)
            .expect("a well-formed FeatureMap");
        self.salon.update(now_ns);
        let costmap = self.salon.costmap();
        self.mppi
            .on_costmap(&costmap, wall_ns(now_ns))
            .expect("salon_costmap's map");
        let scores = self.scores(&image.header);
        self.frontier.on_scores(&scores).expect("valid scores");
        let command = self.mppi.tick(now_ns, wall_ns(now_ns)).command;
        let compressed = self.compressed(&image);
        for msg in [
            Msg::Image(image),
            Msg::Compressed(compressed),
            Msg::CameraInfo(Box::new(info)),
            Msg::Features(features),
            Msg::Scores(scores),
            Msg::CostMap(costmap),
            Msg::Command(command),
        ] {
            self.push(now_ns, msg);
        }
        self.frames += 1;
    }

    /// png and jpeg in turn, as image_transport's compressed plugin writes them.
    fn compressed(&self, image: &Image) -> CompressedImage {
        let rgb = Frame::from_image(image)
            .expect("viking_sim's rgb8")
            .to_rgb_image();
        let (format, kind) = if self.frames.is_multiple_of(2) {
            ("png", image::ImageFormat::Png)
        } else {
            ("rgb8; jpeg compressed rgb8", image::ImageFormat::Jpeg)
        };
        let mut data = Vec::new();
        rgb.write_to(&mut Cursor::new(&mut data), kind)
            .expect("an encodable image");
        CompressedImage {
            header: image.header.clone(),
            format: format.into(),
            data,
        }
    }

    fn features(&mut self, info: &CameraInfo) -> FeatureMap {
        let [w, h] = MODEL_INPUT.map(|v| v / PATCH);
        let mut camera_info =
            Placement::new([info.width, info.height], MODEL_INPUT, Fit::Crop).camera_info(info);
        camera_info.header = info.header.clone();
        let map = FeatureMap {
            header: info.header.clone(),
            model_id: "fuzz_seeded".into(),
            channels: CHANNELS,
            height: h,
            width: w,
            stride: PATCH,
            camera_info,
            encoding: FeatureMap::ENCODING_FLOAT32,
            data: (0..CHANNELS * h * w)
                .map(|_| self.values.random_range(-1.0..1.0))
                .collect(),
            data_f16: Vec::new(),
        };
        if self.frames.is_multiple_of(2) {
            map
        } else {
            map.into_f16()
        }
    }

    /// affordance_head's layout (its default bins), NaN for the outer bins (outside the field of view).
    fn scores(&mut self, header: &Header) -> HeadingScores {
        let bins = affordance_head::HeadParams::default()
            .bins()
            .expect("default bins");
        HeadingScores {
            header: Header {
                stamp: header.stamp.clone(),
                frame_id: messages::BASE_LINK.into(),
            },
            angle_min: bins.centre(0) as f32,
            angle_increment: bins.increment() as f32,
            scores: (0..bins.count)
                .map(|k| {
                    if k < 16 || k >= bins.count - 16 {
                        f32::NAN
                    } else {
                        self.values.random_range(0.0..1.0)
                    }
                })
                .collect(),
        }
    }
}
