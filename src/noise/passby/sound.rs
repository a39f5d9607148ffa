//! The pass-by as a sound to listen to (docs/noise.md, "Listening to a pass-by"): the sound
//! pressure at the receiver sampled at 44.1 kHz, its 16-bit WAV file, and the analysis that
//! reads L_AF(t) back from the samples.
//!
//! **Rolling noise.** One seeded Gaussian white noise (deterministic: the same file on every
//! run) is split into the one-third octave bands of `setup.bands` in the frequency domain,
//! with the bin weights of the band energies ([`crate::spectral::band_energies`]: $\sqrt{w_k}$
//! on the amplitude); each band's noise $n_b(t)$ is normalised to a unit mean square and
//! shaped by the model's rolling mean square of that band, $p_b(t) = n_b(t)\sqrt{\overline{p^2_b}(t)}$
//! (slot means of the pass-by history, linearly interpolated between slot centres).
//!
//! **Impacts.** Each axle's impact is the job's contact force pulse filtered band by band:
//! the dynamic force spectrum $F_k$ (the record the impact levels come from) weighted per
//! band by $g_b = \sqrt{E_b/E_{F,b}}$ ($E_b$ the receiver's band energy of one impact,
//! $E_{F,b}$ the force's), $P_k = F_k\sum_b g_b\sqrt{w_{k,b}}$: the pressure pulse has the
//! model's band energies and the force's band-wise time envelope (the model's own, see
//! [`super::envelope`]); only the phase of the force→pressure transfer is left out (taken as
//! zero within each band, as the band levels take its magnitude as constant). The pulse is
//! computed on the 44.1 kHz grid directly (the same frequency bins, the record's duration)
//! and added at each axle's impact moment $t_a$ (its largest dynamic force there).
//!
//! **Calibration.** The samples are Pa; the WAV's full scale (sample value ±32767) is the
//! smallest value of the 1–2–5 series at or above 1.05 times the largest |p|, stated by
//! [`Sound::full_scale_pa`] (printed by `railimpact listen`): p = sample / 32767 × full scale.
//!
//! **Check** ([`laf_of_samples`]): the samples split into the same bands, A-weighted per
//! band at its exact centre, squared and F time weighted sample by sample.

use super::weighting::{level_db, time_weighted, TAU_F_S};
use super::{PassBy, PassBySource};
use crate::noise::setup::NoiseSetup;
use crate::spectral::{a_weighting_db, band_energies, Spectrum, ThirdOctave};
use crate::{Error, Result};
use num_complex::Complex64 as C64;
use std::path::Path;

/// Sampling rate of the sound (Hz).
pub const SAMPLE_RATE_HZ: u32 = 44_100;
/// Seed of the rolling noise.
const SEED: u64 = 0x5eed_0f7a_55b1;

/// The sound pressure at the receiver: sample i at `t0_s + i / SAMPLE_RATE_HZ`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sound {
    pub t0_s: f64,
    pub pressure_pa: Vec<f64>,
}

/// Bin k's weight in band [f1, f2]: the fraction of its interval inside (0 for DC).
fn weight(s: &Spectrum, k: usize, f1: f64, f2: f64) -> f64 {
    let (lo, hi) = s.bin_interval_hz(k);
    if k == 0 {
        0.0
    } else {
        ((hi.min(f2) - lo.max(f1)).max(0.0) * s.n as f64 * s.dt).min(1.0)
    }
}

/// The bins of `s` that touch band b.
fn bins(s: &Spectrum, b: &ThirdOctave) -> std::ops::RangeInclusive<usize> {
    let df = s.df();
    let last = s.values.len() - 1;
    let k0 = ((b.lower_hz() / df + 0.5).floor() as usize).min(last);
    let k1 = ((b.upper_hz() / df + 0.5).floor() as usize).min(last);
    k0..=k1
}

/// `s` restricted to band b (amplitude weights √w_k), back in time.
fn band_signal(s: &Spectrum, b: &ThirdOctave) -> Result<Vec<f64>> {
    let mut values = vec![C64::new(0.0, 0.0); s.values.len()];
    for k in bins(s, b) {
        values[k] = s.values[k] * weight(s, k, b.lower_hz(), b.upper_hz()).sqrt();
    }
    Spectrum {
        dt: s.dt,
        n: s.n,
        values,
    }
    .inverse()
}

