//! `farsight record`: demonstration drives in a simulated world, logged to rosbag2 bags with the world's
//! satellite image and DEM beside them (the inputs of `farsight prior` and `farsight label`).

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use farsight_courses::planner::{inflate_lethal, true_traversability};
use farsight_record::{ExpertNoise, Perception, RecordParams, pick_drives, record_drive};
use farsight_sensors::{Camera, Intrinsics, Pose};
use farsight_world::products::{
    SatelliteParams, satellite_image, write_grid_geotiff, write_satellite_geotiff,
};
use farsight_world::truth::true_cost;
use farsight_world::{WorldParams, generate};
use radio_features::{RadioFeatures, RadioParams};
use salon_costmap::{SalonCostmap, SalonParams, params::MountParams};

use farsight_prior::layers::Layer;

use crate::prior::create_dir;
use crate::progress::bar;

/// Record expert demonstrations in a simulated world (camera, LiDAR, IMU, odometry, GPS, features, cost maps)
#[derive(Debug, Args)]
pub struct RecordCommand {
    /// Seed of the procedural world
    #[arg(long, default_value_t = 1)]
    world_seed: u64,
    /// A YAML file of world parameters (farsight_world::WorldParams keys; `seed` is --world-seed's)
    #[arg(long)]
    world_params: Option<PathBuf>,
    /// Number of drives
    #[arg(long, default_value_t = 3)]
    drives: usize,
    /// Straight-line distance from start to goal [m], at least
    #[arg(long, default_value_t = 150.0)]
    min_distance: f64,
    /// ... and at most
    #[arg(long, default_value_t = 300.0)]
    max_distance: f64,
    /// Seed of the starts, goals and the expert's wandering
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[arg(long, value_enum, default_value_t = CameraChoice::Viking)]
    camera: CameraChoice,
    #[arg(long, default_value_t = 2)]
    camera_hz: u32,
    #[arg(long, default_value_t = 2)]
    lidar_hz: u32,
    #[arg(long, default_value_t = 4.0)]
    speed: f64,
    /// Standard deviation of the expert's sideways wandering [m]
    #[arg(long, default_value_t = 0.6)]
    lateral_noise: f64,
    /// Each drive ends after this long [s]
    #[arg(long, default_value_t = 200.0)]
    time_limit: f64,
    /// radio_features' parameter file (the model and its input size as the graph runs it)
    #[arg(long, default_value = "params/radio_features.yaml")]
    radio_params: PathBuf,
    #[arg(long, default_value = "params/salon_costmap.yaml")]
    salon_params: PathBuf,
    /// VFM input size [px], as sim.launch.yaml's vfm_width × vfm_height
    #[arg(long, default_value_t = 224)]
    vfm_width: i64,
    #[arg(long, default_value_t = 126)]
    vfm_height: i64,
    /// Output folder: world.yaml, satellite.tif, dem.tif, camera.json, drives.json, drive_NN/ bags
    #[arg(short, long)]
    out: PathBuf,
}

/// The camera on the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CameraChoice {
    /// TartanDrive 2.0's camera binned to 512×272 (fx 238.8: 94° across) at the Viking's roll cage, 1.6 m up
    Viking,
    /// Another vehicle's (an OOD camera): a narrow lens like ORFD's, 512×288 with a 47° field of view (fx
    /// 594), 2.0 m up, pitched 8° down
    Narrow,
}

impl CameraChoice {
    fn camera(self) -> Camera {
        match self {
            Self::Viking => Camera {
                intrinsics: Intrinsics::tartan_drive().downscaled(2),
                ..Camera::default()
            },
            Self::Narrow => Camera {
                intrinsics: Intrinsics {
                    width: 512,
                    height: 288,
                    fx: 594.0,
                    fy: 594.0,
                    cx: 255.5,
                    cy: 143.5,
                },
                mount: Pose::new(1.2, 0.0, 2.0, 0.0, 0.14, 0.0),
                ..Camera::default()
            },
        }
    }
}

/// The true traversability (1 − cost, lethal 0) on the satellite image's pixels, for evaluation only: the
/// label pipeline must plan on the prior, `farsight eval` judges against this.
fn write_truth(
    out: &std::path::Path,
    world: &farsight_world::World,
    truth: &farsight_world::Grid<f32>,
) -> anyhow::Result<()> {
    let satellite = crate::prior::read_satellite(&out.join("satellite.tif"))?;
    let frame = farsight_vehicle::geodesy::EnuFrame::new(world.origin);
    let (w, h) = (
        satellite.georef.width as usize,
        satellite.georef.height as usize,
    );
    let data = true_traversability(truth, [w, h], |p| satellite.georef.pixel_to_enu(&frame, p));
    let dir = out.join("truth");
    create_dir(&dir)?;
    let layer = Layer::new(w, h, data)?;
    layer.write_npy(&dir.join("traversability.npy"))?;
    farsight_prior::layers::write_png(
        &dir.join("traversability.png"),
        &layer.traversability_image(),
    )?;
    Ok(())
}

