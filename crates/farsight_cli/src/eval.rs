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
    Better, Confusion, LocalPlanner, Table, average_precision, heading_error, modified_hausdorff,
    roc_auc, truncate_to_radius,
};
use farsight_fmm::{Grid, Point, TravelTime, travel_time_from_point};
use farsight_label::frontier::{FrontierRule, GridPose};
use farsight_label::sample::{LabelParams, PriorView, label_pose};
use farsight_msgs::FeatureMap;
use farsight_msgs::sensor_msgs::msg::CameraInfo;
use farsight_prior::layers::Layer;
use farsight_prior::registration::{LogTopics, Track, read_track};
use farsight_sensors::{Camera, HitKind, Pose, Scene};
use farsight_vehicle::geodesy::EnuFrame;
use farsight_world::{Pose2, WorldParams, generate};
use frontier_selector::geometry::wrap;
use frontier_selector::values::{Layout, frontier_values};
use serde::Deserialize;

use crate::features::{CameraFile, DatasetInfo, FeatureCache, read_index, read_json};
use crate::prior::read_satellite;
use crate::progress::bar;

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
    /// A bin or pixel is predicted a frontier at this fraction of the image's largest score
    #[arg(long, default_value_t = 0.5)]
    threshold: f64,
    /// Pixels whose ground point is this close to a viable frontier path are positives [m]
    #[arg(long, default_value_t = 1.5)]
    path_half_width: f64,
    /// Evaluate one sample in this many
    #[arg(long, default_value_t = 1)]
    every: usize,
    #[arg(short, long)]
    out: PathBuf,
}

/// Per method and split, everything the tables pool.
#[derive(Debug, Default, Clone)]
struct Tally {
    pixel_scores: Vec<f64>,
    pixel_truth: Vec<bool>,
    pixels: Confusion,
    headings: Confusion,
    heading_errors: Vec<f64>,
    mhd: Vec<f64>,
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
    goals: HashMap<PathBuf, [f64; 2]>,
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
            goals: drives.into_iter().map(|d| (d.bag, d.drive.goal)).collect(),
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

/// The grid frame has y southwards: headings turn the other way.
fn grid_heading(enu_heading: f64) -> f64 {
    -enu_heading
}

impl EvalCommand {
    pub fn run(self) -> anyhow::Result<()> {
        if self.every == 0
            || self.horizon.is_nan()
            || self.horizon <= 0.0
            || !(0.0..=1.0).contains(&self.threshold)
        {
            bail!("--every ≥ 1, --horizon > 0 and --threshold in [0, 1] are required");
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
            let mut tallies = vec![Tally::default(); models.len() + 1];
            for dataset in datasets.split(',') {
                self.evaluate_dataset(Path::new(dataset), &models, &mut tallies)
                    .with_context(|| format!("split {split}: {dataset}"))?;
            }
            results.push((split.clone(), tallies));
        }
        self.write_report(&models, &results)
    }

    fn evaluate_dataset(
        &self,
        dataset: &Path,
        models: &[(String, String)],
        tallies: &mut [Tally],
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
            let here = world.pixel([pose.x, pose.y]);
            let ahead = world.pixel([pose.x + pose.yaw.cos(), pose.y + pose.yaw.sin()]);
            let yaw_px = (here[1] - ahead[1]).atan2(ahead[0] - here[0]);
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
            let Ok(truth) = label_pose(&world.view(), here, yaw_px, &[], &label_params) else {
                skipped += 1;
                continue;
            };
            let mask = ground_truth_mask(
                &world,
                &hit_camera,
                &truth,
                &label_params.rule,
                pose_on_ground(&world, pose.x, pose.y, pose.yaw)?,
                self.path_half_width,
            );
            let map = feature_map(&cache, features.slice(ndarray::s![row.row, .., .., ..]));

            // The goal-conditioned task: the privileged path to the drive's goal, when it is beyond 2H.
            let goal = world.goals.get(&row.bag).copied();
            let start = world.grid_point([pose.x, pose.y]);
            let global = match goal {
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
                    to_goal[&row.bag]
                        .as_ref()
                        .and_then(|times| {
                            times
                                .trace(Point {
                                    x: start[0],
                                    y: start[1],
                                })
                                .ok()
                        })
                        .map(|p| p.iter().rev().map(|q| [q.x, q.y]).collect::<Vec<_>>())
                        .map(|p| (p, (g[1] - pose.y).atan2(g[0] - pose.x)))
                }
                _ => None,
            };
            let planner = global
                .as_ref()
                .map(|_| LocalPlanner::new(&grid, &world.truth.data, start, self.horizon))
                .transpose()
                .ok()
                .flatten();
            let truncated = global
                .as_ref()
                .and_then(|(p, _)| truncate_to_radius(p, start, self.horizon).ok());
            let judge = |tally: &mut Tally, heading_base: f64| {
                let (Some(planner), Some((global, _)), Some(truncated)) =
                    (&planner, &global, &truncated)
                else {
                    return;
                };
                let Ok(local) = planner.plan(grid_heading(pose.yaw + heading_base)) else {
                    return;
                };
                if let Ok(e) = heading_error(&local.path, global, start, self.horizon) {
                    tally.heading_errors.push(e);
                }
                if let Ok(d) = modified_hausdorff(&local.path, &truncated.path) {
                    tally.mhd.push(d);
                }
            };
            let goal_heading = global.as_ref().map(|(_, h)| wrap(h - pose.yaw));

