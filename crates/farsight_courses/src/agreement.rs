//! How well a local cost map agrees with the true cost: Spearman's rank correlation over the cells the map
//! has observed. Ranks, not values, because a learned cost is only meant to order the ground (SALON's cost is
//! a vibration scale, the true cost a material price).

use farsight_world::Grid;
use serde::{Deserialize, Serialize};

/// A cost map laid over the world: `width`×`height` cells of `resolution` metres from `origin` (the lower-left
/// corner, ENU), row-major, NaN where the map knows nothing.
#[derive(Debug, Clone, Copy)]
pub struct LocalMap<'a> {
    pub origin: [f64; 2],
    pub resolution: f64,
    pub width: usize,
    pub height: usize,
    pub cost: &'a [f32],
}

/// Agreement of one local map with the true cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Agreement {
    /// Spearman's ρ over the observed cells.
    pub spearman: f64,
    /// How many cells were observed (finite in the map and inside the world).
    pub cells: usize,
    /// Episode time of the map [s].
    pub time_s: f64,
}

/// Spearman's ρ of the observed cells of `map` against `truth` sampled at each cell's centre; `None` with
/// fewer than 10 observed cells or when either side is constant.
pub fn agreement(map: &LocalMap, truth: &Grid<f32>, time_s: f64) -> Option<Agreement> {
    let (mut ours, mut theirs) = (Vec::new(), Vec::new());
    for row in 0..map.height {
        for col in 0..map.width {
            let c = map.cost[row * map.width + col];
            let x = map.origin[0] + (col as f64 + 0.5) * map.resolution;
            let y = map.origin[1] + (row as f64 + 0.5) * map.resolution;
            if let (true, Some(&t)) = (c.is_finite(), truth.at(x, y)) {
                ours.push(f64::from(c));
                theirs.push(f64::from(t));
            }
        }
    }
    if ours.len() < 10 {
        return None;
    }
    spearman(&ours, &theirs).map(|rho| Agreement {
        spearman: rho,
        cells: ours.len(),
        time_s,
    })
}

/// Spearman's ρ: Pearson's correlation of the ranks, ties given their mean rank (as scipy.stats.spearmanr).
pub fn spearman(a: &[f64], b: &[f64]) -> Option<f64> {
    assert_eq!(a.len(), b.len(), "paired samples");
    pearson(&ranks(a), &ranks(b))
}

fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let mut ranks = vec![0.0; values.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        // Ranks start at 1; a run of ties from start to end - 1 shares their mean.
        let mean = (start + end + 1) as f64 / 2.0;
        for &i in &order[start..end] {
            ranks[i] = mean;
        }
        start = end;
    }
    ranks
}

fn pearson(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    (saa > 0.0 && sbb > 0.0).then(|| sab / (saa * sbb).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms() {
        // A monotone map of the truth agrees perfectly; its reverse perfectly disagrees.
        let a = [0.1, 0.5, 0.2, 0.9, 0.3];
        let up: Vec<f64> = a.iter().map(|x| x * x * 3.0 + 1.0).collect();
        let down: Vec<f64> = a.iter().map(|x| -x).collect();
        assert!((spearman(&a, &up).unwrap() - 1.0).abs() < 1e-12);
        assert!((spearman(&a, &down).unwrap() + 1.0).abs() < 1e-12);
        // Ties share their mean rank: [1, 2.5, 2.5, 4].
        assert_eq!(ranks(&[0.0, 1.0, 1.0, 5.0]), [1.0, 2.5, 2.5, 4.0]);
        assert_eq!(spearman(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]), None);
    }

    #[test]
    fn unobserved_cells_do_not_count() {
        let truth = Grid::filled(20, 20, 1.0, [0.0, 0.0], 0.0f32);
        let mut truth = truth;
        for (i, v) in truth.data.iter_mut().enumerate() {
            *v = (i % 20) as f32 / 20.0;
        }
        // The map covers columns 5..15 of row 3..13 of the world, one metre per cell, and is NaN on its left half.
        let (w, h) = (10, 10);
        let cost: Vec<f32> = (0..w * h)
            .map(|i| {
                if i % w < 5 {
                    f32::NAN
                } else {
                    0.3 + (i % w) as f32
                }
            })
            .collect();
        let map = LocalMap {
            origin: [5.0, 3.0],
            resolution: 1.0,
            width: w,
            height: h,
            cost: &cost,
        };
        let got = agreement(&map, &truth, 60.0).unwrap();
        assert_eq!(got.cells, 50);
        assert!((got.spearman - 1.0).abs() < 1e-12);
    }
}
