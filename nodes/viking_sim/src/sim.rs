//! The simulation loop's pure core: commands in, the world stepped in whole steps of integer time, and the
//! messages due at each step out. The same commands at the same steps give bit-identical outputs.

use std::time::Duration;

use farsight_msgs::{
    ackermann_msgs::msg::AckermannDriveStamped,
    nav_msgs::msg::Odometry,
    rosgraph_msgs::msg::Clock,
    sensor_msgs::msg::{CameraInfo, Image, Imu as ImuMsg, NavSatFix, PointCloud2},
};
use farsight_sensors::{Camera, Intrinsics, Lidar, Pose, Scene, point_cloud2};
use farsight_vehicle::{
    DriveCommand, Gps, GpsParams, Imu, ImuParams, OdometryParams, Vehicle, VehicleEvent,
    VehicleParams, VehicleState,
};

use crate::episode::{Episode, EpisodeError, Judgement};
use crate::messages::{self, CAMERA_OPTICAL, LIDAR_LINK};
use crate::params::SimParams;
use crate::scenario::Scenario;
use crate::schedule::{Schedule, Stream};

/// One message the simulator publishes.
#[derive(Debug, Clone)]
pub enum Output {
    Clock(Clock),
    Imu(ImuMsg),
    /// Boxed: odometry's two 6×6 covariances would make every other output as large.
    Odometry(Box<Odometry>),
    Gps(NavSatFix),
    Camera(Image, CameraInfo),
    Lidar(PointCloud2),
    /// Evaluation only (`true_costmap`): the true cost around the vehicle, with each LiDAR scan.
    TrueCostMap(Box<farsight_msgs::CostMap>),
}

/// Something that happened while stepping, for the shell to log.
#[derive(Debug)]
pub enum SimEvent {
    Vehicle(VehicleEvent),
    /// The operator put the vehicle back on the right route.
    Intervention(farsight_courses::Intervention),
    EpisodeFinished(farsight_courses::Outcome, Vec<std::path::PathBuf>),
    EpisodeFailed(EpisodeError),
}

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("vehicle: {0}")]
    Vehicle(String),
    #[error("/viking/cmd: {0}")]
    Command(String),
    #[error("{0}")]
    Episode(#[from] EpisodeError),
}

/// The simulated Viking in its world.
pub struct Sim {
    schedule: Schedule,
    scene: Scene,
    vehicle: Vehicle,
    imu: Imu,
    gps: Gps,
    odometry: OdometryParams,
    camera: Camera,
    lidar: Lidar,
    episode: Option<Episode>,
    step: u64,
    true_costmap: bool,
}

fn camera_for(name: &str) -> Camera {
    let factor = match name {
        "1024x544" => 1,
        "256x136" => 4,
        _ => 2,
    };
    Camera {
        intrinsics: Intrinsics::tartan_drive().downscaled(factor),
        ..Camera::default()
    }
}

impl Sim {
    pub fn new(params: &SimParams, scenario: &Scenario) -> Result<Self, SimError> {
        let rates = [
            params.step_hz,
            params.imu_hz,
            params.odom_hz,
            params.gps_hz,
            params.camera_hz,
            params.lidar_hz,
        ]
        .map(|r| r as u32);
        let schedule = Schedule::new(rates[0], rates);
        let world = scenario.world.clone();
        let vehicle = Vehicle::new(
            VehicleParams::default(),
            &world,
            scenario.start,
            Duration::ZERO,
        )
        .map_err(|e| SimError::Vehicle(e.to_string()))?;
        let seed = params.noise_seed as u64;
        let imu = Imu::new(
            ImuParams {
                rate_hz: params.imu_hz as f64,
                ..Default::default()
            },
            seed,
        )
        .map_err(|e| SimError::Vehicle(e.to_string()))?;
        let gps = Gps::new(
            GpsParams {
                rate_hz: params.gps_hz as f64,
                ..Default::default()
            },
            world.origin,
            seed + 1,
        )
        .map_err(|e| SimError::Vehicle(e.to_string()))?;
        Ok(Self {
            schedule,
            scene: Scene::new(world),
            vehicle,
            imu,
            gps,
            odometry: OdometryParams::default(),
            camera: camera_for(&params.camera),
            lidar: Lidar::default(),
            episode: match &scenario.course {
                Some(course) => Some(Episode::new(
                    course,
                    scenario.world.clone(),
                    std::path::Path::new(&params.report_dir),
                    params.report_every_s,
                )?),
                None => None,
            },
            step: 0,
            true_costmap: params.true_costmap,
        })
    }

    pub fn time(&self) -> Duration {
        Duration::from_nanos(self.schedule.time_ns(self.step) as u64)
    }

