//! The training dataset: for every (n-th) logged camera image, the image, the pose and its heading-space
//! labels. The format (documented in the README):
//!
//! - `dataset.json`: what made it (bins, radius, cell size, camera mount) and how many samples;
//! - `index.jsonl`: one JSON object per sample: `row` in the label arrays, `bag`, `stamp_ns`, `image` (a path
//!   relative to the dataset), `latitude_deg`, `longitude_deg`, `yaw_enu_rad`, `pixel` (satellite col, row),
//!   `demonstrated_heading` (rad in base_link, or null), `paths`, `frontiers`;
//! - `labels.npy`: float32 `[samples, 3, K]`: A*_k, P_k, C*_k (A* NaN outside the field of view);
//! - `images/<row>.png`: the camera image as logged (rgb8);
//! - `previews/<row>.png`: for every `preview_every`-th sample, the paths and frontiers on the satellite crop.

use std::io::Write;
use std::path::{Path, PathBuf};

use farsight_bag::BagReader;
use farsight_heading::{HeadingBins, Mount};
use farsight_msgs::sensor_msgs::msg::{CameraInfo, Image};
use farsight_prior::registration::{Alignment, LogTopics, nanoseconds, read_track};
use farsight_satellite::Georef;
use farsight_vision::{Fit, Frame, Placement};
use image::RgbImage;

use crate::frontier::FrontierRule;
use crate::preview::preview;
use crate::sample::{LabelParams, PriorView, label_pose, pixel_pose};

/// What the dataset reads from each bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DatasetTopics {
    pub log: LogTopics,
    pub image: String,
    pub camera_info: String,
}

impl Default for DatasetTopics {
    fn default() -> Self {
        Self {
            log: LogTopics::default(),
            image: "/camera/image_raw".into(),
            camera_info: "/camera/camera_info".into(),
        }
    }
}

/// How the dataset is made.
#[derive(Debug, Clone)]
pub struct DatasetParams {
    pub radius_m: f64,
    pub cell_m: f64,
    pub goals: usize,
    pub bins: HeadingBins,
    /// camera_link in base_link (affordance_head's `camera_mount`).
    pub mount: Mount,
    pub mount_rpy: [f64; 3],
    pub min_distance_m: f64,
    /// The VFM's input [width, height] and how the image is fitted to it (radio_features' `input_width`,
    /// `input_height`, `fit`): the labels' field of view is the part of the image the model sees.
    pub model_input: [u32; 2],
    pub fit: Fit,
    /// Label one image in this many.
    pub every: usize,
    pub preview_every: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error(transparent)]
    Prior(#[from] farsight_prior::PriorError),
    #[error(transparent)]
    Bag(#[from] farsight_bag::BagError),
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    #[error("{bag}: no {topic} message before the first image: the field of view is unknown")]
    NoCameraInfo { bag: PathBuf, topic: String },
    #[error("{bag}: camera_info: {error}")]
    Camera { bag: PathBuf, error: String },
    #[error("labels: {0}")]
    Labels(String),
}

/// What writing a dataset did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DatasetSummary {
    pub samples: usize,
    /// Images not labelled, each with the reason (no pose at its stamp, off the prior, bad encoding).
    pub skipped: Vec<String>,
    pub alignments: Vec<(PathBuf, f64)>,
}

/// The satellite prior the labels are planned on.
pub struct Prior<'a> {
    pub view: PriorView<'a>,
    pub georef: &'a Georef,
    /// The satellite image, for previews.
    pub rgb: &'a RgbImage,
}

