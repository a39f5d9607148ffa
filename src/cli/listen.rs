//! `railimpact listen RESULTS_DIR --job ID [--train T] --out passby.wav [--cache DIR]`: the
//! pass-by of one job as a WAV file (mono, 16 bit, 44.1 kHz; docs/noise.md, "Listening to a
//! pass-by").
//!
//! The job is re-run from the folder's study with the cache (`railimpact::engine::listen`);
//! `--train T` takes the train from the `[train]` table of the TOML file T instead of the
//! study's. The calibration (the full scale in Pa) is printed; the file is written
//! atomically. Bad input (no such folder, unknown job, a bad train file, an `--out` that
//! cannot be written) exits 2 and names it.

use clap::Args;
use railimpact::engine::listen::listen_input;
use railimpact::noise::passby::{pass_by, sound};
use railimpact::store::parquet_io::read;
use railimpact::store::passby::{passby_from_batch, passby_schema, PASSBY_FILE};
use railimpact::study::{Train, TrainConfig};
use railimpact::Error;
use serde::Deserialize;
use std::path::{Path, PathBuf};

use super::{cache_root, open_cache, usage, CacheDir};

#[derive(Debug, Args)]
pub struct ListenArgs {
    results_dir: PathBuf,
    /// The job (`runs.job_id`).
    #[arg(long)]
    job: String,
    /// A TOML file with a `[train]` table (the study's syntax) to hear instead of the
    /// study's train.
    #[arg(long)]
    train: Option<PathBuf>,
    /// The WAV file to write.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    dir: CacheDir,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TrainFile {
    train: TrainConfig,
}

/// The train of `--train T`.
fn train_of(path: &Path) -> Result<Train, Error> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| usage("--train", format!("cannot read {origin}: {e}")))?;
    let file: TrainFile = toml::from_str(&text)
        .map_err(|e| Error::input(&origin, "train", e.message().to_string()))?;
    file.train.resolve(&origin)
}

/// `--out` must name a file in an existing folder.
fn check_out(out: &Path) -> Result<(), Error> {
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if out.is_dir() {
        return Err(usage("--out", format!("{} is a folder", out.display())));
    }
    if !parent.is_dir() {
        return Err(usage(
            "--out",
            format!("the folder {} does not exist", parent.display()),
        ));
    }
    Ok(())
}

/// The stored L_AF,max of the job's whole pass-by, if the folder has it.
fn stored_max(dir: &Path, job: &str) -> Option<f64> {
    let path = dir.join(PASSBY_FILE);
    let batches = read(&path, None, &passby_schema()).ok()?;
    batches
        .iter()
        .filter_map(|b| passby_from_batch(b).ok())
        .flatten()
        .find(|(id, r)| id == job && r.impact_index.is_none())
        .map(|(_, r)| r.laf_max_dba)
}

pub fn listen(a: ListenArgs) -> anyhow::Result<i32> {
    check_out(&a.out)?;
    let other_train = a.train.as_deref().map(train_of).transpose()?;
    let cache = open_cache(cache_root(&a.dir))?;
    let input = listen_input(&a.results_dir, &a.job, &cache)?;
    let train = other_train.as_ref().unwrap_or(&input.train);
    let p = pass_by(&input.source, train, input.speed_m_s, &input.setup)?;
    if other_train.is_none() {
        if let Some(stored) = stored_max(&a.results_dir, &a.job) {
            if (stored - p.laf_max_dba).abs() > 0.01 {
                return Err(Error::Numerical(format!(
                    "job {}: the re-run's pass-by maximum {:.2} dB(A) is not the stored {stored:.2} \
                     dB(A) of {}: the folder was written by another model version or cache",
                    a.job,
                    p.laf_max_dba,
                    a.results_dir.join(PASSBY_FILE).display()
                ))
                .into());
            }
        }
    }
    let s = sound::synthesize(
        &input.source,
        &p,
        &input.force,
        input.peak_index,
        &input.setup,
    )?;
    let full = s.write_wav(&a.out).map_err(|e| match e {
        Error::Io { source, .. } => usage(
            "--out",
            format!("cannot write {}: {source}", a.out.display()),
        ),
        e => e,
    })?;
    println!(
        "{}: {:.1} s, {} Hz, 16 bit mono; calibration: full scale (sample ±32767) = {full} Pa, \
         p = sample / 32767 × {full} Pa; time 0 s of the pass-by at {:.3} s into the file",
        a.out.display(),
        s.pressure_pa.len() as f64 / sound::SAMPLE_RATE_HZ as f64,
        sound::SAMPLE_RATE_HZ,
        -s.t0_s
    );
    println!(
        "pass-by: {} axles at {:.1} km/h, L_AF,max {:.1} dB(A), SEL {:.1} dB(A), L_Aeq {:.1} dB(A)",
        train.axles_m.len(),
        input.speed_m_s * 3.6,
        p.laf_max_dba,
        p.sel_dba,
        p.laeq_dba
    );
    Ok(0)
}
