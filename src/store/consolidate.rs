//! Consolidation: merges the per-job parts (and the rows of earlier consolidated tables
//! that have no part) into `runs.parquet` and the data tables `force.parquet`,
//! `spectra.parquet`, `passby.parquet` and `passby_history.parquet` (one row group per job
//! that has rows).
//!
//! - **Order.** Jobs follow the given study order; jobs not in it come after, sorted by
//!   id. Extra columns: the study's, in its order, then any others found, sorted by name.
//!   The output depends only on the rows, the order and the extra columns, never on the
//!   order in which parts were written, and the writer sets no timestamp: the same inputs
//!   give byte-identical files (consolidating again from the tables alone gives the same
//!   bytes too).
//! - **Copied, not encoded again.** A job's rows are appended to each data table as the
//!   column chunks its part holds (compressed pages, statistics, page indexes), copied
//!   without decoding ([`super::chunks`]: parts and tables share the writer properties
//!   and the Parquet schema, one row group per job); a job without a part has its row
//!   groups copied from the previous table the same way. A part is opened and its footer,
//!   schema and chunk extents checked; one that fails is treated as unreadable (below).
//! - **Bounded memory.** The data tables are streamed in windows of
//!   [`CONSOLIDATE_WINDOW`] jobs: the window's parts are opened and checked in parallel
//!   while the previous window is appended by the four tables' writers at once; at most
//!   two windows' parts are open, and no rows are held. Each writer gets the same chunks
//!   in the same order as one job after the other would give it: the same bytes.
//!   Only the runs rows (a few hundred bytes per job) and one row-group index per job are
//!   kept for the whole study.
//! - **Crash safety.** All tables are written to temporary names, fsynced, and
//!   renamed force, spectra, passby, passby_history, then runs; the parts are deleted only after that. Each new
//!   table holds every job of the old one, and parts win over tables, so a crash at any
//!   point leaves a folder from which the next consolidation gives the same result.
//! - **Parts are deleted** (from several threads: [`REMOVERS`]) after a successful
//!   consolidation (the consolidated tables are
//!   the source of truth; [`super::completed_jobs`] reads both), so the folder stays tidy.
//!   A part whose files cannot be read is kept and reported, and the job's previous
//!   consolidated rows (if any) are used; an incomplete part abandoned for more than
//!   [`super::atomic::STALE_TEMP_AGE`] is deleted, and so are the files of a part without
//!   its force file (left when a part was consumed while another writer of the same job
//!   replaced it: [`super::parts::PartScan::is_debris`]).
//! - **Summary.** With the tables in place, `summary.parquet` is written from the merged
//!   runs rows ([`super::summary`]).
//! - **Concurrency.** An exclusive lock on `<dir>/parts/.lock` ([`lock_results`], an
//!   `O_EXCL` lock file with owner and heartbeat, safe on NFS: [`crate::io::lock`])
//!   serialises consolidations of one folder (and the drawing of its figures); parts may
//!   be written meanwhile (those not yet listed are kept; a part replaced after it was
//!   read is kept too, for its writer's own consolidation: each file is moved aside and
//!   deleted only if it is the one read, so a newer file renamed in at that moment stays).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fs;
use std::path::Path;

use arrow_schema::SchemaRef;
use rayon::prelude::*;

use super::chunks::{parquet_schema, CopyWriter, Encoded};
use super::encode::runs_batch;
use super::parquet_io::{row_group_jobs_of, StreamWriter};
use super::parts::{
    part_path, read_consolidated_runs, remove_part, scan_parts, DATA_TABLES, FORCE_FILE, PARTS_DIR,
    RUNS_FILE, SPECTRA_FILE,
};
use super::passby::{passby_history_schema, passby_schema, PASSBY_FILE, PASSBY_HISTORY_FILE};
use super::rows::{JobStatus, RunRow};
use super::schema::{force_schema, runs_schema, spectra_schema, ExtraColumn, ValueType};
use crate::io::atomic::{remove_stale_temps, sync_dir};
use crate::io::lock::FileLock;
use crate::{Error, Result};
use parquet::schema::types::SchemaDescriptor;

