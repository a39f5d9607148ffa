//! The tables of a results folder as the figures need them: `runs.parquet` (required,
//! read whole: a few hundred bytes per job), `force.parquet` (indexed by job, each job's
//! row groups read only when a figure draws it), `spectra.parquet` (read whole: a few
//! hundred rows per job, [`SpectraTable`]), `study.resolved.toml` (parsed) and
//! `manifest.json`. Anything but the runs table may be
//! absent or unreadable: [`Results::notes`] then says why, and the figures that need it
//! are reported missing.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::store::decode::{force_from_batch, spectra_from_batch};
use arrow_array::RecordBatch;
use arrow_schema::SchemaRef;

use crate::store::parquet_io::{metadata, open_meta, read_with, row_group_jobs_of, FileMeta};
use crate::store::parts::read_consolidated_runs;
use crate::store::{
    force_schema, spectra_schema, ForceRows, JobStatus, RunRow, SpectrumRow, FORCE_FILE, PARTS_DIR,
};
use crate::store::{RUNS_FILE, SPECTRA_FILE};
use crate::{Error, Result};

/// A one-job-per-row-group table opened once: its footer and the row groups of each job.
pub struct JobIndex {
    path: PathBuf,
    meta: FileMeta,
    groups: HashMap<String, Vec<usize>>,
    /// Job ids in row-group order (each once).
    order: Vec<String>,
}

impl JobIndex {
    /// Opens `path`, reads its footer and indexes its row groups by job.
    pub fn open(path: &Path) -> Result<Self> {
        let meta = open_meta(path)?;
        let mut groups: HashMap<String, Vec<usize>> = HashMap::new();
        let mut order = Vec::new();
        for (i, id) in row_group_jobs_of(meta.metadata(), path)?
            .into_iter()
            .enumerate()
        {
            if !groups.contains_key(&id) {
                order.push(id.clone());
            }
            groups.entry(id).or_default().push(i);
        }
        Ok(JobIndex {
            path: path.to_path_buf(),
            meta,
            groups,
            order,
        })
    }

    /// True when the table holds rows of `job_id`.
    pub fn has(&self, job_id: &str) -> bool {
        self.groups.contains_key(job_id)
    }

    /// The batches of `job_id` (None when the table has no rows of it), conformed to
    /// `schema`; the footer is not read again.
    pub fn batches(&self, job_id: &str, schema: &SchemaRef) -> Option<Result<Vec<RecordBatch>>> {
        let groups = self.groups.get(job_id)?;
        Some(read_with(
            &self.path,
            &self.meta,
            Some(groups.clone()),
            schema,
        ))
    }
}

/// `force.parquet` with the row groups of each job.
pub struct ForceTable(JobIndex);

impl ForceTable {
    /// Opens `path` and indexes its row groups by job.
    pub fn open(path: &Path) -> Result<Self> {
        JobIndex::open(path).map(ForceTable)
    }

    /// True when the table holds rows of `job_id`.
    pub fn has(&self, job_id: &str) -> bool {
        self.0.has(job_id)
    }

    /// The time history of `job_id` (empty when the table has none).
    pub fn job(&self, job_id: &str) -> Result<ForceRows> {
        let Some(batches) = self.0.batches(job_id, &force_schema()) else {
            return Ok(ForceRows::default());
        };
        let mut out = ForceRows::default();
        for b in batches? {
            let r = force_from_batch(&b)?;
            out.t_s.extend(r.t_s);
            out.x_m.extend(r.x_m);
            out.force_n.extend(r.force_n);
            out.force_wing_n.extend(r.force_wing_n);
            out.force_nose_n.extend(r.force_nose_n);
            out.wheel_z_m.extend(r.wheel_z_m);
            out.rail_z_m.extend(r.rail_z_m);
        }
        Ok(out)
    }
}

/// `spectra.parquet`: the rows of each job (one row group per job, as the store writes it).
#[derive(Debug, Default)]
pub struct SpectraTable {
    jobs: HashMap<String, Vec<SpectrumRow>>,
}

impl SpectraTable {
    /// Reads the whole table at `path` (its footer once).
    pub fn open(path: &Path) -> Result<Self> {
        let index = JobIndex::open(path)?;
        let mut jobs: HashMap<String, Vec<SpectrumRow>> = HashMap::new();
        for id in &index.order {
            let rows = jobs.entry(id.clone()).or_default();
            for b in index
                .batches(id, &spectra_schema())
                .unwrap_or(Ok(Vec::new()))?
            {
                rows.extend(spectra_from_batch(&b)?);
            }
        }
        Ok(SpectraTable { jobs })
    }
    /// The (band centre Hz, level dB) pairs of `quantity` for `job_id`, by band; empty when
    /// the job has none. Non-finite levels are kept (the figures skip them).
    pub fn levels(&self, job_id: &str, quantity: &str) -> Vec<(f64, f64)> {
        let mut out: Vec<(f64, f64)> = self
            .jobs
            .get(job_id)
            .map(|rows| {
                rows.iter()
                    .filter(|r| r.quantity == quantity)
                    .map(|r| (r.band_hz, r.level_db))
                    .collect()
            })
            .unwrap_or_default();
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }

