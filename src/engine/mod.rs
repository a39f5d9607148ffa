//! The engine: runs a study's jobs in parallel, isolates failures, resumes interrupted
//! runs and splits a study into shards for a cluster.
//!
//! ```text
//! run_study(loaded, opts)
//!   plan_study (preflight.rs): expand, validate, read every input file once, warnings,
//!     resource estimate (estimate.rs) ─► refuse above the limits (nothing written)
//!   run_plan: jobs (study order) ─► shard I/N: index % N == I − 1
//!   <out>/study.resolved.toml            (atomic; paths absolute)
//!   <out>/study.source.toml              (atomic; the study as written, for `status`)
//!   store::completed_jobs(out) ─► skip the jobs already ok (failed ones run again)
//!   rayon pool of `threads` ─► schedule.rs: group by Green's set, build once, run jobs
//!       each job ─► job.rs ─► store::write_job_part (at once: a kill loses no finished job)
//!   under <out>/parts/.lock: store::consolidate if anything changed (all job ids in
//!       study order, extra columns)
//!   <out>/manifest.json                   (unless nothing ran and nothing changed)
//! ```
//!
//! `collect.rs`: consolidation alone (`railimpact consolidate`); `slurm.rs`: a study as a
//! Slurm job array with a dependent consolidation job (`railimpact slurm`).
//!
//! - **Resume.** The per-job parts are the journal: a rerun skips every job whose part (or
//!   consolidated row) says ok, so rerunning a finished study runs nothing and writes
//!   nothing (it succeeds on a full disk); a killed run restarts where it stopped; shards of one study may write
//!   into one folder (one process each, any order), each consolidating what is there.
//! - **Parallelism.** One rayon pool of `threads` threads; everything of a job runs on it,
//!   the Green's function build's own `par_iter` included (nested parallelism on one pool,
//!   no oversubscription). Scheduling and the sharing of Green's function sets (built once
//!   per track even when jobs start together, decoded once, no locks held across parallel
//!   work): see `schedule.rs`.
//! - **Failure isolation.** A job that errs, panics or produces non-finite numbers is
//!   a `failed` row with its reason; the others go on ([`RunReport::failed`]; the binary
//!   exits with 1).
//! - **Determinism.** Everything in the tables except `elapsed_s` is independent of the
//!   thread count and of timing; `force.parquet` is byte-identical between runs.
//! - **Cache statistics** ([`RunReport::cache`], `manifest.json`): the cache's counters over
//!   the run, plus one hit for every job served by the in-memory set of another job of
//!   the same track (so a set needed by k jobs and built once shows 1 miss, k − 1 hits).
//! - **Progress** on stderr (`progress.rs`): a bar on a terminal, `[k/n] job …` lines
//!   otherwise, nothing when quiet.
//! - [`available_threads`]: the CPUs this process may use (`threads.rs`); [`cap_threads`]
//!   lowers a request above them.

mod collect;
pub mod estimate;
mod job;
pub mod listen;
pub mod preflight;
mod progress;
mod schedule;
pub mod slurm;
pub mod status;
mod threads;

pub use job::{force_rows, job_row, record_summary};

pub use collect::consolidate_results;
pub use estimate::{Estimate, Limits, MemoryLimit};
pub use preflight::{plan_study, Plan, PlanOptions};
pub use status::{status, StatusReport};
pub use threads::{available_threads, cap_threads, cpus_available};

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Instant, SystemTime};

use crate::cache::{Cache, CacheStats};
use crate::store::{self, CacheCounts, JobCounts, JobStatus, Manifest};
use crate::study::{self, resolve_path, Job, LoadedStudy, StudyFile};
use crate::{Error, Result};

