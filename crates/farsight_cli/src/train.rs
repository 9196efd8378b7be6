//! `farsight train`: the affordance decoder f^A_θ trained on cached VFM features (`farsight features`) with
//! the paper's loss or one of its baselines, exported as the ONNX file affordance_head loads.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use farsight_heading::{HeadingTable, Mount};
use farsight_sensors::{Camera, Pose};
use farsight_train::{Losses, Method, Progress, Samples, TrainParams, loss_curve_png, train};
use nalgebra::Point3;
use serde::Deserialize;

use crate::features::{Bins, CameraFile, DatasetInfo, FeatureCache, read_index, read_json};
use crate::progress::bar;

/// Train the affordance decoder on labelled datasets (ours: eq. 9; the DOS and LRN baselines)
#[derive(Debug, Args)]
pub struct TrainCommand {
    /// Datasets written by `farsight label` with features cached by `farsight features`; one camera
    #[arg(long = "dataset", required = true)]
    datasets: Vec<PathBuf>,
    #[arg(long, value_enum, default_value_t = MethodChoice::Ours)]
    method: MethodChoice,
    #[arg(long, default_value_t = 10)]
    epochs: usize,
    #[arg(long, default_value_t = 16)]
    batch_size: usize,
    #[arg(long, default_value_t = 1e-3)]
    learning_rate: f64,
    #[arg(long, default_value_t = 1e-4)]
    weight_decay: f32,
    /// Share of the samples held out for validation: whole drives (bags) adding up to about that many
    #[arg(long, default_value_t = 0.1)]
    validation_fraction: f32,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Half the vehicle's width [m]: how wide the demonstrated path is drawn into LRN's image targets
    #[arg(long, default_value_t = 0.8)]
    lrn_half_width: f64,
    /// λ_reg of eq. 9 (ours): the weight of Σ|A_k|
    #[arg(long, default_value_t = 1e-6)]
    lambda_reg: f32,
    /// σ [bins] of DOS's Gaussian target around the demonstrated bin
    #[arg(long, default_value_t = 3.0)]
    dos_sigma_bins: f32,
    /// Bins either side of the demonstrated one that DOS's ranking loss leaves out
    #[arg(long, default_value_t = 3)]
    dos_exclude_bins: usize,
    /// Output folder: decoder.onnx, loss_curve.png, history.json, checkpoints/
    #[arg(short, long)]
    out: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MethodChoice {
    /// Frontier labels from the satellite prior, EMD in heading space (eq. 9)
    Ours,
    /// Demonstration only: MSE to a Gaussian around the demonstrated heading and a ranking loss
    Dos,
    /// LRN-style: the demonstrated future path projected into the image, BCE in image space
    Lrn,
}

#[derive(Debug, Deserialize)]
struct Row {
    row: usize,
    bag: PathBuf,
    demonstrated_heading: Option<f64>,
    #[serde(default)]
    future_base_link: Vec<[f64; 2]>,
}

/// One camera and heading layout for all datasets: the heading table is built once.
#[derive(Debug, PartialEq)]
struct Geometry {
    cache: FeatureCache,
    bins: Bins,
    mount_rpy: [f64; 3],
    mount_xyz: [f64; 3],
}

impl TrainCommand {
    pub fn run(self) -> anyhow::Result<()> {
        let mut method = match self.method {
            MethodChoice::Ours => Method::OURS,
            MethodChoice::Dos => Method::DOS,
            MethodChoice::Lrn => Method::LRN,
        };
        match &mut method {
            Method::Ours { lambda_reg } => *lambda_reg = self.lambda_reg,
            Method::Dos {
                sigma_bins,
                exclude_bins,
                ..
            } => (*sigma_bins, *exclude_bins) = (self.dos_sigma_bins, self.dos_exclude_bins),
            Method::Lrn { .. } => {}
        }
        let mut samples = Samples::default();
        let mut geometry: Option<Geometry> = None;
        let mut image_targets = Vec::new();
        for dataset in &self.datasets {
            let cache: FeatureCache = read_json(&dataset.join("features.json"))
                .context("run `farsight features` on the dataset first")?;
            let info: DatasetInfo = read_json(&dataset.join("dataset.json"))?;
            // The camera's height comes from the recording (the world folder around the dataset).
            let mount_xyz = dataset
                .parent()
                .map(|w| w.join("camera.json"))
                .filter(|p| p.exists())
                .map(|p| read_json::<CameraFile>(&p).map(|c| c.mount_xyz))
                .transpose()?
                .unwrap_or([1.5, 0.0, 1.6]);
            let here = Geometry {
                cache: FeatureCache {
                    samples: 0,
                    ..cache.clone()
                },
                bins: info.bins,
                mount_rpy: info.camera_mount_rpy,
                mount_xyz,
            };
            match &geometry {
                None => geometry = Some(here),
                Some(g) if *g == here => {}
                Some(g) => bail!(
                    "{}: camera, features or bins differ from the first dataset's ({:?} vs {:?}): train on one camera at a time",
                    dataset.display(),
                    here,
                    g
                ),
            }
            let features: ndarray::Array4<f32> =
                ndarray_npy::read_npy(dataset.join("features.npy"))
                    .with_context(|| format!("{}/features.npy", dataset.display()))?;
            let labels: ndarray::Array3<f32> = ndarray_npy::read_npy(dataset.join("labels.npy"))
                .with_context(|| format!("{}/labels.npy", dataset.display()))?;
            let rows: Vec<Row> = read_index(dataset)?;
            let n = rows.len();
            if features.shape()[0] != n || labels.shape() != [n, 3, info.bins.count] {
                bail!(
                    "{}: {n} index rows, features {:?}, labels {:?}",
                    dataset.display(),
                    features.shape(),
                    labels.shape()
                );
            }
            let g = geometry.as_ref().expect("set above");
            let bins = g.bins.heading_bins();
            let projector = Projector::new(g);
            for row in &rows {
                let visible = |b: usize| labels[[row.row, 0, b]].is_finite();
                samples.drive.push(row.bag.display().to_string());
                samples.demonstrated_bin.push(
                    row.demonstrated_heading
                        .and_then(|h| bins.bin_of(h))
                        .filter(|&b| visible(b)),
                );
                if self.method == MethodChoice::Lrn {
                    image_targets
                        .extend(projector.target(&row.future_base_link, self.lrn_half_width));
                }
            }
            samples.features.extend(features.iter().copied());
            samples.heading_labels.extend(labels.iter().copied());
            samples.n += n;
        }
        let g = geometry.context("no dataset")?;
        samples.channels = g.cache.channels;
        samples.height = g.cache.height;
        samples.width = g.cache.width;
        if self.method == MethodChoice::Lrn {
            samples.image_targets = Some(image_targets);
        }
        let table = heading_table(&g)?;
        crate::prior::create_dir(&self.out)?;
        let checkpoints = self.out.join("checkpoints");
        crate::prior::create_dir(&checkpoints)?;
        let params = TrainParams {
            epochs: self.epochs,
            batch_size: self.batch_size,
            learning_rate: self.learning_rate,
            weight_decay: self.weight_decay,
            seed: self.seed,
            validation_fraction: self.validation_fraction,
            dataset: self
                .datasets
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(","),
            ..TrainParams::default()
        };
        let progress = bar(self.epochs as u64, &format!("train {}", method.name()));
        let trained = train(
            &samples,
            &table,
            &method,
            &params,
            Some(&checkpoints),
            &mut |p| match p {
                Progress::Batch {
                    epoch,
                    batch,
                    batches,
                    loss,
                } => progress.set_message(format!(
                    "train {} epoch {epoch} batch {batch}/{batches} loss {loss:.3e}",
                    method.name()
                )),
                Progress::Epoch(e) => {
                    progress.set_position(e.epoch as u64);
                    // Without a terminal the bar is hidden: one line per epoch for the log instead.
                    if progress.is_hidden() {
                        eprintln!(
                            "{} epoch {}: train {}, validation {}, {:.0} s",
                            method.name(),
                            e.epoch,
                            losses(&e.train),
                            e.validation.as_ref().map_or("-".into(), losses),
                            e.seconds
                        );
                    }
                }
            },
        )?;
        progress.finish_and_clear();
        match &trained.validation_drives {
            Some(drives) => eprintln!("validation drives: {}", drives.join(", ")),
            None if self.validation_fraction > 0.0 => eprintln!(
                "warning: one drive only: validation is a random share of its frames, near-copies of the training frames"
            ),
            None => {}
        }
        let onnx = self.out.join("decoder.onnx");
        std::fs::write(&onnx, trained.decoder.to_onnx())
            .with_context(|| format!("cannot write {}", onnx.display()))?;
        loss_curve_png(
            &trained.history,
            &format!("{} on {} samples", method.describe(), samples.n),
            &self.out.join("loss_curve.png"),
        )?;
        std::fs::write(
            self.out.join("history.json"),
            serde_json::to_string_pretty(&serde_json::json!({
                "method": method.describe(),
                "samples": samples.n,
                "skipped": trained.skipped,
                "validation_drives": trained.validation_drives,
                "history": trained.history,
            }))?,
        )?;
        eprintln!(
            "{} samples ({} skipped) → {} ({} epochs)",
            samples.n,
            trained.skipped,
            onnx.display(),
            trained.history.len()
        );
        Ok(())
    }
}

/// "total (part value, ...)", e.g. `3.1e-4 (emd 2.4e-4, regulariser 7.0e-5)`.
fn losses(l: &Losses) -> String {
    let parts: Vec<String> = (l.parts.iter())
        .map(|(name, v)| format!("{name} {v:.4e}"))
        .collect();
    format!("{:.4e} ({})", l.total, parts.join(", "))
}

/// The heatmap's camera (the model input's intrinsics at 4× the feature grid) and affordance_head's table.
fn heading_table(g: &Geometry) -> anyhow::Result<HeadingTable> {
    let [roll, pitch, yaw] = g.mount_rpy;
    Ok(HeadingTable::new(
        g.cache.heatmap_intrinsics(),
        &Mount::from_rpy(roll, pitch, yaw),
        g.bins.heading_bins(),
    )?)
}

/// Draws ground points of base_link into the heatmap, as LRN's hindsight labels do with tracked points:
/// the ground is taken flat at base_link's height, so hills and occluders put labels where the path is
/// hidden (the label noise the paper describes for LRN).
struct Projector {
    camera: Camera,
}

impl Projector {
    fn new(g: &Geometry) -> Self {
        let [x, y, z] = g.mount_xyz;
        let [roll, pitch, yaw] = g.mount_rpy;
        Self {
            camera: g.cache.heatmap_camera(Pose::new(x, y, z, roll, pitch, yaw)),
        }
    }

    /// 0/1 per heatmap pixel: 1 under the path, `half_width` to either side.
    fn target(&self, path: &[[f64; 2]], half_width: f64) -> Vec<u8> {
        let k = self.camera.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let mut out = vec![0u8; w * h];
        let base_to_optical = self.camera.optical_in_base().inverse();
        let steps = (2.0 * half_width / 0.1).ceil() as usize;
        for p in path {
            for s in 0..=steps {
                let lateral = -half_width + 2.0 * half_width * s as f64 / steps as f64;
                let optical = base_to_optical * Point3::new(p[0], p[1] + lateral, 0.0);
                let Some([u, v]) = k.project(&optical) else {
                    continue;
                };
                let (u, v) = ((u + 0.5).floor(), (v + 0.5).floor());
                if u >= 0.0 && v >= 0.0 && (u as usize) < w && (v as usize) < h {
                    out[v as usize * w + u as usize] = 1;
                }
            }
        }
        out
    }
}