/// The consolidated files of [`DATA_TABLES`], in that order.
const DATA_FILES: [&str; 4] = [FORCE_FILE, SPECTRA_FILE, PASSBY_FILE, PASSBY_HISTORY_FILE];

/// The schemas of [`DATA_TABLES`], in that order.
fn data_schemas() -> [SchemaRef; 4] {
    [
        force_schema(),
        spectra_schema(),
        passby_schema(),
        passby_history_schema(),
    ]
}

/// The lock file of a results folder, inside its parts folder.
const LOCK_FILE: &str = ".lock";

/// Rows of `runs.parquet` per batch written (row groups still follow the writer's limit).
const RUNS_CHUNK: usize = 4096;

/// What a consolidation did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ConsolidateReport {
    /// Rows of the new `runs.parquet`.
    pub jobs: usize,
    pub ok: usize,
    pub failed: usize,
    /// Jobs taken from parts / from the previous consolidated tables.
    pub from_parts: usize,
    pub from_existing: usize,
    /// Jobs not in the given study order (placed after the others, sorted by id).
    pub unordered_jobs: usize,
    pub force_rows: u64,
    pub spectra_rows: u64,
    /// Rows of `passby.parquet` and `passby_history.parquet`.
    pub passby_rows: u64,
    pub passby_history_rows: u64,
    /// Parts that were missing a file or unreadable (kept unless abandoned), sorted.
    pub incomplete_parts: Vec<String>,
    /// Parts deleted after the tables were written (consumed or abandoned).
    pub parts_removed: usize,
    /// Stale temporary files removed.
    pub temps_removed: usize,
}

/// Where a job's rows come from.
enum Source {
    Part,
    Existing,
}

/// A previous data table, opened once: its footer, each job's row groups, and whether
/// its Parquet schema is the table's (checked when a job needs its rows).
struct OldTable {
    file: Encoded,
    index: HashMap<String, Vec<usize>>,
    schema: std::result::Result<(), String>,
}

impl OldTable {
    /// The table at `path` (None: there is none), to be checked against `schema`.
    fn open(path: &Path, schema: &SchemaDescriptor) -> Result<Option<Self>> {
        if !path.exists() {
            return Ok(None);
        }
        let file = Encoded::open(path)?;
        let mut index: HashMap<String, Vec<usize>> = HashMap::new();
        for (i, job) in row_group_jobs_of(file.metadata(), path)?
            .into_iter()
            .enumerate()
        {
            index.entry(job).or_default().push(i);
        }
        let schema = file.check_schema(schema).map_err(|e| e.to_string());
        Ok(Some(Self {
            file,
            index,
            schema,
        }))
    }
}

/// A job's row groups in one data table, in the file they are encoded in.
enum Chunks<'a> {
    /// Every row group of the job's part file.
    Part(Encoded),
    /// Row groups of the previous table.
    Old(&'a Encoded, Vec<usize>),
}

impl Chunks<'_> {
    fn copy_to(&self, w: &mut CopyWriter) -> Result<u64> {
        match self {
            Chunks::Part(e) => w.copy(e, &e.all_row_groups()),
            Chunks::Old(e, groups) => w.copy(e, groups),
        }
    }
}

/// A job's row groups of each data table (None: it has no rows there), from its part or
/// from the previous tables. A part is opened and checked (footer, schema, chunks within
/// the file) but not decoded: its chunks are copied as they are ([`super::chunks`]).
fn load_job<'a>(
    dir: &Path,
    id: &str,
    source: &Source,
    old: &'a [Option<OldTable>; 4],
    schemas: &[SchemaDescriptor; 4],
) -> Result<JobData<'a>> {
    let mut out: JobData<'a> = Default::default();
    for (k, table) in DATA_TABLES.iter().enumerate() {
        out[k] = match source {
            Source::Part => {
                let e = Encoded::open(&part_path(dir, id, table))?;
                e.check_schema(&schemas[k])?;
                Some(Chunks::Part(e))
            }
            Source::Existing => match old[k].as_ref() {
                Some(t) => match t.index.get(id) {
                    Some(groups) => {
                        t.schema.clone().map_err(Error::Store)?;
                        Some(Chunks::Old(&t.file, groups.clone()))
                    }
                    None => None,
                },
                None => None,
            },
        };
    }
    Ok(out)
}

