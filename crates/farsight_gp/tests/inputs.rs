//! What the crate refuses (each with its named problem, never a panic), and what it promises besides accuracy:
//! the same seed gives the same model, the map path agrees with the f64 path and reports its progress, and far
//! from the data the prediction returns to the prior.

use farsight_gp::{
    ArdKernel, ExactGp, GpError, HyperConfig, SparseConfig, SparseGp, fit_hyperparameters,
};

const DIM: usize = 3;

fn data(n: usize) -> (Vec<f32>, Vec<f64>) {
    let x: Vec<f32> = (0..n * DIM)
        .map(|i| ((i * 37) % 101) as f32 / 101.0)
        .collect();
    let y = x
        .chunks(DIM)
        .map(|r| f64::from(r[0] * r[1]) + 0.3)
        .collect();
    (x, y)
}

fn kernel() -> ArdKernel {
    ArdKernel::new(vec![0.3, 0.5, 1.0], 0.1, 1e-3).unwrap()
}

#[test]
fn bad_training_data_is_refused_by_name() {
    let (x, y) = data(20);
    let k = kernel();
    let mut nan_x = x.clone();
    nan_x[7] = f32::NAN;
    assert!(matches!(
        ExactGp::fit(&k, &nan_x, DIM, &y),
        Err(GpError::NonFiniteFeature {
            row: 2,
            column: 1,
            ..
        })
    ));
    let mut inf_y = y.clone();
    inf_y[4] = f64::INFINITY;
    assert!(matches!(
        SparseGp::fit(&k, &x, DIM, &inf_y, &SparseConfig::default()),
        Err(GpError::NonFiniteTarget { index: 4, .. })
    ));
    // Targets may be f32 too, and a NaN there is named the same way.
    let mut y32: Vec<f32> = y.iter().map(|&v| v as f32).collect();
    y32[5] = f32::NAN;
    assert!(matches!(
        fit_hyperparameters(&x, DIM, &y32, &HyperConfig::default()),
        Err(GpError::NonFiniteTarget { index: 5, .. })
    ));
    assert_eq!(
        ExactGp::fit(&k, &x, DIM, &y[..19]).unwrap_err(),
        GpError::LengthMismatch {
            rows: 20,
            targets: 19
        }
    );
    assert_eq!(
        ExactGp::fit(&k, &x[..59], DIM, &y).unwrap_err(),
        GpError::RaggedFeatures { len: 59, dim: 3 }
    );
    assert_eq!(
        ExactGp::fit(&k, &[], DIM, &[] as &[f64]).unwrap_err(),
        GpError::Empty
    );
    assert_eq!(
        fit_hyperparameters(&[], DIM, &[] as &[f64], &HyperConfig::default()).unwrap_err(),
        GpError::Empty
    );
    assert_eq!(
        ExactGp::fit(&k, &x, 2, &y).unwrap_err(),
        GpError::DimensionMismatch {
            expected: 3,
            got: 2
        }
    );
    assert_eq!(
        fit_hyperparameters(&x, 0, &y, &HyperConfig::default()).unwrap_err(),
        GpError::ZeroDimension
    );
}

#[test]
fn bad_queries_settings_and_hyperparameters_are_refused_by_name() {
    let (x, y) = data(20);
    let k = kernel();
    let predictor = ExactGp::fit(&k, &x, DIM, &y).unwrap().into_predictor();
    assert_eq!(
        predictor.predict(&x[..8], 4).unwrap_err(),
        GpError::DimensionMismatch {
            expected: 3,
            got: 4
        }
    );
    assert_eq!(
        predictor.predict_map(&x[..8], DIM).unwrap_err(),
        GpError::RaggedFeatures { len: 8, dim: 3 }
    );
    assert_eq!(predictor.predict_map(&[], DIM).unwrap_err(), GpError::Empty);
    let mut inf_q = x[..9].to_vec();
    inf_q[8] = f32::NEG_INFINITY;
    assert!(matches!(
        predictor.predict_map(&inf_q, DIM),
        Err(GpError::NonFiniteFeature {
            row: 2,
            column: 2,
            ..
        })
    ));
    // Inducing points are checked like features.
    assert!(matches!(
        SparseGp::fit_with_inducing(&k, &x, DIM, &y, &[0.0, f32::NAN, 0.0]),
        Err(GpError::NonFiniteFeature { .. })
    ));
    let none = SparseConfig {
        inducing: 0,
        ..SparseConfig::default()
    };
    assert!(matches!(
        SparseGp::fit(&k, &x, DIM, &y, &none),
        Err(GpError::InvalidConfig(_))
    ));
    let inverted = HyperConfig {
        noise_bounds: (1.0, 1e-3),
        ..HyperConfig::default()
    };
    assert!(matches!(
        fit_hyperparameters(&x, DIM, &y, &inverted),
        Err(GpError::InvalidConfig(_))
    ));
    assert!(matches!(
        ArdKernel::new(vec![1.0, 0.0], 1.0, 0.1),
        Err(GpError::InvalidHyperparameter {
            name: "lengthscale",
            ..
        })
    ));
    assert!(matches!(
        ArdKernel::new(vec![1.0], f64::NAN, 0.1),
        Err(GpError::InvalidHyperparameter {
            name: "signal_variance",
            ..
        })
    ));
    assert!(matches!(
        ArdKernel::from_log_params(&[0.0]),
        Err(GpError::InvalidConfig(_))
    ));
    assert_eq!(
        ArdKernel::from_log_params(&[0.0, 0.0]).unwrap_err(),
        GpError::ZeroDimension
    );
    assert_eq!(
        ArdKernel::from_log_params(&k.log_params())
            .unwrap()
            .lengthscales()[2],
        1.0
    );
}

