//! A small bounded quasi-Newton minimiser: L-BFGS directions restricted to the variables not held at a bound,
//! steps projected onto the box, and a backtracking (Armijo) line search. Enough for the D + 2 smooth
//! log-hyperparameters; the full L-BFGS-B Cauchy-point machinery is not needed at this size.

use std::collections::VecDeque;

/// Curvature pairs kept.
const MEMORY: usize = 10;
/// Largest change of any coordinate in one step (log space: a factor e).
const MAX_STEP: f64 = 1.0;
const ARMIJO: f64 = 1e-4;
const BACKTRACKS: usize = 40;

/// Where the search ended.
#[derive(Debug, Clone)]
pub(crate) struct Minimum {
    pub(crate) x: Vec<f64>,
    pub(crate) value: f64,
    pub(crate) evaluations: usize,
}

/// Stopping rules: iterations, the largest projected-gradient component, and the relative decrease of a step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stop {
    pub(crate) iterations: usize,
    pub(crate) gradient: f64,
    pub(crate) decrease: f64,
}

/// Minimises `f` (value and gradient, `None` where it cannot be evaluated) over `lower ≤ x ≤ upper` from `x0`.
/// `None` if `f` cannot be evaluated at the (clamped) start.
pub(crate) fn minimise(
    mut f: impl FnMut(&[f64]) -> Option<(f64, Vec<f64>)>,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    stop: Stop,
) -> Option<Minimum> {
    let clamp = |x: Vec<f64>| -> Vec<f64> {
        x.iter()
            .zip(lower.iter().zip(upper))
            .map(|(v, (lo, hi))| v.clamp(*lo, *hi))
            .collect()
    };
    let mut x = clamp(x0.to_vec());
    let (mut fx, mut g) = f(&x)?;
    let mut evaluations = 1;
    let mut history: VecDeque<(Vec<f64>, Vec<f64>)> = VecDeque::new();
    for _ in 0..stop.iterations {
        // A variable at a bound whose gradient pushes it outwards is held there for this step.
        let held: Vec<bool> = (0..x.len())
            .map(|i| (x[i] <= lower[i] && g[i] > 0.0) || (x[i] >= upper[i] && g[i] < 0.0))
            .collect();
        let pg: Vec<f64> = g
            .iter()
            .zip(&held)
            .map(|(v, &h)| if h { 0.0 } else { *v })
            .collect();
        if pg.iter().all(|v| v.abs() <= stop.gradient) {
            break;
        }
        let mut d: Vec<f64> = two_loop(&history, &pg).iter().map(|v| -v).collect();
        d.iter_mut()
            .zip(&held)
            .filter(|(_, h)| **h)
            .for_each(|(v, _)| *v = 0.0);
        if dot(&d, &pg) >= 0.0 {
            // Not a descent direction (stale curvature): fall back to steepest descent.
            history.clear();
            d = pg.iter().map(|v| -v).collect();
        }
        let largest = d.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let mut t = (MAX_STEP / largest).min(1.0);
        let mut accepted = None;
        for _ in 0..BACKTRACKS {
            let candidate = clamp(x.iter().zip(&d).map(|(v, dv)| v + t * dv).collect());
            evaluations += 1;
            if let Some((fc, gc)) = f(&candidate) {
                let step: Vec<f64> = candidate.iter().zip(&x).map(|(a, b)| a - b).collect();
                if fc < fx && fc <= fx + ARMIJO * dot(&g, &step).min(0.0) {
                    accepted = Some((candidate, fc, gc, step));
                    break;
                }
            }
            t *= 0.5;
        }
        let Some((candidate, fc, gc, step)) = accepted else {
            break;
        };
        let change: Vec<f64> = gc.iter().zip(&g).map(|(a, b)| a - b).collect();
        if dot(&step, &change) > 1e-12 {
            if history.len() == MEMORY {
                history.pop_front();
            }
            history.push_back((step, change));
        }
        let decrease = fx - fc;
        (x, fx, g) = (candidate, fc, gc);
        if decrease <= stop.decrease * fx.abs().max(1.0) {
            break;
        }
    }
    Some(Minimum {
        x,
        value: fx,
        evaluations,
    })
}

/// The L-BFGS two-loop recursion: H g from the stored (s, y) pairs, H₀ scaled by sᵀy / yᵀy of the newest pair.
fn two_loop(history: &VecDeque<(Vec<f64>, Vec<f64>)>, g: &[f64]) -> Vec<f64> {
    let mut q = g.to_vec();
    let mut alphas = Vec::with_capacity(history.len());
    for (s, y) in history.iter().rev() {
        let a = dot(s, &q) / dot(s, y);
        q.iter_mut().zip(y).for_each(|(qi, yi)| *qi -= a * yi);
        alphas.push(a);
    }
    if let Some((s, y)) = history.back() {
        let gamma = dot(s, y) / dot(y, y);
        q.iter_mut().for_each(|v| *v *= gamma);
    }
    for ((s, y), a) in history.iter().zip(alphas.iter().rev()) {
        let b = dot(y, &q) / dot(s, y);
        q.iter_mut().zip(s).for_each(|(qi, si)| *qi += (a - b) * si);
    }
    q
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    const STOP: Stop = Stop {
        iterations: 200,
        gradient: 1e-10,
        decrease: 0.0,
    };

    #[test]
    fn minimises_rosenbrock_and_respects_bounds() {
        let rosen = |x: &[f64]| {
            let (a, b) = (x[0], x[1]);
            let value = (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
            let grad = vec![
                -2.0 * (1.0 - a) - 400.0 * a * (b - a * a),
                200.0 * (b - a * a),
            ];
            Some((value, grad))
        };
        let free = minimise(rosen, &[-1.2, 1.0], &[-5.0, -5.0], &[5.0, 5.0], STOP).unwrap();
        assert!(
            (free.x[0] - 1.0).abs() < 1e-5 && (free.x[1] - 1.0).abs() < 1e-5,
            "{:?}",
            free.x
        );
        // With b ≤ 0.5 the constrained minimum is on the bound.
        let held = minimise(rosen, &[-1.2, 0.0], &[-5.0, -5.0], &[5.0, 0.5], STOP).unwrap();
        assert_eq!(held.x[1], 0.5);
        assert!(
            (held.x[0] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-2,
            "{:?}",
            held.x
        );
    }
}
