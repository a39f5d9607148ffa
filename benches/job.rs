//! One whole job on a warm cache (figures in benches/README.md, "One job"): the reference
//! track, the 1-D crossing, Hertz, the rigid wheel, 100 km/h (18 001 steps), with the
//! stages `engine::job::simulate_job` runs, in its order — the job's crossing and SI
//! parameters, the moving Green's function, the time loop, the summary, the noise stage
//! ([`NoisePrep::job_noise`]: force spectrum, impact and rolling noise, the pass-by's band
//! envelopes), the pass-by and its rows, the force rows — and the writing of its part
//! (five Parquet files, fsynced; and, as a run's worker does it, only encoded: a saver
//! thread writes it). What the group shares (the stationary Green's set, the
//! noise stage's prep) is obtained once, outside the measurement, as the engine does.
//!
//! Beside it, the parts of a job, and the band envelopes against the code they replaced
//! (per band on the full grid, as first written).
//!
//! `cargo bench --bench job`; the Green's set comes from `$RAILIMPACT_CACHE` when set (a
//! warm cache), else it is built once into a temporary one (~30 s).

use criterion::{criterion_group, criterion_main, Criterion};
use railimpact::cache::Cache;
use railimpact::engine::{force_rows, job_row, record_summary};
use railimpact::green::{self, GreenSettings};
use railimpact::interaction::{simulate, RunSummary, SimulationResult};
use railimpact::noise::passby::{self, STEP_S};
use railimpact::noise::{job_wheel, spectra_rows, NoisePrep};
use railimpact::pipeline::{JobCrossing, JobParams};
use railimpact::store::{self, ForceRows, PassByRows, RunRow, SpectrumRow};
use railimpact::study::{CrossingKind, StudyFile};
use railimpact::track::TrackModel;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

/// The rows of a job, as the engine builds them (its summary in the runs row).
struct Rows {
    row: RunRow,
    force: ForceRows,
    spectra: Vec<SpectrumRow>,
    passby: PassByRows,
}

fn run_row(study: &StudyFile, s: &RunSummary, impact: f64, rolling: f64) -> RunRow {
    let mut row = job_row(study, "bench0000000000", "bench", 0.1);
    record_summary(&mut row, s);
    row.impact_noise_dba = Some(impact);
    row.rolling_noise_dba = Some(rolling);
    row
}

/// The physics of one job (the stages of `engine::job::simulate_job`).
fn job(
    study: &StudyFile,
    sg: &green::StationaryGreen,
    prep: &NoisePrep,
) -> (Rows, SimulationResult) {
    let here = Path::new(".");
    let crossing = JobCrossing::from_study(study, here, "bench").unwrap();
    let params = JobParams::resolve(study, "bench").unwrap();
    let moving = params.moving_green(sg);
    let input = params
        .simulation_input(&moving, &crossing.heights, "bench")
        .unwrap();
    let result = simulate(&input).unwrap();
    let summary = RunSummary::from_result(&result);
    let speed = params.motion.speed_m_per_s;
    let n = prep
        .job_noise(&result, params.hertz_stiffness_n_per_m, speed)
        .unwrap();
    let spectra = spectra_rows(&n.impact, Some(&n.rolling));
    let train = study.train.resolve("bench").unwrap();
    let pb = passby::pass_by(&n.source, &train, speed, &prep.setup).unwrap();
    let rows = Rows {
        row: run_row(study, &summary, n.impact.overall_dba, n.rolling.overall_dba),
        force: force_rows(&result, study.simulation.output_every),
        spectra,
        passby: passby::passby_rows(&pb),
    };
    (rows, result)
}

fn write_part(dir: &Path, r: &Rows) {
    store::write_job_part_with(dir, &r.row, &r.force, &r.spectra, &r.passby).unwrap();
}

fn whole_job(c: &mut Criterion) {
    let here = Path::new(".");
    let mut study = StudyFile::default();
    study.vehicle.speed_kmh = 100.0;
    study.crossing.kind = CrossingKind::Profile1d;
    let tmp = tempfile::tempdir().unwrap();
    let cache_dir = std::env::var_os("RAILIMPACT_CACHE")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| tmp.path().join("cache"));
    let cache = Cache::open(&cache_dir).unwrap();
    let s = GreenSettings::from_simulation(&study.simulation);
    let (sg, outcome) = green::load_or_build(&cache, &study.track, &s, here, "bench").unwrap();
    let track = TrackModel::from_config(&study.track, here, "bench").unwrap();
    let wheel = job_wheel(&study, None, "bench").unwrap();
    let prep = NoisePrep::new(&study, &track, &wheel, here, "bench").unwrap();
    let (rows, result) = job(&study, &sg, &prep);
    eprintln!(
        "Green's set {outcome}; 100 km/h: {} steps, {} force rows, {} spectra rows, {} pass-by slots",
        result.t_s.len(),
        rows.force.len(),
        rows.spectra.len(),
        rows.passby.history.time_s.len()
    );
    let out = tmp.path().join("out");

    let mut g = c.benchmark_group("one job (reference track, 1-D crossing, 100 km/h)");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    g.bench_function("whole job, part written", |b| {
        b.iter(|| {
            let (rows, _) = job(&study, &sg, &prep);
            write_part(&out, &rows);
            black_box(rows.force.len())
        })
    });
    // What a worker of a run spends on a job: the part is encoded there and written by
    // a saver thread (src/engine/schedule.rs), so the fsyncs are not the worker's.
    g.bench_function("whole job, part encoded (a worker's share)", |b| {
        b.iter(|| {
            let (rows, _) = job(&study, &sg, &prep);
            let part = store::encode_job_part(&rows.row, &rows.force, &rows.spectra, &rows.passby);
            black_box(part.unwrap().job_id().len())
        })
    });
    let params = JobParams::resolve(&study, "bench").unwrap();
    g.bench_function("moving Green's function", |b| {
        b.iter(|| black_box(params.moving_green(&sg).n_lags))
    });
    let kh = params.hertz_stiffness_n_per_m;
    let speed = params.motion.speed_m_per_s;
    g.bench_function("noise stage (job_noise)", |b| {
        b.iter(|| {
            black_box(
                prep.job_noise(&result, kh, speed)
                    .unwrap()
                    .impact
                    .overall_dba,
            )
        })
    });
    let force = prep.force_spectrum(&result).unwrap();
    let peak = passby::peak_index(&result.force_n, result.static_load_n);
    let bands = &prep.setup.bands;
    g.bench_function("band envelopes", |b| {
        b.iter(|| black_box(passby::band_envelopes(&force, peak, bands, STEP_S).unwrap()))
    });
    g.bench_function("band envelopes, full grid per band (before)", |b| {
        b.iter(|| black_box(passby::band_envelopes_full_grid(&force, peak, bands, STEP_S).unwrap()))
    });
    let n = prep.job_noise(&result, kh, speed).unwrap();
    let train = study.train.resolve("bench").unwrap();
    g.bench_function("pass-by and its rows", |b| {
        b.iter(|| {
            let pb = passby::pass_by(&n.source, &train, speed, &prep.setup).unwrap();
            black_box(passby::passby_rows(&pb).history.time_s.len())
        })
    });
    g.bench_function("part written", |b| b.iter(|| write_part(&out, &rows)));
    g.bench_function("part encoded", |b| {
        b.iter(|| {
            let part = store::encode_job_part(&rows.row, &rows.force, &rows.spectra, &rows.passby);
            black_box(part.unwrap().job_id().len())
        })
    });
    g.finish();
}

criterion_group!(benches, whole_job);
criterion_main!(benches);
