//! Flexible-wheel benchmarks: the modal analysis of the generic wheel up to 4 kHz with the
//! default mesh (cold: mesh, every harmonic's Sturm count and Lanczos solve; target ≤ 30 s on
//! 2 cores), the same from the cache (warm), and one time step of the discretised wheel.
//!
//! `cargo bench --bench wheel` (about 2 minutes on 2 cores).

use criterion::{criterion_group, criterion_main, Criterion};
use railimpact::cache::Cache;
use railimpact::wheel::RigidWheel;
use railimpact::wheel::{self, FlexibleWheel, ModalSettings, WheelSection, DAMPING_RATIO};
use std::hint::black_box;
use std::time::Duration;

const RIGID: RigidWheel = RigidWheel {
    mass: 350.0,
    stiffness: 1.0e6,
    damping: 1.0e4,
};

fn modal_analysis(c: &mut Criterion) {
    let section = WheelSection::default();
    let settings = ModalSettings::default();
    let mut g = c.benchmark_group("wheel modes (generic wheel, 4 kHz, default mesh)");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    g.bench_function("cold", |b| {
        b.iter(|| {
            let m = wheel::modal_analysis(black_box(&section), &settings, &wheel::STEEL, "bench")
                .unwrap();
            black_box(m.modes.len())
        })
    });
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::open(dir.path()).unwrap();
    wheel::load_or_build(&cache, &section, &settings, "bench").unwrap();
    g.measurement_time(Duration::from_secs(5));
    g.bench_function("warm (from the cache)", |b| {
        b.iter(|| {
            let cache = Cache::open(dir.path()).unwrap();
            let (m, outcome) = wheel::load_or_build(&cache, &section, &settings, "bench").unwrap();
            assert!(outcome.is_hit());
            black_box(m.modes.len())
        })
    });
    g.finish();
}

fn time_step(c: &mut Criterion) {
    let modes = wheel::modal_analysis(
        &WheelSection::default(),
        &ModalSettings::default(),
        &wheel::STEEL,
        "bench",
    )
    .unwrap();
    let w = FlexibleWheel::new(RIGID, &modes, DAMPING_RATIO).unwrap();
    let d = w.discretise(20e-6).unwrap();
    let mut s = d.rest();
    let mut f = 0.0;
    c.bench_function(
        &format!("flexible wheel: known + advance, {} modes", w.modes.len()),
        |b| {
            b.iter(|| {
                let k = d.known(&s, f);
                let f_next = 1.0 + 1e-3 * k;
                d.advance(&mut s, f, f_next);
                f = f_next;
                black_box(k)
            })
        },
    );
}

criterion_group!(benches, modal_analysis, time_step);
criterion_main!(benches);