/// How to run a study.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The results folder (`results/<study name>` by default, chosen by the caller).
    pub out_dir: PathBuf,
    pub cache: Arc<Cache>,
    /// Worker threads (`--threads`, else [`available_threads`]); 0 is taken as 1.
    pub threads: usize,
    /// `Some((i, n))`: run only shard i of n (1-based): the jobs with index % n == i − 1.
    pub shard: Option<(usize, usize)>,
    /// No progress output.
    pub quiet: bool,
}

/// What a run did. `total = ok + failed + skipped` (the jobs of the shard, or all).
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    pub total: usize,
    /// Jobs run now that succeeded / failed.
    pub ok: usize,
    pub failed: usize,
    /// Jobs not run because an earlier run had completed them (ok).
    pub skipped: usize,
    /// Wall time of the whole run (s).
    pub elapsed_s: f64,
    /// Cache use during the run, in-memory sharing counted as hits (module docs).
    pub cache: CacheStats,
    /// Whether the tables were consolidated (rewritten) by this run: false when it ran
    /// nothing new (a finished study run again writes nothing).
    pub tables_written: bool,
    /// Worker threads of the run (also those that draw its figures: [`plot_after_run`]).
    pub threads: usize,
}

impl RunReport {
    /// True when no job failed (exit code 0).
    pub fn all_ok(&self) -> bool {
        self.failed == 0
    }
}

/// Runs the study's jobs (or one shard of them) into `opts.out_dir`; see the module docs.
/// First [`plan_study`] with the machine's available memory as the limit ([`Limits`]):
/// every input checked and the resources estimated before anything is written.
/// Err: bad input (the study, its files, the shard, a run above the limits; exit code 2)
/// or a results file that could not be written. Failed jobs are not errors: see
/// [`RunReport::failed`].
pub fn run_study(loaded: &LoadedStudy, opts: &RunOptions) -> Result<RunReport> {
    let plan_opts = PlanOptions {
        threads: opts.threads.max(1),
        limits: Limits::default(),
        shard: opts.shard,
        keep_jobs: true,
        listing: 0,
    };
    let plan = plan_study(loaded, &plan_opts)?;
    if let Some(why) = plan_opts.limits.refuse_memory(&plan.estimate) {
        return Err(Error::input(loaded.origin(), "", why));
    }
    run_plan(loaded, &plan.jobs, opts)
}

/// Runs the jobs of a plan ([`plan_study`] with `keep_jobs`; the caller has applied the
/// limits and shown the warnings) into `opts.out_dir`; as [`run_study`] otherwise.
pub fn run_plan(loaded: &LoadedStudy, jobs: &[Job], opts: &RunOptions) -> Result<RunReport> {
    // The lock timeout is read now, so a bad setting stops the run before its first job.
    crate::io::lock::LockOptions::from_env()?;
    let started = Instant::now();
    let start_time = SystemTime::now();
    let stats_before = opts.cache.stats();
    let threads = opts.threads.max(1);
    let selected = select_shard(jobs, opts.shard)?;
    let out = opts.out_dir.as_path();
    create_out_dir(out)?;
    let resolved = study::resolved_toml(&resolved_study(loaded));
    let resolved_path = out.join("study.resolved.toml");
    if std::fs::read_to_string(&resolved_path).ok().as_deref() != Some(resolved.as_str()) {
        store::write_text_atomic(&resolved_path, &resolved)?;
    }
    let source = status::source_text(loaded)?;
    let source_path = out.join(status::SOURCE_FILE);
    if std::fs::read_to_string(&source_path).ok().as_deref() != Some(source.as_str()) {
        store::write_text_atomic(&source_path, &source)?;
    }

    let done = store::completed_jobs(out)?;
    let (skipped, to_run): (Vec<&Job>, Vec<&Job>) = selected
        .iter()
        .partition(|j| done.get(&j.id) == Some(&JobStatus::Ok));
    let progress = progress::Progress::new(opts.quiet, to_run.len());
    progress.header(&header(
        loaded,
        &selected,
        skipped.len(),
        to_run.len(),
        opts,
        threads,
    ));

    let counts = run_jobs(loaded, &to_run, opts, &progress, threads);
    progress.finish();
    let counts = counts?;

    let order: Vec<String> = jobs.iter().map(|j| j.id.clone()).collect();
    // Checked first without the lock: a finished study run again takes no lock and so
    // writes nothing (creating the lock file needs room on the disk).
    let tables_written = store::consolidation_needed(out, &order)? && {
        let _lock = store::lock_results(out)?;
        let needed = store::consolidation_needed(out, &order)?;
        if needed {
            store::consolidate_locked(out, &order, &job::extra_declarations(jobs))?;
        }
        needed
    };
    let cache = run_stats(stats_before, opts.cache.stats(), counts.memory_hits);
    let report = RunReport {
        total: selected.len(),
        ok: counts.ok,
        failed: counts.failed,
        skipped: skipped.len(),
        elapsed_s: started.elapsed().as_secs_f64(),
        cache,
        tables_written,
        threads,
    };
    if to_run.is_empty() && !tables_written && out.join("manifest.json").is_file() {
        return Ok(report); // a finished study run again: nothing to write
    }
    let manifest = Manifest {
        study: loaded.file.study.name.clone(),
        model_version: crate::MODEL_VERSION.to_owned(),
        start_time,
        end_time: SystemTime::now(),
        jobs: JobCounts {
            total: report.total as u64,
            ok: report.ok as u64,
            failed: report.failed as u64,
            cached: report.skipped as u64,
        },
        cache: CacheCounts {
            hits: cache.hits,
            misses: cache.misses,
            bytes: cache.bytes_read + cache.bytes_written,
        },
        threads,
    };
    store::write_manifest(out, &manifest)?;
    Ok(report)
}

