//! Impact noise as heard: the pass-by of a train over the crossing at the receiver
//! (docs/noise.md, "Pass-by"), its A-weighted level with time weighting F, the maximum and
//! exposure levels per impact and per train, the impacts' prominence over the rolling noise
//! and their impulsiveness (NT ACOU 112).
//!
//! **Train and time.** The train ([`Train`], from `[train]`) runs at the job's speed V; its
//! front is at the impact position at t = 0, so axle a (s_a behind the front) reaches it at
//! $t_a = s_a/V$. The receiver stands opposite the impact position, at the noise model's
//! distance and height.
//!
//! **Impacts.** Each axle's impact is the job's impact: one wheel's band energies at the
//! receiver $E_b = T p_0^2 10^{L_b/10}$ ($L_b$ the job's band levels over T = `noise.window_s`,
//! [`crate::noise::ImpactNoise`]); only one wheel of an axle crosses the crossing nose of a
//! turnout, so an axle's impact is one wheel's (A: the other wheel runs on the closure or stock
//! rail). Band b's energy is spread in time as the contact force's band-b energy is
//! ([`envelope`]), from $t_a$ on.
//!
//! **Rolling noise.** The train as moving point sources per axle (rail and sleepers at each
//! rail, each wheel), normalised so that an infinite train of the noise model's axle density
//! gives the model's rolling level ([`history::rolling`]); the powers per axle are the model's
//! at the job's speed (nominal track, ISO 3095 or the study's roughness).
//!
//! **Levels.** Per band and slot of h = [`STEP_S`] the mean squares $p_b^2(t)$ of impacts and
//! rolling; A-weighted sum $p_A^2 = \sum_b 10^{A_b/10}p_b^2$ (IEC 61672-1 A-weighting at the
//! band's exact centre); $L_{AF}(t)$ by [`weighting::time_weighted`] (exact for slot means), at
//! the end of each slot. Per impact a (the slots between the midpoints to its neighbours'
//! impact moments): $L_{AF,max}$ of the whole sound; $L_{AE}$ of the impact alone,
//! $10\lg(\sum_b 10^{A_b/10}E_b/(p_0^2\cdot 1\,\text{s}))$; the prominence
//! $\Delta L = L_{AF,max} - L_{AF,rolling}$ at the moment of the maximum; the NT ACOU 112 rating of
//! its onset ([`impulsive`]). Per pass-by: $L_{AF,max}$, $L_{AE}$ of the whole sound,
//! $L_{Aeq,T_p}$ over the pass-by time $T_p = \ell/V$ (ℓ the train's length: the transit
//! exposure level of ISO 3095:2013), the rolling noise's own $L_{AF,max}$ and $L_{AE}$, and
//! the adjustment $K_I$ of the most prominent impulse.
//!
//! The history spans from the first axle [`MARGIN_M`] before the impact position (at least
//! 1 s before its impact) to the last axle as far after it (at least 2 s). The F weighting of
//! the rolling noise starts from its first slot's mean square (the approaching train was
//! audible before the history begins), that of the impacts from zero.

pub mod envelope;
pub mod history;
pub mod impulsive;
pub mod rows;
pub mod sound;
pub mod weighting;

pub use envelope::{band_envelopes, band_envelopes_full_grid, peak_index, BandEnvelope};
pub use impulsive::Impulsiveness;
pub use rows::passby_rows;

use crate::noise::impact::ImpactNoise;
use crate::noise::propagation::P_REF;
use crate::noise::rolling::RollingNoise;
use crate::noise::setup::NoiseSetup;
use crate::spectral::a_weighting_db;
use crate::study::Train;
use crate::{Error, Result};
use history::{BandHistory, Grid};
use weighting::{
    equivalent_level_db, exposure_level_db, level_db, time_weighted, time_weighted_from, TAU_F_S,
};

/// Step of the pass-by history (s).
pub const STEP_S: f64 = 0.001;
/// Distance before and after the impact position covered by the history (m).
pub const MARGIN_M: f64 = 150.0;

/// One axle's sound: what the pass-by is built from (per band of `setup.bands`).
#[derive(Debug, Clone, PartialEq)]
pub struct PassBySource {
    /// One axle's impact energy at the receiver per band (Pa² s).
    pub impact_energy_pa2s: Vec<f64>,
    /// The band envelopes of the impact, in slots of [`STEP_S`].
    pub envelopes: Vec<BandEnvelope>,
    /// Rolling noise of the nominal train (the stationary line): track part (rail and
    /// sleepers) and wheel part, mean square per band (Pa²).
    pub rolling_track_p2: Vec<f64>,
    pub rolling_wheel_p2: Vec<f64>,
}

