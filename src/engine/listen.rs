//! What `railimpact listen` needs of one job of a results folder: the job is run again.
//!
//! The tables hold the pass-by's levels but not what its sound is made of (the contact
//! force record at every time step and the band envelopes), so the job is re-run from the
//! folder's study (`study.source.toml`, as `railimpact status` reads it: the run's own job
//! ids) with the cache the run used: its Green's set, wheel modes and crossing are read from
//! there (built again, and stored, if the cache lacks them). The results are deterministic,
//! so the re-run gives the run's own record, impact and rolling noise; a job whose stored
//! pass-by maximum differs from the re-run's by more than 0.01 dB is refused (the folder and
//! the model or the cache disagree).

use std::path::Path;
use std::sync::Arc;

use crate::cache::Cache;
use crate::green::{self, GreenSettings};
use crate::noise::passby::{peak_index, PassBySource};
use crate::noise::setup::NoiseSetup;
use crate::pipeline::artifacts;
use crate::spectral::Spectrum;
use crate::study::{self, Train};
use crate::{Error, Result};

/// One job's pass-by inputs, re-run.
#[derive(Debug, Clone)]
pub struct ListenInput {
    pub source: PassBySource,
    /// The job's dynamic force spectrum and the sample of its impact moment.
    pub force: Spectrum,
    pub peak_index: usize,
    /// The job's speed (m/s).
    pub speed_m_s: f64,
    pub setup: NoiseSetup,
    /// The study's train (`[train]`, or the default).
    pub train: Train,
}

/// Re-runs job `job_id` of the results folder `dir` (module doc). Errors: `dir` not a
/// results folder, an unknown job id (`--job`), a job on a track that does not radiate
/// (input errors); a job that fails on the re-run (numerical).
pub fn listen_input(dir: &Path, job_id: &str, cache: &Cache) -> Result<ListenInput> {
    let shown = dir.display().to_string();
    if !dir.is_dir() {
        return Err(Error::input(
            &shown,
            "",
            "not a folder (give the results folder of `railimpact run`)",
        ));
    }
    if !dir.join("study.resolved.toml").is_file() {
        return Err(Error::input(
            &shown,
            "",
            "has no study.resolved.toml: not the results folder of a `railimpact run`",
        ));
    }
    let loaded = super::status::load_source(dir)?;
    let jobs = study::expand(&loaded)?;
    let Some(job) = jobs.iter().find(|j| j.id == job_id) else {
        return Err(Error::input(
            "command line",
            "--job",
            format!(
                "no job {job_id} in the study of {shown} ({} jobs; `railimpact status {shown}` \
                 and runs.parquet list them)",
                jobs.len()
            ),
        ));
    };
    let origin = loaded.origin();
    let f = &job.file;
    let train = f.train.resolve(&origin)?;
    let settings = GreenSettings::from_simulation(&f.simulation);
    let (green, _) = green::load_or_build(cache, &f.track, &settings, &loaded.dir, &origin)?;
    let memo = crate::noise::memo::ResponseMemo::default();
    let a = artifacts::obtain_rest(&loaded, cache, job, &memo, &|_| {})?.with(green);
    if !a.noise.radiates() {
        return Err(Error::input(
            &origin,
            "track.kind",
            format!("job {job_id} is on a lumped track: it radiates no noise, there is no pass-by to listen to"),
        ));
    }
    let a = Arc::new(a);
    let physics = super::job::simulate_job(&loaded, job, &a, true)
        .map_err(|e| Error::Numerical(format!("job {job_id} failed when run again: {e}")))?;
    let (Some((source, speed_m_s)), Some(record)) = (physics.passby_source, physics.record) else {
        return Err(Error::Numerical(format!("job {job_id}: no pass-by")));
    };
    let force = a.noise.force_spectrum(&record)?;
    Ok(ListenInput {
        source,
        force,
        peak_index: peak_index(&record.force_n, record.static_load_n),
        speed_m_s,
        setup: a.noise.setup.clone(),
        train,
    })
}