/// Labels every `every`-th image of each bag into `out`.
pub fn write_dataset(
    bags: &[PathBuf],
    topics: &DatasetTopics,
    prior: &Prior,
    params: &DatasetParams,
    out: &Path,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<DatasetSummary, DatasetError> {
    for dir in ["images", "previews"] {
        let d = out.join(dir);
        std::fs::create_dir_all(&d).map_err(|e| DatasetError::Io(d.clone(), e))?;
    }
    let index_path = out.join("index.jsonl");
    let mut index = std::io::BufWriter::new(
        std::fs::File::create(&index_path).map_err(|e| DatasetError::Io(index_path.clone(), e))?,
    );
    let readers = bags
        .iter()
        .map(BagReader::open)
        .collect::<Result<Vec<_>, _>>()?;
    let count_of = |r: &BagReader, topic: &str| {
        r.topics()
            .iter()
            .find(|t| t.topic.name == topic)
            .map_or(0, |t| t.message_count)
    };
    let total: u64 = readers.iter().map(|r| count_of(r, &topics.image)).sum();
    let (mut done, mut rows) = (0u64, Vec::<f32>::new());
    let mut summary = DatasetSummary::default();
    let mut model_camera: Option<CameraInfo> = None;
    for (bag, reader) in bags.iter().zip(&readers) {
        let (track, fixes) = read_track(reader, &topics.log)?;
        let alignment = Alignment::fit(&track, &fixes)?;
        summary.alignments.push((bag.clone(), alignment.rms_m));
        let to_pixel = |p: [f64; 2]| {
            prior
                .georef
                .geodetic_to_pixel(alignment.odom_to_geodetic(p))
        };
        let mut rule: Option<FrontierRule> = None;
        for (i, msg) in reader
            .messages_on(&[&topics.camera_info, &topics.image])?
            .enumerate()
        {
            let msg = msg?;
            if msg.topic.name == topics.camera_info {
                if rule.is_none() {
                    let info = msg.decode::<CameraInfo>()?;
                    let seen =
                        Placement::new([info.width, info.height], params.model_input, params.fit)
                            .camera_info(&info);
                    rule = Some(frontier_rule(&seen, params, bag)?);
                    model_camera.get_or_insert(seen);
                }
                continue;
            }
            done += 1;
            progress(done, total);
            if i % params.every != 0 {
                continue;
            }
            let rule = rule.clone().ok_or_else(|| DatasetError::NoCameraInfo {
                bag: bag.clone(),
                topic: topics.camera_info.clone(),
            })?;
            let image = msg.decode::<Image>()?;
            let stamp = nanoseconds(&image.header.stamp);
            let skip = |why: String| format!("{}: image at {stamp} ns: {why}", bag.display());
            let Some(pose) = track.at(stamp) else {
                summary
                    .skipped
                    .push(skip("no odometry at its stamp".into()));
                continue;
            };
            let (here, yaw) = pixel_pose(to_pixel, [pose.x, pose.y], pose.yaw);
            let future = future_pixels(&track, stamp, &to_pixel, params.radius_m);
            let label_params = LabelParams {
                radius_m: params.radius_m,
                cell_m: params.cell_m,
                goals: params.goals,
                rule,
            };
            let labels = match label_pose(&prior.view, here, yaw, &future, &label_params) {
                Ok(l) => l,
                Err(e) => {
                    summary.skipped.push(skip(e.to_string()));
                    continue;
                }
            };
            let rgb = match Frame::from_image(&image) {
                Ok(frame) => frame.to_rgb_image(),
                Err(e) => {
                    summary.skipped.push(skip(e.to_string()));
                    continue;
                }
            };
            let row = summary.samples;
            let image_name = format!("images/{row:06}.png");
            save(&rgb, &out.join(&image_name))?;
            if row % params.preview_every == 0 {
                save(
                    &preview(prior.rgb, &labels),
                    &out.join(format!("previews/{row:06}.png")),
                )?;
            }
            let l = &labels.labels;
            rows.extend(&l.affordance);
            rows.extend(&l.frontier);
            rows.extend(&l.traversability);
            let position = alignment.odom_to_geodetic([pose.x, pose.y]);
            let line = serde_json::json!({
                "row": row,
                "bag": bag,
                "stamp_ns": stamp,
                "image": image_name,
                "latitude_deg": position.latitude_deg,
                "longitude_deg": position.longitude_deg,
                "yaw_enu_rad": pose.yaw + alignment.rotation,
                "pixel": here,
                "demonstrated_heading": l.demonstrated.map(|d| d.heading),
                "future_base_link": future_base_link(&track, stamp, FUTURE_IN_IMAGE_M),
                "paths": labels.paths.len(),
                "frontiers": l.frontiers.len(),
            });
            writeln!(index, "{line}").map_err(|e| DatasetError::Io(index_path.clone(), e))?;
            summary.samples += 1;
        }
    }
    index
        .flush()
        .map_err(|e| DatasetError::Io(index_path.clone(), e))?;
    let k = params.bins.count;
    let labels = ndarray::Array3::from_shape_vec((summary.samples, 3, k), rows)
        .map_err(|e| DatasetError::Labels(e.to_string()))?;
    let path = out.join("labels.npy");
    let file = std::fs::File::create(&path).map_err(|e| DatasetError::Io(path.clone(), e))?;
    ndarray_npy::WriteNpyExt::write_npy(&labels, std::io::BufWriter::new(file))
        .map_err(|e| DatasetError::Labels(e.to_string()))?;
    let description = serde_json::json!({
        "format": "farsight frontier labels v1 (see crates/farsight_label/src/dataset.rs)",
        "samples": summary.samples,
        "bins": { "count": k, "min": params.bins.min, "max": params.bins.max },
        "radius_m": params.radius_m,
        "cell_m": params.cell_m,
        "goals": params.goals,
        "min_distance_m": params.min_distance_m,
        "camera_mount_rpy": params.mount_rpy,
        "model_camera": model_camera.map(|c| serde_json::json!({
            "width": c.width, "height": c.height, "k": c.k,
        })),
        "labels": ["affordance A*_k", "frontier P_k", "traversability C*_k"],
        "bags": bags,
    });
    let path = out.join("dataset.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&description).unwrap_or_default(),
    )
    .map_err(|e| DatasetError::Io(path, e))?;
    Ok(summary)
}

/// The headings the model sees, from the CameraInfo of its input and the mount.
fn frontier_rule(
    info: &CameraInfo,
    params: &DatasetParams,
    bag: &Path,
) -> Result<FrontierRule, DatasetError> {
    FrontierRule::for_camera(info, &params.mount, params.bins, params.min_distance_m).map_err(|e| {
        DatasetError::Camera {
            bag: bag.to_owned(),
            error: e.to_string(),
        }
    })
}

/// How far ahead the logged trajectory is kept in base_link: beyond this a path is a pixel or less in the
/// image of any camera here.
const FUTURE_IN_IMAGE_M: f64 = 60.0;

/// The logged trajectory after `stamp` in the base_link frame at `stamp` (x forward, y left; metres, rounded
/// to centimetres), every half metre, out to `max_m` from the vehicle: what image-space baselines (LRN)
/// project into the image.
fn future_base_link(
    track: &farsight_prior::registration::Track,
    stamp: i64,
    max_m: f64,
) -> Vec<[f64; 2]> {
    let Some(now) = track.at(stamp) else {
        return Vec::new();
    };
    let (s, c) = now.yaw.sin_cos();
    let samples = track.samples();
    let start = samples.partition_point(|p| p.stamp_ns <= stamp);
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut last = [0.0, 0.0];
    for p in &samples[start..] {
        let (dx, dy) = (p.x - now.x, p.y - now.y);
        let local = [c * dx + s * dy, -s * dx + c * dy];
        if local[0].hypot(local[1]) > max_m {
            break;
        }
        if (local[0] - last[0]).hypot(local[1] - last[1]) >= 0.5 {
            out.push(local.map(|v| (v * 100.0).round() / 100.0));
            last = local;
        }
    }
    out
}

/// The logged trajectory after `stamp`, in satellite pixels, every half metre or so, out to `radius_m`.
fn future_pixels(
    track: &farsight_prior::registration::Track,
    stamp: i64,
    to_pixel: &dyn Fn([f64; 2]) -> [f64; 2],
    radius_m: f64,
) -> Vec<[f64; 2]> {
    let samples = track.samples();
    let start = samples.partition_point(|s| s.stamp_ns <= stamp);
    let Some(first) = samples.get(start.saturating_sub(1)) else {
        return Vec::new();
    };
    let mut last = [first.x, first.y];
    let mut out = Vec::new();
    for s in &samples[start..] {
        let p = [s.x, s.y];
        if (p[0] - last[0]).hypot(p[1] - last[1]) < 0.5 {
            continue;
        }
        if (p[0] - first.x).hypot(p[1] - first.y) > radius_m * 1.05 {
            break;
        }
        out.push(to_pixel(p));
        last = p;
    }
    out
}

fn save(image: &RgbImage, path: &Path) -> Result<(), DatasetError> {
    image
        .save(path)
        .map_err(|e| DatasetError::Io(path.to_owned(), std::io::Error::other(e.to_string())))
}
