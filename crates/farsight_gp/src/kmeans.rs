//! Inducing points by k-means (k-means++ seeding, then Lloyd iterations) in the kernel's metric, where distance
//! is what decides how well an inducing point stands in for a training point.

use nalgebra::DMatrix;
use rand::RngExt;
use rand::rngs::ChaCha8Rng;

use crate::kernel::column_norms;

/// Up to `k` centres (columns) for the points (columns of a D × n matrix). Fewer come back only when the points
/// have fewer than `k` distinct values. Empty clusters keep their previous centre.
pub(crate) fn kmeans(
    points: &DMatrix<f64>,
    k: usize,
    iterations: usize,
    rng: &mut ChaCha8Rng,
) -> DMatrix<f64> {
    let dim = points.nrows();
    let mut centres = plus_plus(points, k, rng);
    for _ in 0..iterations {
        let assignment = nearest(points, &centres);
        let mut sums = vec![0.0; centres.len()];
        let mut counts = vec![0usize; centres.ncols()];
        for (point, &c) in points.as_slice().chunks_exact(dim).zip(&assignment) {
            sums[c * dim..(c + 1) * dim]
                .iter_mut()
                .zip(point)
                .for_each(|(s, p)| *s += p);
            counts[c] += 1;
        }
        let mut moved = false;
        for ((centre, sum), &count) in centres
            .as_mut_slice()
            .chunks_exact_mut(dim)
            .zip(sums.chunks_exact(dim))
            .zip(&counts)
        {
            if count > 0 {
                for (c, s) in centre.iter_mut().zip(sum) {
                    let mean = s / count as f64;
                    moved |= mean != *c;
                    *c = mean;
                }
            }
        }
        if !moved {
            break;
        }
    }
    centres
}

/// k-means++: each next seed is drawn with probability proportional to its squared distance from the seeds so far.
fn plus_plus(points: &DMatrix<f64>, k: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
    let dim = points.nrows();
    let rows: Vec<&[f64]> = points.as_slice().chunks_exact(dim).collect();
    let distance =
        |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
    let first = rng.random_range(0..rows.len());
    let mut chosen = vec![first];
    let mut d2: Vec<f64> = rows.iter().map(|r| distance(r, rows[first])).collect();
    while chosen.len() < k {
        let total: f64 = d2.iter().sum();
        if total <= 0.0 {
            break;
        }
        let mut target = rng.random::<f64>() * total;
        // Rounding can leave the target unspent: fall back to the last point not yet covered.
        let next = d2
            .iter()
            .position(|&d| {
                target -= d;
                target < 0.0
            })
            .or_else(|| d2.iter().rposition(|&d| d > 0.0));
        let Some(next) = next else { break };
        chosen.push(next);
        for (d, r) in d2.iter_mut().zip(&rows) {
            *d = d.min(distance(r, rows[next]));
        }
    }
    points.select_columns(&chosen)
}

/// The nearest centre of every point: argmin_c ‖z_c‖² − 2 z_c·x, the cross products as one gemm.
fn nearest(points: &DMatrix<f64>, centres: &DMatrix<f64>) -> Vec<usize> {
    let norms = column_norms(centres);
    let mut cross = DMatrix::zeros(centres.ncols(), points.ncols());
    cross.gemm(1.0, &centres.transpose(), points, 0.0);
    cross
        .column_iter()
        .map(|col| {
            let mut best = (0, f64::INFINITY);
            for (c, (&dot, &norm)) in col.iter().zip(&norms).enumerate() {
                let score = norm - 2.0 * dot;
                if score < best.1 {
                    best = (c, score);
                }
            }
            best.0
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn finds_separated_clusters_and_stops_at_distinct_points() {
        // Three tight clusters in 2-D: every centre must land inside one, one centre per cluster.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let anchors = [(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)];
        let points = DMatrix::from_fn(2, 300, |d, j| {
            let a = anchors[j % 3];
            [a.0, a.1][d] + (j as f64 * 0.37).sin() * 0.1
        });
        let centres = kmeans(&points, 3, 20, &mut rng);
        let mut hits = [0; 3];
        for c in centres.column_iter() {
            let i = anchors
                .iter()
                .position(|a| (c[0] - a.0).abs() < 0.5 && (c[1] - a.1).abs() < 0.5)
                .expect("centre inside a cluster");
            hits[i] += 1;
        }
        assert_eq!(hits, [1, 1, 1]);
        // Two distinct values cannot give five centres.
        let two = DMatrix::from_fn(1, 10, |_, j| (j % 2) as f64);
        assert_eq!(kmeans(&two, 5, 5, &mut rng).ncols(), 2);
    }
}
