//! The map product at full size: hyperparameters from 1000 of N = 100 000 synthetic visited cells (D = 16), a
//! sparse GP with M = 256 inducing points, then mean + variance for every pixel of a 4096 × 4096 map; and the
//! exact GP (n = 2000) on 20 000 pixels against scikit-learn's. `cargo bench -p farsight_gp`;
//! `FARSIGHT_GP_MAP_SIDE=1024` for a quicker run.

use std::time::Instant;

use farsight_gp::{ExactGp, HyperConfig, SparseConfig, SparseGp, fit_hyperparameters};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde_json::json;

const DIM: usize = 16;
const VISITED: usize = 100_000;
const EXACT_TRAIN: usize = 2000;
const EXACT_QUERY: usize = 20_000;

/// Spatially smooth per-pixel "satellite features" on a side × side map: a few plane waves per channel, as PCA
/// components of upsampled VFM features look, plus a little pixel noise.
struct Terrain {
    waves: Vec<[f32; 4]>,
}

impl Terrain {
    fn new(rng: &mut ChaCha8Rng) -> Self {
        let waves = (0..DIM * 3)
            .map(|_| {
                let angle = rng.random::<f32>() * std::f32::consts::TAU;
                let frequency = 2.0 + 30.0 * rng.random::<f32>();
                [
                    frequency * angle.cos(),
                    frequency * angle.sin(),
                    rng.random::<f32>() * std::f32::consts::TAU,
                    0.5 + rng.random::<f32>(),
                ]
            })
            .collect();
        Self { waves }
    }

    /// Features at map coordinates (u, v) in [0, 1)².
    fn features(&self, u: f32, v: f32, noise: f32, out: &mut [f32]) {
        for (d, f) in out.iter_mut().enumerate() {
            *f = self.waves[d * 3..d * 3 + 3]
                .iter()
                .map(|w| w[3] * (w[0] * u + w[1] * v + w[2]).sin())
                .sum::<f32>()
                + noise;
        }
    }
}

/// Traversability in [0, 1]: a smooth function of the first few features.
fn traversability(f: &[f32]) -> f64 {
    let s = 0.8 * f[0] - 0.5 * f[1] + 0.3 * f[2] * f[3];
    1.0 / (1.0 + f64::from(-s).exp())
}

