//! `farsight eval`: the paper's offline evaluation (Tables I and II) of trained decoders on simulated
//! datasets. The predictions come from the deployed cores (affordance_head's decoder and eq. 8,
//! frontier_selector's V_k); the ground truth from the simulator's privileged knowledge, which only
//! evaluation reads: the true traversability (`truth/`), the world (for the renderer's per-pixel ground
//! points) and the drives' goals.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use affordance_head::{AffordanceHead, CameraMount, HeadParams, OrtDecoder};
use anyhow::{Context, bail};
use clap::Args;
use farsight_bag::BagReader;
use farsight_eval::{
    GoalTask, PathOutcome, PathRaster, PixelTruth, Report, Settings, SplitTally, ground_truth_mask,
};
use farsight_fmm::{Grid, Point, TravelTime, travel_time_from_point};
use farsight_label::frontier::FrontierRule;
use farsight_label::sample::{LabelParams, PoseLabels, PriorView, frontier_scores};
use farsight_msgs::FeatureMap;
use farsight_msgs::sensor_msgs::msg::CameraInfo;
use farsight_prior::layers::Layer;
use farsight_prior::registration::{LogTopics, Track, read_track};
use farsight_sensors::{Camera, Pose, Scene};
use farsight_vehicle::geodesy::EnuFrame;
use farsight_world::{Pose2, WorldParams, generate};
use frontier_selector::geometry::wrap;
use frontier_selector::values::{Layout, frontier_values};
use serde::Deserialize;

use crate::features::{CameraFile, DatasetInfo, FeatureCache, read_index, read_json};
use crate::prior::read_satellite;
use crate::progress::bar;

/// Goal-conditioned columns without a decoder: driving at the goal; the selection fed with the true labels
/// A*_k = P_k·C*_k; with the true P_k alone, which picks the true frontier nearest the goal heading; and the
/// true frontier with the least true regret (what choosing among the true frontiers can at best achieve); and
/// the heading in view with the least true regret, the bound of every rule that chooses among the camera's bins.
const BASELINES: [&str; 5] = ["NFE", "True A*", "True P", "Best frontier", "Best in view"];

/// Evaluate decoders against the simulator's ground truth: Markdown tables, JSON and PNG charts
#[derive(Debug, Args)]
pub struct EvalCommand {
    /// NAME=DATASET[,DATASET...]: labelled datasets with cached features (`farsight label`, `farsight features`)
    /// inside the world folders `farsight record` wrote
    #[arg(long = "split", required = true)]
    splits: Vec<String>,
    /// NAME=DECODER.onnx, in the tables' column order (the NFE baseline is added)
    #[arg(long = "model", required = true)]
    models: Vec<String>,
    /// The controller's horizon H [m] (frontier_selector's horizon_m)
    #[arg(long, default_value_t = 20.0)]
    horizon: f64,
    /// σ of the goal Gaussian D_k [rad] (frontier_selector's goal_sigma_rad)
    #[arg(long, default_value_t = 0.5)]
    goal_sigma: f64,
    /// A bin or pixel is predicted a frontier at this fraction (in (0, 1]) of the sample's largest score
    #[arg(long, default_value_t = 0.5)]
    threshold: f64,
    /// A predicted bin this many bins from a true frontier bin (and the other way round) counts as found
    #[arg(long, default_value_t = 2)]
    tolerance_bins: usize,
    /// Pixels whose ground point is this close to a viable frontier path are positives [m]
    #[arg(long, default_value_t = 1.5)]
    path_half_width: f64,
    /// Table I's far field: the ground beyond this distance from the vehicle [m]
    #[arg(long, default_value_t = 20.0)]
    far_field_m: f64,
    /// Evaluate one sample in this many
    #[arg(long, default_value_t = 1)]
    every: usize,
    #[arg(short, long)]
    out: PathBuf,
}

#[derive(Debug, Deserialize)]
struct Row {
    row: usize,
    bag: PathBuf,
    stamp_ns: i64,
}

#[derive(Debug, Deserialize)]
struct DriveEntry {
    bag: PathBuf,
    drive: farsight_record::Drive,
}

