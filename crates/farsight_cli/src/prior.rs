//! `farsight prior register|features|fit`: the global traversability prior, one step per subcommand, each
//! writing `.npy` arrays and PNGs into one output folder that the next step reads; `farsight prior quality`
//! scores a prior against a true map (evaluation only).

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use farsight_prior::PriorError;
use farsight_prior::layers::{Layer, read_features, write_features, write_png};
use farsight_prior::registration::{LogTopics, Registration, register_bag};
use farsight_satellite::{FeatureParams, SatelliteImage, Vfm, satellite_features};
use image::RgbImage;

use crate::progress::bar;

/// Build the satellite traversability prior (paper IV-B)
#[derive(Debug, Args)]
pub struct PriorCommand {
    #[command(subcommand)]
    step: Step,
}

#[derive(Debug, Subcommand)]
enum Step {
    Register(Register),
    Features(Features),
    Fit(crate::fit::Fit),
    Quality(Quality),
}

/// Score a fitted prior against the true traversability (evaluation only): lethal AUROC, passable Spearman ρ
#[derive(Debug, Args)]
struct Quality {
    /// The folder `farsight prior fit` wrote (traversability.npy); quality.json is written there
    #[arg(long)]
    dir: PathBuf,
    /// The true traversability on the same pixels (`farsight record` writes truth/traversability.npy)
    #[arg(long)]
    truth: PathBuf,
}

impl Quality {
    fn run(self) -> anyhow::Result<()> {
        let prior = Layer::read_npy(&self.dir.join("traversability.npy"))?;
        let truth = Layer::read_npy(&self.truth)?;
        if (prior.width, prior.height) != (truth.width, truth.height) {
            bail!(
                "the prior is {}×{} px but the truth {}×{}",
                prior.width,
                prior.height,
                truth.width,
                truth.height
            );
        }
        let quality = farsight_eval::prior_quality::prior_quality(&prior.data, &truth.data)?;
        let text = serde_json::to_string_pretty(&quality)?;
        let path = self.dir.join("quality.json");
        std::fs::write(&path, &text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("{text}");
        Ok(())
    }
}

/// Register the salon_costmap output of drive logs into the satellite image by GPS
#[derive(Debug, Args)]
struct Register {
    /// The satellite GeoTIFF (the simulator's, with its .json sidecar, or EPSG:3857/4326)
    #[arg(long)]
    satellite: PathBuf,
    /// rosbag2 folders with odometry, GPS and costmaps
    #[arg(long = "bag", required = true)]
    bags: Vec<PathBuf>,
    #[arg(long, default_value = "/odom")]
    odom_topic: String,
    #[arg(long, default_value = "/gps/fix")]
    gps_topic: String,
    #[arg(long, default_value = "/salon/costmap")]
    costmap_topic: String,
    /// Output folder: registered.npy (traversability of the passable observations, NaN where none),
    /// lethal.npy (1 where any observation was lethal, 0 observed and never, NaN unvisited), registered.png,
    /// observations.npy
    #[arg(short, long)]
    out: PathBuf,
}

/// Per-pixel VFM features of the satellite image (tiles blended, PCA, upsampled)
#[derive(Debug, Args)]
struct Features {
    #[arg(long)]
    satellite: PathBuf,
    /// The VFM (ONNX, [1,3,H,W] → [1,C,H/14,W/14], ImageNet-normalised input)
    #[arg(long, default_value = ".cache/models/dinov2_vits14_backbone.onnx")]
    model: PathBuf,
    #[arg(long, default_value_t = 224)]
    tile: usize,
    #[arg(long, default_value_t = 112)]
    stride: usize,
    /// Dimensions kept by the PCA
    #[arg(long, default_value_t = 16)]
    dim: usize,
    /// Resample the image first so that one model patch covers this much ground [m] (default: the image's
    /// own pixels; finer than the road's width helps the GP tell a road from the fields beside it)
    #[arg(long)]
    patch_ground_m: Option<f64>,
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Output folder: features.npy ([H, W, dim] float32), features.png (first three channels), features.json
    #[arg(short, long)]
    out: PathBuf,
}

impl PriorCommand {
    pub fn run(self) -> anyhow::Result<()> {
        match self.step {
            Step::Register(r) => r.run(),
            Step::Features(f) => f.run(),
            Step::Fit(f) => f.run(),
            Step::Quality(q) => q.run(),
        }
    }
}

pub fn read_satellite(path: &Path) -> anyhow::Result<SatelliteImage> {
    SatelliteImage::read(path).with_context(|| format!("satellite image {}", path.display()))
}

pub fn create_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))
}

