//! Seeded randomness and coherent noise, written here so that a world is the same for a seed forever (no
//! dependency whose stream may change between versions).

/// SplitMix64: small, fast, and good enough for placing trees and bending trails.
#[derive(Debug, Clone)]
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// A generator for one named purpose, so adding draws to one stage leaves the others unchanged.
    pub(crate) fn stream(seed: u64, purpose: u64) -> Self {
        Self::new(mix(seed ^ mix(purpose)))
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.0)
    }

    /// Uniform in [0, 1).
    pub(crate) fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }

    pub(crate) fn chance(&mut self, p: f64) -> bool {
        self.f64() < p
    }
}

/// The SplitMix64 finaliser: a bijective 64-bit hash.
pub(crate) fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// 64-bit hash of an integer lattice point.
pub(crate) fn hash2(seed: u64, ix: i64, iy: i64) -> u64 {
    mix(seed ^ mix((ix as u64).wrapping_mul(0x632B_E59B_D9B4_E019) ^ (iy as u64)))
}

const S: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// 16 unit gradients (k·22.5°); a table instead of `sin`/`cos` keeps a megacell world fast.
#[rustfmt::skip]
const GRADIENTS: [(f64, f64); 16] = [(1.0000000, 0.0000000), (0.9238795, 0.3826834), (S, S), (0.3826834, 0.9238795), (0.0000000, 1.0000000), (-0.3826834, 0.9238795), (-S, S), (-0.9238795, 0.3826834), (-1.0000000, 0.0000000), (-0.9238795, -0.3826834), (-S, -S), (-0.3826834, -0.9238795), (0.0000000, -1.0000000), (0.3826834, -0.9238795), (S, -S), (0.9238795, -0.3826834)];

/// 2-D gradient (Perlin-style) noise in about [-1, 1], feature size 1.
pub(crate) fn gradient(seed: u64, x: f64, y: f64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (ix, iy) = (x0 as i64, y0 as i64);
    let dot = |cx: i64, cy: i64, dx: f64, dy: f64| {
        let (gx, gy) = GRADIENTS[(hash2(seed, ix + cx, iy + cy) >> 60) as usize];
        gx * dx + gy * dy
    };
    let fade = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let (u, v) = (fade(fx), fade(fy));
    let n00 = dot(0, 0, fx, fy);
    let n10 = dot(1, 0, fx - 1.0, fy);
    let n01 = dot(0, 1, fx, fy - 1.0);
    let n11 = dot(1, 1, fx - 1.0, fy - 1.0);
    let south = n00 + u * (n10 - n00);
    let north = n01 + u * (n11 - n01);
    // The raw range is about ±0.7; scale it to about ±1.
    1.4 * (south + v * (north - south))
}

/// Fractal sum of `octaves` gradient noises, the first with wavelength `wavelength` [m]; about [-1, 1].
pub(crate) fn fbm(seed: u64, x: f64, y: f64, wavelength: f64, octaves: u32) -> f64 {
    let (mut sum, mut amp, mut norm, mut f) = (0.0, 1.0, 0.0, 1.0 / wavelength);
    for o in 0..octaves {
        sum += amp * gradient(seed.wrapping_add(o as u64 * 7919), x * f, y * f);
        norm += amp;
        amp *= 0.5;
        f *= 2.03;
    }
    sum / norm
}

/// Smooth 0 → 1 step between `e0` and `e1`.
pub(crate) fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_bounded_continuous_and_seeded() {
        let mut max = 0.0f64;
        for i in 0..2000 {
            let (x, y) = (i as f64 * 0.137, i as f64 * 0.071);
            let n = fbm(3, x, y, 10.0, 4);
            max = max.max(n.abs());
            assert!((n - fbm(3, x + 1e-4, y, 10.0, 4)).abs() < 1e-3);
        }
        assert!(max > 0.3 && max <= 1.2, "{max}");
        assert_ne!(gradient(1, 0.5, 0.5), gradient(2, 0.5, 0.5));
        let mut r = Rng::new(9);
        let mean = (0..10_000).map(|_| r.f64()).sum::<f64>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02);
    }
}
