//! farsight_gp against scikit-learn (tests/peers/gp_reference.py): the exact posterior, the log marginal
//! likelihood and its gradient, the sparse posterior with all and with few inducing points, and the
//! hyperparameter search. Measured differences are printed (`cargo test -p farsight_gp -- --nocapture`).

use farsight_gp::{ArdKernel, ExactGp, HyperConfig, SparseConfig, SparseGp, fit_hyperparameters};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde_json::{Value, json};

fn peer(mode: &str, request: &Value) -> Value {
    let reply =
        farsight_testkit::peer_exchange("gp_reference.py", &[mode], request.to_string().as_bytes());
    serde_json::from_slice(&reply).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn rows(x: &[f32], dim: usize) -> Vec<Vec<f32>> {
    x.chunks(dim).map(<[f32]>::to_vec).collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Uniform features in [0, 1]^dim and a smooth traversability-like target in [0, 1] with a little noise.
fn smooth_data(n: usize, dim: usize, seed: u64) -> (Vec<f32>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x: Vec<f32> = (0..n * dim).map(|_| rng.random::<f32>()).collect();
    let y = x
        .chunks(dim)
        .map(|r| {
            let (a, b, c) = (f64::from(r[0]), f64::from(r[1]), f64::from(r[2]));
            0.5 + 0.3 * (3.0 * a).sin() * (2.0 * b).cos()
                + 0.1 * c
                + 0.02 * (rng.random::<f64>() - 0.5)
        })
        .collect();
    (x, y)
}

fn fixed_request(kernel: &ArdKernel, x: &[f32], y: &[f64], q: &[f32], dim: usize) -> Value {
    json!({
        "x_train": rows(x, dim), "y_train": y, "x_test": rows(q, dim),
        "lengthscale": kernel.lengthscales(),
        "signal_variance": kernel.signal_variance(),
        "noise_variance": kernel.noise_variance(),
    })
}

fn ard8() -> ArdKernel {
    ArdKernel::new(vec![0.4, 0.6, 0.8, 1.0, 1.3, 1.6, 2.0, 3.0], 0.05, 1e-3).unwrap()
}

#[test]
fn exact_posterior_equals_scikit_learn() {
    let dim = 8;
    let (x, y) = smooth_data(300, dim, 1);
    let (q, _) = smooth_data(200, dim, 2);
    let kernel = ard8();
    let reference = peer("predict", &fixed_request(&kernel, &x, &y, &q, dim));
    let (sk_mean, sk_std) = (floats(&reference["mean"]), floats(&reference["std"]));

    let gp = ExactGp::fit(&kernel, &x, dim, &y).unwrap();
    let ours = gp.predictor().predict(&q, dim).unwrap();
    let std: Vec<f64> = ours.variance.iter().map(|v| v.sqrt()).collect();
    let (dm, ds) = (
        max_abs_diff(&ours.mean, &sk_mean),
        max_abs_diff(&std, &sk_std),
    );
    // The f32 map path on the same model.
    let map = gp.predictor().predict_map(&q, dim).unwrap();
    let widen = |v: &[f32]| v.iter().map(|&m| f64::from(m)).collect::<Vec<_>>();
    let map_std: Vec<f64> = map.variance.iter().map(|v| f64::from(*v).sqrt()).collect();
    let (fm, fs) = (
        max_abs_diff(&widen(&map.mean), &sk_mean),
        max_abs_diff(&map_std, &sk_std),
    );
    println!(
        "exact n=300 D=8: f64 max |Δmean| {dm:.2e} |Δstd| {ds:.2e}; f32 map |Δmean| {fm:.2e} |Δstd| {fs:.2e}"
    );
    assert!(dm < 1e-3 && ds < 1e-3, "f64: mean {dm:e}, std {ds:e}");
    assert!(fm < 1e-3 && fs < 1e-3, "f32: mean {fm:e}, std {fs:e}");
}

#[test]
fn log_marginal_likelihood_and_gradient_equal_scikit_learn() {
    let dim = 8;
    let (x, y) = smooth_data(300, dim, 3);
    let kernels = [
        ard8(),
        ArdKernel::new(vec![0.2, 0.3, 5.0, 0.7, 0.9, 1.1, 0.5, 2.5], 0.2, 0.02).unwrap(),
    ];
    let thetas: Vec<Vec<f64>> = kernels.iter().map(ArdKernel::log_params).collect();
    let reference = peer(
        "lml",
        &json!({"x_train": rows(&x, dim), "y_train": y, "thetas": thetas}),
    );
    for (kernel, reference) in kernels.iter().zip(reference.as_array().unwrap()) {
        let gp = ExactGp::fit(kernel, &x, dim, &y).unwrap();
        let sk_lml = reference["lml"].as_f64().unwrap();
        let sk_grad = floats(&reference["gradient"]);
        let lml = gp.log_marginal_likelihood();
        let grad = gp.log_marginal_likelihood_gradient();
        let lml_rel = (lml - sk_lml).abs() / sk_lml.abs();
        let scale = sk_grad.iter().fold(1.0_f64, |m, g| m.max(g.abs()));
        let grad_rel = max_abs_diff(&grad, &sk_grad) / scale;
        println!(
            "LML {lml:.6} (sklearn {sk_lml:.6}) rel {lml_rel:.1e}; gradient rel {grad_rel:.1e}"
        );
        assert!(lml_rel < 1e-6, "LML {lml} vs {sk_lml}");
        assert!(grad_rel < 1e-6, "gradient {grad:?} vs {sk_grad:?}");
    }
}

#[test]
fn sparse_with_every_training_point_inducing_is_the_exact_posterior() {
    let dim = 8;
    let (x, y) = smooth_data(300, dim, 4);
    let (q, _) = smooth_data(100, dim, 5);
    let kernel = ard8();
    let reference = peer("predict", &fixed_request(&kernel, &x, &y, &q, dim));
    let sparse = SparseGp::fit_with_inducing(&kernel, &x, dim, &y, &x).unwrap();
    let ours = sparse.predictor().predict(&q, dim).unwrap();
    let std: Vec<f64> = ours.variance.iter().map(|v| v.sqrt()).collect();
    let dm = max_abs_diff(&ours.mean, &floats(&reference["mean"]));
    let ds = max_abs_diff(&std, &floats(&reference["std"]));
    // With Z = X the bound is tight: the ELBO equals the exact LML up to the jitter.
    let exact = ExactGp::fit(&kernel, &x, dim, &y)
        .unwrap()
        .log_marginal_likelihood();
    println!(
        "sparse Z=X n=300: max |Δmean| {dm:.2e} |Δstd| {ds:.2e}; ELBO {:.4} vs LML {exact:.4} (jitter {:.0e})",
        sparse.elbo(),
        sparse.jitter()
    );
    assert!(dm < 1e-3 && ds < 1e-3, "mean {dm:e}, std {ds:e}");
    assert!(sparse.elbo() <= exact + 1e-6 && exact - sparse.elbo() < 1e-2 * exact.abs());
}

#[test]
fn sparse_with_few_inducing_points_stays_close_to_the_exact_posterior() {
    // Smooth target in 4-D, N = 2000 training points, M = 64 k-means inducing points.
    let dim = 4;
    let (x, y) = smooth_data(2000, dim, 6);
    let (q, _) = smooth_data(500, dim, 7);
    let kernel = ArdKernel::new(vec![0.5, 0.5, 0.8, 2.0], 0.05, 1e-4).unwrap();
    let reference = peer("predict", &fixed_request(&kernel, &x, &y, &q, dim));
    let (sk_mean, sk_std) = (floats(&reference["mean"]), floats(&reference["std"]));
    let config = SparseConfig {
        inducing: 64,
        ..SparseConfig::default()
    };
    let sparse = SparseGp::fit(&kernel, &x, dim, &y, &config).unwrap();
    let ours = sparse.predictor().predict(&q, dim).unwrap();
    let rmse = (ours
        .mean
        .iter()
        .zip(&sk_mean)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / ours.mean.len() as f64)
        .sqrt();
    let y_std = {
        let m = y.iter().sum::<f64>() / y.len() as f64;
        (y.iter().map(|v| (v - m).powi(2)).sum::<f64>() / y.len() as f64).sqrt()
    };
    // DTC/VFE variance is not bounded below by the exact one in general: at an inducing point it is
    // var(u | y) under a model that hears y without the Nyström residual K − Q as extra noise, which can be
    // smaller. The shortfall is of the order of that residual, small when M points cover a smooth 4-D input
    // set, so a small tolerance holds; the excess is what the approximation costs.
    let gap: Vec<f64> = ours
        .variance
        .iter()
        .zip(&sk_std)
        .map(|(v, s)| v - s * s)
        .collect();
    let under = -gap.iter().cloned().fold(f64::INFINITY, f64::min);
    let over = gap.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let lml = peer(
        "lml",
        &json!({"x_train": rows(&x, dim), "y_train": y, "thetas": [kernel.log_params()], "gradient": false}),
    )[0]["lml"]
        .as_f64()
        .unwrap();
    println!(
        "sparse N=2000 M=64 D=4: mean RMSE {rmse:.2e} (target std {y_std:.3}); variance below exact by at most \
         {under:.2e}, above by at most {over:.2e} (s² = 0.05); ELBO {:.2} ≤ exact LML {lml:.2}",
        sparse.elbo()
    );
    // Measured 1.2e-3 (1 % of the target's spread); the bound leaves a factor of 4.
    assert!(rmse < 5e-3, "mean RMSE {rmse:e}");
    // Measured 1.1e-6 = 2e-5 s²; the bound is 2e-3 s².
    assert!(under < 1e-4, "sparse variance below exact by {under:e}");
    // Titsias' bound is a lower bound on the exact evidence: a theorem, checked against scikit-learn's LML.
    assert!(sparse.elbo() <= lml + 1e-6);
}

#[test]
fn hyperparameter_search_reaches_scikit_learns_optimum() {
    let (dim, n) = (3, 200);
    let truth = json!({"n": n, "lengthscale": [0.15, 0.3, 0.6], "signal_variance": 0.05,
                       "noise_variance": 1e-3, "mean": 0.5, "seed": 11});
    let data = peer("sample", &truth);
    let x: Vec<f32> = floats(&data["x"]).iter().map(|&v| v as f32).collect();
    let y = floats(&data["y"]);
    let reference = peer(
        "fit",
        &json!({"x_train": rows(&x, dim), "y_train": y, "restarts": 2}),
    );
    let sk_lml = reference["lml"].as_f64().unwrap();
    let sk_l: Vec<f64> = floats(&reference["theta"])[..dim]
        .iter()
        .map(|v| v.exp())
        .collect();

    let config = HyperConfig {
        seed: 3,
        ..HyperConfig::default()
    };
    let fit = fit_hyperparameters(&x, dim, &y, &config).unwrap();
    assert_eq!(fit.points, n);
    println!(
        "hyperparameters: LML {:.4} vs sklearn {sk_lml:.4} (Δ {:+.2e}); l {:?} vs sklearn {sk_l:?} (truth [0.15, 0.3, 0.6]); \
         s² {:.4}, σ² {:.2e}; {} evaluations",
        fit.log_marginal_likelihood,
        fit.log_marginal_likelihood - sk_lml,
        fit.kernel.lengthscales(),
        fit.kernel.signal_variance(),
        fit.kernel.noise_variance(),
        fit.evaluations
    );
    // The robust check is the objective itself: both maximise the same LML, so ours must be at least as high
    // (up to optimiser tolerance). Lengthscales of a 200-point sample are only loosely identified.
    assert!(
        fit.log_marginal_likelihood >= sk_lml - 1e-3,
        "LML {} < {sk_lml}",
        fit.log_marginal_likelihood
    );
    // And the reported value is the exact LML at the returned kernel.
    let again = ExactGp::fit(&fit.kernel, &x, dim, &y)
        .unwrap()
        .log_marginal_likelihood();
    assert!((again - fit.log_marginal_likelihood).abs() < 1e-8 * again.abs());
}
