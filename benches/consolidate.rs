//! Consolidation (src/store/consolidate.rs): the parts of a finished run merged into the
//! tables — the parts listed and checked, every job's row groups copied into the four data
//! tables, runs and summary written, the tables fsynced and renamed, the parts deleted.
//!
//! The parts are those of a run of `studies/paper_1d.toml` (72 jobs) made first into a
//! temporary folder and cache (not timed), or of the results folder
//! `RAILIMPACT_BENCH_RESULTS` (e.g. a run of `studies/paper.toml`, 144 jobs): each job's
//! row groups of the consolidated tables copied back into a part of its own, as the run
//! wrote it. Each iteration consolidates a fresh copy of those parts (the copy is not
//! timed), on pools of 1 and 2 threads; "again" consolidates a folder from its tables alone
//! (no parts: every job's row groups copied from the previous tables).
//!
//! `cargo bench --bench consolidate`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use railimpact::cache::Cache;
use railimpact::engine::{run_study, RunOptions};
use railimpact::store::chunks::{CopyWriter, Encoded};
use railimpact::store::encode::runs_batch;
use railimpact::store::parquet_io::{row_group_jobs, write_file};
use railimpact::store::parts::{part_path, read_consolidated_runs};
use railimpact::store::passby::{passby_history_schema, passby_schema};
use railimpact::store::{consolidate, force_schema, runs_schema, spectra_schema, PARTS_DIR};
use railimpact::study::load_study;
use std::collections::HashMap;
use std::fs;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

const DATA: [(&str, &str); 4] = [
    ("force", "force.parquet"),
    ("spectra", "spectra.parquet"),
    ("passby", "passby.parquet"),
    ("passby_history", "passby_history.parquet"),
];

/// A consolidated results folder (and the temporary folder holding it, if any).
fn results() -> (PathBuf, Option<tempfile::TempDir>) {
    if let Some(dir) = std::env::var_os("RAILIMPACT_BENCH_RESULTS") {
        return (PathBuf::from(dir), None);
    }
    let tmp = tempfile::tempdir().unwrap();
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_1d.toml");
    let loaded = load_study(&study).unwrap();
    let out = tmp.path().join("results");
    let opts = RunOptions {
        out_dir: out.clone(),
        cache: Arc::new(Cache::open(tmp.path().join("cache")).unwrap()),
        threads: 2,
        shard: None,
        quiet: true,
    };
    assert!(run_study(&loaded, &opts).unwrap().all_ok());
    (out, Some(tmp))
}

/// Writes the parts of every job of the consolidated folder `from` into `to`; returns
/// the job ids in table order.
fn make_parts(from: &Path, to: &Path) -> Vec<String> {
    fs::create_dir_all(to.join(PARTS_DIR)).unwrap();
    let schemas = [
        force_schema(),
        spectra_schema(),
        passby_schema(),
        passby_history_schema(),
    ];
    let runs = read_consolidated_runs(from).unwrap();
    for ((table, file), schema) in DATA.iter().zip(&schemas) {
        let path = from.join(file);
        let src = Encoded::open(&path).unwrap();
        let mut groups: HashMap<String, Vec<usize>> = HashMap::new();
        for (g, id) in row_group_jobs(&path).unwrap().into_iter().enumerate() {
            groups.entry(id).or_default().push(g);
        }
        for row in &runs {
            let mut w =
                CopyWriter::create(&part_path(to, &row.job_id, table), schema.clone()).unwrap();
            if let Some(g) = groups.get(&row.job_id) {
                w.copy(&src, g).unwrap();
            }
            w.finish().unwrap().commit().unwrap();
        }
    }
    for row in &runs {
        let extra = row.extra_columns();
        let batch = runs_batch(std::slice::from_ref(row), &extra).unwrap();
        write_file(
            &part_path(to, &row.job_id, "runs"),
            runs_schema(&extra),
            &[batch],
        )
        .unwrap();
    }
    runs.into_iter().map(|r| r.job_id).collect()
}

/// A fresh folder holding a copy of the files of `from` and of its parts (not the lock
/// or other hidden files).
fn copy_folder(from: &Path) -> tempfile::TempDir {
    let to = tempfile::tempdir().unwrap();
    for sub in ["", PARTS_DIR] {
        let dst = to.path().join(sub);
        fs::create_dir_all(&dst).unwrap();
        let Ok(entries) = fs::read_dir(from.join(sub)) else {
            continue;
        };
        for e in entries {
            let e = e.unwrap();
            let hidden = e.file_name().to_string_lossy().starts_with('.');
            if e.file_type().unwrap().is_file() && !hidden {
                fs::copy(e.path(), dst.join(e.file_name())).unwrap();
            }
        }
    }
    to
}

fn consolidation(c: &mut Criterion) {
    let (results, _tmp) = results();
    let parts = tempfile::tempdir().unwrap();
    let order = make_parts(&results, parts.path());
    let mut group = c.benchmark_group("consolidate");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(20));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let jobs = order.len();
        group.bench_function(format!("{jobs} parts, {threads} thread(s)"), |b| {
            b.iter_batched(
                || copy_folder(parts.path()),
                |dir| {
                    let report = pool.install(|| consolidate(dir.path(), &order, &[]).unwrap());
                    assert_eq!(report.from_parts, jobs);
                    black_box(report);
                    dir
                },
                BatchSize::PerIteration,
            )
        });
        group.bench_function(format!("{jobs} jobs again, {threads} thread(s)"), |b| {
            b.iter_batched(
                || copy_folder(&results),
                |dir| {
                    let report = pool.install(|| consolidate(dir.path(), &order, &[]).unwrap());
                    assert_eq!(report.from_existing, jobs);
                    black_box(report);
                    dir
                },
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, consolidation);
criterion_main!(benches);