/// Jobs read ahead together by consolidation (their parts open at once).
const CONSOLIDATE_WINDOW: usize = 16;

/// One job's row groups of [`DATA_TABLES`], in that order.
type JobData<'a> = [Option<Chunks<'a>>; 4];

/// A job's data read from its part (if it has one) and from the earlier tables (if the
/// part is missing or unreadable and the tables have the job).
type JobLoads<'a> = (Option<Result<JobData<'a>>>, Option<Result<JobData<'a>>>);

/// Appends a window's jobs to the four data tables, each job's row groups copied, the
/// writers at once; the rows each table received.
fn write_window(writers: &mut [CopyWriter], taken: &[(RunRow, JobData)]) -> Vec<Result<u64>> {
    writers
        .par_iter_mut()
        .enumerate()
        .map(|(k, w)| {
            let mut n = 0u64;
            for (_, data) in taken {
                if let Some(chunks) = &data[k] {
                    n += chunks.copy_to(w)?;
                }
            }
            Ok(n)
        })
        .collect()
}

/// Threads that delete parts. An unlink of a file whose blocks were fsynced can wait on
/// the disk for milliseconds (a few ms each on a file system mounted with `discard`:
/// 2.6 s for the 720 files of 144 parts one by one, 0.1 s from 8 threads), so the
/// deletions are issued concurrently; they wait, they do not compute.
const REMOVERS: usize = 8;

/// Deletes the parts `ids` ([`remove_part`], each part's runs file first) from up to
/// [`REMOVERS`] threads; returns how many were removed whole.
fn remove_parts(scan: &super::parts::PartScan, ids: &[&str]) -> usize {
    if ids.is_empty() {
        return 0;
    }
    let chunk = ids.len().div_ceil(REMOVERS);
    std::thread::scope(|s| {
        let handles: Vec<_> = ids
            .chunks(chunk)
            .map(|c| s.spawn(move || c.iter().filter(|id| remove_part(scan, id)).count()))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .sum()
    })
}

/// The extra columns of the output: `declared` first, then the others found in `rows`,
/// sorted by name, each typed by its values (integers and floats together are float64).
fn extra_columns(declared: &[ExtraColumn], rows: &[RunRow]) -> Result<Vec<ExtraColumn>> {
    let known: HashSet<&str> = declared.iter().map(|(n, _)| n.as_str()).collect();
    let mut found: BTreeMap<String, ValueType> = BTreeMap::new();
    for (name, value) in rows.iter().flat_map(|r| &r.extra) {
        if known.contains(name.as_str()) {
            continue;
        }
        let t = value.value_type();
        let merged = match found.get(name) {
            None => t,
            Some(&prev) if prev == t => t,
            Some(ValueType::Int64 | ValueType::Float64)
                if matches!(t, ValueType::Int64 | ValueType::Float64) =>
            {
                ValueType::Float64
            }
            Some(prev) => {
                return Err(Error::Store(format!(
                    "extra column {name} has values of types {} and {}",
                    prev.as_str(),
                    t.as_str()
                )))
            }
        };
        found.insert(name.clone(), merged);
    }
    Ok(declared.iter().cloned().chain(found).collect())
}

/// Merges parts and previous tables of the results folder `dir` into the three
/// consolidated tables; see the module docs. `job_order`: job ids in study order;
/// `study_extra`: the study's swept extra columns (name, type), in study-file order.
pub fn consolidate(
    dir: &Path,
    job_order: &[String],
    study_extra: &[ExtraColumn],
) -> Result<ConsolidateReport> {
    let _lock = lock_results(dir)?;
    consolidate_locked(dir, job_order, study_extra)
}

/// The results folder's lock (`<dir>/parts/.lock`, folder created if needed): held by
/// every consolidation and by the drawing of the figures and the report, so several
/// writers of one folder take turns and the last one sees every job.
pub fn lock_results(dir: &Path) -> Result<FileLock> {
    let parts_dir = dir.join(PARTS_DIR);
    fs::create_dir_all(&parts_dir).map_err(|e| Error::io(&parts_dir, e))?;
    FileLock::exclusive(&parts_dir.join(LOCK_FILE))
}

