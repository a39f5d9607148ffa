//! `railimpact noise rolling STUDY.toml [--out FILE] [--cache DIR]`: rolling noise alone
//! (ISO 3095 or the study's roughness, contact filter, two axles per 20 m car) at 7.5 m
//! for every speed of the study (its `speed_kmh` grid, else `vehicle.speed_kmh`), on the
//! nominal track of the study's `[track]` with the study's wheel.
//!
//! Prints one line per speed with the overall dB(A) and a JSON summary line; the band
//! table `speed_kmh, band_hz, level_db, level_a_db` (dB re 20 µPa) goes to FILE
//! (`.parquet` or `.csv`) or, without `--out`, as CSV to stdout.

use clap::Args;
use railimpact::cache::Cache;
use railimpact::noise::{job_wheel, rolling_columns, rolling_summary, rolling_table, NoisePrep};
use railimpact::store::{write_csv, write_table};
use railimpact::study::{self, WheelModel};
use railimpact::track::TrackModel;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct RollingArgs {
    study: PathBuf,
    /// `.parquet` or `.csv`; CSV on stdout without it.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Cache folder for the flexible wheel's modes (default: $RAILIMPACT_CACHE, else
    /// ~/.cache/railimpact).
    #[arg(long)]
    cache: Option<PathBuf>,
}

pub fn rolling(a: RollingArgs) -> anyhow::Result<i32> {
    let loaded = study::load_study(&a.study)?;
    let jobs = study::expand(&loaded)?;
    let origin = loaded.origin();
    let f = &jobs[0].file;
    let mut speeds: Vec<f64> = jobs.iter().map(|j| j.file.vehicle.speed_kmh).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let modes = match f.vehicle.wheel {
        WheelModel::Rigid => None,
        WheelModel::Flexible => {
            let cache = Cache::open(a.cache.clone().unwrap_or_else(Cache::default_root))?;
            Some(
                railimpact::wheel::flexible_from_study(&cache, &f.vehicle, &loaded.dir, &origin)?.1,
            )
        }
    };
    let track = TrackModel::from_config(&f.track, &loaded.dir, &origin)?;
    let wheel = job_wheel(f, modes.as_deref(), &origin)?;
    let prep = NoisePrep::new(f, &track, &wheel, &loaded.dir, &origin)?;
    let rows = rolling_table(&prep, &speeds)?;
    let summary = rolling_summary(&rows);
    for s in &summary {
        eprintln!(
            "rolling noise at {} km/h: {:.1} dB(A) at {} m ({} wheel)",
            s.speed_kmh,
            s.overall_dba,
            f.noise.receiver_distance_m,
            f.vehicle.wheel.as_str()
        );
    }
    let json: Vec<_> = summary
        .iter()
        .map(|s| serde_json::json!({"speed_kmh": s.speed_kmh, "rolling_noise_dba": s.overall_dba}))
        .collect();
    let cols = rolling_columns(&rows);
    match &a.out {
        Some(p) => {
            write_table(p, &cols)?;
            println!("{}", serde_json::json!({ "speeds": json }));
        }
        None => write_csv(std::io::stdout().lock(), &cols)?,
    }
    Ok(0)
}
