//! Time-loop benchmarks (figures in benches/README.md): one job of the reference track and
//! the 1-D crossing at 100 and 200 km/h, and the bare arithmetic of its convolution (a
//! dot product of the same number of lags with the same interpolation between two rows),
//! to compare a step with the machine's multiply-add rate.
//!
//! `cargo bench --bench interaction` (needs the reference Green's set: built once into a
//! temporary cache, ~30 s).

use criterion::{criterion_group, criterion_main, Criterion};
use railimpact::cache::Cache;
use railimpact::geometry::crossing::Crossing1d;
use railimpact::green::{self, GreenSettings, MovingGreen};
use railimpact::interaction::{simulate, SimulationInput};
use railimpact::pipeline::JobParams;
use railimpact::study::StudyFile;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn time_loop(c: &mut Criterion) {
    let study = StudyFile::default();
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::open(dir.path()).unwrap();
    let s = GreenSettings::from_simulation(&study.simulation);
    let (sg, _) = green::load_or_build(&cache, &study.track, &s, Path::new("."), "bench").unwrap();
    let geometry = Crossing1d::from_config(&study.crossing, Path::new("."), "bench").unwrap();
    let mut g = c.benchmark_group("time loop (reference track, 1-D crossing)");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for speed_kmh in [100.0, 200.0] {
        let mut job = study.clone();
        job.vehicle.speed_kmh = speed_kmh;
        let mg = MovingGreen::from_stationary(&sg, speed_kmh / 3.6, 1.0);
        let input = JobParams::resolve(&job, "bench")
            .and_then(|p| p.simulation_input(&mg, &geometry, "bench"))
            .unwrap();
        let steps = simulate(&input).unwrap().t_s.len();
        eprintln!("{speed_kmh} km/h: {steps} steps × {} lags", mg.n_lags);
        g.bench_function(
            format!("{speed_kmh} km/h: whole job ({steps} steps)"),
            |b| b.iter(|| black_box(simulate(&input).unwrap().force_n.len())),
        );
        g.bench_function(format!("{speed_kmh} km/h: moving Green's function"), |b| {
            b.iter(|| black_box(MovingGreen::from_stationary(&sg, speed_kmh / 3.6, 1.0).n_lags))
        });
    }
    // The bare arithmetic of one step: Σ_m F[m]·(a[m] + w·(b[m] − a[m])) over n_lags.
    let n = sg.n_lags;
    let (f, a, b2): (Vec<f64>, Vec<f64>, Vec<f64>) = (
        (0..n).map(|i| i as f64).collect(),
        (0..n).map(|i| 1.0 / (1.0 + i as f64)).collect(),
        (0..n).map(|i| 0.5 / (1.0 + i as f64)).collect(),
    );
    g.bench_function(
        format!("bare convolution arithmetic, {n} lags × 1000 steps"),
        |bch| {
            bch.iter(|| {
                let mut acc = 0.0;
                for step in 0..1000 {
                    let w = black_box(step as f64 * 1e-3);
                    acc += f
                        .iter()
                        .zip(&a)
                        .zip(&b2)
                        .map(|((f, a), b)| f * (a + w * (b - a)))
                        .sum::<f64>();
                }
                black_box(acc)
            })
        },
    );
    g.finish();
}

/// Model variants of one job on the generic 3-D crossing at 100 km/h: Hertz per rail, the
/// NORM contact table (target: ≤ 20 % slower than Hertz) and the flexible wheel (target:
/// ≤ 30 % slower than the rigid one). The table (≈ 30 s) and the wheel's modes (≈ 4 s) are
/// built once, outside the measurement.
fn model_variants(c: &mut Criterion) {
    use railimpact::interaction::RailForce;
    use railimpact::pipeline::crossing::table_settings;
    use railimpact::pipeline::JobCrossing;
    use railimpact::study::CrossingKind;
    let mut study = StudyFile::default();
    study.crossing.kind = CrossingKind::Generic;
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::open(dir.path()).unwrap();
    let s = GreenSettings::from_simulation(&study.simulation);
    let (sg, _) = green::load_or_build(&cache, &study.track, &s, Path::new("."), "bench").unwrap();
    let crossing = JobCrossing::from_study(&study, Path::new("."), "bench").unwrap();
    let table = railimpact::contact::table::ContactTable::build(
        crossing.surface.as_deref().unwrap(),
        crossing.wheel_profile.as_ref().unwrap(),
        &table_settings(&study),
        "bench",
    )
    .unwrap();
    let (flexible, _, _) =
        railimpact::wheel::flexible_from_study(&cache, &study.vehicle, Path::new("."), "bench")
            .unwrap();
    let mg = MovingGreen::from_stationary(&sg, study.vehicle.speed_kmh / 3.6, 1.0);
    let base = JobParams::resolve(&study, "bench")
        .and_then(|p| p.simulation_input(&mg, &crossing.heights, "bench"))
        .unwrap();
    let mut g = c.benchmark_group("job variants (reference track, generic crossing, 100 km/h)");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("rigid wheel, Hertz", |b| {
        b.iter(|| black_box(simulate(&base).unwrap().force_n.len()))
    });
    let with_table = SimulationInput {
        rails: Some(&table as &dyn RailForce),
        ..base
    };
    g.bench_function("rigid wheel, NORM table", |b| {
        b.iter(|| black_box(simulate(&with_table).unwrap().force_n.len()))
    });
    let flex = SimulationInput {
        flexible: Some(&flexible),
        ..base
    };
    g.bench_function(
        format!("flexible wheel ({} modes), Hertz", flexible.modes.len()),
        |b| b.iter(|| black_box(simulate(&flex).unwrap().force_n.len())),
    );
    g.finish();
}

criterion_group!(benches, time_loop, model_variants);
criterion_main!(benches);
