//! Seeded noise: Gaussian draws and band-limited Gaussian processes. Only `ChaCha8Rng` streams and fixed
//! arithmetic, so a seed gives the same numbers on every run and every machine.

use rand::RngExt;
use rand::rngs::ChaCha8Rng;
use std::f64::consts::PI;

/// One standard normal draw (Box–Muller; the second value is dropped to keep the stream simple).
pub(crate) fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    // 1 - u is in (0, 1], so the logarithm is finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

/// A second-order IIR section in direct form I.
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
}

impl Biquad {
    const IDENTITY: Biquad = Biquad {
        b: [1.0, 0.0, 0.0],
        a: [0.0, 0.0],
        x: [0.0; 2],
        y: [0.0; 2],
    };

    /// Low- or high-pass section (RBJ cookbook, bilinear transform) at `f0` with quality `q`.
    fn new(f0: f64, fs: f64, q: f64, high_pass: bool) -> Self {
        let w0 = 2.0 * PI * f0 / fs;
        let (sin_w, cos_w) = w0.sin_cos();
        let alpha = sin_w / (2.0 * q);
        let a0 = 1.0 + alpha;
        let (b0, b1) = if high_pass {
            ((1.0 + cos_w) / 2.0, -(1.0 + cos_w))
        } else {
            ((1.0 - cos_w) / 2.0, 1.0 - cos_w)
        };
        Biquad {
            b: [b0 / a0, b1 / a0, b0 / a0],
            a: [-2.0 * cos_w / a0, (1.0 - alpha) / a0],
            ..Self::IDENTITY
        }
    }

    fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

/// Quality factors of the two sections of a 4th-order Butterworth filter.
const BUTTERWORTH4_Q: [f64; 2] = [0.541_196_100_146_197, 1.306_562_964_876_376_6];

/// Gaussian noise band-passed to `[lo, hi]` Hz (4th-order Butterworth high-pass at `lo`, none if `lo` is 0, and
/// low-pass at `hi`), scaled to unit variance, so that a caller's gain is the RMS of what it gets.
#[derive(Debug, Clone)]
pub(crate) struct BandNoise {
    sections: [Biquad; 4],
    unit_scale: f64,
}

impl BandNoise {
    /// `fs` is the rate `next` is called at; `0 <= lo < hi < fs / 2` (checked by the caller's parameters).
    pub(crate) fn new(lo: f64, hi: f64, fs: f64) -> Self {
        let hp = |q| {
            if lo > 0.0 {
                Biquad::new(lo, fs, q, true)
            } else {
                Biquad::IDENTITY
            }
        };
        let mut sections = [
            hp(BUTTERWORTH4_Q[0]),
            hp(BUTTERWORTH4_Q[1]),
            Biquad::new(hi, fs, BUTTERWORTH4_Q[0], false),
            Biquad::new(hi, fs, BUTTERWORTH4_Q[1], false),
        ];
        // The variance of filtered unit white noise is the energy of the impulse response; a 2 Hz high-pass at
        // 100 Hz rings for a few hundred samples, so 2^16 samples capture it to rounding.
        let mut probe = sections;
        let energy: f64 = (0..1 << 16)
            .map(|i| {
                let y = Self::run(&mut probe, if i == 0 { 1.0 } else { 0.0 });
                y * y
            })
            .sum();
        for s in &mut sections {
            s.x = [0.0; 2];
            s.y = [0.0; 2];
        }
        Self {
            sections,
            unit_scale: 1.0 / energy.sqrt(),
        }
    }

    fn run(sections: &mut [Biquad; 4], x: f64) -> f64 {
        sections.iter_mut().fold(x, |v, s| s.step(v))
    }

    /// The next sample of the unit-variance band-limited process, driven by one draw from `rng`.
    pub(crate) fn next(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        let w = gaussian(rng);
        Self::run(&mut self.sections, w) * self.unit_scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn band_noise_has_unit_variance() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut n = BandNoise::new(2.0, 30.0, 100.0);
        let k = 200_000;
        let var = (0..k).map(|_| n.next(&mut rng).powi(2)).sum::<f64>() / k as f64;
        assert!((var - 1.0).abs() < 0.03, "{var}");
        let g = (0..k).map(|_| gaussian(&mut rng)).collect::<Vec<_>>();
        let mean = g.iter().sum::<f64>() / k as f64;
        let var = g.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / k as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
    }
}
