//! Per-job parts: the crash-safe journal of a running study.
//!
//! Each completed job is written at once as five small Parquet files in `<dir>/parts/`:
//! `<job_id>.force.parquet`, `<job_id>.spectra.parquet`, `<job_id>.passby.parquet`,
//! `<job_id>.passby_history.parquet` and, last, `<job_id>.runs.parquet` (one row). Each is written to a temporary name, fsynced and renamed, and the folder is
//! fsynced between the data files and the runs file. The runs file is the commit marker: a
//! job counts as complete only when all five files are there and readable, so a SIGKILL
//! at any moment loses no completed (written) job and leaves no half-written visible file (at worst
//! hidden temporary files, or data files without their runs file: an *incomplete* part,
//! which is re-run; so is a part of an older version with only the first three files).
//! Rewriting a job first removes its runs file, so an old status never pairs with new data.
//! Failed jobs have an empty force file (and usually empty spectra and pass-by files).
//!
//! [`completed_jobs`] merges the complete parts with the consolidated `runs.parquet`
//! (parts win: they are newer); see [`super::consolidate()`] for what happens to parts after.

use parquet::file::metadata::ParquetMetaDataReader;
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// A part's file as it was opened: path, inode and modification time.
pub(crate) type OpenedFile = (PathBuf, u64, SystemTime);

use super::decode::runs_from_batch;
use super::encode::{force_batch, runs_batch, spectra_batch};
use super::parquet_io::{encode_file, open, open_file, read, read_from};
use super::passby::{passby_batch, passby_history_batch, PassByRows};
use super::rows::{ForceRows, JobStatus, RunRow, SpectrumRow};
use crate::io::atomic::{remove_stale_temps, sync_dir, STALE_TEMP_AGE};
use crate::{Error, Result};

/// Folder of the parts inside a results folder.
pub const PARTS_DIR: &str = "parts";
/// File of the consolidated runs table inside a results folder.
pub const RUNS_FILE: &str = "runs.parquet";
/// File of the consolidated force table inside a results folder.
pub const FORCE_FILE: &str = "force.parquet";
/// File of the consolidated spectra table inside a results folder.
pub const SPECTRA_FILE: &str = "spectra.parquet";

/// The tables of a part, in write order (runs last: the commit marker).
const TABLES: [&str; 5] = ["force", "spectra", "passby", "passby_history", "runs"];
/// The data tables of a part (all but runs), in the order [`super::consolidate()`] merges them.
pub(crate) const DATA_TABLES: [&str; 4] = ["force", "spectra", "passby", "passby_history"];

/// `<dir>/parts/<job_id>.<table>.parquet`.
pub fn part_path(dir: &Path, job_id: &str, table: &str) -> PathBuf {
    dir.join(PARTS_DIR)
        .join(format!("{job_id}.{table}.parquet"))
}

fn check_job_id(job_id: &str) -> Result<()> {
    let ok = !job_id.is_empty()
        && job_id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        Err(Error::Store(format!(
            "job id {job_id:?} is not a file-name-safe identifier"
        )))
    }
}

/// Writes the results of one completed (ok or failed) job without a pass-by as a part
/// ([`write_job_part_with`] with no pass-by rows).
pub fn write_job_part(
    dir: &Path,
    row: &RunRow,
    force: &ForceRows,
    spectra: &[SpectrumRow],
) -> Result<()> {
    write_job_part_with(dir, row, force, spectra, &PassByRows::default())
}

/// Writes the results of one completed (ok or failed) job as a part; see the module docs.
/// Safe to call from several threads and processes at once for different jobs.
pub fn write_job_part_with(
    dir: &Path,
    row: &RunRow,
    force: &ForceRows,
    spectra: &[SpectrumRow],
    passby: &PassByRows,
) -> Result<()> {
    encode_job_part(row, force, spectra, passby)?.write(dir)
}

/// A job's part encoded in memory: the bytes of its five files, in write order. Encoding
/// is computation and writing is waiting on the disk, so a run does the first on its
/// worker threads and the second on a thread of its own ([`crate::engine`]).
pub struct EncodedPart {
    job_id: String,
    files: Vec<Vec<u8>>,
}

