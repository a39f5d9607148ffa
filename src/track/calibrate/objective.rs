//! The least-squares objective of a calibration (docs/calibration.md).
//!
//! For response k at frequency f_i, with model H_m(f_i; p) and measurement H_i, the
//! residuals are the complex logarithm of their ratio, in decibels:
//!
//! $$ r^{mag}_{ki} = 20\lg\frac{|H_m|}{|H_i|}, \qquad
//!    r^{ph}_{ki} = \frac{20}{\ln 10}\,\mathrm{wrap}(\arg H_m - \arg H_i) $$
//!
//! (the phase residual only when fitted: 1 rad counts as 8.686 dB, a neper). Each
//! one-third octave band (IEC 61260-1, base ten) of each response counts once, however
//! many points it holds: the weight of a point is w_{ki} = 1/n_{k,b(i)}, n_{k,b} the
//! points of response k in band b. The objective is
//!
//! $$ S(p) = \sum_{k,i} w_{ki}\,\big[(r^{mag}_{ki})^2 + (r^{ph}_{ki})^2\big]. $$

use num_complex::Complex64 as C64;

use super::measured::Measured;
use crate::spectral::ThirdOctave;

/// dB per neper: 20 / ln 10.
pub const DB_PER_NEPER: f64 = 8.685_889_638_065_036;

/// The band of each frequency and the weight 1/n_b of each point.
pub fn band_weights(freq_hz: &[f64]) -> (Vec<ThirdOctave>, Vec<f64>) {
    let bands: Vec<ThirdOctave> = freq_hz
        .iter()
        .map(|&f| ThirdOctave::from_nominal_hz(f))
        .collect();
    let w = bands
        .iter()
        .map(|b| 1.0 / bands.iter().filter(|c| *c == b).count() as f64)
        .collect();
    (bands, w)
}

/// Phase difference wrapped to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r - t
    } else {
        r
    }
}

/// Appends the residuals of one response (magnitude, then phase when `phase`).
pub fn residuals_into(model: &[C64], m: &Measured, phase: bool, out: &mut Vec<f64>) {
    for (h, &mag) in model.iter().zip(&m.magnitude) {
        out.push(20.0 * (h.norm() / mag).log10());
    }
    if phase {
        let ph = m.phase.as_ref().expect("phase checked");
        for (h, &a) in model.iter().zip(ph) {
            out.push(DB_PER_NEPER * wrap(h.arg() - a));
        }
    }
}