fn named(arg: &str, what: &str) -> anyhow::Result<(String, String)> {
    let (name, value) = arg
        .split_once('=')
        .with_context(|| format!("{what} `{arg}`: expected NAME=VALUE"))?;
    Ok((name.to_owned(), value.to_owned()))
}

/// Everything of one world that evaluation needs, in the satellite pixel grid (x east, y south, metres).
struct WorldTruth {
    scene: Scene,
    frame: EnuFrame,
    georef: farsight_satellite::Georef,
    truth: Layer,
    pixel_m: f64,
    camera_mount: Pose,
    /// Each drive's goal by its bag's folder name: drives.json and the index may name the bags by other
    /// paths (relative or absolute, or the folder moved since), but a drive's folder name is its own.
    goals: HashMap<std::ffi::OsString, [f64; 2]>,
}

impl WorldTruth {
    fn load(dir: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(dir.join("world.yaml")).with_context(|| {
            format!(
                "{}: no world.yaml (`farsight record` writes it)",
                dir.display()
            )
        })?;
        let params: WorldParams = serde_saphyr::from_str(&text)?;
        let world = generate(&params)
            .map_err(|e| anyhow::anyhow!("world: {e}"))?
            .world;
        let satellite = read_satellite(&dir.join("satellite.tif"))?;
        let truth = Layer::read_npy(&dir.join("truth/traversability.npy"))?;
        let camera: CameraFile = read_json(&dir.join("camera.json"))?;
        let [x, y, z] = camera.mount_xyz;
        let [roll, pitch, yaw] = camera.mount_rpy;
        let drives: Vec<DriveEntry> = read_json(&dir.join("drives.json"))?;
        let [gx, gy] = satellite.georef.pixel_size_m();
        Ok(Self {
            frame: EnuFrame::new(world.origin),
            scene: Scene::new(std::sync::Arc::new(world)),
            georef: satellite.georef,
            truth,
            pixel_m: 0.5 * (gx + gy),
            camera_mount: Pose::new(x, y, z, roll, pitch, yaw),
            goals: drives
                .into_iter()
                .filter_map(|d| Some((d.bag.file_name()?.to_owned(), d.drive.goal)))
                .collect(),
        })
    }

    /// ENU metres → satellite pixel coordinates (corners at integers).
    fn pixel(&self, enu: [f64; 2]) -> [f64; 2] {
        self.georef.enu_to_pixel(&self.frame, enu)
    }

    /// ENU → the FMM grid's metres (the node of pixel (c, r) at (c·dx, r·dx)).
    fn grid_point(&self, enu: [f64; 2]) -> [f64; 2] {
        let [c, r] = self.pixel(enu);
        [(c - 0.5) * self.pixel_m, (r - 0.5) * self.pixel_m]
    }

    fn view(&self) -> PriorView<'_> {
        PriorView {
            width: self.truth.width,
            height: self.truth.height,
            pixel_m: self.pixel_m,
            traversability: &self.truth.data,
        }
    }
}

impl EvalCommand {
    pub fn run(self) -> anyhow::Result<()> {
        if self.every == 0
            || self.horizon.is_nan()
            || self.horizon <= 0.0
            || self.threshold.is_nan()
            || self.threshold <= 0.0
            || self.threshold > 1.0
            || self.far_field_m.is_nan()
            || self.far_field_m < 0.0
        {
            bail!(
                "--every ≥ 1, --horizon > 0, --threshold in (0, 1] and --far-field-m ≥ 0 are required"
            );
        }
        let models: Vec<(String, String)> = self
            .models
            .iter()
            .map(|m| named(m, "--model"))
            .collect::<Result<_, _>>()?;
        let splits: Vec<(String, String)> = self
            .splits
            .iter()
            .map(|s| named(s, "--split"))
            .collect::<Result<_, _>>()?;
        crate::prior::create_dir(&self.out)?;
        let mut results = Vec::new();
        for (split, datasets) in &splits {
            let mut tally = SplitTally::new(models.len(), BASELINES.len());
            for dataset in datasets.split(',') {
                self.evaluate_dataset(Path::new(dataset), &models, &mut tally)
                    .with_context(|| format!("split {split}: {dataset}"))?;
            }
            results.push((split.clone(), tally));
        }
        let names: Vec<&str> = models.iter().map(|(n, _)| n.as_str()).collect();
        let settings = Settings {
            threshold: self.threshold,
            tolerance_bins: self.tolerance_bins,
            far_field_m: self.far_field_m,
        };
        let report = Report::new(&names, &BASELINES, &results, settings)?;
        let markdown = report.markdown();
        std::fs::write(self.out.join("tables.md"), &markdown)?;
        std::fs::write(
            self.out.join("metrics.json"),
            serde_json::to_string_pretty(&report.metrics)?,
        )?;
        for (file, chart) in report.charts()? {
            chart.save(self.out.join(file))?;
        }
        println!("{markdown}");
        eprintln!("tables, metrics.json and charts → {}", self.out.display());
        Ok(())
    }

