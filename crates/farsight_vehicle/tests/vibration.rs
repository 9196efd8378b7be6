//! The IMU's ground vibration, measured the way SALON measures it: Welch band power of the accelerometer axes.

mod common;

use common::{flat, secs};
use farsight_vehicle::{DriveCommand, Imu, ImuParams, Pose2, Vehicle, VehicleParams};
use farsight_world::Material;
use std::f64::consts::PI;
use std::time::Duration;

const FS: f64 = 100.0;

/// One-sided power spectral density by Welch's method: 256-sample Hann segments, half overlapping, each
/// de-meaned; a plain DFT, so this reference shares nothing with the model's filters.
fn welch(x: &[f64]) -> Vec<f64> {
    let n = 256;
    let window: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos())
        .collect();
    let w2: f64 = window.iter().map(|w| w * w).sum();
    let mut psd = vec![0.0; n / 2 + 1];
    let mut segments = 0;
    for start in (0..=x.len() - n).step_by(n / 2) {
        let seg = &x[start..start + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        for (k, p) in psd.iter_mut().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for (i, v) in seg.iter().enumerate() {
                let a = 2.0 * PI * (k * i) as f64 / n as f64;
                re += (v - mean) * window[i] * a.cos();
                im -= (v - mean) * window[i] * a.sin();
            }
            let one_sided = if k == 0 || k == n / 2 { 1.0 } else { 2.0 };
            *p += one_sided * (re * re + im * im) / (FS * w2);
        }
        segments += 1;
    }
    psd.iter().map(|p| p / segments as f64).collect()
}

/// Power [(m/s²)²] between `lo` and `hi` Hz.
fn band_power(psd: &[f64], lo: f64, hi: f64) -> f64 {
    let df = FS / (2 * (psd.len() - 1)) as f64;
    psd.iter()
        .enumerate()
        .filter(|(k, _)| (lo..=hi).contains(&(*k as f64 * df)))
        .map(|(_, p)| p * df)
        .sum()
}

/// The three accelerometer axes (x, y, z) over 40 s at `speed` straight ahead on `material`, after 4 s to settle.
fn record(material: Material, speed: f64, params: ImuParams) -> [Vec<f64>; 3] {
    let w = flat(260.0, 20.0, material);
    let mut v = Vehicle::new(
        VehicleParams::default(),
        &w,
        Pose2 {
            x: 5.0,
            y: 10.0,
            yaw: 0.0,
        },
        Duration::ZERO,
    )
    .unwrap();
    let mut imu = Imu::new(params, 42).unwrap();
    let cmd = DriveCommand {
        speed,
        ..Default::default()
    };
    let mut axes = [Vec::new(), Vec::new(), Vec::new()];
    for tick in 1..=4400u32 {
        let now = imu.period() * tick;
        v.command(cmd, now).unwrap();
        v.advance_to(&w, now);
        let r = imu.sample(v.state());
        if now > secs(4.0) {
            for (axis, a) in axes.iter_mut().zip(r.linear_acceleration) {
                axis.push(a);
            }
        }
    }
    assert!(!v.state().at_map_edge && (v.state().speed - speed).abs() < 1e-6);
    axes
}

/// SALON's bands: vertical 2–30 Hz, longitudinal 0–22 Hz, lateral 9–13 Hz.
fn salon_powers(axes: &[Vec<f64>; 3]) -> [f64; 3] {
    [
        band_power(&welch(&axes[2]), 2.0, 30.0),
        band_power(&welch(&axes[0]), 0.0, 22.0),
        band_power(&welch(&axes[1]), 9.0, 13.0),
    ]
}

#[test]
fn vibration_grows_with_speed_and_roughness_and_vanishes_at_rest() {
    let ladder = [
        Material::Trail,
        Material::ShortGrass,
        Material::Brush,
        Material::Rock,
    ];
    let mut previous = [0.0; 3];
    for material in ladder {
        let slow = salon_powers(&record(material, 2.0, ImuParams::default()));
        let fast = salon_powers(&record(material, 5.0, ImuParams::default()));
        for axis in 0..3 {
            assert!(
                fast[axis] > 2.0 * slow[axis],
                "{material:?} axis {axis}: {slow:?} → {fast:?}"
            );
            assert!(
                fast[axis] > 1.2 * previous[axis],
                "{material:?} axis {axis} is not rougher: {fast:?}"
            );
        }
        previous = fast;
    }
    // The RMS scales with roughness × speed, so the power with its square: rock at 5 m/s against a trail at 2.
    let trail = salon_powers(&record(Material::Trail, 2.0, ImuParams::default()))[0];
    let expected = (0.06 * 5.0f64 / (0.005 * 2.0)).powi(2);
    assert!(
        (previous[0] / trail / expected - 1.0).abs() < 0.3,
        "{} vs {expected}",
        previous[0] / trail
    );

    // At rest only the sensor noise is left: far below a trail at walking pace, and nothing at all without it.
    let rest = salon_powers(&record(Material::Rock, 0.0, ImuParams::default()))[0];
    assert!(rest < 0.05 * trail, "{rest} vs {trail}");
    let noiseless = ImuParams {
        accel_noise_m_s2: 0.0,
        ..Default::default()
    };
    let silent = salon_powers(&record(Material::Rock, 0.0, noiseless));
    assert!(silent.iter().all(|p| *p < 1e-20), "{silent:?}");
}

#[test]
fn vertical_vibration_lives_in_its_band_and_has_the_configured_rms() {
    let quiet = ImuParams {
        accel_noise_m_s2: 0.0,
        ..Default::default()
    };
    let axes = record(Material::Brush, 4.0, quiet);
    let psd = welch(&axes[2]);
    let inside = band_power(&psd, 2.0, 30.0);
    let total = band_power(&psd, 0.0, 50.0);
    assert!(inside > 0.9 * total, "{inside} of {total}");
    assert!(band_power(&psd, 40.0, 50.0) < 0.02 * total);
    assert!(band_power(&psd, 0.0, 1.0) < 0.02 * total);
    // RMS = 12 /s × 0.05 m × 4 m/s = 2.4 m/s².
    let rms = total.sqrt();
    assert!((rms - 2.4).abs() < 0.25, "{rms}");
}
