//! `railimpact status RESULTS_DIR`: how far a run (or the shards of a cluster run) has got,
//! read from the results folder alone, so that a morning cron job can tell a complete sweep
//! from one that stopped at 3 a.m.
//!
//! - The study is the folder's `study.source.toml` ([`SOURCE_FILE`], written by every run
//!   before its first job: the study's value tree as written, with the folder its relative
//!   paths resolve against, so the jobs and their ids are the run's own; a results folder of
//!   an older run without it falls back on `study.resolved.toml`, whose absolute paths give
//!   other ids to jobs that name files); its jobs are expanded in study order and split
//!   into shards as `run --shard I/N` does (job index % N == I − 1).
//! - A job is **done** when its row is in the consolidated `runs.parquet` or in a complete
//!   part (`parts/`), **failed** when that row says so (with its error), **pending**
//!   otherwise (never started, killed, or a part left incomplete).
//! - The cache entries the pending jobs need and the cache lacks: the stationary Green's set
//!   of each track, the flexible wheel's modes, the 3-D crossing. (A NORM contact table's key
//!   depends on the designed crossing's surface, so it is not listed; the run builds it.)
//!
//! Complete means every job done and none failed.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use crate::cache::{Cache, CacheKey};
use crate::green::{GreenSettings, GREEN_FORMAT_VERSION};
use crate::store::{JobStatus, RunRow};
use crate::study::{self, CrossingKind, Job, LoadedStudy, WheelModel};
use crate::{Error, Result};

/// Jobs of one shard (or of the whole study).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Counts {
    pub total: usize,
    pub done: usize,
    pub failed: usize,
    pub pending: usize,
}

/// What `status` found.
#[derive(Debug, Clone)]
pub struct StatusReport {
    pub study: String,
    pub all: Counts,
    /// Per shard 1…N when asked for N shards.
    pub shards: Vec<Counts>,
    /// Failed jobs: (job id, error), in study order.
    pub failed: Vec<(String, String)>,
    /// Pending job ids, in study order.
    pub pending: Vec<String>,
    /// Cache entries the pending jobs need that the cache does not hold: "kind/hash (what)".
    pub missing_cache: Vec<String>,
}

impl StatusReport {
    /// Every job done, none failed.
    pub fn complete(&self) -> bool {
        self.all.pending == 0 && self.all.failed == 0
    }
}

/// The file of a results folder that `status` reads the study from.
pub const SOURCE_FILE: &str = "study.source.toml";

/// The first line of [`SOURCE_FILE`]: the folder the study's relative paths resolve against.
const FOLDER_LINE: &str = "# railimpact: the study as written; relative paths from ";

/// The text of [`SOURCE_FILE`] for a loaded study.
pub fn source_text(loaded: &LoadedStudy) -> Result<String> {
    let dir = std::path::absolute(&loaded.dir).unwrap_or_else(|_| loaded.dir.clone());
    let body = toml::to_string(&loaded.raw)
        .map_err(|e| Error::Store(format!("cannot write the study as TOML: {e}")))?;
    Ok(format!("{FOLDER_LINE}{}\n{body}", dir.display()))
}

/// The study of a results folder (module docs).
pub(crate) fn load_source(dir: &Path) -> Result<LoadedStudy> {
    let source = dir.join(SOURCE_FILE);
    let Ok(text) = std::fs::read_to_string(&source) else {
        return study::load_study(&dir.join("study.resolved.toml"));
    };
    let origin = source.display().to_string();
    let folder = text
        .lines()
        .next()
        .and_then(|l| l.strip_prefix(FOLDER_LINE))
        .ok_or_else(|| {
            Error::input(
                &origin,
                "",
                "its first line does not name the study's folder",
            )
        })?;
    study::parse_study_str(&text, &origin, Path::new(folder))
}

/// The study of the results folder `dir`; a path that is not the results folder of a
/// `railimpact run` is bad input.
pub(crate) fn results_study(dir: &Path) -> Result<LoadedStudy> {
    let resolved = dir.join("study.resolved.toml");
    if !dir.is_dir() {
        return Err(Error::input(
            dir.display().to_string(),
            "",
            "not a folder (give the results folder of `railimpact run`)",
        ));
    }
    if !resolved.is_file() {
        return Err(Error::input(
            dir.display().to_string(),
            "",
            "has no study.resolved.toml: not the results folder of a `railimpact run` (or the \
             run stopped before its first job)",
        ));
    }
    load_source(dir)
}