impl PassBySource {
    /// From the job's impact and rolling noise and the envelopes of its force record.
    pub fn from_noise(
        impact: &ImpactNoise,
        rolling: &RollingNoise,
        envelopes: Vec<BandEnvelope>,
        setup: &NoiseSetup,
    ) -> Self {
        let p2 = |l: f64| P_REF * P_REF * 10f64.powf(l / 10.0);
        Self {
            impact_energy_pa2s: impact
                .pressure_db
                .iter()
                .map(|l| p2(*l) * setup.window)
                .collect(),
            envelopes,
            rolling_track_p2: rolling
                .rail_db
                .iter()
                .zip(&rolling.sleeper_db)
                .map(|(r, s)| p2(*r) + p2(*s))
                .collect(),
            rolling_wheel_p2: rolling.wheel_db.iter().map(|l| p2(*l)).collect(),
        }
    }
}

/// The [`PassBySource`] of a job: its impact and rolling noise (from `prep`) and the band
/// envelopes of its force record `result`.
pub fn job_source(
    prep: &crate::noise::NoisePrep,
    result: &crate::interaction::SimulationResult,
    impact: &ImpactNoise,
    rolling: &RollingNoise,
) -> Result<PassBySource> {
    let force = prep.force_spectrum(result)?;
    source_of_spectrum(prep, &force, result, impact, rolling)
}

/// As [`job_source`] with the record's force spectrum given (`prep.force_spectrum(result)`,
/// the one `impact` was computed from).
pub fn source_of_spectrum(
    prep: &crate::noise::NoisePrep,
    force: &crate::spectral::Spectrum,
    result: &crate::interaction::SimulationResult,
    impact: &ImpactNoise,
    rolling: &RollingNoise,
) -> Result<PassBySource> {
    let peak = peak_index(&result.force_n, result.static_load_n);
    let envelopes = band_envelopes(force, peak, &prep.setup.bands, STEP_S)?;
    Ok(PassBySource::from_noise(
        impact,
        rolling,
        envelopes,
        &prep.setup,
    ))
}

/// One impact of the pass-by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactEvent {
    pub impact_index: usize,
    /// The moment the axle reaches the impact position (s from the front's).
    pub time_s: f64,
    /// L_AF,max of the whole sound around this impact (dB(A)).
    pub laf_max_dba: f64,
    /// The moment of that maximum (s).
    pub max_time_s: f64,
    /// L_AE of this impact alone (dB(A)).
    pub sel_dba: f64,
    /// ΔL = L_AF,max − L_AF(rolling) at the maximum (dB).
    pub prominence_db: f64,
    pub impulsiveness: Impulsiveness,
}

/// The pass-by at the receiver.
#[derive(Debug, Clone, PartialEq)]
pub struct PassBy {
    pub grid: Grid,
    /// Per band and slot (Pa²), unweighted.
    pub bands: BandHistory,
    /// A-weights per band (dB).
    pub a_weights_db: Vec<f64>,
    /// L_AF at the end of each slot: total, impacts alone, rolling alone (dB(A)).
    pub laf_dba: Vec<f64>,
    pub laf_impact_dba: Vec<f64>,
    pub laf_rolling_dba: Vec<f64>,
    pub impacts: Vec<ImpactEvent>,
    pub laf_max_dba: f64,
    pub sel_dba: f64,
    /// L_Aeq over T_p = ℓ/V (dB(A)).
    pub laeq_dba: f64,
    pub pass_time_s: f64,
    pub rolling_laf_max_dba: f64,
    pub rolling_sel_dba: f64,
    /// Impacts alone: L_AE of all of them (dB(A)).
    pub impact_sel_dba: f64,
    /// K_I of the most prominent impulse (NT ACOU 112) (dB).
    pub impulsiveness_db: f64,
}

