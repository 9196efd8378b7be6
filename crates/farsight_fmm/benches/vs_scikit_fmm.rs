//! First-order FMM on 2000×2000 against scikit-fmm (`tests/peers/fmm_reference.py`, timing only
//! `skfmm.travel_time`), and one label-pipeline sample: FMM over a 600×600 crop at 1 m and 64 paths traced
//! back from a circle of R = 300 m. One thread. `cargo bench -p farsight_fmm`.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use farsight_fmm::{Grid, Point, point_source_phi, travel_time, travel_time_from_point};

/// Smooth terrain, 0.2 to 1.8 m/s, with impassable blobs where a ripple peaks (about 5 % of the cells).
fn terrain(grid: &Grid) -> Vec<f64> {
    let dx = grid.cell_size();
    (0..grid.cells())
        .map(|i| {
            let (x, y) = (
                (i % grid.width()) as f64 * dx,
                (i / grid.width()) as f64 * dx,
            );
            let ripple = (0.11 * x + 0.3).sin() * (0.07 * y - 1.1).sin();
            if ripple > 0.9 {
                0.0
            } else {
                1.0 + 0.5 * (0.013 * x + 0.021 * y).sin() + 0.3 * (0.05 * x - 0.031 * y).cos()
            }
        })
        .collect()
}

/// The best of `runs` timings of `f`, in seconds, and its last result.
fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let start = Instant::now();
        out = Some(black_box(f()));
        best = best.min(start.elapsed().as_secs_f64());
    }
    (best, out.unwrap())
}

/// scikit-fmm's best time over `runs` calls and its result, or why it could not run.
fn skfmm(grid: &Grid, phi: &[f64], speed: &[f64], runs: usize) -> Result<(f64, Vec<f64>), String> {
    let python = std::env::var_os("FARSIGHT_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| farsight_testkit::repo_root().join(".venv/bin/python"));
    if !python.exists() {
        return Err(format!(
            "{} is missing (`cargo xtask setup` makes the venv)",
            python.display()
        ));
    }
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let write = |name: &str, values: &[f64]| {
        let path = dir.path().join(name);
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        std::fs::write(&path, bytes)
            .map(|_| path)
            .map_err(|e| e.to_string())
    };
    let (phi_path, speed_path) = (write("phi", phi)?, write("speed", speed)?);
    let out = dir.path().join("out");
    let output = farsight_testkit::peer("fmm_reference.py")
        .args([
            grid.width().to_string().as_ref(),
            grid.height().to_string().as_ref(),
            grid.cell_size().to_string().as_ref(),
            phi_path.as_os_str(),
            speed_path.as_os_str(),
            out.as_os_str(),
            runs.to_string().as_ref(),
        ])
        .output()
        .map_err(|e| e.to_string())?;
    if !output.status.success() {
        return Err(String::from_utf8_lossy(&output.stderr).into_owned());
    }
    let seconds = String::from_utf8_lossy(&output.stdout)
        .trim()
        .parse()
        .map_err(|e| format!("peer printed no time: {e}"))?;
    let times = std::fs::read(out)
        .map_err(|e| e.to_string())?
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    Ok((seconds, times))
}

fn main() {
    let grid = Grid::new(2000, 2000, 1.0).unwrap();
    let speed = terrain(&grid);
    let phi = point_source_phi(
        &grid,
        Point {
            x: 1000.3,
            y: 999.6,
        },
    )
    .unwrap();
    let (ours, field) = best_of(3, || travel_time(&grid, &speed, &phi).unwrap());
    println!("2000x2000, order 1, one thread:");
    println!("  farsight_fmm       {:>8.1} ms", ours * 1e3);
    match skfmm(&grid, &phi, &speed, 3) {
        Ok((theirs, times)) => {
            let worst = field
                .times()
                .iter()
                .zip(&times)
                .filter(|(_, b)| b.is_finite())
                .map(|(a, b)| if a == b { 0.0 } else { (a - b).abs() / b })
                .fold(0.0, f64::max);
            println!("  skfmm.travel_time  {:>8.1} ms", theirs * 1e3);
            println!(
                "  ratio skfmm / ours {:>8.2}x   (max relative difference {worst:.1e})",
                theirs / ours
            );
        }
        Err(why) => println!("  scikit-fmm not timed: {why}"),
    }

    let crop = Grid::new(600, 600, 1.0).unwrap();
    let speed = terrain(&crop);
    let source = Point { x: 300.0, y: 300.0 };
    let (sample, (goals, traced)) = best_of(10, || {
        let field = travel_time_from_point(&crop, &speed, source).unwrap();
        let goals = field.circle_goals(source, 300.0, 64, 0.0);
        let traced = goals
            .iter()
            .filter(|g| field.trace(g.point).is_ok())
            .count();
        (goals.len(), traced)
    });
    let (fmm_only, _) = best_of(10, || {
        travel_time_from_point(&crop, &speed, source).unwrap()
    });
    println!(
        "label sample: 600x600 at 1 m, R = 300 m, 64 headings ({goals} goals reachable, {traced} traced):"
    );
    println!(
        "  FMM + paths        {:>8.1} ms   (FMM alone {:.1} ms)",
        sample * 1e3,
        fmm_only * 1e3
    );
}