#[test]
fn same_seed_same_model_and_the_map_path_agrees_with_f64() {
    let (x, y) = data(600);
    let config = HyperConfig {
        max_points: 100,
        restarts: 1,
        max_iterations: 30,
        seed: 9,
        ..HyperConfig::default()
    };
    let a = fit_hyperparameters(&x, DIM, &y, &config).unwrap();
    let b = fit_hyperparameters(&x, DIM, &y, &config).unwrap();
    assert_eq!(a.kernel, b.kernel);
    assert_eq!(a.points, 100);

    let sparse = SparseConfig {
        inducing: 32,
        seed: 4,
        ..SparseConfig::default()
    };
    let one = SparseGp::fit(&a.kernel, &x, DIM, &y, &sparse).unwrap();
    let two = SparseGp::fit(&a.kernel, &x, DIM, &y, &sparse).unwrap();
    assert_eq!(one.inducing_points(), two.inducing_points());
    assert_eq!(one.inducing_points().len(), 32 * DIM);

    // 5000 queries: two chunks, so progress is reported more than once and ends at the total.
    let queries: Vec<f32> = (0..5000 * DIM)
        .map(|i| ((i * 53) % 97) as f32 / 97.0)
        .collect();
    let mut reports = Vec::new();
    let map = one
        .predictor()
        .predict_map_with_progress(&queries, DIM, |done, total| reports.push((done, total)))
        .unwrap();
    assert_eq!(reports.last(), Some(&(5000, 5000)));
    assert!(reports.windows(2).all(|w| w[0].0 < w[1].0));
    let precise = one.predictor().predict(&queries, DIM).unwrap();
    assert_eq!(map, two.predictor().predict_map(&queries, DIM).unwrap());
    let worst = |a: &[f32], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(&p, q)| (f64::from(p) - q).abs())
            .fold(0.0, f64::max)
    };
    let (dm, dv) = (
        worst(&map.mean, &precise.mean),
        worst(&map.variance, &precise.variance),
    );
    println!(
        "f32 map vs f64: max |Δmean| {dm:.1e}, max |Δvar| {dv:.1e} (s² {:.2})",
        a.kernel.signal_variance()
    );
    assert!(dm < 1e-5);
    assert!(dv < 1e-5 * a.kernel.signal_variance());
}

#[test]
fn far_from_the_data_the_prediction_is_the_prior() {
    let (x, y) = data(50);
    let k = kernel();
    let far = [100.0_f32, -100.0, 100.0];
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let exact = ExactGp::fit(&k, &x, DIM, &y).unwrap();
    let sparse = SparseGp::fit(&k, &x, DIM, &y, &SparseConfig::default()).unwrap();
    for predictor in [exact.predictor(), sparse.predictor()] {
        let p = predictor.predict(&far, DIM).unwrap();
        assert!((p.mean[0] - mean).abs() < 1e-12 && (predictor.target_mean() - mean).abs() < 1e-12);
        assert!((p.variance[0] - k.signal_variance()).abs() < 1e-12);
    }
    // Fewer rows than the 256 inducing points asked for: every row becomes one.
    assert_eq!(sparse.predictor().centres(), 50);
}
