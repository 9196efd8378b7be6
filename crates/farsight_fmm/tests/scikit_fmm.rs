//! Arrival times against scikit-fmm (`tests/peers/fmm_reference.py`: `skfmm.travel_time(phi, speed, dx,
//! order=1)`, impassable cells masked): the same unreached cells, and times within 1e-6 relative.

use farsight_fmm::{Grid, Point, point_source_phi, travel_time};
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

/// scikit-fmm's times on the grid, inf where masked or unreached.
fn skfmm(grid: &Grid, phi: &[f64], speed: &[f64]) -> Vec<f64> {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, values: &[f64]| {
        let path = dir.path().join(name);
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        std::fs::write(&path, bytes).unwrap();
        path
    };
    let (phi_path, speed_path) = (write("phi", phi), write("speed", speed));
    let out = dir.path().join("out");
    farsight_testkit::run_ok(farsight_testkit::peer("fmm_reference.py").args([
        grid.width().to_string().as_ref(),
        grid.height().to_string().as_ref(),
        grid.cell_size().to_string().as_ref(),
        phi_path.as_os_str(),
        speed_path.as_os_str(),
        out.as_os_str(),
    ]));
    std::fs::read(out)
        .unwrap()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

/// Asserts that ours and scikit-fmm's times agree and returns the largest relative difference.
fn assert_matches_skfmm(case: &str, grid: &Grid, phi: &[f64], speed: &[f64]) -> f64 {
    let ours = travel_time(grid, speed, phi).unwrap();
    let reference = skfmm(grid, phi, speed);
    assert_eq!(reference.len(), grid.cells());
    let mut worst: f64 = 0.0;
    let mut reached = 0;
    for (i, (&a, &b)) in ours.times().iter().zip(&reference).enumerate() {
        assert_eq!(
            a.is_finite(),
            b.is_finite(),
            "{case}: cell {i}: ours {a}, skfmm {b}"
        );
        if b.is_finite() {
            reached += 1;
            worst = worst.max(if a == b { 0.0 } else { (a - b).abs() / b.abs() });
        }
    }
    println!("{case}: {reached} reached cells, max relative difference {worst:.3e}");
    assert!(worst <= 1e-6, "{case}: max relative difference {worst:e}");
    worst
}

/// 1 + a sum of six random plane waves, between 0.2 and 1.8 m/s.
fn smooth_speed(grid: &Grid, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let waves: Vec<[f64; 4]> = (0..6)
        .map(|_| {
            let angle = rng.random::<f64>() * std::f64::consts::TAU;
            let k = 0.02 + 0.15 * rng.random::<f64>();
            let phase = rng.random::<f64>() * std::f64::consts::TAU;
            [0.8 / 6.0, k * angle.cos(), k * angle.sin(), phase]
        })
        .collect();
    let dx = grid.cell_size();
    (0..grid.cells())
        .map(|i| {
            let (x, y) = (
                (i % grid.width()) as f64 * dx,
                (i / grid.width()) as f64 * dx,
            );
            1.0 + waves
                .iter()
                .map(|[a, kx, ky, p]| a * (kx * x + ky * y + p).sin())
                .sum::<f64>()
        })
        .collect()
}

#[test]
fn constant_speed_point_source() {
    let grid = Grid::new(120, 100, 1.0).unwrap();
    let phi = point_source_phi(&grid, Point { x: 47.3, y: 52.8 }).unwrap();
    assert_matches_skfmm("constant speed", &grid, &phi, &vec![1.5; grid.cells()]);
}

#[test]
fn random_smooth_speed() {
    let grid = Grid::new(150, 150, 1.0).unwrap();
    let phi = point_source_phi(&grid, Point { x: 80.6, y: 61.1 }).unwrap();
    assert_matches_skfmm("smooth speed", &grid, &phi, &smooth_speed(&grid, 7));
}

#[test]
fn impassable_walls_with_a_gap_and_a_closed_pocket() {
    let grid = Grid::new(160, 120, 1.0).unwrap();
    let (w, h) = (grid.width(), grid.height());
    let mut speed = smooth_speed(&grid, 11);
    // A wall across the whole grid at row 40 but for a gap at columns 100..108, a half wall at column 60,
    // and a closed box (rows 80..=95, columns 20..=40) whose inside is never reached.
    for col in (0..w).filter(|c| !(100..108).contains(c)) {
        speed[40 * w + col] = 0.0;
    }
    for row in 40..h - 20 {
        speed[row * w + 60] = 0.0;
    }
    for row in 80..=95 {
        for col in 20..=40 {
            if row == 80 || row == 95 || col == 20 || col == 40 {
                speed[row * w + col] = 0.0;
            }
        }
    }
    // A line source along row 5: phi is exactly 0 there, the other kind of initial front.
    let phi: Vec<f64> = (0..grid.cells()).map(|i| (i / w) as f64 - 5.0).collect();
    assert_matches_skfmm("walls", &grid, &phi, &speed);
    let ours = travel_time(&grid, &speed, &phi).unwrap();
    assert!(ours.times()[85 * w + 30].is_infinite(), "inside the box");
    assert!(ours.times()[40 * w + 10].is_infinite(), "on the wall");
    assert!(ours.times()[100 * w + 30].is_finite(), "beyond the gap");
}

#[test]
fn rectangular_grid_with_a_disc_source_and_dx_not_1() {
    let grid = Grid::new(173, 61, 0.37).unwrap();
    let dx = grid.cell_size();
    // phi < 0 inside a disc of radius 4 m: the march runs outwards and inwards from its edge.
    let phi: Vec<f64> = (0..grid.cells())
        .map(|i| {
            let (x, y) = ((i % 173) as f64 * dx, (i / 173) as f64 * dx);
            (x - 20.0).hypot(y - 9.0) - 4.0
        })
        .collect();
    assert_matches_skfmm(
        "rectangular, dx = 0.37",
        &grid,
        &phi,
        &smooth_speed(&grid, 3),
    );
}
