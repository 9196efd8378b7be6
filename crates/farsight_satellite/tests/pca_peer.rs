//! The PCA against scikit-learn's on the same vectors.

use farsight_satellite::Pca;
use farsight_testkit::{peer, run_ok};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

const ROWS: usize = 3000;
const CHANNELS: usize = 64;
const DIM: usize = 16;

/// Rows with a known spectrum: 24 latent directions with standard deviations falling by 0.8 each (well
/// separated eigenvalues, so the components are defined), mixed by a random matrix, plus white noise.
fn vectors() -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut normal = move || {
        let (u1, u2) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let mix: Vec<f64> = (0..24 * CHANNELS).map(|_| normal()).collect();
    let offset: Vec<f64> = (0..CHANNELS).map(|_| 3.0 * normal()).collect();
    let mut out = Vec::with_capacity(ROWS * CHANNELS);
    for _ in 0..ROWS {
        let z: Vec<f64> = (0..24).map(|k| 0.8f64.powi(k) * normal()).collect();
        for c in 0..CHANNELS {
            let v: f64 = (0..24).map(|k| z[k] * mix[k * CHANNELS + c]).sum();
            out.push((offset[c] + v + 0.01 * normal()) as f32);
        }
    }
    out
}

#[test]
fn pca_matches_scikit_learn() {
    let x = vectors();
    let ours = Pca::fit(&x, CHANNELS, DIM, ROWS, 0);

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.f32");
    std::fs::write(
        &path,
        x.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>(),
    )
    .unwrap();
    let out = run_ok(
        peer("satellite_reference.py")
            .arg("pca")
            .arg(&path)
            .args([ROWS, CHANNELS, DIM].map(|v| v.to_string())),
    );
    let theirs: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let floats = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };

    let ratio = floats(&theirs["explained_variance_ratio"]);
    let worst_ratio = ratio
        .iter()
        .zip(&ours.explained_variance_ratio)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let mut worst_component = 0.0f64;
    let mut flipped = 0;
    for (k, row) in theirs["components"].as_array().unwrap().iter().enumerate() {
        let theirs = floats(row);
        let ours = &ours.components[k * CHANNELS..(k + 1) * CHANNELS];
        let dot: f64 = theirs.iter().zip(ours).map(|(a, b)| a * b).sum();
        flipped += usize::from(dot < 0.0);
        let sign = dot.signum();
        let diff = theirs
            .iter()
            .zip(ours)
            .map(|(a, b)| (a - sign * b).abs())
            .fold(0.0, f64::max);
        worst_component = worst_component.max(diff);
    }
    eprintln!(
        "PCA vs scikit-learn: ratios {:.4?}… (sum {:.6}); worst |Δratio| {worst_ratio:.1e}, worst component \
         entry {worst_component:.1e}, {flipped} of {DIM} signs differ",
        &ours.explained_variance_ratio[..4],
        ours.explained_variance_ratio.iter().sum::<f64>()
    );
    assert!(worst_ratio < 1e-4, "{worst_ratio}");
    assert!(worst_component < 1e-4, "{worst_component}");
    // Both put each component's largest entry positive, so even the signs agree.
    assert_eq!(flipped, 0);
    let mean = floats(&theirs["mean"]);
    assert!(
        mean.iter()
            .zip(&ours.mean)
            .all(|(a, b)| (a - b).abs() < 1e-9)
    );

    // Projections are centred and carry the explained variance.
    let y = ours.project(&x);
    let var0: f64 = y
        .iter()
        .step_by(DIM)
        .map(|&v| f64::from(v).powi(2))
        .sum::<f64>()
        / (ROWS - 1) as f64;
    assert!((var0 / ours.explained_variance[0] - 1.0).abs() < 1e-4);
}

#[test]
fn a_seeded_subset_is_reproducible_and_close_to_the_full_fit() {
    let x = vectors();
    let full = Pca::fit(&x, CHANNELS, DIM, ROWS, 0);
    let a = Pca::fit(&x, CHANNELS, DIM, 1000, 5);
    assert_eq!(a, Pca::fit(&x, CHANNELS, DIM, 1000, 5));
    assert_ne!(a, Pca::fit(&x, CHANNELS, DIM, 1000, 6));
    let gap = (a.explained_variance_ratio[0] - full.explained_variance_ratio[0]).abs();
    assert!(gap < 0.03, "{gap}");
}
