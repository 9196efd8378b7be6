//! `farsight features`: the frozen VFM's features of every dataset image, cached once for training and
//! evaluation (`features.npy` [N, C, h, w] float32 and `features.json` with the camera the model saw).
//!
//! A bag logged with the graph running already holds `/radio/features` for each image (same stamp); those are
//! used as they are. Otherwise, or with `--recompute`, radio_features' core runs on the images.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::Args;
use farsight_bag::BagReader;
use farsight_msgs::FeatureMap;
use farsight_msgs::sensor_msgs::msg::{CameraInfo, Image};
use farsight_prior::registration::nanoseconds;
use radio_features::{Input, RadioFeatures, RadioParams};

use crate::progress::bar;
use crate::record::load_params;

/// Cache the VFM features of a dataset's images (for `farsight train` and `farsight eval`)
#[derive(Debug, Args)]
pub struct FeaturesCommand {
    /// The folder `farsight label` wrote
    #[arg(long)]
    dataset: PathBuf,
    #[arg(long, default_value = "/radio/features")]
    features_topic: String,
    #[arg(long, default_value = "/camera/camera_info")]
    camera_info_topic: String,
    /// Run the VFM on the images even where the bag has features
    #[arg(long)]
    recompute: bool,
    /// radio_features' parameter file, for --recompute or bags without features
    #[arg(long, default_value = "params/radio_features.yaml")]
    radio_params: PathBuf,
    #[arg(long, default_value_t = 224)]
    vfm_width: i64,
    #[arg(long, default_value_t = 126)]
    vfm_height: i64,
}

/// One line of `index.jsonl` (the fields this step needs).
#[derive(Debug, serde::Deserialize)]
pub struct IndexRow {
    pub row: usize,
    pub bag: PathBuf,
    pub stamp_ns: i64,
    pub image: PathBuf,
}

pub fn read_index<T: serde::de::DeserializeOwned>(dataset: &Path) -> anyhow::Result<Vec<T>> {
    let path = dataset.join("index.jsonl");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{} (run `farsight label` first)", path.display()))?;
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            serde_json::from_str(line).with_context(|| format!("{}:{}", path.display(), i + 1))
        })
        .collect()
}

impl FeaturesCommand {
    pub fn run(self) -> anyhow::Result<()> {
        let rows: Vec<IndexRow> = read_index(&self.dataset)?;
        if rows.is_empty() {
            bail!("{}: the dataset has no samples", self.dataset.display());
        }
        let mut by_bag: BTreeMap<&Path, Vec<&IndexRow>> = BTreeMap::new();
        for row in &rows {
            by_bag.entry(row.bag.as_path()).or_default().push(row);
        }
        let mut radio: Option<RadioFeatures> = None;
        let mut maps: Vec<Option<FeatureMap>> = vec![None; rows.len()];
        let progress = bar(rows.len() as u64, "features");
        for (bag, wanted) in by_bag {
            let reader = BagReader::open(bag)?;
            let stamps: HashMap<i64, usize> = wanted.iter().map(|r| (r.stamp_ns, r.row)).collect();
            let mut info: Option<CameraInfo> = None;
            let topics = [
                self.features_topic.as_str(),
                self.camera_info_topic.as_str(),
            ];
            for msg in reader.messages_on(&topics)? {
                let msg = msg?;
                if msg.topic.name == self.camera_info_topic {
                    info.get_or_insert(msg.decode()?);
                } else if !self.recompute {
                    let map: FeatureMap = msg.decode()?;
                    if let Some(&row) = stamps.get(&nanoseconds(&map.header.stamp)) {
                        map.validate()
                            .with_context(|| format!("{}: features of row {row}", bag.display()))?;
                        maps[row] = Some(map);
                        progress.inc(1);
                    }
                }
            }
            let missing: Vec<&&IndexRow> =
                wanted.iter().filter(|r| maps[r.row].is_none()).collect();
            for row in missing {
                let info = info.clone().with_context(|| {
                    format!(
                        "{}: no {} to compute features with",
                        bag.display(),
                        self.camera_info_topic
                    )
                })?;
                if radio.is_none() {
                    let mut params: RadioParams =
                        load_params("/radio_features", &self.radio_params)?;
                    params.input_width = self.vfm_width;
                    params.input_height = self.vfm_height;
                    radio = Some(RadioFeatures::new(params)?);
                }
                let radio = radio.as_mut().expect("just loaded");
                let image = png_as_image(&self.dataset.join(&row.image), info.header.clone())?;
                radio.on_camera_info(info);
                maps[row.row] = Some(radio.process(&Input::Raw(image))?.map);
                progress.inc(1);
            }
        }
        progress.finish_and_clear();
        let maps: Vec<FeatureMap> = maps
            .into_iter()
            .map(|m| m.expect("every row filled"))
            .collect();
        check_label_camera(&self.dataset, &maps[0].camera_info)?;
        write_cache(&self.dataset, &maps)
    }
}

