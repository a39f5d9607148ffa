//! A synthetic "measured" response: the model's own response for known `[track]` values
//! with seeded noise on its complex logarithm, ln H̃ = ln H + (ε₁ + jε₂)/8.686, ε₁, ε₂
//! independent normal with standard deviation σ dB (σ dB on the magnitude, σ/8.686 rad on
//! the phase). It makes the worked example's file (`studies/data/calibration/`) and the
//! recovery tests' data.
//!
//! The normal deviates come from SplitMix64 (Steele, Lea & Flood, OOPSLA 2014) and the
//! Box–Muller transform, written out here so that a seed gives the same file on every
//! platform and every future version (the `rand` crate does not promise that of its
//! seeded generators across versions).

use num_complex::Complex64 as C64;

use super::objective::DB_PER_NEPER;

/// SplitMix64.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// Two independent standard normal deviates (Box–Muller).
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let (a, b) = (self.uniform(), self.uniform());
        let r = (-2.0 * a.ln()).sqrt();
        let t = std::f64::consts::TAU * b;
        (r * t.cos(), r * t.sin())
    }
}

/// `h` with σ dB of noise on its complex logarithm (module doc), from `seed`.
pub fn with_noise(h: &[C64], sigma_db: f64, seed: u64) -> Vec<C64> {
    let mut g = SplitMix64::new(seed);
    h.iter()
        .map(|&v| {
            let (e1, e2) = g.normal_pair();
            v * C64::new(sigma_db * e1 / DB_PER_NEPER, sigma_db * e2 / DB_PER_NEPER).exp()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_has_the_stated_spread_in_db() {
        let h = vec![C64::new(1e-9, 2e-9); 20000];
        let n = with_noise(&h, 1.0, 42);
        let d: Vec<f64> = n
            .iter()
            .zip(&h)
            .map(|(a, b)| 20.0 * (a.norm() / b.norm()).log10())
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
        assert!(mean.abs() < 0.03 && (sd - 1.0).abs() < 0.03, "{mean} {sd}");
        assert_eq!(with_noise(&h[..3], 1.0, 7), with_noise(&h[..3], 1.0, 7));
    }
}
