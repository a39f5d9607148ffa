//! Study benchmarks (src/study/grid.rs, src/study/combine.rs, src/engine/preflight.rs):
//! what `railimpact check` does with a large grid — expand it into jobs (each validated,
//! its id computed), read the input files once, estimate the resources, list the first
//! 1000 — for a 10⁵-job grid of six axes over four tables on the lumped track (no physics
//! is done). Target: 10⁶ jobs in ≤ 20 s, i.e. ≤ 2 s here.
//!
//! `cargo bench --bench study`.

use criterion::{criterion_group, criterion_main, Criterion};
use railimpact::engine::{plan_study, Limits, PlanOptions};
use railimpact::study::{check_report_of, parse_study_str};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

/// 20 speeds × 10 dip angles × 1 move × 5 receiver distances × 10 track stiffnesses ×
/// 10 static loads = 10⁵ jobs.
const GRID: &str = r#"[study]
name = "bench"

[track]
kind = "lumped"

[grid]
speed_kmh = [40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 140, 150, 160, 170, 180, 190, 200, 210, 220, 230]
dip_angle_mrad = [4, 6, 8, 10, 12, 14, 16, 18, 20, 22]
move = ["facing"]
"noise.receiver_distance_m" = [5.0, 5.5, 6.0, 6.5, 7.0]
"track.lumped_stiffness_mn_per_m" = [100, 120, 140, 160, 180, 200, 220, 240, 260, 280]
"vehicle.static_load_kn" = [60, 65, 70, 75, 80, 85, 90, 95, 100, 105]
"#;

fn check_large_grid(c: &mut Criterion) {
    let loaded = parse_study_str(GRID, "bench.toml", Path::new(".")).unwrap();
    let opts = PlanOptions {
        threads: 2,
        limits: Limits { memory: None },
        shard: None,
        keep_jobs: false,
        listing: 1000,
    };
    let mut group = c.benchmark_group("study");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function(
        "check of a 10^5-job grid (expand, validate, ids, estimate, listing)",
        |b| {
            b.iter(|| {
                let plan = plan_study(black_box(&loaded), &opts).unwrap();
                assert_eq!(plan.total, 100_000);
                black_box(check_report_of(&loaded, &plan.jobs, plan.total))
            })
        },
    );
    group.finish();
}

criterion_group!(benches, check_large_grid);
criterion_main!(benches);
