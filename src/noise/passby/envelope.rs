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

use crate::spectral::fft::inverse_plan;
use crate::spectral::{Spectrum, ThirdOctave};
use crate::{Error, Result};
use num_complex::Complex64 as C64;
use rayon::prelude::*;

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
///
/// What is the same for every band is done once: the slot of each sample and the inverse
/// plan. The bands run in parallel (each independent of the others, so the result does not
/// depend on the thread count), each worker reusing its buffers from band to band. Per band
/// only the bins with a non-zero weight are filled (the others are zero, as on the full
/// grid), and each slot's squares are summed before one division by the band's total (the
/// inverse's scale Δf cancels and is not applied). The per-band full-grid computation this
/// replaced ([`band_envelopes_full_grid`]: the weights mapped over every bin,
/// [`Spectrum::inverse`], one division per sample) gives the same fractions to 1e-12
/// relative (a test).
pub fn band_envelopes(
    force: &Spectrum,
    peak_index: usize,
    bands: &[ThirdOctave],
    step_s: f64,
) -> Result<Vec<BandEnvelope>> {
    let df = force.df();
    let nbins = force.values.len();
    let slots: Vec<i64> = (0..force.n)
        .map(|i| slot_of(i, peak_index, force, step_s))
        .collect();
    let lo = slots.iter().copied().min().unwrap_or(0);
    let hi = slots.iter().copied().max().unwrap_or(-1);
    let width = (hi - lo + 1) as usize;
    // Each sample's slot from the first one.
    let offsets: Vec<u32> = slots.iter().map(|s| (s - lo) as u32).collect();
    drop(slots);
    let plan = inverse_plan(force.n);
    let zero = C64::new(0.0, 0.0);
    let nyquist = (force.n % 2 == 0).then(|| nbins - 1);
    // The bands are independent: in parallel, each worker with its own buffers.
    let buffers = || {
        let spec = vec![zero; nbins];
        (spec, plan.make_output_vec(), plan.make_scratch_vec())
    };
    bands
        .par_iter()
        .map_init(buffers, |(spec, x, scratch), b| {
            let (f1, f2) = (b.lower_hz(), b.upper_hz());
            // The bins whose interval can overlap [f1, f2] (one bin of margin each side;
            // the overlap test below decides, as on the full grid).
            let k0 = ((f1 / df).floor() as usize).saturating_sub(1).max(1);
            let k1 = ((f2 / df).ceil() as usize + 1).min(nbins.saturating_sub(1));
            spec.iter_mut().for_each(|v| *v = zero);
            let bins = spec.iter_mut().zip(&force.values).enumerate();
            for (k, (s, v)) in bins.take(k1 + 1).skip(k0) {
                let (blo, bhi) = force.bin_interval_hz(k);
                let overlap = (bhi.min(f2) - blo.max(f1)).max(0.0);
                if overlap != 0.0 {
                    *s = v * (overlap / df).sqrt();
                }
            }
            spec[0].im = 0.0;
            if let Some(last) = nyquist {
                spec[last].im = 0.0;
            }
            plan.process_with_scratch(spec, x, scratch)
                .map_err(|e| Error::Numerical(format!("inverse FFT: {e}")))?;
            // The fractions do not depend on the scale of x: the inverse's factor Δf is
            // left out, and each slot's sum of squares is divided by the total once.
            let mut fractions = vec![0.0; width];
            for (v, j) in x.iter().zip(&offsets) {
                fractions[*j as usize] += v * v;
            }
            let energy: f64 = fractions.iter().sum::<f64>();
            if !(energy > 0.0 && energy.is_finite()) {
                return Ok(BandEnvelope::impulse());
            }
            fractions.iter_mut().for_each(|f| *f /= energy);
            Ok(BandEnvelope {
                first_slot: lo,
                fractions,
            })
        })
        .collect()
}

/// The slot of record sample i: its time relative to the impact moment (sample
/// `peak_index`; circular, samples past the middle stand for negative times) in steps of
/// `step_s`, rounded down.
fn slot_of(i: usize, peak_index: usize, force: &Spectrum, step_s: f64) -> i64 {
    let n = force.n as i64;
    let mut rel = i as i64 - peak_index as i64;
    if rel >= n / 2 {
        rel -= n;
    } else if rel < -n / 2 {
        rel += n;
    }
    (rel as f64 * force.dt / step_s).floor() as i64
}

/// The envelopes as first written, kept as the reference of [`band_envelopes`] (its test,
/// and the before figure of `benches/job.rs`): per band, the weights mapped over every bin,
/// [`Spectrum::inverse`], each sample's slot computed again, one division per sample.
#[doc(hidden)]
pub fn band_envelopes_full_grid(
    force: &Spectrum,
    peak_index: usize,
    bands: &[ThirdOctave],
    step_s: f64,
) -> Result<Vec<BandEnvelope>> {
    let df = force.df();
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
            let slot = |i: usize| slot_of(i, peak_index, force, step_s);
            let (lo, hi) = (0..x.len())
                .map(slot)
                .fold((i64::MAX, i64::MIN), |(a, b), s| (a.min(s), b.max(s)));
            let mut fractions = vec![0.0; (hi - lo + 1) as usize];
            for (i, v) in x.iter().enumerate() {
                fractions[(slot(i) - lo) as usize] += v * v / energy;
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

    /// An impact-like record: a decaying mix of tones from 40 Hz to 9 kHz on noise-free
    /// samples, so every band of 50 Hz – 10 kHz has energy.
    fn impact_spectrum(n: usize, dt: f64, onset: usize) -> Spectrum {
        let tones = [40.0, 63.0, 170.0, 480.0, 1030.0, 2500.0, 6100.0, 9000.0];
        let x: Vec<f64> = (0..n)
            .map(|i| {
                if i < onset || i > onset + 20_000 {
                    return 0.0;
                }
                let t = (i - onset) as f64 * dt;
                tones
                    .iter()
                    .map(|f| (2.0 * std::f64::consts::PI * f * t).sin() * (-t / 0.01).exp())
                    .sum()
            })
            .collect();
        Spectrum::of_record(&x, dt).unwrap()
    }

    #[test]
    fn envelopes_agree_with_the_full_grid_computation() {
        let bands = ThirdOctave::range(50.0, 10_000.0);
        // The job's grid (2 s at 20 µs, even N), an odd N, and a peak near either end so
        // the circular wrap puts samples on both sides.
        for (n, dt, peak) in [
            (100_000, 20e-6, 41_000),
            (20_001, 50e-6, 3),
            (30_000, 33e-6, 29_990),
        ] {
            let s = impact_spectrum(n, dt, peak.min(n - 1));
            for step in [0.001, 0.0007] {
                let fast = band_envelopes(&s, peak, &bands, step).unwrap();
                let full = band_envelopes_full_grid(&s, peak, &bands, step).unwrap();
                assert_eq!(fast.len(), full.len());
                for (b, (a, e)) in fast.iter().zip(&full).enumerate() {
                    assert_eq!(a.first_slot, e.first_slot, "n {n} band {b}");
                    assert_eq!(a.fractions.len(), e.fractions.len(), "n {n} band {b}");
                    for (j, (x, y)) in a.fractions.iter().zip(&e.fractions).enumerate() {
                        // Relative to the slot's fraction; 1e-18 of the band's energy
                        // below that.
                        assert!(
                            (x - y).abs() <= 1e-12 * y.abs() + 1e-18,
                            "n {n} band {b} slot {j}: {x} against {y}"
                        );
                    }
                    assert!((a.fractions.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                }
            }
        }
    }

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