fn main() {
    let side: usize = std::env::var("FARSIGHT_GP_MAP_SIDE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4096);
    let threads = rayon::current_num_threads();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let terrain = Terrain::new(&mut rng);

    let mut x = vec![0.0_f32; VISITED * DIM];
    let mut y = Vec::with_capacity(VISITED);
    for row in x.chunks_mut(DIM) {
        let noise = 0.05 * (rng.random::<f32>() - 0.5);
        terrain.features(rng.random(), rng.random(), noise, row);
        y.push((traversability(row) + 0.05 * (rng.random::<f64>() - 0.5)).clamp(0.0, 1.0));
    }

    let start = Instant::now();
    let hyper = fit_hyperparameters(&x, DIM, &y, &HyperConfig::default()).expect("hyperparameters");
    let hyper_s = start.elapsed().as_secs_f64();
    let kernel = hyper.kernel;

    let start = Instant::now();
    let sparse = SparseGp::fit(&kernel, &x, DIM, &y, &SparseConfig::default()).expect("sparse fit");
    let fit_s = start.elapsed().as_secs_f64();

    let pixels = side * side;
    let start = Instant::now();
    let mut map = vec![0.0_f32; pixels * DIM];
    let step = 1.0 / side as f32;
    for (p, row) in map.chunks_mut(DIM).enumerate() {
        terrain.features((p % side) as f32 * step, (p / side) as f32 * step, 0.0, row);
    }
    let make_s = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let mut shown = 0;
    let predicted = sparse
        .predictor()
        .predict_map_with_progress(&map, DIM, |done, total| {
            if done * 10 >= (shown + 1) * total {
                shown = done * 10 / total;
                eprint!("\r  predicting: {}%", shown * 10);
            }
        })
        .expect("map prediction");
    eprintln!();
    let predict_s = start.elapsed().as_secs_f64();

    // The f32 map path against the f64 path on the first pixels.
    let check = &map[..EXACT_QUERY.min(pixels) * DIM];
    let precise = sparse
        .predictor()
        .predict(check, DIM)
        .expect("f64 prediction");
    let diff = |a: &[f32], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(&p, q)| (f64::from(p) - q).abs())
            .fold(0.0, f64::max)
    };
    let mean_diff = diff(&predicted.mean, &precise.mean);
    let var_diff = diff(&predicted.variance, &precise.variance);

    println!("farsight_gp on {threads} threads, D = {DIM}:");
    println!(
        "  hyperparameters, exact LML on {} of {VISITED} cells: {hyper_s:.1} s ({} evaluations); l ≈ {:.2}..{:.2}, s² {:.3}, σ² {:.2e}",
        hyper.points,
        hyper.evaluations,
        kernel
            .lengthscales()
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min),
        kernel.lengthscales().iter().cloned().fold(0.0, f64::max),
        kernel.signal_variance(),
        kernel.noise_variance()
    );
    println!(
        "  sparse fit, N = {VISITED}, M = {}: {fit_s:.2} s (k-means + O(N M²)); ELBO {:.0}, jitter {:.1e}",
        sparse.predictor().centres(),
        sparse.elbo(),
        sparse.jitter()
    );
    println!(
        "  map {side}×{side} = {pixels} pixels: predict mean + variance {predict_s:.1} s = {:.2} Mpixel/s \
         (building the synthetic features took {make_s:.1} s)",
        pixels as f64 / predict_s / 1e6
    );
    println!(
        "  f32 map path vs f64 on {} pixels: max |Δmean| {mean_diff:.1e}, max |Δvar| {var_diff:.1e}",
        check.len() / DIM
    );

    // Exact GP, n = 2000, on 20 000 pixels: ours (f32 map path) against scikit-learn's predict(return_std=True).
    let train = &x[..EXACT_TRAIN * DIM];
    let queries = &map[..EXACT_QUERY.min(pixels) * DIM];
    let start = Instant::now();
    let exact = ExactGp::fit(&kernel, train, DIM, &y[..EXACT_TRAIN]).expect("exact fit");
    let exact_fit_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    exact
        .predictor()
        .predict_map(queries, DIM)
        .expect("exact prediction");
    let ours_s = start.elapsed().as_secs_f64();
    let sklearn_s = sklearn_predict_seconds(&kernel, train, &y[..EXACT_TRAIN], queries);
    println!(
        "  exact GP n = {EXACT_TRAIN}, {} pixels: ours {ours_s:.3} s (+ fit {exact_fit_s:.2} s), scikit-learn {sklearn_s:.3} s: {:.1}× faster",
        queries.len() / DIM,
        sklearn_s / ours_s
    );
}

fn sklearn_predict_seconds(
    kernel: &farsight_gp::ArdKernel,
    x: &[f32],
    y: &[f64],
    q: &[f32],
) -> f64 {
    let rows = |v: &[f32]| v.chunks(DIM).map(<[f32]>::to_vec).collect::<Vec<_>>();
    let request = json!({
        "x_train": rows(x), "y_train": y, "x_test": rows(q),
        "lengthscale": kernel.lengthscales(),
        "signal_variance": kernel.signal_variance(),
        "noise_variance": kernel.noise_variance(),
    });
    let reply = farsight_testkit::peer_exchange(
        "gp_reference.py",
        &["time"],
        request.to_string().as_bytes(),
    );
    let reply: serde_json::Value = serde_json::from_slice(&reply).unwrap();
    reply["seconds"].as_f64().unwrap()
}
