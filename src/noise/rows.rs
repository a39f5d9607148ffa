//! The noise stage's rows for the result store and the CLI's rolling-noise table
//! (docs/architecture.md, "Result tables").
//!
//! **Spectra** ([`spectra_rows`], [`excitation_rows`]): `spectra.parquet` quantities
//! [`CONTACT_FORCE`] ("1 N"), [`EQUIVALENT_ROUGHNESS`] ("1 um"), [`IMPACT_PRESSURE`] and
//! [`IMPACT_PRESSURE_A`], [`ROLLING_PRESSURE`] and [`ROLLING_PRESSURE_A`] ("20 uPa"), one
//! row per band (nominal centre); `runs.impact_noise_dba` = [`ImpactNoise::overall_dba`],
//! `runs.rolling_noise_dba` = [`RollingNoise::overall_dba`].
//!
//! **Rolling table** ([`rolling_table`]): rolling noise per band over a list of speeds, with
//! [`rolling_summary`] the overall dB(A) of each and [`rolling_columns`] its columns for
//! `railimpact noise rolling`.

use super::impact::ImpactNoise;
use super::job::{ImpactExcitation, NoisePrep};
use super::rolling::RollingNoise;
use crate::spectral::total_level_db;
use crate::store::{Column, SpectrumRow};
use crate::Result;

/// `spectra.parquet` quantity: contact force, dB re 1 N.
pub const CONTACT_FORCE: &str = "contact_force";
/// `spectra.parquet` quantity: equivalent roughness, dB re 1 µm.
pub const EQUIVALENT_ROUGHNESS: &str = "equivalent_roughness";
/// `spectra.parquet` quantity: impact sound pressure, dB re 20 µPa (and A-weighted).
pub const IMPACT_PRESSURE: &str = "impact_pressure";
pub const IMPACT_PRESSURE_A: &str = "impact_pressure_a";
/// `spectra.parquet` quantity: rolling sound pressure, dB re 20 µPa (and A-weighted).
pub const ROLLING_PRESSURE: &str = "rolling_pressure";
pub const ROLLING_PRESSURE_A: &str = "rolling_pressure_a";
/// References of the `spectra.parquet` levels.
pub const REF_FORCE: &str = "1 N";
pub const REF_ROUGHNESS: &str = "1 um";
pub const REF_PRESSURE: &str = "20 uPa";

fn band_rows(out: &mut Vec<SpectrumRow>, quantity: &str, reference: &str, b: &[f64], l: &[f64]) {
    out.extend(b.iter().zip(l).map(|(band, level)| SpectrumRow {
        quantity: quantity.to_owned(),
        band_hz: *band,
        level_db: *level,
        reference: reference.to_owned(),
    }));
}

/// The `spectra.parquet` rows of an excitation: contact force and equivalent roughness.
pub fn excitation_rows(e: &ImpactExcitation) -> Vec<SpectrumRow> {
    let mut out = Vec::with_capacity(2 * e.band_hz.len());
    band_rows(&mut out, CONTACT_FORCE, REF_FORCE, &e.band_hz, &e.force_db);
    band_rows(
        &mut out,
        EQUIVALENT_ROUGHNESS,
        REF_ROUGHNESS,
        &e.band_hz,
        &e.roughness_db,
    );
    out
}

/// The `spectra.parquet` rows of a job: contact force, equivalent roughness, impact
/// pressure (and A-weighted), rolling pressure (and A-weighted) when given.
pub fn spectra_rows(impact: &ImpactNoise, rolling: Option<&RollingNoise>) -> Vec<SpectrumRow> {
    let b = &impact.band_hz;
    let mut out = Vec::with_capacity(6 * b.len());
    band_rows(&mut out, CONTACT_FORCE, REF_FORCE, b, &impact.force_db);
    band_rows(
        &mut out,
        EQUIVALENT_ROUGHNESS,
        REF_ROUGHNESS,
        b,
        &impact.roughness_db,
    );
    band_rows(
        &mut out,
        IMPACT_PRESSURE,
        REF_PRESSURE,
        b,
        &impact.pressure_db,
    );
    band_rows(
        &mut out,
        IMPACT_PRESSURE_A,
        REF_PRESSURE,
        b,
        &impact.pressure_a_db,
    );
    if let Some(r) = rolling {
        let b = &r.band_hz;
        band_rows(&mut out, ROLLING_PRESSURE, REF_PRESSURE, b, &r.pressure_db);
        band_rows(
            &mut out,
            ROLLING_PRESSURE_A,
            REF_PRESSURE,
            b,
            &r.pressure_a_db,
        );
    }
    out
}

/// One band of the rolling-noise table of `railimpact noise rolling`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingRow {
    pub speed_kmh: f64,
    /// Nominal band centre (Hz).
    pub band_hz: f64,
    /// L_p (dB re 20 µPa) and L_pA.
    pub level_db: f64,
    pub level_a_db: f64,
}

/// Overall rolling noise at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingSummary {
    pub speed_kmh: f64,
    /// Energetic sum of the A-weighted bands (dB(A) re 20 µPa).
    pub overall_dba: f64,
}

/// Rolling noise per band at each speed (km/h), speeds in the given order.
pub fn rolling_table(prep: &NoisePrep, speeds_kmh: &[f64]) -> Result<Vec<RollingRow>> {
    let mut rows = Vec::new();
    for &v in speeds_kmh {
        let r = prep.rolling(v / 3.6)?;
        rows.extend(
            r.band_hz
                .iter()
                .zip(r.pressure_db.iter().zip(&r.pressure_a_db))
                .map(|(b, (l, la))| RollingRow {
                    speed_kmh: v,
                    band_hz: *b,
                    level_db: *l,
                    level_a_db: *la,
                }),
        );
    }
    Ok(rows)
}

/// The overall dB(A) of each speed of a [`rolling_table`], in the table's order.
pub fn rolling_summary(rows: &[RollingRow]) -> Vec<RollingSummary> {
    let mut out: Vec<(f64, Vec<f64>)> = Vec::new();
    for r in rows {
        match out.iter_mut().find(|(v, _)| *v == r.speed_kmh) {
            Some((_, l)) => l.push(r.level_a_db),
            None => out.push((r.speed_kmh, vec![r.level_a_db])),
        }
    }
    out.into_iter()
        .map(|(speed_kmh, l)| RollingSummary {
            speed_kmh,
            overall_dba: total_level_db(&l),
        })
        .collect()
}

/// The columns of a rolling table for `store::write_table` / `write_csv`: `speed_kmh`,
/// `band_hz`, `level_db`, `level_a_db`.
pub fn rolling_columns(rows: &[RollingRow]) -> Vec<(&'static str, Column)> {
    let col = |f: fn(&RollingRow) -> f64| Column::F64(rows.iter().map(f).collect());
    vec![
        ("speed_kmh", col(|r| r.speed_kmh)),
        ("band_hz", col(|r| r.band_hz)),
        ("level_db", col(|r| r.level_db)),
        ("level_a_db", col(|r| r.level_a_db)),
    ]
}
