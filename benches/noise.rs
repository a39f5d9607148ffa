//! Noise-stage benchmarks (src/noise/job.rs): one job's noise stage (impact noise of its
//! force record plus rolling noise at its speed; the group's prep excluded) against the
//! job's time loop, the reference track and the 1-D crossing at 100 km/h (target: noise
//! ≤ 10 % of the time loop), and the prep of a group (track sources at the transition and
//! at three positions of the nominal track, rolling transfer, the impact chain's per-bin
//! factors), for the rigid and for the flexible wheel.
//!
//! `cargo bench --bench noise` (needs the reference Green's set and the generic wheel's
//! modes: both built once into a temporary cache, ~30 s each).

use criterion::{criterion_group, criterion_main, Criterion};
use railimpact::cache::Cache;
use railimpact::geometry::crossing::Crossing1d;
use railimpact::green::{self, GreenSettings, MovingGreen};
use railimpact::interaction::simulate;
use railimpact::noise::{job_wheel, NoisePrep};
use railimpact::pipeline::JobParams;
use railimpact::study::{StudyFile, WheelModel};
use railimpact::track::TrackModel;
use railimpact::wheel::{self, ModalSettings, WheelSection};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn noise_stage(c: &mut Criterion) {
    let here = Path::new(".");
    let mut study = StudyFile::default();
    study.vehicle.speed_kmh = 100.0;
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::open(dir.path()).unwrap();
    let s = GreenSettings::from_simulation(&study.simulation);
    let (sg, _) = green::load_or_build(&cache, &study.track, &s, here, "bench").unwrap();
    let geometry = Crossing1d::from_config(&study.crossing, here, "bench").unwrap();
    let speed = study.vehicle.speed_kmh / 3.6;
    let mg = MovingGreen::from_stationary(&sg, speed, 1.0);
    let input = JobParams::resolve(&study, "bench")
        .and_then(|p| p.simulation_input(&mg, &geometry, "bench"))
        .unwrap();
    let result = simulate(&input).unwrap();
    let track = TrackModel::from_config(&study.track, here, "bench").unwrap();
    let (modes, _) = wheel::load_or_build(
        &cache,
        &WheelSection::default(),
        &ModalSettings::default(),
        "bench",
    )
    .unwrap();
    let mut flexible = study.clone();
    flexible.vehicle.wheel = WheelModel::Flexible;
    let wheels = [
        ("rigid", job_wheel(&study, None, "bench").unwrap()),
        (
            "flexible",
            job_wheel(&flexible, Some(&modes), "bench").unwrap(),
        ),
    ];
    let kh = study.contact.hertz_stiffness_kn_per_mm * 1e6;
    eprintln!(
        "100 km/h: {} steps; flexible wheel: {} modes",
        result.t_s.len(),
        wheels[1].1.modes.len()
    );

    let mut g = c.benchmark_group("noise stage (reference track, 1-D crossing, 100 km/h)");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("time loop of the job", |b| {
        b.iter(|| black_box(simulate(&input).unwrap().force_n.len()))
    });
    for (name, w) in &wheels {
        let prep = NoisePrep::new(&study, &track, w, here, "bench").unwrap();
        g.bench_function(
            format!("{name} wheel: noise of the job (impact + rolling)"),
            |b| {
                b.iter(|| {
                    let i = prep.impact(black_box(&result), kh).unwrap();
                    let r = prep.rolling(speed).unwrap();
                    black_box(i.overall_dba + r.overall_dba)
                })
            },
        );
    }
    g.measurement_time(Duration::from_secs(10));
    for (name, w) in &wheels {
        g.bench_function(format!("{name} wheel: prep of a group"), |b| {
            b.iter(|| {
                let p = NoisePrep::new(&study, &track, black_box(w), here, "bench").unwrap();
                black_box(p.transition_x_m)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, noise_stage);
criterion_main!(benches);
