//! `farsight prior fit`: the GP from satellite features to registered traversability, over the whole map.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use farsight_prior::layers::{Layer, write_png};
use farsight_prior::prior::{FitParams, fit_prior};
use farsight_prior::slope::{lethal_pixels, slope};
use farsight_world::dem::read_dem;

use crate::prior::{overlay, read_matching_features, read_satellite};
use crate::progress::bar;

/// Fit the GP on the registered pixels and predict the prior for every pixel
#[derive(Debug, Args)]
pub struct Fit {
    #[arg(long)]
    satellite: PathBuf,
    /// The folder of `register` and `features` (registered.npy, lethal.npy, features.npy); the prior is written
    /// there too: traversability.npy/.png, variance.npy/.png, lethal_probability.npy/.png, prior.json
    #[arg(long)]
    dir: PathBuf,
    /// A DEM (GeoTIFF or ESRI ASCII; geographic, or the simulator's local-ENU product) whose steep cells
    /// become lethal
    #[arg(long)]
    dem: Option<PathBuf>,
    /// Slopes steeper than this [rad] are lethal
    #[arg(long, default_value_t = 0.44)]
    lethal_slope: f64,
    /// Visited pixels the sparse GP learns from
    #[arg(long, default_value_t = 50_000)]
    training_max: usize,
    /// Inducing points M
    #[arg(long, default_value_t = 256)]
    inducing: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

impl Fit {
    pub fn run(self) -> anyhow::Result<()> {
        let satellite = read_satellite(&self.satellite)?;
        let (w, h) = (
            satellite.rgb.width() as usize,
            satellite.rgb.height() as usize,
        );
        let (dim, features) = read_matching_features(&self.dir, w, h)?;
        let path = self.dir.join("registered.npy");
        let registered = Layer::read_npy(&path)
            .with_context(|| format!("{} (run `farsight prior register` first)", path.display()))?;
        // Written by `farsight prior register` since lethal evidence is kept apart; older folders lack it.
        let evidence_path = self.dir.join("lethal.npy");
        let evidence = evidence_path
            .exists()
            .then(|| Layer::read_npy(&evidence_path))
            .transpose()?;
        if evidence.is_none() {
            eprintln!(
                "{}: none, so no lethal classifier (re-run `farsight prior register`)",
                evidence_path.display()
            );
        }
        let lethal = match &self.dem {
            None => None,
            Some(dem_path) => {
                let dem =
                    read_dem(dem_path).with_context(|| format!("DEM {}", dem_path.display()))?;
                let georef = satellite.georef;
                let lethal = lethal_pixels(&dem, &slope(&dem)?, self.lethal_slope, w, h, &|p| {
                    georef.pixel_to_geodetic(p)
                })?;
                eprintln!(
                    "DEM: {} of {} pixels steeper than {} rad",
                    lethal.iter().filter(|&&l| l).count(),
                    w * h,
                    self.lethal_slope
                );
                Some(lethal)
            }
        };
        let mut params = FitParams {
            training_max: self.training_max,
            ..FitParams::default()
        };
        params.sparse.inducing = self.inducing;
        params.sparse.seed = self.seed;
        params.hyper.seed = self.seed;
        let progress = bar((w * h) as u64, "GP prediction");
        let started = std::time::Instant::now();
        let prior = fit_prior(
            &features,
            dim,
            &registered,
            evidence.as_ref(),
            lethal.as_deref(),
            &params,
            &mut |done, _| progress.set_position(done as u64),
        )?;
        progress.finish_and_clear();
        let seconds = started.elapsed().as_secs_f64();
        prior
            .traversability
            .write_npy(&self.dir.join("traversability.npy"))?;
        prior.variance.write_npy(&self.dir.join("variance.npy"))?;
        write_png(
            &self.dir.join("traversability.png"),
            &prior.traversability.traversability_image(),
        )?;
        write_png(
            &self.dir.join("traversability_over_satellite.png"),
            &overlay(&satellite.rgb, &prior.traversability),
        )?;
        if let Some(p) = &prior.lethal_probability {
            p.write_npy(&self.dir.join("lethal_probability.npy"))?;
            write_png(&self.dir.join("lethal_probability.png"), &p.grey_image(1.0))?;
            eprintln!(
                "lethal classifier: {} pixels with P(lethal) > 0.5",
                p.data.iter().filter(|&&v| v > 0.5).count()
            );
        }
        let max_var = prior.variance.data.iter().copied().fold(0.0f32, f32::max);
        write_png(
            &self.dir.join("variance.png"),
            &prior.variance.grey_image(max_var.max(1e-12)),
        )?;
        let json = serde_json::json!({
            "satellite": self.satellite,
            "dem": self.dem,
            "lethal_slope_rad": self.lethal_slope,
            "visited_pixels": prior.visited_pixels,
            "training_points": prior.training_points,
            "inducing_points": self.inducing,
            "lengthscales": prior.kernel.lengthscales(),
            "signal_variance": prior.kernel.signal_variance(),
            "noise_variance": prior.kernel.noise_variance(),
            "log_marginal_likelihood": prior.log_marginal_likelihood,
            "lethal_classifier": prior.lethal_probability.is_some(),
            "seconds": seconds,
        });
        let path = self.dir.join("prior.json");
        std::fs::write(&path, serde_json::to_string_pretty(&json)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!(
            "prior of {w}×{h} px from {} visited pixels ({} used) in {seconds:.1} s → {}",
            prior.visited_pixels,
            prior.training_points,
            self.dir.display()
        );
        Ok(())
    }
}
