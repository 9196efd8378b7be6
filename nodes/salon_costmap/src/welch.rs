//! Vibration band power by Welch's method, with scipy.signal.welch's default conventions: periodic Hann
//! window, `noverlap = nperseg / 2`, each segment's mean removed (`detrend='constant'`), one-sided density
//! scaling |X_k|² / (fs·Σw²) doubled except at DC and Nyquist, segments averaged. The window is tiny (1 s at
//! 100 Hz, segments of 50), so a plain DFT is used.

use std::f64::consts::TAU;

/// A Welch estimator for one segment length and sample rate.
#[derive(Debug, Clone)]
pub struct Welch {
    nperseg: usize,
    fs: f64,
    window: Vec<f64>,
    /// Σ w², the density normalisation.
    window_power: f64,
    /// cos and sin of 2π·k·n/nperseg for the one-sided bins k, row-major [k][n].
    cos: Vec<f64>,
    sin: Vec<f64>,
}

impl Welch {
    pub fn new(nperseg: usize, fs: f64) -> Self {
        let window: Vec<f64> = (0..nperseg)
            .map(|n| 0.5 - 0.5 * (TAU * n as f64 / nperseg as f64).cos())
            .collect();
        let bins = nperseg / 2 + 1;
        let angle = |k: usize, n: usize| TAU * ((k * n) % nperseg) as f64 / nperseg as f64;
        Self {
            window_power: window.iter().map(|w| w * w).sum(),
            window,
            cos: (0..bins)
                .flat_map(|k| (0..nperseg).map(move |n| angle(k, n).cos()))
                .collect(),
            sin: (0..bins)
                .flat_map(|k| (0..nperseg).map(move |n| angle(k, n).sin()))
                .collect(),
            nperseg,
            fs,
        }
    }

    /// Frequency of one-sided bin k [Hz].
    pub fn frequency(&self, k: usize) -> f64 {
        k as f64 * self.fs / self.nperseg as f64
    }

    /// The one-sided PSD [unit²/Hz] of `x` (at least `nperseg` samples), as `scipy.signal.welch(x, fs,
    /// nperseg=nperseg)` returns it.
    pub fn psd(&self, x: &[f64]) -> Vec<f64> {
        let n = self.nperseg;
        let bins = n / 2 + 1;
        let step = n - n / 2;
        let mut psd = vec![0.0; bins];
        if x.len() < n {
            return psd;
        }
        let segments = (x.len() - n) / step + 1;
        let mut tapered = vec![0.0; n];
        for s in 0..segments {
            let segment = &x[s * step..s * step + n];
            let mean = segment.iter().sum::<f64>() / n as f64;
            for ((t, v), w) in tapered.iter_mut().zip(segment).zip(&self.window) {
                *t = (v - mean) * w;
            }
            for (k, p) in psd.iter_mut().enumerate() {
                let row = k * n..(k + 1) * n;
                let re: f64 = tapered
                    .iter()
                    .zip(&self.cos[row.clone()])
                    .map(|(a, b)| a * b)
                    .sum();
                let im: f64 = tapered.iter().zip(&self.sin[row]).map(|(a, b)| a * b).sum();
                *p += re * re + im * im;
            }
        }
        let scale = 1.0 / (self.fs * self.window_power * segments as f64);
        for (k, p) in psd.iter_mut().enumerate() {
            let one_sided = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                1.0
            } else {
                2.0
            };
            *p *= scale * one_sided;
        }
        psd
    }

    /// Σ PSD·Δf over the bins whose frequency lies in [low, high] Hz (edges included): the band's variance.
    pub fn band_power(&self, x: &[f64], low_hz: f64, high_hz: f64) -> f64 {
        let df = self.fs / self.nperseg as f64;
        self.psd(x)
            .iter()
            .enumerate()
            .filter(|(k, _)| (low_hz..=high_hz).contains(&self.frequency(*k)))
            .map(|(_, p)| p * df)
            .sum()
    }
}

/// One accelerometer axis's band and weight in the vibration cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    pub low_hz: f64,
    pub high_hz: f64,
    pub weight: f64,
}

/// SALON's bands, on the IMU's x (longitudinal), y (lateral), z (vertical) axes.
pub const BANDS: [Band; 3] = [
    Band {
        low_hz: 0.0,
        high_hz: 22.0,
        weight: 0.6,
    },
    Band {
        low_hz: 9.0,
        high_hz: 13.0,
        weight: 0.7,
    },
    Band {
        low_hz: 2.0,
        high_hz: 30.0,
        weight: 1.0,
    },
];

/// The proprioceptive cost of one window of accelerations (x, y, z per sample, IMU frame aligned with
/// base_link): min(1, sqrt(Σ weight·band power) / scale). The square root makes it an RMS acceleration, which
/// the ground's roughness and the speed scale linearly.
pub fn vibration_cost(welch: &Welch, accel: &[[f64; 3]], scale: f64) -> f64 {
    let power: f64 = BANDS
        .iter()
        .enumerate()
        .map(|(axis, band)| {
            let x: Vec<f64> = accel.iter().map(|a| a[axis]).collect();
            band.weight * welch.band_power(&x, band.low_hz, band.high_hz)
        })
        .sum();
    (power.sqrt() / scale).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parseval_for_white_noise_over_the_whole_band() {
        // A zero-mean signal's variance equals the PSD's integral (Parseval), up to the window's leakage.
        let x: Vec<f64> = (0..1000)
            .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
        let power = Welch::new(64, 100.0).band_power(&x, 0.0, 50.0);
        assert!((power / var - 1.0).abs() < 0.1, "{power} vs {var}");
    }
}