/// The status of the results folder `dir` (module docs); `shards`: also count per shard
/// of that many; `cache`: where to look for the entries the pending jobs need.
pub fn status(dir: &Path, shards: Option<usize>, cache: &Cache) -> Result<StatusReport> {
    if shards == Some(0) {
        return Err(Error::input(
            "command line",
            "--shards",
            "must be at least 1",
        ));
    }
    let loaded = results_study(dir)?;
    let jobs = study::expand(&loaded)?;
    let rows = rows_of(dir)?;
    let n = shards.unwrap_or(1);
    let mut report = StatusReport {
        study: loaded.file.study.name.clone(),
        all: Counts::default(),
        shards: vec![Counts::default(); if shards.is_some() { n } else { 0 }],
        failed: Vec::new(),
        pending: Vec::new(),
        missing_cache: Vec::new(),
    };
    let mut pending_jobs = Vec::new();
    for job in &jobs {
        let state = match rows.get(&job.id) {
            Some(r) if r.status == JobStatus::Ok => State::Done,
            Some(r) => State::Failed(r.error.clone().unwrap_or_default()),
            None => State::Pending,
        };
        let mut counted = vec![&mut report.all];
        if let Some(s) = report.shards.get_mut(super::shard_of(job.index, n) - 1) {
            counted.push(s);
        }
        for c in counted {
            c.total += 1;
            match state {
                State::Done => c.done += 1,
                State::Failed(_) => c.failed += 1,
                State::Pending => c.pending += 1,
            }
        }
        match state {
            State::Failed(e) => report.failed.push((job.id.clone(), e)),
            State::Pending => {
                report.pending.push(job.id.clone());
                pending_jobs.push(job);
            }
            State::Done => {}
        }
    }
    report.missing_cache = missing_entries(&loaded, &pending_jobs, cache);
    Ok(report)
}

enum State {
    Done,
    Failed(String),
    Pending,
}

/// Rows of the consolidated table and of the complete parts (a part wins).
fn rows_of(dir: &Path) -> Result<HashMap<String, RunRow>> {
    let mut rows: HashMap<String, RunRow> = crate::store::parts::read_consolidated_runs(dir)?
        .into_iter()
        .map(|r| (r.job_id.clone(), r))
        .collect();
    rows.extend(crate::store::parts::scan_parts(dir)?.complete);
    Ok(rows)
}

/// The cache keys the jobs need, each once, that `cache` does not hold (module docs).
fn missing_entries(loaded: &LoadedStudy, jobs: &[&Job], cache: &Cache) -> Vec<String> {
    let Some(root) = cache.root() else {
        return Vec::new();
    };
    let origin = loaded.origin();
    // kind/hash → what needs it (the first job that does); keys that cannot be computed
    // (an input file gone) are listed with their error.
    let mut needed: BTreeMap<String, String> = BTreeMap::new();
    let mut unknown: BTreeSet<String> = BTreeSet::new();
    for job in jobs {
        let f = &job.file;
        let mut add = |key: Result<CacheKey>, what: String| match key {
            Ok(k) => {
                needed
                    .entry(format!("{}/{}", k.kind, k.hash))
                    .or_insert(what);
            }
            Err(e) => {
                unknown.insert(format!("? ({what}) ({e})"));
            }
        };
        let settings = GreenSettings::from_simulation(&f.simulation);
        add(
            crate::green::cache_inputs(&f.track, &settings, &loaded.dir).map(|inputs| {
                CacheKey::new(crate::green::CACHE_KIND, GREEN_FORMAT_VERSION, inputs)
            }),
            format!("Green's set of job {}", job.id),
        );
        if f.vehicle.wheel == WheelModel::Flexible {
            add(
                crate::wheel::section_from_study(&f.vehicle, &loaded.dir, &origin)
                    .map(|(s, m)| crate::wheel::cache_key(&s, &m)),
                format!("wheel modes of job {}", job.id),
            );
        }
        if f.crossing.kind != CrossingKind::Profile1d {
            add(
                crate::pipeline::crossing::cache_key(f, &loaded.dir, &origin),
                format!("crossing of job {}", job.id),
            );
        }
    }
    unknown
        .into_iter()
        .chain(
            needed
                .into_iter()
                .filter(|(name, _)| !entry_present(root, name))
                .map(|(name, what)| format!("{name} ({what})")),
        )
        .collect()
}

/// Whether the entry `kind/hash` is installed (both files present; `cache verify` checks
/// their contents).
fn entry_present(root: &Path, name: &str) -> bool {
    let dir: PathBuf = root.join(name);
    dir.join("key.json").is_file() && dir.join("data.bin").is_file()
}