/// The pass-by of `train` at `speed_m_s` (m/s).
pub fn pass_by(
    source: &PassBySource,
    train: &Train,
    speed_m_s: f64,
    setup: &NoiseSetup,
) -> Result<PassBy> {
    let nb = setup.bands.len();
    let lens = [
        source.impact_energy_pa2s.len(),
        source.envelopes.len(),
        source.rolling_track_p2.len(),
        source.rolling_wheel_p2.len(),
    ];
    if lens.iter().any(|l| *l != nb) {
        return Err(Error::Numerical(format!(
            "pass-by: {nb} bands but {lens:?} values per band"
        )));
    }
    if !(speed_m_s.is_finite() && speed_m_s > 0.0) || train.axles_m.is_empty() {
        return Err(Error::Numerical(format!(
            "pass-by: speed {speed_m_s} m/s, {} axles",
            train.axles_m.len()
        )));
    }
    let h = STEP_S;
    let times: Vec<f64> = train.axles_m.iter().map(|s| s / speed_m_s).collect();
    let lead = (MARGIN_M / speed_m_s).max(1.0);
    let tail = (MARGIN_M / speed_m_s).max(2.0);
    let t0 = times[0] - lead;
    let len = ((times[times.len() - 1] + tail - t0) / h).ceil() as usize;
    let grid = Grid {
        t0_s: t0,
        step_s: h,
        len,
    };
    let bands = BandHistory {
        impact: history::impacts(&grid, &times, &source.impact_energy_pa2s, &source.envelopes),
        rolling: history::rolling(&grid, source, train, speed_m_s, setup),
    };
    let a_weights_db: Vec<f64> = setup
        .bands
        .iter()
        .map(|b| a_weighting_db(b.centre_hz()))
        .collect();
    let weighted = |series: &[Vec<f64>]| -> Vec<f64> {
        let mut out = vec![0.0; len];
        for (s, a) in series.iter().zip(&a_weights_db) {
            let w = 10f64.powf(a / 10.0);
            out.iter_mut().zip(s).for_each(|(o, v)| *o += w * v);
        }
        out
    };
    let pa_imp = weighted(&bands.impact);
    let pa_roll = weighted(&bands.rolling);
    let y_imp = time_weighted(&pa_imp, h, TAU_F_S);
    // The rolling noise was there before the history begins: its F-weighted mean square
    // starts at its first slot's (the train 150 m away approaches slowly), not at zero.
    let y_roll = time_weighted_from(
        &pa_roll,
        h,
        TAU_F_S,
        pa_roll.first().copied().unwrap_or(0.0),
    );
    let laf_dba: Vec<f64> = y_imp
        .iter()
        .zip(&y_roll)
        .map(|(a, b)| level_db(a + b))
        .collect();
    let laf_impact_dba: Vec<f64> = y_imp.iter().map(|v| level_db(*v)).collect();
    let laf_rolling_dba: Vec<f64> = y_roll.iter().map(|v| level_db(*v)).collect();
    let exposure = |x: &[f64]| x.iter().sum::<f64>() * h;
    let one_impact_a: f64 = source
        .impact_energy_pa2s
        .iter()
        .zip(&a_weights_db)
        .map(|(e, a)| e * 10f64.powf(a / 10.0))
        .sum();
    let max_of =
        |l: &[f64], lo: usize, hi: usize| (lo..hi).fold(lo, |m, j| if l[j] > l[m] { j } else { m });
    let end_s = |j: usize| grid.start_s(j) + h;
    let bounds: Vec<usize> = (0..=times.len())
        .map(|i| match i {
            0 => 0,
            i if i == times.len() => len,
            i => (grid.slot_of(0.5 * (times[i - 1] + times[i])).max(0) as usize).min(len),
        })
        .collect();
    let impacts: Vec<ImpactEvent> = times
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let (lo, hi) = (bounds[i], bounds[i + 1].max(bounds[i] + 1).min(len));
            let m = max_of(&laf_dba, lo, hi);
            ImpactEvent {
                impact_index: i,
                time_s: t,
                laf_max_dba: laf_dba[m],
                max_time_s: end_s(m),
                sel_dba: exposure_level_db(one_impact_a),
                prominence_db: laf_dba[m] - laf_rolling_dba[m],
                impulsiveness: impulsive::rate_onset(&laf_dba, h, m, lo),
            }
        })
        .collect();
    let total_exposure = exposure(&pa_imp) + exposure(&pa_roll);
    let pass_time_s = train.length_m / speed_m_s;
    let impulsiveness_db = impacts
        .iter()
        .filter(|e| e.impulsiveness.prominence.is_finite())
        .max_by(|a, b| {
            a.impulsiveness
                .prominence
                .total_cmp(&b.impulsiveness.prominence)
        })
        .map_or(0.0, |e| e.impulsiveness.adjustment_db);
    Ok(PassBy {
        laf_max_dba: laf_dba.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        sel_dba: exposure_level_db(total_exposure),
        laeq_dba: equivalent_level_db(total_exposure, pass_time_s),
        pass_time_s,
        rolling_laf_max_dba: laf_rolling_dba
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
        rolling_sel_dba: exposure_level_db(exposure(&pa_roll)),
        impact_sel_dba: exposure_level_db(exposure(&pa_imp)),
        impulsiveness_db,
        grid,
        bands,
        a_weights_db,
        laf_dba,
        laf_impact_dba,
        laf_rolling_dba,
        impacts,
    })
}
