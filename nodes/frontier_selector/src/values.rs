//! The paper's V_k = A_k · D_k (section IV-D): D_k is a Gaussian in the angle between bin k and the goal
//! heading, and the selector steers along the bin with the largest V_k.

use std::f64::consts::{PI, TAU};

use crate::geometry::wrap;

/// Bin centres θ_k = angle_min + k · angle_increment in base_link [rad].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    pub angle_min: f32,
    pub angle_increment: f32,
    pub count: usize,
}

impl Layout {
    /// `count` equal bins over the full circle [−π, π), the first centred half a bin above −π.
    pub fn full_circle(count: usize) -> Self {
        let increment = TAU / count as f64;
        Self {
            angle_min: (-PI + 0.5 * increment) as f32,
            angle_increment: increment as f32,
            count,
        }
    }

    pub fn centre(&self, k: usize) -> f64 {
        f64::from(self.angle_min) + k as f64 * f64::from(self.angle_increment)
    }
}

/// D_k = exp(−Δ_k² / 2σ²) with Δ_k = θ_k − θ_goal wrapped to (−π, π]; 1 at the goal heading.
pub fn goal_gaussian(theta_k: f64, goal_heading: f64, sigma: f64) -> f64 {
    let d = wrap(theta_k - goal_heading);
    (-d * d / (2.0 * sigma * sigma)).exp()
}

/// D_k over a layout: V_k when no heading scores are used.
pub fn goal_only(layout: &Layout, goal_heading: f64, sigma: f64) -> Vec<f32> {
    (0..layout.count)
        .map(|k| goal_gaussian(layout.centre(k), goal_heading, sigma) as f32)
        .collect()
}

/// V_k = A_k · D_k (NaN where A_k is NaN, i.e. outside the camera's view) and k*, the bin of the largest
/// V_k among the finite ones; `None` when no bin has a score.
///
/// k* is chosen on ln V_k = ln A_k − Δ_k²/2σ², so a goal far outside the view (where D_k underflows to 0
/// for every bin) still ranks the bins by A_k and their angle to the goal. Ties (for example bins whose A_k
/// are all 0) go to the bin nearest the goal heading, then to the lower index.
pub fn frontier_values(
    layout: &Layout,
    scores: &[f32],
    goal_heading: f64,
    sigma: f64,
) -> (Vec<f32>, Option<usize>) {
    let mut best: Option<(f64, f64, usize)> = None;
    let values = scores
        .iter()
        .enumerate()
        .map(|(k, &a)| {
            if a.is_nan() {
                return f32::NAN;
            }
            let d = wrap(layout.centre(k) - goal_heading);
            let log_v = f64::from(a).ln() - d * d / (2.0 * sigma * sigma);
            let better = best.is_none_or(|(best_log, best_d, _)| {
                log_v > best_log || (log_v == best_log && d.abs() < best_d)
            });
            if better {
                best = Some((log_v, d.abs(), k));
            }
            (f64::from(a) * goal_gaussian(layout.centre(k), goal_heading, sigma)) as f32
        })
        .collect();
    (values, best.map(|(_, _, k)| k))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(angle_min: f32, angle_increment: f32, count: usize) -> Layout {
        Layout {
            angle_min,
            angle_increment,
            count,
        }
    }

    /// Five bins at −0.4, −0.2, 0, 0.2, 0.4 rad, goal at 0.3 rad, σ = 0.2: V_k by hand.
    #[test]
    fn values_and_argmax_against_hand_computed_products() {
        let l = layout(-0.4, 0.2, 5);
        let a = [0.9f32, 0.8, 0.3, 0.5, 0.45];
        let (v, k) = frontier_values(&l, &a, 0.3, 0.2);
        // D_k = exp(−(θ_k − 0.3)² / 0.08): Δ = −0.7, −0.5, −0.3, −0.1, 0.1.
        let expected = [
            0.9 * (-0.49f64 / 0.08).exp(),
            0.8 * (-0.25f64 / 0.08).exp(),
            0.3 * (-0.09f64 / 0.08).exp(),
            0.5 * (-0.01f64 / 0.08).exp(),
            0.45 * (-0.01f64 / 0.08).exp(),
        ];
        for (got, want) in v.iter().zip(expected) {
            assert!((f64::from(*got) - want).abs() < 1e-6, "{got} vs {want}");
        }
        // 0.5·e^−0.125 = 0.441 beats 0.45·e^−0.125 = 0.397 and 0.3·e^−1.125 = 0.097.
        assert_eq!(k, Some(3));
    }

    #[test]
    fn nan_bins_are_skipped_and_stay_nan() {
        let l = layout(-0.4, 0.2, 5);
        let a = [f32::NAN, 0.2, f32::NAN, f32::NAN, 0.1];
        let (v, k) = frontier_values(&l, &a, 0.0, 0.3);
        assert!(v[0].is_nan() && v[2].is_nan() && v[3].is_nan());
        // 0.2·e^(−0.04/0.18) vs 0.1·e^(−0.16/0.18).
        assert_eq!(k, Some(1));
        let (_, none) = frontier_values(&l, &[f32::NAN; 5], 0.0, 0.3);
        assert_eq!(none, None);
    }

    /// A goal straight behind a ±0.4 rad view with σ = 0.05: every D_k underflows to 0 in f64, yet the
    /// argmax still follows A_k·D_k as the closed form ranks it: ln A_k − Δ²/2σ².
    #[test]
    fn a_goal_behind_the_view_still_ranks_the_bins() {
        let l = layout(-0.4, 0.2, 5);
        let a = [0.1f32, 0.2, 0.9, 0.2, 0.1];
        let goal = 3.0;
        let (v, k) = frontier_values(&l, &a, goal, 0.05);
        assert!(v.iter().all(|&x| x == 0.0), "{v:?}");
        let rank = |k: usize| {
            let d = wrap(l.centre(k) - goal);
            f64::from(a[k]).ln() - d * d / (2.0 * 0.05 * 0.05)
        };
        let closed_form = (0..5).max_by(|&i, &j| rank(i).total_cmp(&rank(j))).unwrap();
        assert_eq!(k, Some(closed_form));
        assert_eq!(k, Some(4), "the bin nearest +3 rad wins once D dominates");
    }

    #[test]
    fn zero_scores_tie_towards_the_goal() {
        let l = layout(-0.4, 0.2, 5);
        let (_, k) = frontier_values(&l, &[0.0; 5], -0.25, 0.3);
        assert_eq!(k, Some(1));
    }

    #[test]
    fn goal_gaussian_wraps_across_pi() {
        let sigma = 0.4;
        let near = goal_gaussian(3.1, -3.1, sigma);
        let d = TAU - 6.2;
        assert!((near - (-d * d / (2.0 * sigma * sigma)).exp()).abs() < 1e-12);
        assert_eq!(goal_gaussian(1.0, 1.0, sigma), 1.0);
    }

    #[test]
    fn full_circle_layout_covers_minus_pi_to_pi() {
        let l = Layout::full_circle(4);
        let centres: Vec<f64> = (0..4).map(|k| l.centre(k)).collect();
        for (got, want) in centres
            .iter()
            .zip([-0.75 * PI, -0.25 * PI, 0.25 * PI, 0.75 * PI])
        {
            assert!((got - want).abs() < 1e-6, "{got} vs {want}");
        }
        let d = goal_only(&l, 0.25 * PI, 1.0);
        assert!((d[2] - 1.0).abs() < 1e-6 && d[0] < d[1] && d[1] < d[2]);
    }
}