/// Creates the results folder. A path that is a file, or one that cannot name a folder
/// (a missing or read-only parent, a file on the way, no permission) is bad input naming
/// the option (`--out: … is a file`); other failures (a full disk) are I/O errors.
fn create_out_dir(out: &std::path::Path) -> Result<()> {
    use std::io::ErrorKind as K;
    let bad = |why: String| Error::input("command line", "--out", why);
    if out.exists() && !out.is_dir() {
        return Err(bad(format!("{} is a file, not a folder", out.display())));
    }
    std::fs::create_dir_all(out).map_err(|e| match e.kind() {
        K::NotFound
        | K::PermissionDenied
        | K::AlreadyExists
        | K::NotADirectory
        | K::ReadOnlyFilesystem => bad(format!(
            "cannot create the results folder {}: {e}",
            out.display()
        )),
        _ => Error::io(out, e),
    })
}

/// Draws the figures and `report.html` at the end of a run (`railimpact run` without
/// `--no-plots`) on a pool of the run's threads, under the results folder's lock like
/// every plot ([`crate::plot::plot_results_with`]), so two runs into one folder take
/// turns and the last draws every job. Skipped (None) when the run wrote no table and the report
/// exists: a finished study run again writes nothing.
pub fn plot_after_run(
    report: &RunReport,
    out_dir: &std::path::Path,
    opts: &crate::plot::PlotOptions,
) -> Result<Option<crate::plot::PlotReport>> {
    let existing = out_dir
        .join(crate::plot::PLOTS_DIR)
        .join(crate::plot::REPORT_FILE);
    if !report.tables_written && existing.is_file() {
        return Ok(None);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(report.threads.max(1))
        .thread_name(|i| format!("railimpact-plot-{i}"))
        .build()
        .map_err(|e| Error::io("rayon thread pool", std::io::Error::other(e)))?;
    pool.install(|| crate::plot::plot_results_with(out_dir, opts).map(Some))
}

/// Runs `to_run` on a pool of `threads` threads (nothing to run: no pool).
fn run_jobs(
    loaded: &LoadedStudy,
    to_run: &[&Job],
    opts: &RunOptions,
    progress: &progress::Progress,
    threads: usize,
) -> Result<schedule::Counts> {
    if to_run.is_empty() {
        return Ok(schedule::Counts::default());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("railimpact-{i}"))
        .build()
        .map_err(|e| Error::io("rayon thread pool", std::io::Error::other(e)))?;
    let groups = schedule::group_jobs(loaded, to_run);
    let scheduler = schedule::Scheduler::new(loaded, &opts.cache, &opts.out_dir, progress, groups);
    pool.install(|| scheduler.run(threads + 1))
}

/// The shard (1-based, of `n` ≥ 1) of the job with index `index`: index ≡ shard − 1 (mod n).
pub fn shard_of(index: usize, n: usize) -> usize {
    index % n + 1
}

/// The jobs of shard `(i, n)` (all without a shard), in study order; a bad shard is a
/// usage error.
pub fn select_shard(jobs: &[Job], shard: Option<(usize, usize)>) -> Result<Vec<&Job>> {
    let Some((i, n)) = shard else {
        return Ok(jobs.iter().collect());
    };
    if n == 0 || i == 0 || i > n {
        return Err(Error::input(
            "command line",
            "--shard",
            format!("{i}/{n}: expected I/N with 1 ≤ I ≤ N"),
        ));
    }
    Ok(jobs.iter().filter(|j| shard_of(j.index, n) == i).collect())
}

/// The study as saved in `study.resolved.toml`: defaults written out, and every path (the
/// path fields and swept path values) absolute, so the file works from anywhere.
fn resolved_study(loaded: &LoadedStudy) -> StudyFile {
    let dir = std::path::absolute(&loaded.dir).unwrap_or_else(|_| loaded.dir.clone());
    let mut file = study::resolve::with_resolved_paths(&loaded.file, &dir);
    let absolute = |key: &str, v: &mut toml::Value| {
        if let toml::Value::String(s) = v {
            if study::resolve::is_path_value(key, s) {
                *s = resolve_path(&dir, s).display().to_string();
            }
        }
    };
    for (key, axis) in file.grid.iter_mut() {
        match axis {
            toml::Value::Array(values) => values.iter_mut().for_each(|v| absolute(key, v)),
            // A sampled `choice` of files, or a folder of them.
            toml::Value::Table(t) => {
                if let Some(toml::Value::Array(values)) =
                    t.get_mut("choice").and_then(|c| c.get_mut("values"))
                {
                    values.iter_mut().for_each(|v| absolute(key, v));
                }
                if let Some(toml::Value::String(f)) = t.get_mut("folder") {
                    *f = resolve_path(&dir, f).display().to_string();
                }
            }
            _ => {}
        }
    }
    file
}

/// The cache's counters over the run, in-memory sharing counted as hits.
fn run_stats(before: CacheStats, after: CacheStats, memory_hits: u64) -> CacheStats {
    CacheStats {
        hits: after.hits.saturating_sub(before.hits) + memory_hits,
        misses: after.misses.saturating_sub(before.misses),
        rebuilt: after.rebuilt.saturating_sub(before.rebuilt),
        bytes_read: after.bytes_read.saturating_sub(before.bytes_read),
        bytes_written: after.bytes_written.saturating_sub(before.bytes_written),
    }
}

fn header(
    loaded: &LoadedStudy,
    selected: &[&Job],
    skipped: usize,
    to_run: usize,
    opts: &RunOptions,
    threads: usize,
) -> String {
    let shard = opts
        .shard
        .map_or_else(String::new, |(i, n)| format!(" (shard {i}/{n})"));
    format!(
        "study `{}`: {} job{}{shard}, {skipped} already complete, {to_run} to run on {threads} thread{} → {}",
        loaded.file.study.name,
        selected.len(),
        if selected.len() == 1 { "" } else { "s" },
        if threads == 1 { "" } else { "s" },
        opts.out_dir.display(),
    )
}