/// True when [`consolidate()`] would change the tables: some part is there (complete or
/// not), a table is missing, or the rows of `runs.parquet` are not in study order. A
/// finished study that is run again skips consolidation, so it writes nothing (and
/// succeeds on a full disk).
pub fn consolidation_needed(dir: &Path, job_order: &[String]) -> Result<bool> {
    if std::iter::once(&RUNS_FILE)
        .chain(DATA_FILES.iter())
        .any(|f| !dir.join(f).is_file())
    {
        return Ok(true);
    }
    let parts_dir = dir.join(PARTS_DIR);
    match fs::read_dir(&parts_dir) {
        Ok(entries) => {
            for e in entries {
                let name = e.map_err(|e| Error::io(&parts_dir, e))?.file_name();
                if name.to_string_lossy().ends_with(".parquet") {
                    return Ok(true); // a part, or a temporary file of one
                }
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(Error::io(&parts_dir, e)),
    }
    let position = study_positions(job_order);
    let key = |r: &RunRow| {
        (
            position
                .get(r.job_id.as_str())
                .copied()
                .unwrap_or(usize::MAX),
            r.job_id.clone(),
        )
    };
    let rows = read_consolidated_runs(dir)?;
    Ok(rows.windows(2).any(|w| key(&w[0]) >= key(&w[1])))
}

/// Each job id's first position in the study order.
fn study_positions(job_order: &[String]) -> HashMap<&str, usize> {
    job_order
        .iter()
        .enumerate()
        .rev()
        .map(|(i, id)| (id.as_str(), i))
        .collect()
}

/// [`consolidate()`] with the folder's lock already held ([`lock_results`]).
pub fn consolidate_locked(
    dir: &Path,
    job_order: &[String],
    study_extra: &[ExtraColumn],
) -> Result<ConsolidateReport> {
    let parts_dir = dir.join(PARTS_DIR);
    let mut report = ConsolidateReport {
        temps_removed: remove_stale_temps(dir)?,
        ..Default::default()
    };
    let scan = scan_parts(dir)?;
    report.temps_removed += scan.temps_removed;

    let mut existing: HashMap<String, RunRow> = read_consolidated_runs(dir)?
        .into_iter()
        .map(|r| (r.job_id.clone(), r))
        .collect();
    let paths = DATA_FILES.map(|f| dir.join(f));
    let schemas = data_schemas();
    let [a, b, c, d] = schemas.each_ref().map(parquet_schema);
    let descriptors = [a?, b?, c?, d?];
    let [a, b, c, d] = [0, 1, 2, 3].map(|k| OldTable::open(&paths[k], &descriptors[k]));
    let old: [Option<OldTable>; 4] = [a?, b?, c?, d?];

    // Final order: study order first (deduplicated), then the rest sorted by id.
    let position = study_positions(job_order);
    let mut ids: Vec<&String> = scan
        .complete
        .keys()
        .chain(existing.keys().filter(|k| !scan.complete.contains_key(*k)))
        .collect();
    ids.sort_by(|a, b| {
        let key = |id: &str| position.get(id).copied().unwrap_or(usize::MAX);
        key(a).cmp(&key(b)).then_with(|| a.cmp(b))
    });
    let ids: Vec<String> = ids.into_iter().cloned().collect();
    report.unordered_jobs = ids
        .iter()
        .filter(|id| !position.contains_key(id.as_str()))
        .count();

    let mut writers = paths
        .iter()
        .zip(&schemas)
        .map(|(p, s)| CopyWriter::create(p, s.clone()))
        .collect::<Result<Vec<_>>>()?;
    let mut rows: Vec<RunRow> = Vec::with_capacity(ids.len());
    let mut consumed: Vec<&str> = Vec::new();
    let mut incomplete: Vec<String> = scan.incomplete.clone();
    // Jobs in windows: the window's parts (or earlier rows) are opened in parallel, then each
    // table's writer takes the window's jobs in order, the four writers at once, while the
    // next window is read. The files are the same bytes as one job after the other (each
    // writer copies the same chunks in the same order); the decisions below stay in job
    // order.
    let windows: Vec<&[String]> = ids.chunks(CONSOLIDATE_WINDOW).collect();
    let read_window = |window: &[String], existing: &HashMap<String, RunRow>| -> Vec<JobLoads> {
        window
            .par_iter()
            .map(|id| {
                let part = scan
                    .complete
                    .get(id)
                    .map(|_| load_job(dir, id, &Source::Part, &old, &descriptors));
                let need_existing = !matches!(part, Some(Ok(_))) && existing.contains_key(id);
                let earlier =
                    need_existing.then(|| load_job(dir, id, &Source::Existing, &old, &descriptors));
                (part, earlier)
            })
            .collect()
    };
    let mut next = windows.first().map(|w| read_window(w, &existing));
    for (i, window) in windows.iter().enumerate() {
        let loads = next.take().expect("each window is read before its turn");
        let mut taken: Vec<(RunRow, JobData)> = Vec::with_capacity(window.len());
        for (id, (part, earlier)) in window.iter().zip(loads) {
            match (scan.complete.get(id), part) {
                (Some(row), Some(Ok(data))) => {
                    consumed.push(id);
                    report.from_parts += 1;
                    taken.push((row.clone(), data));
                }
                (_, part) => {
                    if part.is_some() {
                        incomplete.push(id.clone()); // complete-looking part with unreadable data
                    }
                    let Some(row) = existing.remove(id) else {
                        continue;
                    };
                    report.from_existing += 1;
                    let data = earlier.expect("read above for every earlier row")?;
                    taken.push((row, data));
                }
            }
        }
        // The next window's ids are not in this one, so reading them now sees `existing`
        // as the sequential order would.
        let following = windows.get(i + 1);
        let (written, read) = rayon::join(
            || write_window(&mut writers, &taken),
            || following.map(|w| read_window(w, &existing)),
        );
        next = read;
        let counters = [
            &mut report.force_rows,
            &mut report.spectra_rows,
            &mut report.passby_rows,
            &mut report.passby_history_rows,
        ];
        for (counter, n) in counters.into_iter().zip(written) {
            *counter += n?;
        }
        for (row, _) in taken {
            crate::fault::point("consolidate.tables").map_err(|e| Error::io(&paths[0], e))?;
            match row.status {
                JobStatus::Ok => report.ok += 1,
                JobStatus::Failed => report.failed += 1,
            }
            rows.push(row);
        }
    }

    let extra = extra_columns(study_extra, &rows)?;
    let mut runs_w = StreamWriter::create(&dir.join(RUNS_FILE), runs_schema(&extra))?;
    for chunk in rows.chunks(RUNS_CHUNK) {
        runs_w.write(&runs_batch(chunk, &extra)?)?;
    }
    // Footers written and fsynced together (four waits on the disk at once); the renames
    // below stay in order, runs.parquet last.
    let (data, runs) = rayon::join(
        || {
            writers
                .into_par_iter()
                .map(CopyWriter::finish)
                .collect::<Vec<_>>()
        },
        || runs_w.finish(),
    );
    let mut pending = data.into_iter().collect::<Result<Vec<_>>>()?;
    pending.push(runs?);
    for (k, p) in pending.into_iter().enumerate() {
        if k == 1 {
            crate::fault::point("consolidate.commit").map_err(|e| Error::io(dir, e))?;
        }
        p.commit()?;
    }
    super::summary::write_summary(dir, &rows)?;
    sync_dir(dir);
    report.jobs = rows.len();
    crate::fault::point("consolidate.cleanup").map_err(|e| Error::io(&parts_dir, e))?;

    incomplete.sort();
    incomplete.dedup();
    let remove: Vec<&str> = consumed
        .into_iter()
        .chain(
            incomplete
                .iter()
                .filter(|id| scan.is_abandoned(id) || scan.is_debris(id))
                .map(String::as_str),
        )
        .collect();
    report.parts_removed = remove_parts(&scan, &remove);
    sync_dir(&parts_dir);
    incomplete.retain(|id| !scan.is_debris(id));
    report.incomplete_parts = incomplete;
    Ok(report)
}
