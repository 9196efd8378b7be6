//! Seeded Gaussian control noise, correlated in time: each series is a stationary AR(1) process
//! e_t = a·e_{t−1} + √(1−a²)·w_t of standard normal w, so every e_t is standard normal but a sample's
//! commands wander smoothly instead of flickering step to step (which the rate-limited steering could not
//! follow, and the smoothness critic would price out of the softmax). Every sample of every iteration has its own place in one ChaCha8 key's
//! streams (stream = sample, word position = iteration), so the noise does not depend on how samples are
//! split across threads, and a seed gives the same numbers on every run and machine.

use rand::rngs::ChaCha8Rng;
use rand::{Rng, SeedableRng};

#[derive(Debug, Clone)]
pub struct Noise {
    key: [u8; 32],
    steps: usize,
    /// a, and √(1−a²).
    correlation: f32,
    innovation: f32,
}

/// ChaCha words set aside per step: a standard normal pair takes 2 per try of the polar method, 2.55 on
/// average; 4 leaves the next iteration's words untouched except with a vanishing probability.
const WORDS_PER_STEP: u128 = 4;

impl Noise {
    /// `correlation` a in [0, 1): 0 gives independent draws per step.
    pub fn new(seed: u64, steps: usize, correlation: f32) -> Self {
        Self {
            key: ChaCha8Rng::seed_from_u64(seed).get_seed(),
            steps,
            correlation,
            innovation: (1.0 - correlation * correlation).sqrt(),
        }
    }

    /// Fills `a` and `b` (one value per step, with stride `stride` from offset 0) with two independent
    /// series for `sample` in `iteration`.
    pub fn fill(&self, iteration: u64, sample: usize, stride: usize, a: &mut [f32], b: &mut [f32]) {
        let mut rng = ChaCha8Rng::from_seed(self.key);
        rng.set_stream(sample as u64);
        rng.set_word_pos(u128::from(iteration) * WORDS_PER_STEP * self.steps as u128);
        let (mut ea, mut eb) = polar(&mut rng);
        for t in 0..self.steps {
            if t > 0 {
                let (g, h) = polar(&mut rng);
                ea = self.correlation * ea + self.innovation * g;
                eb = self.correlation * eb + self.innovation * h;
            }
            a[t * stride] = ea;
            b[t * stride] = eb;
        }
    }
}

/// Two independent standard normals (Marsaglia's polar method: no trigonometry, one logarithm).
#[inline]
fn polar(rng: &mut ChaCha8Rng) -> (f32, f32) {
    // 24-bit uniforms on [-1, 1).
    const SCALE: f32 = 2.0 / (1u32 << 24) as f32;
    loop {
        let u = (rng.next_u32() >> 8) as f32 * SCALE - 1.0;
        let v = (rng.next_u32() >> 8) as f32 * SCALE - 1.0;
        let s = u * u + v * v;
        if s < 1.0 && s > 0.0 {
            let f = (-2.0 * s.ln() / s).sqrt();
            return (u * f, v * f);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_standard_normal_independent_of_each_other_and_correlated_in_time() {
        // 200 samples × 500 steps of both series.
        let draws = |correlation| {
            let noise = Noise::new(7, 500, correlation);
            let (mut a, mut b) = (vec![0.0; 500], vec![0.0; 500]);
            let (mut all_a, mut all_b) = (Vec::new(), Vec::new());
            for sample in 0..200 {
                noise.fill(3, sample, 1, &mut a, &mut b);
                all_a.extend(a.iter().map(|&v| f64::from(v)));
                all_b.extend(b.iter().map(|&v| f64::from(v)));
            }
            (all_a, all_b)
        };
        // Uncorrelated in time, 100 000 independent draws: standard errors 0.0032 (mean, covariance), 0.0045
        // (variance), 0.00066 (the fraction beyond 2σ, 0.0455 for a standard normal).
        let (a, b) = draws(0.0);
        let n = a.len() as f64;
        let mean = |x: &[f64]| x.iter().sum::<f64>() / n;
        let (ma, mb) = (mean(&a), mean(&b));
        let var = |x: &[f64], m: f64| x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n;
        let cov = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - ma) * (y - mb))
            .sum::<f64>()
            / n;
        assert!(ma.abs() < 0.015 && mb.abs() < 0.015, "{ma} {mb}");
        assert!((var(&a, ma) - 1.0).abs() < 0.02);
        assert!((var(&b, mb) - 1.0).abs() < 0.02);
        assert!(cov.abs() < 0.015, "{cov}");
        let tail = a.iter().filter(|v| v.abs() > 2.0).count() as f64 / n;
        assert!((tail - 0.0455).abs() < 0.003, "{tail}");
        // AR(1) with a = 0.8: still unit variance, lag-1 autocorrelation a and lag-2 a² within each series.
        let (_, b) = draws(0.8);
        assert!((var(&b, mean(&b)) - 1.0).abs() < 0.05);
        for (lag, expected) in [(1, 0.8), (2, 0.64)] {
            let r = b
                .chunks(500)
                .flat_map(|s| s.windows(lag + 1).map(|w| w[0] * w[lag]))
                .sum::<f64>()
                / (200 * (500 - lag)) as f64;
            assert!((r - expected).abs() < 0.03, "lag {lag}: {r}");
        }
    }

    #[test]
    fn a_sample_and_iteration_always_get_the_same_draws_and_others_differ() {
        let noise = Noise::new(1, 4, 0.5);
        let draw = |iteration, sample| {
            let (mut a, mut b) = (vec![0.0; 8], vec![0.0; 8]);
            noise.fill(iteration, sample, 2, &mut a, &mut b);
            (a, b)
        };
        assert_eq!(draw(5, 9), draw(5, 9));
        assert_ne!(draw(5, 9), draw(6, 9));
        assert_ne!(draw(5, 9), draw(5, 10));
        assert_eq!(draw(5, 9).0[1], 0.0, "strided: odd entries untouched");
    }
}