            for (head, tally) in heads.iter_mut().zip(tallies.iter_mut()) {
                let outputs = head.on_features(&map)?;
                let scores = &outputs.scores.scores;
                let best = scores
                    .iter()
                    .filter(|s| s.is_finite())
                    .fold(0.0f32, |m, &s| m.max(s));
                let cut = self.threshold as f32 * best;
                let (pred, actual): (Vec<bool>, Vec<bool>) = (0..bins.count)
                    .filter(|&b| visible[b] && scores[b].is_finite())
                    .map(|b| {
                        (
                            best > 0.0 && scores[b] >= cut,
                            truth.labels.frontier[b] > 0.0,
                        )
                    })
                    .unzip();
                tally.headings += Confusion::from(&pred, &actual)?;
                let heat: Vec<f32> = outputs
                    .heatmap
                    .data
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    .collect();
                let top = heat.iter().fold(0.0f32, |m, &p| m.max(p));
                let (pred, actual): (Vec<bool>, Vec<bool>) = heat
                    .iter()
                    .zip(&mask)
                    .filter_map(|(&p, m)| {
                        m.map(|m| (top > 0.0 && p >= self.threshold as f32 * top, m))
                    })
                    .unzip();
                tally.pixels += Confusion::from(&pred, &actual)?;
                for (&p, m) in heat.iter().zip(&mask) {
                    if let Some(m) = m {
                        tally.pixel_scores.push(f64::from(p));
                        tally.pixel_truth.push(*m);
                    }
                }
                if let Some(goal_heading) = goal_heading {
                    let (_, k) = frontier_values(&layout, scores, goal_heading, self.goal_sigma);
                    judge(tally, k.map_or(goal_heading, |k| layout.centre(k)));
                }
            }
            if let Some(goal_heading) = goal_heading {
                let nfe = tallies.last_mut().expect("NFE's tally");
                judge(nfe, goal_heading);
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

    fn write_report(
        &self,
        models: &[(String, String)],
        results: &[(String, Vec<Tally>)],
    ) -> anyhow::Result<()> {
        let names: Vec<&str> = models.iter().map(|(n, _)| n.as_str()).collect();
        let mut with_nfe = names.clone();
        with_nfe.push("NFE");
        let mut image = Table::new("Environment", &names);
        let mut heading = Table::new("Split - metric type", &with_nfe);
        let mut json = serde_json::Map::new();
        let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        for (split, tallies) in results {
            let models_only = &tallies[..names.len()];
            let row = |f: &dyn Fn(&Tally) -> Option<f64>| -> Vec<Option<f64>> {
                models_only.iter().map(f).collect()
            };
            let auroc = row(&|t| roc_auc(&t.pixel_scores, &t.pixel_truth).ok());
            let auprc = row(&|t| average_precision(&t.pixel_scores, &t.pixel_truth).ok());
            image.push(split, "AUROC", Better::Higher, &auroc)?;
            image.push(split, "AUPRC", Better::Higher, &auprc)?;
            image.push(split, "F1", Better::Higher, &row(&|t| Some(t.pixels.f1())))?;
            image.push(
                split,
                "Precision",
                Better::Higher,
                &row(&|t| Some(t.pixels.precision())),
            )?;
            image.push(
                split,
                "Recall",
                Better::Higher,
                &row(&|t| Some(t.pixels.recall())),
            )?;
            let with_none = |v: Vec<Option<f64>>| -> Vec<Option<f64>> {
                v.into_iter().chain(std::iter::once(None)).collect()
            };
            let group = format!("{split} - classification");
            heading.push(
                &group,
                "F1",
                Better::Higher,
                &with_none(row(&|t| Some(t.headings.f1()))),
            )?;
            heading.push(
                &group,
                "Precision",
                Better::Higher,
                &with_none(row(&|t| Some(t.headings.precision()))),
            )?;
            heading.push(
                &group,
                "Recall",
                Better::Higher,
                &with_none(row(&|t| Some(t.headings.recall()))),
            )?;
            let group = format!("{split} - goal-conditioned");
            let all = |f: &dyn Fn(&Tally) -> Option<f64>| -> Vec<Option<f64>> {
                tallies.iter().map(f).collect()
            };
            heading.push(
                &group,
                "Heading error [rad]",
                Better::Lower,
                &all(&|t| mean(&t.heading_errors)),
            )?;
            heading.push(&group, "MHD [m]", Better::Lower, &all(&|t| mean(&t.mhd)))?;
            let per_method: serde_json::Map<String, serde_json::Value> = with_nfe
                .iter()
                .zip(tallies)
                .map(|(name, t)| {
                    (
                        name.to_string(),
                        serde_json::json!({
                            "pixels": t.pixel_truth.len(),
                            "positive_pixels": t.pixel_truth.iter().filter(|&&m| m).count(),
                            "pixel_confusion": format!("{:?}", t.pixels),
                            "heading_confusion": format!("{:?}", t.headings),
                            "goal_conditioned_samples": t.heading_errors.len(),
                            "heading_error_rad": mean(&t.heading_errors),
                            "mhd_m": mean(&t.mhd),
                        }),
                    )
                })
                .collect();
            json.insert(split.clone(), serde_json::Value::Object(per_method));
        }
        let markdown = format!(
            "## Table I: image-space affordance classification\n\n{}\n\n## Table II: offline frontier estimation\n\n{}\n",
            image.to_markdown(),
            heading.to_markdown()
        );
        std::fs::write(self.out.join("tables.md"), &markdown)?;
        std::fs::write(
            self.out.join("metrics.json"),
            serde_json::to_string_pretty(&json)?,
        )?;
        for (table, metric, file) in [
            (&image, "AUROC", "auroc.png"),
            (&heading, "Recall", "heading_recall.png"),
            (&heading, "Heading error [rad]", "heading_error.png"),
            (&heading, "MHD [m]", "mhd.png"),
        ] {
            table.bar_chart(metric)?.save(self.out.join(file))?;
        }
        println!("{markdown}");
        eprintln!("tables, metrics.json and charts → {}", self.out.display());
        Ok(())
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

/// Per heatmap pixel: `Some(true)` where its ray meets the ground on a viable frontier path (the part from the
/// vehicle to the path's frontier), `Some(false)` on other ground or obstacles, `None` for sky.
fn ground_truth_mask(
    world: &WorldTruth,
    camera: &Camera,
    truth: &farsight_label::sample::PoseLabels,
    rule: &FrontierRule,
    vehicle: Pose,
    half_width_m: f64,
) -> Vec<Option<bool>> {
    // Viable paths rasterised into satellite pixels, widened by the half width.
    let (w, h) = (world.truth.width, world.truth.height);
    let mut on_path = vec![false; w * h];
    let radius_px = half_width_m / world.pixel_m;
    let r = radius_px.ceil() as i64;
    let pose = GridPose {
        position: truth.pose.position,
        yaw: truth.pose.yaw,
    };
    for path in &truth.paths {
        let Some(frontier) = rule.frontier(&truth.crop, &pose, path) else {
            continue;
        };
        let end = path
            .iter()
            .position(|p| *p == frontier.point)
            .unwrap_or(path.len() - 1);
        for pair in path[..=end].windows(2) {
            let (a, b) = (truth.to_pixel(pair[0]), truth.to_pixel(pair[1]));
            let steps = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.5).ceil().max(1.0) as usize;
            for s in 0..=steps {
                let f = s as f64 / steps as f64;
                let p = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                for dr in -r..=r {
                    for dc in -r..=r {
                        if ((dc * dc + dr * dr) as f64).sqrt() > radius_px {
                            continue;
                        }
                        let (c, rr) = (p[0].floor() as i64 + dc, p[1].floor() as i64 + dr);
                        if c >= 0 && rr >= 0 && (c as usize) < w && (rr as usize) < h {
                            on_path[rr as usize * w + c as usize] = true;
                        }
                    }
                }
            }
        }
    }
    let frame = camera.render_with_hits(&world.scene, &vehicle);
    frame
        .hits
        .unwrap_or_default()
        .iter()
        .map(|hit| match hit.kind {
            HitKind::Sky => None,
            HitKind::Trunk | HitKind::Crown => Some(false),
            HitKind::Ground => {
                let [c, r] = world.pixel([f64::from(hit.point[0]), f64::from(hit.point[1])]);
                let inside = c >= 0.0 && r >= 0.0 && (c as usize) < w && (r as usize) < h;
                Some(inside && on_path[r as usize * w + c as usize])
            }
        })
        .collect()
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
