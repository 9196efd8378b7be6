//! `farsight label`: frontier labels for every logged image, planned on the satellite prior (paper IV-C).

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Args;
use farsight_heading::{HeadingBins, Mount};
use farsight_label::dataset::{DatasetParams, DatasetTopics, Prior, write_dataset};
use farsight_label::sample::PriorView;
use farsight_prior::layers::Layer;
use farsight_prior::registration::LogTopics;

use crate::prior::{create_dir, read_satellite};
use crate::progress::bar;

/// Write the training dataset: images, poses and heading labels A*_k, P_k, C*_k
#[derive(Debug, Args)]
pub struct LabelCommand {
    /// The satellite GeoTIFF the prior was built on
    #[arg(long)]
    satellite: PathBuf,
    /// The folder `farsight prior fit` wrote (traversability.npy)
    #[arg(long)]
    prior: PathBuf,
    /// rosbag2 folders with camera images, camera_info, odometry and GPS
    #[arg(long = "bag", required = true)]
    bags: Vec<PathBuf>,
    /// Radius of the goal circle R [m]
    #[arg(long, default_value_t = 300.0)]
    radius: f64,
    /// Cell size of the planning crop [m]
    #[arg(long, default_value_t = 1.0)]
    cell: f64,
    /// Goals on the circle, at fixed angles from the vehicle's heading
    #[arg(long, default_value_t = 256)]
    goals: usize,
    /// K heading bins over [heading-min, heading-max) in base_link, as affordance_head's parameters
    #[arg(long, default_value_t = 128)]
    bins: usize,
    #[arg(long, default_value_t = -std::f64::consts::FRAC_PI_2, allow_hyphen_values = true)]
    heading_min: f64,
    #[arg(long, default_value_t = std::f64::consts::FRAC_PI_2)]
    heading_max: f64,
    /// camera_link orientation in base_link [rad], as affordance_head's camera_mount
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    camera_roll: f64,
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    camera_pitch: f64,
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    camera_yaw: f64,
    /// Frontiers nearer than this [m] say nothing about a heading
    #[arg(long, default_value_t = 5.0)]
    min_distance: f64,
    /// The VFM's input size [px] and fit (radio_features' input_width, input_height, fit, as the graph runs
    /// it): the labels cover the part of the image the model sees
    #[arg(long, default_value_t = 224)]
    vfm_width: u32,
    #[arg(long, default_value_t = 126)]
    vfm_height: u32,
    #[arg(long, default_value = "crop")]
    vfm_fit: farsight_vision::Fit,
    /// Label one image in this many
    #[arg(long, default_value_t = 1)]
    every: usize,
    /// Draw the paths and frontiers of one sample in this many
    #[arg(long, default_value_t = 50)]
    preview_every: usize,
    #[arg(long, default_value = "/camera/image_raw")]
    image_topic: String,
    #[arg(long, default_value = "/camera/camera_info")]
    camera_info_topic: String,
    #[arg(long, default_value = "/odom")]
    odom_topic: String,
    #[arg(long, default_value = "/gps/fix")]
    gps_topic: String,
    /// Output folder (see the README's "Dataset format")
    #[arg(short, long)]
    out: PathBuf,
}

impl LabelCommand {
    pub fn run(self) -> anyhow::Result<()> {
        let sizes_ok = self.radius.is_finite() && self.cell > 0.0 && self.radius > 2.0 * self.cell;
        if !sizes_ok {
            bail!(
                "--radius {} must exceed twice --cell {} (both > 0)",
                self.radius,
                self.cell
            );
        }
        if self.vfm_width == 0 || self.vfm_height == 0 {
            bail!("--vfm-width and --vfm-height must be at least 1 px");
        }
        if self.bins == 0 || self.every == 0 || self.preview_every == 0 || self.goals == 0 {
            bail!("--bins, --goals, --every and --preview-every must be at least 1");
        }
        let finite = self.heading_min.is_finite() && self.heading_max.is_finite();
        if !finite || self.heading_min >= self.heading_max {
            bail!(
                "--heading-min {} must be below --heading-max {}",
                self.heading_min,
                self.heading_max
            );
        }
        let satellite = read_satellite(&self.satellite)?;
        let path = self.prior.join("traversability.npy");
        let traversability = Layer::read_npy(&path)
            .with_context(|| format!("{} (run `farsight prior fit` first)", path.display()))?;
        let (w, h) = (
            satellite.rgb.width() as usize,
            satellite.rgb.height() as usize,
        );
        if (traversability.width, traversability.height) != (w, h) {
            bail!(
                "{} is {}×{} but the satellite image is {w}×{h}",
                path.display(),
                traversability.width,
                traversability.height
            );
        }
        create_dir(&self.out)?;
        let [gx, gy] = satellite.georef.pixel_size_m();
        let prior = Prior {
            view: PriorView {
                width: w,
                height: h,
                pixel_m: 0.5 * (gx + gy),
                traversability: &traversability.data,
            },
            georef: &satellite.georef,
            rgb: &satellite.rgb,
        };
        let params = DatasetParams {
            radius_m: self.radius,
            cell_m: self.cell,
            goals: self.goals,
            bins: HeadingBins {
                count: self.bins,
                min: self.heading_min,
                max: self.heading_max,
            },
            mount: Mount::from_rpy(self.camera_roll, self.camera_pitch, self.camera_yaw),
            mount_rpy: [self.camera_roll, self.camera_pitch, self.camera_yaw],
            min_distance_m: self.min_distance,
            model_input: [self.vfm_width, self.vfm_height],
            fit: self.vfm_fit,
            every: self.every,
            preview_every: self.preview_every,
        };
        let topics = DatasetTopics {
            log: LogTopics {
                odometry: self.odom_topic,
                gps: self.gps_topic,
                costmap: String::new(),
            },
            image: self.image_topic,
            camera_info: self.camera_info_topic,
        };
        let progress = bar(0, "label images");
        let summary = write_dataset(
            &self.bags,
            &topics,
            &prior,
            &params,
            &self.out,
            &mut |done, total| {
                progress.set_length(total);
                progress.set_position(done);
            },
        )?;
        progress.finish_and_clear();
        for (bag, rms) in &summary.alignments {
            eprintln!("{}: odom→GPS rms {rms:.2} m", bag.display());
        }
        for s in &summary.skipped {
            eprintln!("skipped {s}");
        }
        eprintln!("{} samples → {}", summary.samples, self.out.display());
        Ok(())
    }
}
