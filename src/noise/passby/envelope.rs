//! The band-wise time envelope of an impact, from the band-filtered contact force.
//!
//! The force spectrum $F_k$ of the prepared record (the one the impact levels come from) is
//! restricted to band b with the same bin weights as the band energies
//! ([`crate::spectral::band_energies`]: bin k counts with the fraction $w_k$ of its interval
//! inside the band), $F_{b,k} = F_k\sqrt{w_k}$, and transformed back: $f_b(t_i)$. By Parseval
//! $\Delta t\sum_i f_b^2 = E_{F,b}$, the band energy of the force, so the normalised envelope
//! $e_b(t_i) = f_b^2(t_i)\Delta t / E_{F,b}$ sums to one: the receiver's band-b impact energy
//! $E_b$ is spread in time as the force's band-b energy is (the transfer force → pressure is
//! taken as constant across a one-third octave band, the assumption of the band levels
//! themselves). The transform is circular: samples past the middle of the padded record
//! stand for negative times (the band filter is zero phase and rings before and after).
//!
//! Time origin: the record sample of the largest dynamic force $|F - F_0|$, the impact's
//! moment; it is put at the moment the axle reaches the impact position. The envelope is
//! binned into slots of the pass-by step h: slot j (relative) holds the fraction of the
//! energy in $[jh, (j+1)h)$ after the impact moment.

use crate::spectral::{Spectrum, ThirdOctave};
use crate::Result;
use num_complex::Complex64 as C64;

/// One band's envelope: fractions of the band's impact energy per slot (they sum to one).
#[derive(Debug, Clone, PartialEq)]
pub struct BandEnvelope {
    /// The relative slot of `fractions[0]` (slots of the pass-by step from the impact moment).
    pub first_slot: i64,
    pub fractions: Vec<f64>,
}

impl BandEnvelope {
    /// All the energy in the slot of the impact moment (a synthetic impulse).
    pub fn impulse() -> Self {
        Self {
            first_slot: 0,
            fractions: vec![1.0],
        }
    }
}

/// The envelopes per band of the force spectrum `force` (of a record whose impact moment is
/// sample `peak_index`), binned to slots of `step_s`.
pub fn band_envelopes(
    force: &Spectrum,
    peak_index: usize,
    bands: &[ThirdOctave],
    step_s: f64,
) -> Result<Vec<BandEnvelope>> {
    let df = force.df();
    let n = force.n as i64;
    bands
        .iter()
        .map(|b| {
            let (f1, f2) = (b.lower_hz(), b.upper_hz());
            let filtered = force.map(|k, _, v| {
                let (lo, hi) = force.bin_interval_hz(k);
                let overlap = (hi.min(f2) - lo.max(f1)).max(0.0);
                if k == 0 || overlap == 0.0 {
                    C64::new(0.0, 0.0)
                } else {
                    v * (overlap / df).sqrt()
                }
            });
            let x = filtered.inverse()?;
            let energy: f64 = x.iter().map(|v| v * v).sum::<f64>();
            if !(energy > 0.0 && energy.is_finite()) {
                return Ok(BandEnvelope::impulse());
            }
            // Relative time of sample i (circular), binned.
            let slot_of = |i: usize| {
                let mut rel = i as i64 - peak_index as i64;
                if rel >= n / 2 {
                    rel -= n;
                } else if rel < -n / 2 {
                    rel += n;
                }
                (rel as f64 * force.dt / step_s).floor() as i64
            };
            let (lo, hi) = (0..x.len())
                .map(slot_of)
                .fold((i64::MAX, i64::MIN), |(a, b), s| (a.min(s), b.max(s)));
            let mut fractions = vec![0.0; (hi - lo + 1) as usize];
            for (i, v) in x.iter().enumerate() {
                fractions[(slot_of(i) - lo) as usize] += v * v / energy;
            }
            Ok(BandEnvelope {
                first_slot: lo,
                fractions,
            })
        })
        .collect()
}

/// The impact moment of a force record: the sample of the largest |F − F₀|.
pub fn peak_index(force_n: &[f64], static_load_n: f64) -> usize {
    force_n
        .iter()
        .enumerate()
        .fold((0, -1.0), |(bi, bv), (i, f)| {
            let d = (f - static_load_n).abs();
            if d > bv {
                (i, d)
            } else {
                (bi, bv)
            }
        })
        .0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decaying_tone_lands_in_its_band_and_after_its_onset() {
        // A 1 kHz tone decaying from sample 1000 on, Δt = 50 µs, padded to 1 s.
        let dt = 50e-6;
        let n = 20_000;
        let mut x = vec![0.0; n];
        for (i, v) in x.iter_mut().enumerate().skip(1000).take(4000) {
            let t = (i - 1000) as f64 * dt;
            *v = (2.0 * std::f64::consts::PI * 1000.0 * t).sin() * (-t / 0.02).exp();
        }
        let s = Spectrum::of_record(&x, dt).unwrap();
        let bands = ThirdOctave::range(800.0, 1250.0);
        let env = band_envelopes(&s, 1000, &bands, 0.001).unwrap();
        for e in &env {
            assert!((e.fractions.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        }
        let e = &env[1]; // 1 kHz
                         // The energy of e^{-2t/τ}: a fraction 1 − e^{-2·5/20} = 0.39 in the first 5 ms.
        let first5: f64 = (0..5)
            .map(|j| e.fractions[(j - e.first_slot) as usize])
            .sum();
        assert!((first5 - 0.39).abs() < 0.05, "{first5}");
        let before: f64 = (e.first_slot..-2)
            .map(|j| e.fractions[(j - e.first_slot) as usize])
            .sum();
        assert!(before < 0.02, "{before}");
    }
}