/// A deterministic standard Gaussian sequence (xorshift64*, Box–Muller).
fn gaussian(n: usize, seed: u64) -> Vec<f64> {
    let mut state = seed | 1;
    let mut uniform = || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        ((state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut out = Vec::with_capacity(n + 1);
    while out.len() < n {
        let (u, v) = (uniform(), uniform());
        let r = (-2.0 * u.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * v;
        out.push(r * a.cos());
        out.push(r * a.sin());
    }
    out.truncate(n);
    out
}

/// The impact's pressure pulse at 44.1 kHz (module doc) and the sample of its moment.
fn impact_pulse(
    source: &PassBySource,
    force: &Spectrum,
    peak_index: usize,
    bands: &[ThirdOctave],
) -> Result<(Vec<f64>, usize)> {
    let fs = SAMPLE_RATE_HZ as f64;
    let m = (force.duration_s() * fs).round() as usize;
    let grid = Spectrum {
        dt: 1.0 / fs,
        n: m,
        values: vec![C64::new(0.0, 0.0); m / 2 + 1],
    };
    let force_energy = band_energies(force, bands);
    let mut values = grid.values.clone();
    for ((b, e), ef) in bands
        .iter()
        .zip(&source.impact_energy_pa2s)
        .zip(&force_energy)
    {
        if !(*ef > 0.0 && *e > 0.0) {
            continue;
        }
        let g = (e / ef).sqrt();
        for k in bins(force, b) {
            if k < values.len() {
                let w = weight(force, k, b.lower_hz(), b.upper_hz());
                values[k] += force.values[k] * (g * w.sqrt());
            }
        }
    }
    let pulse = Spectrum { values, ..grid }.inverse()?;
    let moment = ((peak_index as f64 * force.dt * fs).round() as usize).min(m.saturating_sub(1));
    Ok((pulse, moment))
}

/// The sound of the pass-by `p` (computed from `source` with [`super::pass_by`]);
/// `force` is the job's dynamic force spectrum and `peak_index` its impact moment's sample
/// ([`super::job_source`] takes the envelopes from the same two).
pub fn synthesize(
    source: &PassBySource,
    p: &PassBy,
    force: &Spectrum,
    peak_index: usize,
    setup: &NoiseSetup,
) -> Result<Sound> {
    let fs = SAMPLE_RATE_HZ as f64;
    let h = p.grid.step_s;
    let n = (p.grid.len as f64 * h * fs).round() as usize;
    if n < 2 {
        return Err(Error::Numerical("pass-by sound: no samples".into()));
    }
    let mut out = vec![0.0; n];
    // Rolling noise, band by band.
    let noise = Spectrum::of_record(&gaussian(n, SEED), 1.0 / fs)?;
    for (b, series) in setup.bands.iter().zip(&p.bands.rolling) {
        if series.iter().all(|v| *v <= 0.0) {
            continue;
        }
        let nb = band_signal(&noise, b)?;
        let ms = nb.iter().map(|v| v * v).sum::<f64>() / n as f64;
        if ms <= 0.0 {
            continue;
        }
        let amp: Vec<f64> = series.iter().map(|v| v.max(0.0).sqrt()).collect();
        for (i, (o, v)) in out.iter_mut().zip(&nb).enumerate() {
            // Slot centres at (j + ½)h; linear between them.
            let x = (i as f64 / fs) / h - 0.5;
            let j = (x.floor().max(0.0) as usize).min(amp.len() - 1);
            let f = (x - j as f64).clamp(0.0, 1.0);
            let a = amp[j] * (1.0 - f) + amp[(j + 1).min(amp.len() - 1)] * f;
            *o += v / ms.sqrt() * a;
        }
    }
    // One pulse per axle.
    let (pulse, moment) = impact_pulse(source, force, peak_index, &setup.bands)?;
    let m = pulse.len() as i64;
    for e in &p.impacts {
        let at = ((e.time_s - p.grid.t0_s) * fs).round() as i64;
        for (i, v) in pulse.iter().enumerate() {
            // Circular: samples past half the record stand for times before the moment.
            let mut rel = i as i64 - moment as i64;
            if rel >= m / 2 {
                rel -= m;
            } else if rel < -m / 2 {
                rel += m;
            }
            let j = at + rel;
            if j >= 0 && (j as usize) < n {
                out[j as usize] += v;
            }
        }
    }
    Ok(Sound {
        t0_s: p.grid.t0_s,
        pressure_pa: out,
    })
}

impl Sound {
    /// The WAV's full scale (Pa): the smallest 1–2–5 value ≥ 1.05 × max |p|.
    pub fn full_scale_pa(&self) -> f64 {
        let peak = self.pressure_pa.iter().fold(0.0f64, |m, v| m.max(v.abs())) * 1.05;
        if peak <= 0.0 {
            return 1.0;
        }
        let decade = 10f64.powf(peak.log10().floor());
        [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * decade)
            .find(|v| *v >= peak)
            .unwrap_or(10.0 * decade)
    }

    /// Writes the sound as a mono 16-bit 44.1 kHz WAV file, atomically; returns the full
    /// scale (Pa).
    pub fn write_wav(&self, path: &Path) -> Result<f64> {
        let full = self.full_scale_pa();
        let spec = hound::WavSpec {
            channels: 1,
            sample_rate: SAMPLE_RATE_HZ,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let wav = |e: hound::Error| Error::Store(format!("{}: {e}", path.display()));
        crate::io::atomic::write_atomic(path, |mut file| {
            {
                let mut w =
                    hound::WavWriter::new(std::io::BufWriter::new(&mut file), spec).map_err(wav)?;
                for p in &self.pressure_pa {
                    let s = (p / full * 32767.0).round().clamp(-32767.0, 32767.0) as i16;
                    w.write_sample(s).map_err(wav)?;
                }
                w.finalize().map_err(wav)?;
            }
            Ok(file)
        })?;
        Ok(full)
    }
}

/// L_AF (dB(A)) at every sample of a sound `pressure_pa` sampled at `rate_hz`, by band
/// analysis in `bands` (module doc).
pub fn laf_of_samples(
    pressure_pa: &[f64],
    rate_hz: f64,
    bands: &[ThirdOctave],
) -> Result<Vec<f64>> {
    let s = Spectrum::of_record(pressure_pa, 1.0 / rate_hz)?;
    let mut pa2 = vec![0.0; pressure_pa.len()];
    for b in bands {
        let w = 10f64.powf(a_weighting_db(b.centre_hz()) / 10.0);
        for (o, v) in pa2.iter_mut().zip(band_signal(&s, b)?) {
            *o += w * v * v;
        }
    }
    Ok(time_weighted(&pa2, 1.0 / rate_hz, TAU_F_S)
        .into_iter()
        .map(level_db)
        .collect())
}
