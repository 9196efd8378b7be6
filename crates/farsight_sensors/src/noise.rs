//! Value noise keyed by world position, so that textures are fixed to the ground and stay put as the vehicle
//! moves (and every run renders the same pixels).

/// A lattice hash in [0, 1).
#[inline]
fn lattice(ix: i64, iy: i64, iz: i64, seed: u32) -> f32 {
    let mut h = (ix as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (iy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (iz as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
        ^ u64::from(seed).wrapping_mul(0x27D4_EB2F_1656_67C5);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    (h >> 40) as f32 / (1u64 << 24) as f32
}

/// `floor(v)` as an integer, and what is left of `v`, without the libm call that baseline x86-64 makes of
/// `f64::floor` (and with one float → integer conversion, not two).
#[inline]
fn split(v: f64) -> (i64, f32) {
    let i = v as i64;
    let i = if i as f64 > v { i - 1 } else { i };
    (i, (v - i as f64) as f32)
}

#[inline]
fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

#[inline]
fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// Lattice values for [`value2`], a tile of `TILE`² hashed once: four table reads are several times cheaper
/// than four hashes, and the ground needs a dozen noise samples a pixel. Each seed reads the tile at its own
/// offset, and the tile repeats only every `TILE` wavelengths.
const TILE: usize = 256;

/// A fixed-size array, so that the masked reads need no bounds checks.
fn tile() -> &'static [f32; TILE * TILE] {
    static TILE_VALUES: std::sync::OnceLock<Box<[f32; TILE * TILE]>> = std::sync::OnceLock::new();
    TILE_VALUES.get_or_init(|| {
        let mut t = Box::new([0.0; TILE * TILE]);
        for (i, v) in t.iter_mut().enumerate() {
            *v = lattice((i % TILE) as i64, (i / TILE) as i64, 0, 0x5EED);
        }
        t
    })
}

/// Smooth value noise in [0, 1) with unit lattice spacing.
pub fn value2(x: f64, y: f64, seed: u32) -> f32 {
    let t = tile();
    let ((ix, fx), (iy, fy)) = (split(x), split(y));
    let (tx, ty) = (smooth(fx), smooth(fy));
    let s = seed.wrapping_mul(0x9E37_79B9) as i64;
    let (ix, iy) = ((ix + s) as usize, (iy + (s >> 8)) as usize);
    let at = |i: usize, j: usize| t[(j % TILE) * TILE + i % TILE];
    let a = lerp(at(ix, iy), at(ix + 1, iy), tx);
    let b = lerp(at(ix, iy + 1), at(ix + 1, iy + 1), tx);
    lerp(a, b, ty)
}

/// Smooth 3D value noise in [0, 1) with unit lattice spacing (tree crowns and bark).
pub fn value3(x: f64, y: f64, z: f64, seed: u32) -> f32 {
    let ((ix, fx), (iy, fy), (iz, fz)) = (split(x), split(y), split(z));
    let (tx, ty, tz) = (smooth(fx), smooth(fy), smooth(fz));
    let plane = |k: i64| {
        let a = lerp(lattice(ix, iy, k, seed), lattice(ix + 1, iy, k, seed), tx);
        let b = lerp(
            lattice(ix, iy + 1, k, seed),
            lattice(ix + 1, iy + 1, k, seed),
            tx,
        );
        lerp(a, b, ty)
    };
    lerp(plane(iz), plane(iz + 1), tz)
}

/// Octaves of [`value2`] from `wavelength` metres down, halving each time, as a signed value in about
/// [-0.5, 0.5]. Octaves shorter than two pixel footprints (`footprint` metres) fade out, which keeps distant
/// ground from sparkling, and saves their cost.
pub fn fbm2(x: f64, y: f64, wavelength: f64, octaves: u32, footprint: f64, seed: u32) -> f32 {
    let mut sum = 0.0;
    let mut amp = 0.5;
    let mut norm = 0.0;
    // Reciprocals, so that each octave multiplies rather than divides (halving a wavelength is exact).
    let (mut wl, mut inv_wl, inv_footprint) = (wavelength, 1.0 / wavelength, 1.0 / footprint);
    for o in 0..octaves {
        let fade = ((wl * inv_footprint - 2.0) * 0.5).clamp(0.0, 1.0) as f32;
        if fade == 0.0 {
            break;
        }
        sum += amp * fade * (value2(x * inv_wl, y * inv_wl, seed.wrapping_add(o)) - 0.5);
        norm += amp;
        amp *= 0.55;
        wl *= 0.5;
        inv_wl *= 2.0;
    }
    if norm == 0.0 { 0.0 } else { sum / norm * 0.9 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuous_bounded_and_deterministic() {
        let mut prev = value2(-10.0, 0.3, 7);
        for i in 1..2000 {
            let x = i as f64 * 0.01 - 10.0;
            let v = value2(x, 0.3, 7);
            assert!((0.0..1.0).contains(&v));
            assert!((v - prev).abs() < 0.05, "jump at {x}");
            prev = v;
        }
        assert_eq!(value3(1.5, -2.25, 3.0, 1), value3(1.5, -2.25, 3.0, 1));
        assert_ne!(value2(0.5, 0.5, 1), value2(0.5, 0.5, 2));
        // Far away (footprint above every wavelength) there is no texture left.
        assert_eq!(fbm2(3.0, 4.0, 2.0, 3, 10.0, 0), 0.0);
    }
}