/// Encodes the part of a job ([`EncodedPart::write`] writes it): the same bytes
/// [`write_job_part_with`] writes.
pub fn encode_job_part(
    row: &RunRow,
    force: &ForceRows,
    spectra: &[SpectrumRow],
    passby: &PassByRows,
) -> Result<EncodedPart> {
    check_job_id(&row.job_id)?;
    let batches = [
        force_batch(&row.job_id, force)?,
        spectra_batch(&row.job_id, spectra)?,
        passby_batch(&row.job_id, &passby.events)?,
        passby_history_batch(&row.job_id, &passby.history)?,
        runs_batch(std::slice::from_ref(row), &row.extra_columns())?,
    ];
    let files = batches
        .iter()
        .map(|b| encode_file(b.schema(), std::slice::from_ref(b)))
        .collect::<Result<Vec<_>>>()?;
    Ok(EncodedPart {
        job_id: row.job_id.clone(),
        files,
    })
}

impl EncodedPart {
    pub fn job_id(&self) -> &str {
        &self.job_id
    }

    /// Writes the part into `<dir>/parts/` (module docs): the old runs file (commit marker)
    /// removed first, each file to a temporary name, fsynced and renamed, the folder
    /// fsynced before the runs file and after it.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let parts = dir.join(PARTS_DIR);
        fs::create_dir_all(&parts).map_err(|e| Error::io(&parts, e))?;
        let marker = part_path(dir, &self.job_id, "runs");
        match fs::remove_file(&marker) {
            Ok(()) => sync_dir(&parts),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(Error::io(&marker, e)),
        }
        for (table, bytes) in TABLES.iter().zip(&self.files) {
            if *table == "runs" {
                sync_dir(&parts); // data files durable before the marker appears
            }
            let path = part_path(dir, &self.job_id, table);
            crate::fault::point(&format!("part.{table}")).map_err(|e| Error::io(&path, e))?;
            write_bytes_durably(&path, bytes)?;
        }
        sync_dir(&parts);
        Ok(())
    }
}

/// Writes `bytes` to a temporary name beside `path`, fsyncs it and renames it over `path`
/// (the caller fsyncs the folder); on error the temporary file is removed. The fault point
/// of a Parquet file half written sits in the middle of the file.
fn write_bytes_durably(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    crate::io::atomic::replace_atomic(path, None, |mut file| {
        let (head, tail) = bytes.split_at(bytes.len() / 2);
        file.write_all(head).map_err(|e| Error::io(path, e))?;
        crate::fault::point("parquet.write").map_err(|e| Error::io(path, e))?;
        file.write_all(tail).map_err(|e| Error::io(path, e))?;
        Ok(file)
    })
}

/// What is in `<dir>/parts/`.
#[derive(Debug, Default)]
pub struct PartScan {
    /// Complete parts: job id → its runs row.
    pub complete: BTreeMap<String, RunRow>,
    /// Job ids with part files that are missing a table or cannot be read (sorted).
    pub incomplete: Vec<String>,
    /// Stale temporary files removed (see [`super::atomic`]).
    pub temps_removed: usize,
    /// Files of each part with their inode number and modification time, so a part is only
    /// deleted if nobody replaced it meanwhile.
    pub(crate) files: BTreeMap<String, Vec<OpenedFile>>,
}

impl PartScan {
    /// True when every file of the incomplete part `job_id` is older than
    /// [`STALE_TEMP_AGE`]: no live writer is still producing it.
    pub(crate) fn is_abandoned(&self, job_id: &str) -> bool {
        let files = self.files.get(job_id).map(Vec::as_slice).unwrap_or(&[]);
        files
            .iter()
            .all(|(_, _, mtime)| mtime.elapsed().is_ok_and(|age| age >= STALE_TEMP_AGE))
    }

    /// True when the incomplete part `job_id` has files but no force file: a writer renames
    /// the force file first and the runs file (the commit marker) last, so this is not a
    /// write in progress but what is left of a part consumed (its files deleted one by one)
    /// while a second writer of the same job replaced them (its later files, a pass-by
    /// table or the runs file, land after the deletion); the job is in the tables.
    pub(crate) fn is_debris(&self, job_id: &str) -> bool {
        let files = self.files.get(job_id).map(Vec::as_slice).unwrap_or(&[]);
        let has = |table: &str| {
            files.iter().any(|(p, _, _)| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().ends_with(&format!(".{table}.parquet")))
            })
        };
        !files.is_empty() && !has("force")
    }
}

