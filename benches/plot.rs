//! Plot benchmarks (src/plot/): the figures and report of a whole results folder
//! ([`railimpact::plot::plot_results_with`]: one read of its tables, every figure built
//! and drawn as PNG and SVG on the rayon pool, the report), on pools of 1 and 2 threads.
//!
//! The folder is `RAILIMPACT_BENCH_RESULTS` when set (e.g. a run of `studies/paper.toml`,
//! with `RAILIMPACT_CACHE` naming its cache for the computed figures), else a run of
//! `studies/paper_1d.toml` (72 jobs; 55 figures) made first into a temporary folder and
//! cache (not timed).
//!
//! `cargo bench --bench plot`.

use criterion::{criterion_group, criterion_main, Criterion};
use railimpact::cache::Cache;
use railimpact::engine::{run_study, RunOptions};
use railimpact::plot::{plot_results_with, PlotOptions};
use railimpact::study::load_study;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// The results folder and cache to plot, and the temporary folder holding them (if any).
fn folder() -> (PathBuf, PathBuf, Option<tempfile::TempDir>) {
    if let Some(dir) = std::env::var_os("RAILIMPACT_BENCH_RESULTS") {
        return (PathBuf::from(dir), Cache::default_root(), None);
    }
    let tmp = tempfile::tempdir().unwrap();
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_1d.toml");
    let loaded = load_study(&study).unwrap();
    let (out, cache) = (tmp.path().join("results"), tmp.path().join("cache"));
    let opts = RunOptions {
        out_dir: out.clone(),
        cache: Arc::new(Cache::open(&cache).unwrap()),
        threads: 2,
        shard: None,
        quiet: true,
    };
    let report = run_study(&loaded, &opts).unwrap();
    assert!(report.all_ok());
    (out, cache, Some(tmp))
}

fn plot_folder(c: &mut Criterion) {
    let (dir, cache, _tmp) = folder();
    let opts = PlotOptions {
        cache_root: Some(cache),
    };
    let mut group = c.benchmark_group("plot");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(30));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        group.bench_function(format!("results folder, {threads} thread(s)"), |b| {
            b.iter(|| {
                let report = pool.install(|| plot_results_with(black_box(&dir), &opts).unwrap());
                assert!(!report.figures.is_empty());
                black_box(report)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, plot_folder);
criterion_main!(benches);