impl Register {
    fn run(self) -> anyhow::Result<()> {
        let satellite = read_satellite(&self.satellite)?;
        create_dir(&self.out)?;
        let (w, h) = (
            satellite.rgb.width() as usize,
            satellite.rgb.height() as usize,
        );
        let topics = LogTopics {
            odometry: self.odom_topic,
            gps: self.gps_topic,
            costmap: self.costmap_topic,
        };
        let mut registration = Registration::new(w, h);
        let georef = satellite.georef;
        let to_pixel = move |g| Some(georef.geodetic_to_pixel(g));
        for bag in &self.bags {
            let progress = bar(0, &format!("register {}", bag.display()));
            let result = register_bag(
                bag,
                &topics,
                &mut registration,
                &to_pixel,
                &mut |done, total| {
                    progress.set_length(total);
                    progress.set_position(done);
                },
            )
            .with_context(|| format!("registering {}", bag.display()))?;
            progress.finish_and_clear();
            eprintln!(
                "{}: {} costmaps, {} pixel observations; odom→GPS fit over {} fixes, rms {:.2} m",
                bag.display(),
                result.costmaps,
                result.pixels_labelled,
                result.alignment.pairs,
                result.alignment.rms_m
            );
            for skipped in &result.skipped {
                eprintln!("  skipped {skipped}");
            }
        }
        let traversability =
            Layer::new(w, h, registration.cost().iter().map(|c| 1.0 - c).collect())?;
        let visited = traversability.data.iter().filter(|t| !t.is_nan()).count();
        if visited == 0 {
            bail!(
                "no costmap cell fell on the satellite image: is it the image of the place the logs were driven?"
            );
        }
        traversability.write_npy(&self.out.join("registered.npy"))?;
        let counts = Layer::new(
            w,
            h,
            registration.counts().iter().map(|&n| n as f32).collect(),
        )?;
        counts.write_npy(&self.out.join("observations.npy"))?;
        let lethal = Layer::new(w, h, registration.lethal())?;
        lethal.write_npy(&self.out.join("lethal.npy"))?;
        eprintln!(
            "{} pixels with lethal evidence (a LiDAR step under them)",
            lethal.data.iter().filter(|&&l| l == 1.0).count()
        );
        write_png(
            &self.out.join("registered.png"),
            &overlay(&satellite.rgb, &traversability),
        )?;
        eprintln!(
            "{visited} of {} pixels labelled ({:.1} %) → {}",
            w * h,
            100.0 * visited as f64 / (w * h) as f64,
            self.out.display()
        );
        Ok(())
    }
}

/// The satellite image with a traversability layer's colours over it where the layer is known.
pub fn overlay(rgb: &RgbImage, layer: &Layer) -> RgbImage {
    let colours = layer.traversability_image();
    RgbImage::from_fn(rgb.width(), rgb.height(), |x, y| {
        let s = rgb.get_pixel(x, y).0;
        if layer.at(x as usize, y as usize).is_nan() {
            image::Rgb(s.map(|v| v / 2))
        } else {
            let c = colours.get_pixel(x, y).0;
            image::Rgb(std::array::from_fn(|i| {
                ((u16::from(s[i]) + 3 * u16::from(c[i])) / 4) as u8
            }))
        }
    })
}

impl Features {
    fn run(self) -> anyhow::Result<()> {
        let satellite = read_satellite(&self.satellite)?;
        create_dir(&self.out)?;
        let mut vfm = Vfm::dinov2(&self.model, self.threads)
            .with_context(|| format!("VFM {}", self.model.display()))?;
        let params = FeatureParams {
            tile_px: self.tile,
            stride_px: self.stride,
            dim: self.dim,
            patch_ground_m: self.patch_ground_m,
            ..FeatureParams::default()
        };
        let progress = bar(0, "VFM tiles");
        let features = satellite_features(&satellite, &params, &mut vfm, &mut |done, total| {
            progress.set_length(total as u64);
            progress.set_position(done as u64);
        })?;
        progress.finish_and_clear();
        let map = &features.map;
        write_features(
            &self.out.join("features.npy"),
            map.width,
            map.height,
            map.dim,
            &map.data,
        )?;
        write_png(
            &self.out.join("features.png"),
            &false_colour(map.width, map.height, map.dim, &map.data),
        )?;
        let explained: f64 = features.pca.explained_variance_ratio.iter().sum();
        let json = serde_json::json!({
            "satellite": self.satellite,
            "model": self.model,
            "tile_px": self.tile,
            "stride_px": self.stride,
            "dim": map.dim,
            "explained_variance_ratio": features.pca.explained_variance_ratio,
        });
        let path = self.out.join("features.json");
        std::fs::write(&path, serde_json::to_string_pretty(&json)?)
            .map_err(|e| PriorError::Io(path.clone(), e))?;
        eprintln!(
            "{}×{} px, {} channels keeping {:.1} % of the VFM's variance → {}",
            map.width,
            map.height,
            map.dim,
            100.0 * explained,
            self.out.display()
        );
        Ok(())
    }
}

/// The first three feature channels as colours, each stretched over its 1st–99th percentile.
pub fn false_colour(width: usize, height: usize, dim: usize, data: &[f32]) -> RgbImage {
    let range: Vec<(f32, f32)> = (0..3.min(dim))
        .map(|d| {
            let mut v: Vec<f32> = data.iter().skip(d).step_by(dim).copied().collect();
            v.sort_by(f32::total_cmp);
            (v[v.len() / 100], v[v.len() * 99 / 100])
        })
        .collect();
    RgbImage::from_fn(width as u32, height as u32, |x, y| {
        let i = (y as usize * width + x as usize) * dim;
        image::Rgb(std::array::from_fn(|c| {
            range.get(c).map_or(0, |&(lo, hi)| {
                (255.0 * ((data[i + c] - lo) / (hi - lo).max(1e-12)).clamp(0.0, 1.0)) as u8
            })
        }))
    })
}

/// Reads `features.npy` and checks it matches the image.
pub fn read_matching_features(
    dir: &Path,
    width: usize,
    height: usize,
) -> anyhow::Result<(usize, Vec<f32>)> {
    let path = dir.join("features.npy");
    let (w, h, dim, data) = read_features(&path)
        .with_context(|| format!("{} (run `farsight prior features` first)", path.display()))?;
    if (w, h) != (width, height) {
        bail!(
            "{} is {w}×{h} but the satellite image is {width}×{height}",
            path.display()
        );
    }
    Ok((dim, data))
}
