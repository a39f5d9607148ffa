//! Exponential time weighting F and the energy levels of a sampled mean square (docs/noise.md,
//! "Pass-by").
//!
//! IEC 61672-1:2013 §3.6 defines the time-weighted sound level
//! $$ L_{\tau}(t) = 10\lg\Big[\frac{1}{\tau}\int_{-\infty}^{t} p^2(\xi)\,e^{-(t-\xi)/\tau}\,d\xi\,\Big/\,p_0^2\Big],
//!    \qquad \tau_F = 0.125\ \text{s}. $$
//! Its mean square $y(t)$ obeys $\tau\,\dot y = p^2 - y$. For a mean square that is constant,
//! $x_j$, over each slot $[t_j, t_j + h)$ (the slot means of [`super::history`]) the update
//! $$ y_{j+1} = y_j\,e^{-h/\tau} + x_j\,(1 - e^{-h/\tau}) $$
//! is exact at the slot ends, whatever h. Consequences, used as tests:
//! - a step of $p^2 = P^2$ from t = 0: $y(t) = P^2(1 - e^{-t/\tau})$;
//! - after the input stops, $y$ decays as $e^{-t/\tau}$: $10\lg e = 4.343$ dB per τ, i.e.
//!   34.7 dB/s for F;
//! - a burst of duration $T_b$ of a stationary signal peaks at its end at
//!   $10\lg(1 - e^{-T_b/\tau})$ dB re the stationary level: −1.0, −18.0 and −27.0 dB for
//!   200, 2 and 0.25 ms, the reference toneburst responses of IEC 61672-1:2013, Table 3.
//!
//! Exposure: $E = \int p^2 dt = h\sum_j x_j$ (Pa² s); sound exposure level
//! $L_E = 10\lg(E/(p_0^2 T_0))$, $T_0$ = 1 s (ISO 1996-1:2016, 3.1.8); equivalent level over T,
//! $L_{eq,T} = 10\lg(E/(p_0^2 T))$.

use crate::noise::propagation::P_REF;

/// The F time constant τ_F (s), IEC 61672-1:2013.
pub const TAU_F_S: f64 = 0.125;

/// The time-weighted mean square at the end of each slot (Pa²), from the slot means `x`
/// (Pa²) of step `h_s` (s), time constant `tau_s` (s), starting from zero.
pub fn time_weighted(x: &[f64], h_s: f64, tau_s: f64) -> Vec<f64> {
    time_weighted_from(x, h_s, tau_s, 0.0)
}

/// [`time_weighted`] starting from the mean square `y0_pa2` (Pa²) at the start of the first
/// slot (a sound that was already there before the series begins).
pub fn time_weighted_from(x: &[f64], h_s: f64, tau_s: f64, y0_pa2: f64) -> Vec<f64> {
    let a = (-h_s / tau_s).exp();
    let mut y = y0_pa2;
    x.iter()
        .map(|xi| {
            y = y * a + xi * (1.0 - a);
            y
        })
        .collect()
}

/// Sound pressure level (dB re 20 µPa) of a mean square (Pa²); −∞ for zero.
pub fn level_db(p2: f64) -> f64 {
    10.0 * (p2 / (P_REF * P_REF)).log10()
}

/// Sound exposure level (dB re (20 µPa)² · 1 s) of an exposure (Pa² s).
pub fn exposure_level_db(exposure_pa2s: f64) -> f64 {
    level_db(exposure_pa2s)
}

/// Equivalent level over `duration_s` (dB re 20 µPa) of an exposure (Pa² s).
pub fn equivalent_level_db(exposure_pa2s: f64, duration_s: f64) -> f64 {
    level_db(exposure_pa2s / duration_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_rises_as_one_minus_exp() {
        let h = 0.003;
        let y = time_weighted(&vec![1.0; 400], h, TAU_F_S);
        for (j, yj) in y.iter().enumerate() {
            let t = (j + 1) as f64 * h;
            assert!((yj - (1.0 - (-t / TAU_F_S).exp())).abs() < 1e-12, "{j}");
        }
    }

    #[test]
    fn the_decay_is_4_343_db_per_time_constant() {
        let h = 0.001;
        let mut x = vec![1.0; 1000];
        x.extend(vec![0.0; 500]);
        let y = time_weighted(&x, h, TAU_F_S);
        // 125 slots = one τ after the end of the input.
        let drop = level_db(y[999]) - level_db(y[999 + 125]);
        assert!(
            (drop - 10.0 * std::f64::consts::E.log10()).abs() < 1e-9,
            "{drop}"
        );
        assert!((drop / TAU_F_S - 34.74).abs() < 0.01);
    }
}