/// A node's parameters from its ROS 2 parameter file, validated as the node would.
pub fn load_params<P: farsight_node::NodeParams>(
    node: &str,
    file: &std::path::Path,
) -> anyhow::Result<P> {
    let argv = ["--ros-args", "--params-file", &file.display().to_string()].map(String::from);
    let (ros, _) = ros2args::parse_ros2_args(&argv)?;
    let (params, _) = farsight_node::params::load::<P>(node, &ros)
        .with_context(|| format!("{node} parameters"))?;
    Ok(params)
}

impl RecordCommand {
    pub fn run(self) -> anyhow::Result<()> {
        if self.drives == 0 || !(self.min_distance > 0.0 && self.min_distance < self.max_distance) {
            bail!(
                "--drives must be at least 1 and 0 < --min-distance {} < --max-distance {}",
                self.min_distance,
                self.max_distance
            );
        }
        let mut world_params = match &self.world_params {
            Some(file) => {
                let text = std::fs::read_to_string(file)
                    .with_context(|| format!("cannot read {}", file.display()))?;
                serde_saphyr::from_str::<WorldParams>(&text)
                    .with_context(|| format!("{}: not world parameters", file.display()))?
            }
            None => WorldParams::default(),
        };
        world_params.seed = self.world_seed;
        let generated = generate(&world_params).map_err(|e| anyhow::anyhow!("world: {e}"))?;
        create_dir(&self.out)?;
        let world = Arc::new(generated.world.clone());
        let write = |name: &str, text: String| {
            let path = self.out.join(name);
            std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
        };
        write("world.yaml", serde_saphyr::to_string(&world_params)?)?;
        write_satellite_geotiff(
            &self.out.join("satellite.tif"),
            &world,
            &satellite_image(&world, &SatelliteParams::default()),
        )?;
        write_grid_geotiff(
            &self.out.join("dem.tif"),
            &world.heights,
            world.origin,
            "height_m",
        )?;
        let camera = self.camera.camera();
        let m = camera.mount;
        write(
            "camera.json",
            serde_json::to_string_pretty(&serde_json::json!({
                "camera": format!("{:?}", self.camera).to_lowercase(),
                "mount_xyz": [m.x, m.y, m.z],
                "mount_rpy": [m.roll, m.pitch, m.yaw],
            }))?,
        )?;

        let truth = true_cost(&world, world_params.lethal_slope_rad);
        write_truth(&self.out, &world, &truth)?;
        let inflated = inflate_lethal(
            &truth,
            farsight_courses::ProtocolParams::default().vehicle_radius_m,
        );
        let drives = pick_drives(
            &generated,
            &inflated,
            self.drives,
            self.min_distance,
            self.max_distance,
            self.seed,
        )?;
        let mut radio: RadioParams = load_params("/radio_features", &self.radio_params)?;
        radio.input_width = self.vfm_width;
        radio.input_height = self.vfm_height;
        radio.half = true;
        let mut salon: SalonParams = load_params("/salon_costmap", &self.salon_params)?;
        salon.camera_mount = MountParams {
            x: m.x,
            y: m.y,
            z: m.z,
            roll: m.roll,
            pitch: m.pitch,
            yaw: m.yaw,
        };
        let mut report = Vec::new();
        for (i, (drive, field)) in drives.iter().enumerate() {
            let mut perception = Perception {
                radio: RadioFeatures::new(radio.clone())
                    .with_context(|| format!("loading {}", radio.model_path))?,
                salon: SalonCostmap::new(salon.clone()),
            };
            let params = RecordParams {
                camera,
                camera_hz: self.camera_hz,
                lidar_hz: self.lidar_hz,
                speed_mps: self.speed,
                noise: ExpertNoise {
                    lateral_m: self.lateral_noise,
                    ..ExpertNoise::default()
                },
                seed: self.seed * 1000 + i as u64,
                time_limit_s: self.time_limit,
                ..RecordParams::default()
            };
            let progress = bar(
                self.time_limit as u64,
                &format!("drive {}/{}", i + 1, drives.len()),
            );
            let bag = self.out.join(format!("drive_{i:02}"));
            let summary = record_drive(
                world.clone(),
                field,
                drive,
                &params,
                &mut perception,
                &bag,
                &mut |t| progress.set_position(t as u64),
            )
            .with_context(|| format!("recording {}", bag.display()))?;
            progress.finish_and_clear();
            eprintln!(
                "{}: {} after {:.0} s, {:.0} m driven (optimal {:.0} m), {} images, {} cost maps",
                bag.display(),
                if summary.reached_goal {
                    "goal reached"
                } else {
                    "time limit"
                },
                summary.duration_s,
                summary.driven_m,
                drive.optimal_length_m,
                summary.images,
                summary.costmaps
            );
            report.push(serde_json::json!({ "bag": bag, "drive": drive, "summary": summary }));
        }
        write("drives.json", serde_json::to_string_pretty(&report)?)?;
        Ok(())
    }
}