/// The labels' field of view was computed for the camera the model sees (`farsight label --vfm-*`): features
/// computed for another input would pair labels with headings the model does not see.
fn check_label_camera(dataset: &Path, seen: &CameraInfo) -> anyhow::Result<()> {
    let info: serde_json::Value = read_json(&dataset.join("dataset.json"))?;
    let Some(label) = info.get("model_camera").filter(|c| !c.is_null()) else {
        return Ok(());
    };
    let k: Vec<f64> = serde_json::from_value(label["k"].clone()).unwrap_or_default();
    let same = label["width"] == seen.width
        && label["height"] == seen.height
        && k.len() == 9
        && k.iter().zip(&seen.k).all(|(a, b)| (a - b).abs() < 1e-6);
    if !same {
        bail!(
            "{}: the labels were made for a {}×{} model input but the features' camera is {}×{} (K {:?}): label with the same --vfm-width/--vfm-height/--vfm-fit as the features",
            dataset.display(),
            label["width"],
            label["height"],
            seen.width,
            seen.height,
            seen.k
        );
    }
    Ok(())
}

fn png_as_image(
    path: &Path,
    header: farsight_msgs::std_msgs::msg::Header,
) -> anyhow::Result<Image> {
    let rgb = image::open(path)
        .with_context(|| format!("cannot read {}", path.display()))?
        .to_rgb8();
    Ok(Image {
        header,
        height: rgb.height(),
        width: rgb.width(),
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: rgb.width() * 3,
        data: rgb.into_raw(),
    })
}

/// `dataset.json` of `farsight label` (the fields training and evaluation need).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct DatasetInfo {
    pub bins: Bins,
    pub radius_m: f64,
    pub cell_m: f64,
    pub goals: usize,
    pub min_distance_m: f64,
    pub camera_mount_rpy: [f64; 3],
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub struct Bins {
    pub count: usize,
    pub min: f64,
    pub max: f64,
}

impl Bins {
    pub fn heading_bins(self) -> farsight_heading::HeadingBins {
        farsight_heading::HeadingBins {
            count: self.count,
            min: self.min,
            max: self.max,
        }
    }
}

/// `camera.json` of `farsight record`: the camera's mount in base_link.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct CameraFile {
    pub mount_xyz: [f64; 3],
    pub mount_rpy: [f64; 3],
}

pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: unexpected content", path.display()))
}

/// What the features were computed with; training and evaluation read it back.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FeatureCache {
    pub model_id: String,
    pub samples: usize,
    pub channels: usize,
    pub height: usize,
    pub width: usize,
    /// The camera as the model saw it (after resize and crop): the heading table is built from it.
    pub k: [f64; 9],
    pub image_width: u32,
    pub image_height: u32,
}

impl FeatureCache {
    /// The model input's intrinsics rescaled to the decoder's heatmap (4× the feature grid), as
    /// affordance_head rescales them for its heading table.
    pub fn heatmap_intrinsics(&self) -> farsight_heading::Intrinsics {
        farsight_heading::Intrinsics::from_k(&self.k, self.image_width, self.image_height)
            .rescaled(4 * self.width as u32, 4 * self.height as u32)
    }

    /// The camera of the decoder's heatmap at `mount` (for rendering and projecting into it).
    pub fn heatmap_camera(&self, mount: farsight_sensors::Pose) -> farsight_sensors::Camera {
        let k = self.heatmap_intrinsics();
        farsight_sensors::Camera {
            intrinsics: farsight_sensors::Intrinsics {
                width: k.width,
                height: k.height,
                fx: k.fx,
                fy: k.fy,
                cx: k.cx,
                cy: k.cy,
            },
            mount,
            ..farsight_sensors::Camera::default()
        }
    }
}

fn write_cache(dataset: &Path, maps: &[FeatureMap]) -> anyhow::Result<()> {
    let first = &maps[0];
    let cache = FeatureCache {
        model_id: first.model_id.clone(),
        samples: maps.len(),
        channels: first.channels as usize,
        height: first.height as usize,
        width: first.width as usize,
        k: first.camera_info.k,
        image_width: first.camera_info.width,
        image_height: first.camera_info.height,
    };
    let mut values = Vec::with_capacity(maps.len() * cache.channels * cache.height * cache.width);
    for (row, map) in maps.iter().enumerate() {
        let same = map.model_id == cache.model_id
            && [
                map.channels as usize,
                map.height as usize,
                map.width as usize,
            ] == [cache.channels, cache.height, cache.width]
            && map.camera_info.k == cache.k;
        if !same {
            bail!(
                "row {row}: features of {} {}×{}×{} (K {:?}) differ from row 0's {} {}×{}×{}: one dataset, one model and camera",
                map.model_id,
                map.channels,
                map.height,
                map.width,
                map.camera_info.k,
                cache.model_id,
                cache.channels,
                cache.height,
                cache.width
            );
        }
        values.extend_from_slice(&map.values()?);
    }
    let array = ndarray::Array4::from_shape_vec(
        (maps.len(), cache.channels, cache.height, cache.width),
        values,
    )?;
    let path = dataset.join("features.npy");
    let file = std::fs::File::create(&path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    ndarray_npy::WriteNpyExt::write_npy(&array, std::io::BufWriter::new(file))?;
    std::fs::write(
        dataset.join("features.json"),
        serde_json::to_string_pretty(&cache)?,
    )?;
    eprintln!(
        "{} samples of {} {}×{}×{} → {}",
        cache.samples,
        cache.model_id,
        cache.channels,
        cache.height,
        cache.width,
        path.display()
    );
    Ok(())
}
