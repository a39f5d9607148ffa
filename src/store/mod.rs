//! Result tables: Arrow schemas and crash-safe Parquet writers for a results folder.
//!
//! A results folder `results/<study>/` holds (names and columns are the contracts of
//! docs/architecture.md, "Result tables"; `schemas/results.md` documents them with units):
//!
//! - `runs.parquet` (one row per job), `force.parquet` (time histories, one row group per
//!   job), `spectra.parquet` (one-third octave spectra, one row group per job),
//!   `passby.parquet` and `passby_history.parquet` (the train's pass-by: [`passby`]);
//! - `summary.parquet` ([`summary`]): count, mean and percentiles of the results per
//!   combination of the non-sampled parameters, rewritten with the tables;
//! - `manifest.json` ([`write_manifest`]) and `study.resolved.toml` ([`write_text_atomic`]);
//! - while a study runs, `parts/`: each completed job as five small Parquet files
//!   ([`write_job_part`]), the journal that makes an interrupted run resumable
//!   ([`completed_jobs`]); [`consolidate()`] merges them into the three tables and deletes them.
//!
//! Every file is written to a temporary name, fsynced and renamed ([`atomic`]): a reader
//! never sees half a file and a SIGKILL at any moment loses no completed (written) job.
//! Memory stays bounded by one job: parts are written per job and consolidation streams
//! the force and spectra rows job by job. [`write_table`] / [`write_csv`] ([`export`])
//! write the subcommands' small tables.
//!
//! Use by a run: [`completed_jobs`]`(dir)` at the start (skip those; a failed job is
//! reported as failed, retrying it is the caller's choice); [`write_job_part`] for each
//! finished job, from any worker thread; at the end
//! [`consolidate()`]`(dir, &job_ids_in_study_order, &extra_columns)`, then [`write_manifest`].
//! Rows are [`RunRow`], [`ForceRows`] and [`SpectrumRow`]; a failed job is a `RunRow` with
//! status failed, the error text, null physics values, and empty force rows and spectra.

pub mod chunks;
pub mod consolidate;
pub mod decode;
pub mod encode;
pub mod export;
pub mod manifest;
pub mod parquet_io;
pub mod parts;
pub mod passby;
pub mod rows;
pub mod schema;
pub mod summary;

pub use crate::io::atomic::write_text_atomic;
pub use crate::io::lock::FileLock;
pub use consolidate::{
    consolidate, consolidate_locked, consolidation_needed, lock_results, ConsolidateReport,
};
pub use export::{write_csv, write_table, Column};
pub use manifest::{rfc3339_utc, write_manifest, CacheCounts, JobCounts, Manifest};
pub use parts::{
    completed_jobs, encode_job_part, scan_parts, write_job_part, write_job_part_with, EncodedPart,
    PartScan, FORCE_FILE, PARTS_DIR, RUNS_FILE, SPECTRA_FILE,
};
pub use passby::{PassByHistory, PassByRow, PassByRows, PASSBY_FILE, PASSBY_HISTORY_FILE};
pub use rows::{ExtraValue, ForceRows, JobStatus, RunRow, SpectrumRow};
pub use schema::{
    force_schema, results_schema_json, runs_schema, spectra_schema, ColumnSpec, ExtraColumn,
    ValueType,
};
pub use summary::SUMMARY_FILE;
