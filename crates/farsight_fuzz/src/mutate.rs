//! Seeded mutations of valid messages: the same seed and stream give the same inputs on every machine
//! (ChaCha8 is a portable stream).

use rand::{Rng, RngExt, SeedableRng, rngs::ChaCha8Rng};

/// Bytes before a CDR payload (its encapsulation header); CDR aligns fields from there.
const HEADER: usize = 4;

const BYTES: [u8; 6] = [0x00, 0x01, 0x7f, 0x80, 0xfe, 0xff];
/// Lengths and counts: empty, one, off by one, small, large, and the signed and unsigned limits.
const U32S: [u32; 10] = [
    0,
    1,
    2,
    3,
    16,
    0x1_0000,
    0x1000_0000,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
];
const U64S: [u64; 6] = [0, 1, 0x7fff_ffff, 0xffff_ffff, i64::MAX as u64, u64::MAX];
const F32S: [f32; 10] = [
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::MAX,
    f32::MIN,
    f32::MIN_POSITIVE / 2.0,
    -0.0,
    0.0,
    1e30,
    -1e-30,
];
const F64S: [f64; 10] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE / 2.0,
    -0.0,
    0.0,
    1e300,
    -1e-300,
];

/// How a stream's inputs are laid out, so that typed values land on field boundaries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// CDR: 4-byte values at multiples of 4 and 8-byte ones at multiples of 8, counted after the header.
    Cdr,
    /// Packed records (MCAP, YAML): any offset.
    Packed,
}

/// Produces inputs from seeds: mostly a few stacked mutations, some seeds unchanged (so the core's state
/// stays realistic between mutated inputs), some pure random bytes.
pub struct Mutator {
    rng: ChaCha8Rng,
    layout: Layout,
}

impl Mutator {
    /// One stream per (seed, name): selecting targets does not change any target's inputs.
    pub fn new(seed: u64, stream: &str, layout: Layout) -> Self {
        // FNV-1a of the name, mixed into the seed.
        let name = stream.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
        });
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed ^ name),
            layout,
        }
    }

    /// The next input in place of `seed`.
    pub fn input(&mut self, seed: &[u8]) -> Vec<u8> {
        match self.rng.random_range(0..100) {
            0..4 => self.random_bytes(),
            4..12 => seed.to_vec(),
            _ => {
                let mut bytes = seed.to_vec();
                for _ in 0..self.rng.random_range(1..=4) {
                    self.mutate(&mut bytes);
                }
                bytes
            }
        }
    }

    /// Up to 256 random bytes, half of them behind a valid CDR header so they reach the decoder.
    fn random_bytes(&mut self) -> Vec<u8> {
        let mut bytes = vec![0; self.rng.random_range(0..=256)];
        self.rng.fill_bytes(&mut bytes);
        if self.layout == Layout::Cdr && bytes.len() >= HEADER && self.rng.random_bool(0.5) {
            bytes[..HEADER].copy_from_slice(&[0, 1, 0, 0]);
        }
        bytes
    }

    /// A random offset where `size` bytes fit, on a field boundary for CDR; `None` when none fits.
    fn offset(&mut self, len: usize, size: usize) -> Option<usize> {
        let (start, step) = match self.layout {
            Layout::Cdr => (HEADER, size),
            Layout::Packed => (0, 1),
        };
        let slots = len.checked_sub(start + size)? / step + 1;
        Some(start + self.rng.random_range(0..slots) * step)
    }

    fn put(&mut self, bytes: &mut [u8], value: &[u8]) {
        if let Some(at) = self.offset(bytes.len(), value.len()) {
            bytes[at..at + value.len()].copy_from_slice(value);
        }
    }

    fn pick<T: Copy>(&mut self, values: &[T]) -> T {
        values[self.rng.random_range(0..values.len())]
    }

    fn mutate(&mut self, bytes: &mut Vec<u8>) {
        let len = bytes.len();
        match self.rng.random_range(0..11) {
            0 if len > 0 => {
                let at = self.rng.random_range(0..len * 8);
                bytes[at / 8] ^= 1 << (at % 8);
            }
            1 if len > 0 => {
                let at = self.rng.random_range(0..len);
                bytes[at] = self.pick(&BYTES);
            }
            2..=5 => {
                let value = self.typed_value();
                self.put(bytes, &value);
            }
            // A length or count off by a little.
            6 => {
                if let Some(at) = self.offset(len, 4) {
                    let word = &mut bytes[at..at + 4];
                    let v = u32::from_le_bytes(word.try_into().expect("4 bytes"));
                    let delta = self.rng.random_range(1..=16);
                    let v = if self.rng.random_bool(0.5) {
                        v.wrapping_add(delta)
                    } else {
                        v.wrapping_sub(delta)
                    };
                    word.copy_from_slice(&v.to_le_bytes());
                }
            }
            7 if len > 0 => bytes.truncate(self.rng.random_range(0..len)),
            8 => {
                let mut tail = vec![0; self.rng.random_range(1..=64)];
                self.rng.fill_bytes(&mut tail);
                bytes.extend_from_slice(&tail);
            }
            9 if len > 0 => {
                let (from, to) = self.span(len);
                let chunk = bytes[from..to].to_vec();
                let at = self.rng.random_range(0..=len);
                bytes.splice(at..at, chunk);
            }
            10 if len > 0 => {
                let (from, to) = self.span(len);
                bytes.drain(from..to);
            }
            _ => {}
        }
    }

    /// An interesting u32, u64, f32 or f64, little-endian.
    fn typed_value(&mut self) -> Vec<u8> {
        match self.rng.random_range(0..4) {
            0 => self.pick(&U32S).to_le_bytes().to_vec(),
            1 => self.pick(&U64S).to_le_bytes().to_vec(),
            2 => self.pick(&F32S).to_le_bytes().to_vec(),
            _ => self.pick(&F64S).to_le_bytes().to_vec(),
        }
    }

    /// A random span of at most 64 bytes.
    fn span(&mut self, len: usize) -> (usize, usize) {
        let from = self.rng.random_range(0..len);
        let to = (from + self.rng.random_range(1..=64)).min(len);
        (from, to)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_and_stream_give_the_same_inputs() {
        let seed: Vec<u8> = (0..200).map(|i| i as u8).collect();
        let inputs = |s, name| {
            let mut m = Mutator::new(s, name, Layout::Cdr);
            (0..500).map(|_| m.input(&seed)).collect::<Vec<_>>()
        };
        assert_eq!(inputs(3, "a"), inputs(3, "a"));
        assert_ne!(inputs(3, "a"), inputs(4, "a"));
        assert_ne!(inputs(3, "a"), inputs(3, "b"));
        let mutated = inputs(3, "a").iter().filter(|i| **i != seed).count();
        assert!(mutated > 400, "{mutated} of 500 mutated");
    }

    #[test]
    fn typed_values_land_on_cdr_field_boundaries() {
        let mut m = Mutator::new(1, "aligned", Layout::Cdr);
        for _ in 0..1000 {
            let at = m.offset(30, 8).unwrap();
            assert!(
                at >= HEADER && (at - HEADER).is_multiple_of(8) && at + 8 <= 30,
                "{at}"
            );
        }
        assert_eq!(m.offset(11, 8), None);
        assert_eq!(m.offset(12, 8), Some(4));
    }
}
