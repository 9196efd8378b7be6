//! Cosine (spherical) k-means and the cluster residual descriptors SALON feeds its GP, after the authors'
//! VLAD block: each feature f is L2-normalised, its residual to every unit centre c_k is taken, and the
//! descriptor's k-th value is the residual's L1 norm, here divided by √C so that it does not grow with the
//! channel count (d_k = ‖f̂ − c_k‖₁ / √C). The smallest value names the feature's cluster.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

/// K unit centres in C dimensions, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Centres {
    pub channels: usize,
    pub centres: Vec<f32>,
}

/// `v` scaled to unit length; `None` for a zero or non-finite vector.
pub fn normalised(v: &[f32]) -> Option<Vec<f32>> {
    let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    (norm.is_finite() && norm > 0.0).then(|| v.iter().map(|x| x / norm).collect())
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Centres {
    pub fn count(&self) -> usize {
        self.centres.len() / self.channels
    }

    pub fn centre(&self, k: usize) -> &[f32] {
        &self.centres[k * self.channels..(k + 1) * self.channels]
    }

    /// The centre nearest in angle to unit vector `x`.
    pub fn nearest(&self, x: &[f32]) -> usize {
        (0..self.count())
            .map(|k| (k, dot(x, self.centre(k))))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(0, |(k, _)| k)
    }

    /// Fits K centres to unit vectors `samples` (row-major, C each): k-means++ seeding on cosine distance
    /// (1 − x·c) from a seeded ChaCha8 stream, then `iterations` Lloyd steps whose centres are the normalised
    /// means of their members; an emptied cluster restarts at the sample farthest from its centre.
    pub fn fit(samples: &[f32], channels: usize, k: usize, iterations: usize, seed: u64) -> Self {
        let n = samples.len() / channels;
        let row = |i: usize| &samples[i * channels..(i + 1) * channels];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut centres: Vec<f32> = row(rng.random_range(0..n)).to_vec();
        let mut distance: Vec<f32> = (0..n).map(|i| 1.0 - dot(row(i), &centres)).collect();
        while centres.len() < k * channels {
            let total: f32 = distance.iter().map(|d| d.max(0.0)).sum();
            let pick = if total > 0.0 {
                let mut target = rng.random::<f32>() * total;
                (0..n)
                    .find(|&i| {
                        target -= distance[i].max(0.0);
                        target <= 0.0
                    })
                    .unwrap_or(n - 1)
            } else {
                rng.random_range(0..n)
            };
            let c = row(pick).to_vec();
            for (i, d) in distance.iter_mut().enumerate() {
                *d = d.min(1.0 - dot(row(i), &c));
            }
            centres.extend(c);
        }
        let mut model = Self { channels, centres };
        let mut labels = vec![0usize; n];
        for _ in 0..iterations {
            for (i, l) in labels.iter_mut().enumerate() {
                *l = model.nearest(row(i));
            }
            let mut sums = vec![0.0f32; k * channels];
            let mut members = vec![0usize; k];
            for (i, &l) in labels.iter().enumerate() {
                members[l] += 1;
                for (s, x) in sums[l * channels..(l + 1) * channels]
                    .iter_mut()
                    .zip(row(i))
                {
                    *s += x;
                }
            }
            for c in 0..k {
                let fresh = if members[c] == 0 {
                    // The sample least like its own centre starts the empty cluster afresh.
                    let worst = (0..n)
                        .map(|i| (i, dot(row(i), model.centre(labels[i]))))
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .map_or(0, |(i, _)| i);
                    Some(row(worst).to_vec())
                } else {
                    normalised(&sums[c * channels..(c + 1) * channels])
                };
                if let Some(fresh) = fresh {
                    model.centres[c * channels..(c + 1) * channels].copy_from_slice(&fresh);
                }
            }
        }
        model
    }

    /// The residual descriptor of unit vector `x`: ‖x − c_k‖₁ / √C for every centre k.
    pub fn descriptor(&self, x: &[f32], out: &mut [f32]) {
        let scale = 1.0 / (self.channels as f32).sqrt();
        for (k, d) in out.iter_mut().enumerate() {
            *d = x
                .iter()
                .zip(self.centre(k))
                .map(|(a, b)| (a - b).abs())
                .sum::<f32>()
                * scale;
        }
    }
}

/// The cluster a descriptor says: the centre with the smallest residual.
pub fn cluster_of(descriptor: &[f32]) -> usize {
    descriptor
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(k, _)| k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_well_separated_clusters() {
        // Five true directions in 32-D, 60 samples each with 10 % noise, shuffled by a stride.
        let (c, k, per) = (32, 5, 60);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let truth: Vec<Vec<f32>> = (0..k)
            .map(|_| {
                normalised(
                    &(0..c)
                        .map(|_| rng.random::<f32>() - 0.5)
                        .collect::<Vec<_>>(),
                )
                .unwrap()
            })
            .collect();
        let mut samples = Vec::new();
        let mut labels = Vec::new();
        for i in 0..k * per {
            let j = (i * 7) % k;
            let noisy: Vec<f32> = truth[j]
                .iter()
                .map(|t| t + 0.1 * (rng.random::<f32>() - 0.5) / (c as f32).sqrt())
                .collect();
            samples.extend(normalised(&noisy).unwrap());
            labels.push(j);
        }
        let model = Centres::fit(&samples, c, k, 20, 11);
        // Every true cluster maps to exactly one fitted cluster, and back.
        let mut mapping = vec![None; k];
        for (i, &truth_label) in labels.iter().enumerate() {
            let fitted = model.nearest(&samples[i * c..(i + 1) * c]);
            match mapping[truth_label] {
                None => mapping[truth_label] = Some(fitted),
                Some(m) => assert_eq!(m, fitted, "true cluster {truth_label} split"),
            }
        }
        let mut fitted: Vec<usize> = mapping.iter().map(|m| m.unwrap()).collect();
        fitted.sort();
        fitted.dedup();
        assert_eq!(fitted.len(), k, "two true clusters merged");
        // Each fitted centre is within a few degrees of its true direction.
        for (j, m) in mapping.iter().enumerate() {
            assert!(dot(&truth[j], model.centre(m.unwrap())) > 0.99);
        }
    }

    #[test]
    fn descriptor_is_zero_at_its_centre_and_names_it() {
        let model = Centres {
            channels: 2,
            centres: vec![1.0, 0.0, 0.0, 1.0],
        };
        let mut d = [0.0; 2];
        model.descriptor(&[0.0, 1.0], &mut d);
        // ‖(0,1) − (1,0)‖₁ / √2 = √2.
        assert!((d[0] - 2.0f32.sqrt()).abs() < 1e-6 && d[1] == 0.0);
        assert_eq!(cluster_of(&d), 1);
    }
}