    /// True when some job has rows of `quantity`.
    pub fn has_quantity(&self, quantity: &str) -> bool {
        self.jobs
            .values()
            .any(|rows| rows.iter().any(|r| r.quantity == quantity))
    }

    /// Total number of rows.
    pub fn rows(&self) -> usize {
        self.jobs.values().map(Vec::len).sum()
    }
}

/// Everything the figures and the report read from a results folder.
pub struct Results {
    pub dir: PathBuf,
    /// All rows of `runs.parquet`, in table order.
    pub runs: Vec<RunRow>,
    /// `force.parquet`, or why it cannot be used.
    pub force: std::result::Result<ForceTable, String>,
    /// Rows of `spectra.parquet`, or why it cannot be used.
    pub spectra_rows: std::result::Result<u64, String>,
    /// `spectra.parquet` read, or why it cannot be used.
    pub spectra: std::result::Result<SpectraTable, String>,
    /// `study.resolved.toml` parsed (None when absent or unreadable: see `notes`).
    pub study: Option<toml::Table>,
    /// Its text as written.
    pub study_text: Option<String>,
    /// `manifest.json` parsed.
    pub manifest: Option<serde_json::Value>,
    /// What is absent or unreadable besides the tables (for the report).
    pub notes: Vec<String>,
}

impl Results {
    /// The ok jobs.
    pub fn ok_runs(&self) -> impl Iterator<Item = &RunRow> {
        self.runs.iter().filter(|r| r.status == JobStatus::Ok)
    }

    /// The study name: `[study] name` of the resolved study, else the runs' `study`
    /// column, else the folder name.
    pub fn study_name(&self) -> String {
        self.study_str("name")
            .or_else(|| self.runs.first().map(|r| r.study.clone()))
            .unwrap_or_else(|| {
                self.dir
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default()
            })
    }

    /// A string field of the `[study]` table.
    pub fn study_str(&self, key: &str) -> Option<String> {
        let t = self.study.as_ref()?.get("study")?.as_table()?;
        t.get(key)?.as_str().map(str::to_string)
    }
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Reads the results folder `dir`. Errors (input errors naming the path) only when `dir`
/// is not a folder or has no readable `runs.parquet`.
pub fn load(dir: &Path) -> Result<Results> {
    let shown = dir.display().to_string();
    if !dir.is_dir() {
        return Err(Error::input(shown, "", "no such results folder"));
    }
    let runs_path = dir.join(RUNS_FILE);
    if !runs_path.is_file() {
        let parts = dir.join(PARTS_DIR);
        let hint = if parts.is_dir() {
            " (the run has not consolidated its parts yet: run the study again to finish it)"
        } else {
            ""
        };
        return Err(Error::input(
            runs_path.display().to_string(),
            "",
            format!("no runs table: not a finished results folder{hint}"),
        ));
    }
    let runs = read_consolidated_runs(dir).map_err(|e| {
        Error::input(
            runs_path.display().to_string(),
            "",
            format!("unreadable: {e}"),
        )
    })?;
    let mut notes = Vec::new();
    let force_path = dir.join(FORCE_FILE);
    let force = if !force_path.is_file() {
        Err(format!("{FORCE_FILE} is missing"))
    } else {
        ForceTable::open(&force_path).map_err(|e| format!("{FORCE_FILE} is unreadable: {e}"))
    };
    let spectra_path = dir.join(SPECTRA_FILE);
    let spectra_rows = if !spectra_path.is_file() {
        Err(format!("{SPECTRA_FILE} is missing"))
    } else {
        metadata(&spectra_path)
            .map(|m| m.file_metadata().num_rows().max(0) as u64)
            .map_err(|e| format!("{SPECTRA_FILE} is unreadable: {e}"))
    };
    let spectra = match &spectra_rows {
        Err(why) => Err(why.clone()),
        Ok(0) => Ok(SpectraTable::default()),
        Ok(_) => SpectraTable::open(&spectra_path)
            .map_err(|e| format!("{SPECTRA_FILE} is unreadable: {e}")),
    };
    let study_path = dir.join("study.resolved.toml");
    let study_text = std::fs::read_to_string(&study_path).ok();
    let study = match &study_text {
        Some(text) => match text.parse::<toml::Table>() {
            Ok(t) => Some(t),
            Err(e) => {
                notes.push(format!("{} is not valid TOML: {e}", file_name(&study_path)));
                None
            }
        },
        None => {
            notes.push(format!("{} is missing", file_name(&study_path)));
            None
        }
    };
    let manifest_path = dir.join("manifest.json");
    let manifest = match std::fs::read_to_string(&manifest_path) {
        Ok(text) => match serde_json::from_str(&text) {
            Ok(v) => Some(v),
            Err(e) => {
                notes.push(format!("manifest.json is not valid JSON: {e}"));
                None
            }
        },
        Err(_) => {
            notes.push("manifest.json is missing".to_string());
            None
        }
    };
    Ok(Results {
        dir: dir.to_path_buf(),
        runs,
        force,
        spectra_rows,
        spectra,
        study,
        study_text,
        manifest,
        notes,
    })
}