/// Lists the parts of a results folder, removing stale temporary files, and reads every
/// runs file and every data file's footer to tell complete parts from incomplete ones.
pub fn scan_parts(dir: &Path) -> Result<PartScan> {
    let parts = dir.join(PARTS_DIR);
    let mut scan = PartScan {
        temps_removed: remove_stale_temps(&parts)?,
        ..Default::default()
    };
    let entries = match fs::read_dir(&parts) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(scan),
        Err(e) => return Err(Error::io(&parts, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(&parts, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".parquet") else {
            continue;
        };
        let Some((id, table)) = stem.rsplit_once('.') else {
            continue;
        };
        if !TABLES.contains(&table) || check_job_id(id).is_err() {
            continue; // temporary files (hidden) and anything else are not parts
        }
        let Ok(meta) = entry.metadata() else { continue };
        let mtime = meta.modified().unwrap_or(SystemTime::UNIX_EPOCH);
        scan.files
            .entry(id.to_string())
            .or_default()
            .push((entry.path(), meta.ino(), mtime));
    }
    // Each part's files opened and its runs row read in parallel (five footers per job:
    // serial, this was a quarter of a warm study's consolidation); the outcome is the same
    // whatever the order, as the maps are keyed by id and the incomplete list is in id order.
    let read: Vec<Option<RunRow>> = scan
        .files
        .par_iter_mut()
        .map(|(id, files)| {
            let row = read_complete_part(dir, id).map(|(row, read_files)| {
                *files = read_files;
                row
            });
            files.sort();
            row
        })
        .collect();
    for (id, row) in scan.files.keys().zip(read) {
        match row {
            Some(row) => {
                scan.complete.insert(id.clone(), row);
            }
            None => scan.incomplete.push(id.clone()),
        }
    }
    Ok(scan)
}

/// The runs row of part `id` if all its files are present and readable, with the
/// files exactly as read (inode and modification time of the opened files, not of a
/// listing made earlier: another writer may replace a part between the two, and the
/// files recorded are the ones [`remove_part`] may delete once consolidated).
fn read_complete_part(dir: &Path, id: &str) -> Option<(RunRow, Vec<OpenedFile>)> {
    let mut files = Vec::with_capacity(TABLES.len());
    let mut opened = |table: &str| {
        let path = part_path(dir, id, table);
        let file = fs::File::open(&path).ok()?;
        let meta = file.metadata().ok()?;
        let mtime = meta.modified().unwrap_or(SystemTime::UNIX_EPOCH);
        files.push((path.clone(), meta.ino(), mtime));
        Some((file, path))
    };
    // The data files' footers are parsed (a truncated or foreign file has none); their
    // Arrow schemas and contents are consolidation's to check (`super::chunks`).
    for table in DATA_TABLES {
        let (file, _) = opened(table)?;
        ParquetMetaDataReader::new().parse_and_finish(&file).ok()?;
    }
    let (file, path) = opened("runs")?;
    let builder = open_file(file, &path).ok()?;
    let schema = builder.schema().clone();
    let batches = read_from(builder, &path, None, &schema).ok()?;
    let mut rows: Vec<RunRow> = batches
        .iter()
        .map(runs_from_batch)
        .collect::<Result<Vec<_>>>()
        .ok()?
        .concat();
    (rows.len() == 1 && rows[0].job_id == id).then(|| (rows.remove(0), files))
}

/// Reads all rows of a consolidated `runs.parquet` (empty when the file does not exist).
pub fn read_consolidated_runs(dir: &Path) -> Result<Vec<RunRow>> {
    let path = dir.join(RUNS_FILE);
    if !path.exists() {
        return Ok(Vec::new());
    }
    let schema = open(&path)?.schema().clone();
    let batches = read(&path, None, &schema)?;
    Ok(batches
        .iter()
        .map(runs_from_batch)
        .collect::<Result<Vec<_>>>()?
        .concat())
}

/// The jobs of a results folder that are done, with their status: complete parts and rows
/// of the consolidated `runs.parquet` (a part wins over a row). Incomplete or unreadable
/// parts are left out (their jobs are not complete, unless the consolidated table has
/// them); stale temporary files (in `dir` and `dir/parts`) are removed, live ones ignored.
/// Failed jobs are reported as [`JobStatus::Failed`]: whether to retry them is the
/// caller's choice. A missing folder has no completed jobs.
pub fn completed_jobs(dir: &Path) -> Result<HashMap<String, JobStatus>> {
    remove_stale_temps(dir)?;
    let scan = scan_parts(dir)?;
    let mut done: HashMap<String, JobStatus> = read_consolidated_runs(dir)?
        .into_iter()
        .map(|r| (r.job_id, r.status))
        .collect();
    done.extend(scan.complete.into_iter().map(|(id, r)| (id, r.status)));
    Ok(done)
}

/// Deletes the files of part `id` (runs file first) if each still has the inode seen in
/// the scan ([`remove_if_same`]); returns whether all were removed.
pub(crate) fn remove_part(scan: &PartScan, id: &str) -> bool {
    let Some(files) = scan.files.get(id) else {
        return true;
    };
    let mut ordered: Vec<&OpenedFile> = files.iter().collect();
    ordered.sort_by_key(|(p, _, _)| !p.to_string_lossy().ends_with(".runs.parquet"));
    let mut all = true;
    for (path, ino, _) in ordered {
        all &= remove_if_same(path, *ino);
    }
    all
}

/// Deletes `path` if it is still the file with inode `ino`; true if deleted.
///
/// Checking the inode and then deleting by name is a race: another writer of the same job
/// may rename its newer file over `path` between the two, and the newer file would be
/// deleted (seen with two processes writing one folder: a part left without its pass-by
/// history). So the file is first moved aside under a temporary name (atomic: whatever is
/// at `path` at that instant), its inode checked there, and deleted only if it is the one
/// seen; a newer file is linked back to `path` unless a still newer one has arrived there
/// meanwhile (a hard link never replaces), in which case the moved one is stale.
fn remove_if_same(path: &Path, ino: u64) -> bool {
    remove_if_same_with(path, ino, || {})
}

/// [`remove_if_same`] with `meanwhile` run once the file is moved aside (tests: another
/// writer's rename arriving then).
fn remove_if_same_with(path: &Path, ino: u64, meanwhile: impl FnOnce()) -> bool {
    let aside = crate::io::atomic::temp_path(path);
    if fs::rename(path, &aside).is_err() {
        return false; // gone already (or not ours to move)
    }
    meanwhile();
    if fs::metadata(&aside).is_ok_and(|m| m.ino() == ino) {
        return fs::remove_file(&aside).is_ok();
    }
    match fs::hard_link(&aside, path) {
        // Back in place, or a newer file is there: the moved one goes.
        Ok(()) => drop(fs::remove_file(&aside)),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => drop(fs::remove_file(&aside)),
        // No hard links on this file system: moved back (replacing a file newer still,
        // if one came in these microseconds; the part is then re-run).
        Err(_) => drop(fs::rename(&aside, path)),
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ino(p: &Path) -> u64 {
        fs::metadata(p).unwrap().ino()
    }

    /// A writer's file renamed over `path` (as a part's files are written).
    fn replace(path: &Path, text: &str) {
        let tmp = crate::io::atomic::temp_path(path);
        fs::write(&tmp, text).unwrap();
        fs::rename(&tmp, path).unwrap();
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut n: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    }

    #[test]
    fn only_the_file_seen_is_deleted_whenever_a_newer_one_arrives() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.passby_history.parquet");
        // Still the file seen: deleted.
        replace(&p, "seen");
        assert!(remove_if_same(&p, ino(&p)));
        assert!(names(dir.path()).is_empty());
        // Replaced before the removal: the newer file stays, nothing else is left.
        replace(&p, "seen");
        let seen = ino(&p);
        replace(&p, "newer");
        assert!(!remove_if_same(&p, seen));
        assert_eq!(fs::read_to_string(&p).unwrap(), "newer");
        assert_eq!(names(dir.path()), vec!["x.passby_history.parquet"]);
        // The newer file arrives while the one seen is being removed (the race a check by
        // name then an unlink by name loses): it stays.
        let seen = ino(&p);
        assert!(remove_if_same_with(&p, seen, || replace(&p, "newest")));
        assert_eq!(fs::read_to_string(&p).unwrap(), "newest");
        assert_eq!(names(dir.path()), vec!["x.passby_history.parquet"]);
        // Replaced before, and a still newer one arrives meanwhile: the newest stays.
        let seen = ino(&p);
        replace(&p, "second");
        assert!(!remove_if_same_with(&p, seen, || replace(&p, "third")));
        assert_eq!(fs::read_to_string(&p).unwrap(), "third");
        assert_eq!(names(dir.path()), vec!["x.passby_history.parquet"]);
        // Gone already.
        fs::remove_file(&p).unwrap();
        assert!(!remove_if_same(&p, seen));
    }
}