    fn evaluate_dataset(
        &self,
        dataset: &Path,
        models: &[(String, String)],
        tally: &mut SplitTally,
    ) -> anyhow::Result<()> {
        let world_dir = dataset
            .parent()
            .with_context(|| format!("{}: not inside a world folder", dataset.display()))?;
        let world = WorldTruth::load(world_dir)?;
        let info: DatasetInfo = read_json(&dataset.join("dataset.json"))?;
        let cache: FeatureCache = read_json(&dataset.join("features.json"))?;
        let features: ndarray::Array4<f32> = ndarray_npy::read_npy(dataset.join("features.npy"))
            .with_context(|| format!("{}/features.npy", dataset.display()))?;
        let labels: ndarray::Array3<f32> = ndarray_npy::read_npy(dataset.join("labels.npy"))
            .with_context(|| format!("{}/labels.npy", dataset.display()))?;
        let rows: Vec<Row> = read_index(dataset)?;
        if features.shape()[0] != rows.len() || labels.shape()[0] != rows.len() {
            bail!(
                "{}: {} index rows, {} feature maps, {} label rows",
                dataset.display(),
                rows.len(),
                features.shape()[0],
                labels.shape()[0]
            );
        }
        let bins = info.bins.heading_bins();
        let layout = Layout {
            angle_min: bins.centre(0) as f32,
            angle_increment: bins.increment() as f32,
            count: bins.count,
        };
        let [roll, pitch, yaw] = info.camera_mount_rpy;
        let mut heads = models
            .iter()
            .map(|(name, path)| {
                let params = HeadParams {
                    decoder_path: path.clone(),
                    heading_bins: bins.count as i64,
                    heading_min: bins.min,
                    heading_max: bins.max,
                    camera_mount: CameraMount { roll, pitch, yaw },
                    ..HeadParams::default()
                };
                let decoder = OrtDecoder::load(Path::new(path), 2, "")
                    .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
                Ok(AffordanceHead::new(&params, decoder))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let hit_camera = cache.heatmap_camera(world.camera_mount);
        let grid = Grid::new(world.truth.width, world.truth.height, world.pixel_m)?;
        let speed: Vec<f64> = world.truth.data.iter().map(|&t| f64::from(t)).collect();
        let mut tracks: HashMap<PathBuf, Track> = HashMap::new();
        let mut to_goal: HashMap<PathBuf, Option<TravelTime>> = HashMap::new();
        let progress = bar(rows.len() as u64, &format!("eval {}", dataset.display()));
        let mut skipped = 0usize;
        for (i, row) in rows.iter().enumerate() {
            progress.set_position(i as u64);
            if i % self.every != 0 {
                continue;
            }
            if !tracks.contains_key(&row.bag) {
                let reader = BagReader::open(&row.bag)?;
                let topics = LogTopics {
                    odometry: "/odom".into(),
                    gps: "/gps/fix".into(),
                    costmap: String::new(),
                };
                tracks.insert(row.bag.clone(), read_track(&reader, &topics)?.0);
            }
            // The simulator's odometry is the true pose in the world's ENU frame.
            let Some(pose) = tracks[&row.bag].at(row.stamp_ns) else {
                continue;
            };
            let visible: Vec<bool> = (0..bins.count)
                .map(|b| labels[[row.row, 0, b]].is_finite())
                .collect();
            let label_params = LabelParams {
                radius_m: info.radius_m,
                cell_m: info.cell_m,
                goals: info.goals,
                rule: FrontierRule {
                    bins,
                    visible_bins: visible.clone(),
                    min_distance_m: info.min_distance_m,
                },
            };
            // A pose the true map calls impassable (the vehicle grazing a lethal cell) has no true labels.
            let Ok((truth, true_frontiers)) = frontier_scores(
                &world.view(),
                |p| world.pixel(p),
                [pose.x, pose.y],
                pose.yaw,
                &label_params,
            ) else {
                skipped += 1;
                continue;
            };
            let frontier: Vec<bool> = truth.labels.frontier.iter().map(|&p| p > 0.0).collect();
            let vehicle = pose_on_ground(&world, pose.x, pose.y, pose.yaw)?;
            let mask = self.mask(&world, &hit_camera, &truth, &label_params.rule, &vehicle);
            let map = feature_map(&cache, features.slice(ndarray::s![row.row, .., .., ..]));

            // The goal-conditioned task: the privileged path to the drive's goal, when it is beyond 2H.
            let start = world.grid_point([pose.x, pose.y]);
            let goal = match row
                .bag
                .file_name()
                .and_then(|n| world.goals.get(n))
                .copied()
            {
                Some(g) if (g[0] - pose.x).hypot(g[1] - pose.y) > 2.0 * self.horizon => {
                    if !to_goal.contains_key(&row.bag) {
                        let [x, y] = world.grid_point(g);
                        let times = travel_time_from_point(&grid, &speed, Point { x, y });
                        if let Err(e) = &times {
                            eprintln!(
                                "{}: no goal-conditioned samples (goal at ({:.1}, {:.1})): {e}",
                                row.bag.display(),
                                g[0],
                                g[1]
                            );
                        }
                        to_goal.insert(row.bag.clone(), times.ok());
                    }
                    to_goal[&row.bag].as_ref().and_then(|times| {
                        let global = times.trace(Point {
                            x: start[0],
                            y: start[1],
                        });
                        let global = global.ok()?.iter().rev().map(|q| [q.x, q.y]).collect();
                        let task =
                            GoalTask::new(&grid, &world.truth.data, start, global, self.horizon)
                                .ok()?;
                        let heading = wrap((g[1] - pose.y).atan2(g[0] - pose.x) - pose.yaw);
                        Some((task, heading, times))
                    })
                }
                _ => None,
            };
            // Headings in base_link; the task's grid has y southwards, so they turn the other way there.
            let judge = |(task, _, to_goal): &(GoalTask, f64, &TravelTime), heading: f64| {
                task.judge(-(pose.yaw + heading), to_goal)
            };

            let mut outcomes = Vec::with_capacity(heads.len() + 1);
            for (head, method) in heads.iter_mut().zip(&mut tally.methods) {
                let outputs = head.on_features(&map)?;
                let scores = &outputs.scores.scores;
                method.add_headings(
                    scores,
                    &visible,
                    &frontier,
                    self.threshold,
                    self.tolerance_bins,
                )?;
                let heat: Vec<f32> = outputs
                    .heatmap
                    .data
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    .collect();
                method.add_image(&heat, &mask, self.threshold)?;
                if let Some(goal) = &goal {
                    let (_, k) = frontier_values(&layout, scores, goal.1, self.goal_sigma);
                    outcomes.push(judge(goal, k.map_or(goal.1, |k| layout.centre(k))));
                }
            }
            tally.samples += 1;
            if let Some(goal) = &goal {
                // NFE heads for the goal; the true labels are the selection rule's upper bound: what
                // V_k = A_k·D_k chooses when A is right, with and without the paths' traversability C*.
                outcomes.push(judge(goal, goal.1));
                for truth_scores in [&truth.labels.affordance, &true_frontiers] {
                    let (_, k) = frontier_values(&layout, truth_scores, goal.1, self.goal_sigma);
                    outcomes.push(judge(goal, k.map_or(goal.1, |k| layout.centre(k))));
                }
                // Every heading in view judged once (the true frontiers are among them): the least regret of
                // the frontiers bounds any choice among them, that of all bounds any choice in view.
                let in_view: Vec<(usize, Option<PathOutcome>)> = (0..bins.count)
                    .filter(|&b| visible[b])
                    .map(|b| (b, judge(goal, layout.centre(b))))
                    .collect();
                let least_regret = |keep: &dyn Fn(usize) -> bool| {
                    in_view
                        .iter()
                        .filter(|&&(b, _)| keep(b))
                        .filter_map(|&(_, outcome)| outcome)
                        .min_by(|a, b| a.regret.total_cmp(&b.regret))
                };
                // Without a true frontier in view, as True P, at the goal.
                outcomes.push(least_regret(&|b| frontier[b]).or_else(|| judge(goal, goal.1)));
                outcomes.push(least_regret(&|_| true));
                let half_bin = 0.5 * f64::from(layout.angle_increment);
                let goal_in_view = in_view
                    .iter()
                    .any(|&(b, _)| (layout.centre(b) - goal.1).abs() <= half_bin);
                tally.add_outcomes(&outcomes, goal_in_view);
            }
        }
        progress.finish_and_clear();
        if skipped > 0 {
            eprintln!(
                "{}: {skipped} samples skipped (no true labels: the pose is on impassable ground)",
                dataset.display()
            );
        }
        Ok(())
    }

    /// Table I's truth for one sample: the viable paths up to their frontiers, `path_half_width` wide, seen
    /// through the heatmap's camera from the vehicle.
    fn mask(
        &self,
        world: &WorldTruth,
        camera: &Camera,
        truth: &PoseLabels,
        rule: &FrontierRule,
        vehicle: &Pose,
    ) -> Vec<Option<PixelTruth>> {
        let mut paths = PathRaster::new(world.truth.width, world.truth.height);
        for path in &truth.paths {
            let Some(frontier) = rule.frontier(&truth.crop, &truth.pose, path) else {
                continue;
            };
            let end = path
                .iter()
                .position(|p| *p == frontier.point)
                .unwrap_or(path.len() - 1);
            let pixels: Vec<[f64; 2]> = path[..=end].iter().map(|&p| truth.to_pixel(p)).collect();
            paths.draw(&pixels, self.path_half_width / world.pixel_m);
        }
        let hits = camera
            .render_with_hits(&world.scene, vehicle)
            .hits
            .unwrap_or_default();
        ground_truth_mask(
            &hits,
            &paths,
            |p| world.pixel(p),
            [vehicle.x, vehicle.y],
            self.far_field_m,
        )
    }
}

/// The vehicle's full pose where the simulator would put it (on the ground, tilted with it).
fn pose_on_ground(world: &WorldTruth, x: f64, y: f64, yaw: f64) -> anyhow::Result<Pose> {
    let vehicle = farsight_vehicle::Vehicle::new(
        farsight_vehicle::VehicleParams::default(),
        world.scene.world(),
        Pose2 { x, y, yaw },
        std::time::Duration::ZERO,
    )
    .map_err(|e| anyhow::anyhow!("vehicle at ({x:.1}, {y:.1}): {e}"))?;
    let s = vehicle.state();
    Ok(Pose::new(s.x, s.y, s.z, s.roll, s.pitch, s.yaw))
}

/// A cached feature map as the FeatureMap affordance_head receives.
fn feature_map(cache: &FeatureCache, values: ndarray::ArrayView3<f32>) -> FeatureMap {
    FeatureMap {
        model_id: cache.model_id.clone(),
        channels: cache.channels as u32,
        height: cache.height as u32,
        width: cache.width as u32,
        stride: 14,
        camera_info: CameraInfo {
            width: cache.image_width,
            height: cache.image_height,
            k: cache.k,
            ..Default::default()
        },
        encoding: FeatureMap::ENCODING_FLOAT32,
        data: values.iter().copied().collect(),
        ..Default::default()
    }
}