    pub fn state(&self) -> &VehicleState {
        self.vehicle.state()
    }

    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Replaces the camera (intrinsics and mount), e.g. the other camera of an out-of-distribution recording.
    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = camera;
    }

    /// The episode being judged, when the scenario is a course.
    pub fn episode(&self) -> Option<&Episode> {
        self.episode.as_ref()
    }

    /// A drive command, taking effect now. A command with a non-finite field is refused whole, naming the
    /// field, so the watchdog stops the vehicle rather than it driving on garbage.
    pub fn command(&mut self, msg: &AckermannDriveStamped) -> Result<(), SimError> {
        let d = &msg.drive;
        for (name, value) in [
            ("steering_angle", d.steering_angle),
            ("steering_angle_velocity", d.steering_angle_velocity),
            ("speed", d.speed),
            ("acceleration", d.acceleration),
        ] {
            if !value.is_finite() {
                return Err(SimError::Command(format!(
                    "drive.{name} is {value}; command ignored"
                )));
            }
        }
        let command = DriveCommand {
            steering_angle: f64::from(d.steering_angle),
            steering_angle_velocity: f64::from(d.steering_angle_velocity.abs()),
            speed: f64::from(d.speed),
            acceleration: f64::from(d.acceleration.abs()),
        };
        self.vehicle
            .command(command, self.time())
            .map_err(|e| SimError::Command(e.to_string()))
    }

    /// Lockstep: the graph answered a camera frame `latency` (wall clock) after it was sent; the episode
    /// report gives the distribution (the camera → command latency of this machine's graph).
    pub fn observe_answer(&mut self, latency: std::time::Duration) {
        if let Some(episode) = &mut self.episode {
            episode.observe_answer(latency.as_secs_f64());
        }
    }

    /// The graph's cost map, judged against the true cost for the episode report (on a course).
    pub fn observe_costmap(&mut self, map: &farsight_msgs::CostMap) {
        let t = self.time().as_secs_f64();
        if let Some(episode) = &mut self.episode {
            episode.observe_costmap(t, map);
        }
    }

    /// The messages due now (at step 0: everything), without advancing.
    pub fn outputs(&mut self) -> Vec<Output> {
        let now = self.time();
        let due: Vec<Stream> = self.schedule.due(self.step).collect();
        let state = *self.vehicle.state();
        let mut outputs: Vec<Output> = due
            .iter()
            .map(|&stream| self.output(stream, now, &state))
            .collect();
        if let Some(episode) = self.episode.as_ref().filter(|_| self.true_costmap)
            && due.contains(&Stream::Lidar)
        {
            let header = messages::header(now, messages::ODOM);
            outputs.push(Output::TrueCostMap(Box::new(
                episode.true_local_map(state.x, state.y, header),
            )));
        }
        outputs
    }

    /// Advances one step; returns what happened on the way (vehicle events, and on a course the episode's
    /// interventions, after which the vehicle stands where the operator put it).
    pub fn advance(&mut self) -> Vec<SimEvent> {
        self.step += 1;
        let until = self.time();
        let mut events: Vec<SimEvent> = self
            .vehicle
            .advance_to(self.scene.world(), until)
            .into_iter()
            .map(SimEvent::Vehicle)
            .collect();
        if let Some(episode) = &mut self.episode {
            let s = self.vehicle.state();
            match episode.judge(
                until.as_secs_f64(),
                farsight_world::Pose2 {
                    x: s.x,
                    y: s.y,
                    yaw: s.yaw,
                },
            ) {
                Ok(Judgement::Continue) => {}
                Ok(Judgement::Intervention(i)) => {
                    if let Err(e) = self.vehicle.place(self.scene.world(), i.reset_to) {
                        events.push(SimEvent::EpisodeFailed(EpisodeError::Unplannable {
                            course: "reset".into(),
                            reason: e.to_string(),
                        }));
                    }
                    events.push(SimEvent::Intervention(i));
                }
                Ok(Judgement::Finished(outcome, files)) => {
                    events.push(SimEvent::EpisodeFinished(outcome, files))
                }
                Err(e) => events.push(SimEvent::EpisodeFailed(e)),
            }
        }
        events
    }

    fn output(&mut self, stream: Stream, now: Duration, state: &VehicleState) -> Output {
        let pose = Pose::new(
            state.x,
            state.y,
            state.z,
            state.roll,
            state.pitch,
            state.yaw,
        );
        match stream {
            Stream::Clock => Output::Clock(Clock {
                clock: messages::time(now),
            }),
            Stream::Imu => Output::Imu(messages::imu(&self.imu.sample(state))),
            Stream::Odometry => {
                Output::Odometry(Box::new(messages::odometry(&self.odometry.reading(state))))
            }
            Stream::Gps => Output::Gps(messages::nav_sat_fix(&self.gps.sample(state))),
            Stream::Camera => {
                let frame = self.camera.render(&self.scene, &pose);
                let header = messages::header(now, CAMERA_OPTICAL);
                let k = self.camera.intrinsics;
                let info = CameraInfo {
                    header: header.clone(),
                    height: k.height,
                    width: k.width,
                    distortion_model: "plumb_bob".into(),
                    d: vec![0.0; 5],
                    k: k.k(),
                    r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                    p: k.p(),
                    ..Default::default()
                };
                let image = Image {
                    header,
                    height: frame.height,
                    width: frame.width,
                    encoding: "rgb8".into(),
                    is_bigendian: 0,
                    step: frame.width * 3,
                    data: frame.rgb,
                };
                Output::Camera(image, info)
            }
            Stream::Lidar => Output::Lidar(point_cloud2(
                &self.lidar.scan(&self.scene, &pose),
                messages::header(now, LIDAR_LINK),
            )),
        }
    }
}
