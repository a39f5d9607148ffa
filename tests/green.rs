//! Green's function checks (docs/model.md §3): Fourier transform returns the receptance, the
//! static response is the static compliance, causality, determinism, cache behaviour.

use num_complex::Complex64 as C64;
use railimpact::cache::{Cache, Outcome};
use railimpact::green::{self, GreenSettings, MovingGreen, StationaryGreen};
use railimpact::study::{SimulationConfig, StudyFile, TrackConfig, TrackKind};
use railimpact::track::TrackModel;
use std::f64::consts::PI;
use std::path::Path;
mod common;
use common::corrupt_entry;

/// A short crossing-panel track and a 1 m section: quick to compute.
fn short() -> (TrackConfig, SimulationConfig) {
    let track = TrackConfig {
        bays: 40,
        tcp_sleeper: 20,
        panel_first_sleeper: 12,
        panel_last_sleeper: 28,
        ..TrackConfig::default()
    };
    let sim = SimulationConfig {
        section_length_m: 0.6,
        lead_in_m: 0.15,
        green_energy_tolerance: 1e-6,
        ..SimulationConfig::default()
    };
    (track, sim)
}

fn set(track: &TrackConfig, sim: &SimulationConfig) -> StationaryGreen {
    let model = TrackModel::from_config(track, Path::new("."), "t").unwrap();
    StationaryGreen::compute(&model, &GreenSettings::from_simulation(sim)).unwrap()
}

/// $\sum_m h(m) e^{-j\omega m\Delta t}$ of a stored function.
fn dft(sg: &StationaryGreen, e: usize, r: isize, f: f64) -> C64 {
    let fun = sg.function(e, r);
    fun.values()
        .enumerate()
        .map(|(i, h)| C64::from_polar(h, -2.0 * PI * f * (fun.start + i) as f64 * sg.dt))
        .sum()
}

#[test]
fn fourier_transform_of_the_green_functions_returns_the_receptance() {
    let (track, mut sim) = short();
    // A contact "faster than sound" can use every lag of every offset: nothing is cut at
    // the start of the cross functions, so their transforms are the full receptances.
    sim.green_max_speed_kmh = 1e6;
    let sg = set(&track, &sim);
    let model = TrackModel::from_config(&track, Path::new("."), "t").unwrap();
    let e = sg.n_exc / 2;
    let x = sg.x_exc(e);
    // (Above ~2.5 kHz the taper's precursor, lumped at t = 0, makes the point function's
    // transform differ by up to ~10 % at 3 kHz: a known limit of the 5–8 kHz taper, see
    // the module docs. Within a few hertz of the lightly damped pinned–pinned resonance, ~1 kHz, the
    // truncated tail still matters at the few-per-cent level: frequencies here avoid it.)
    for r in [0isize, 3, -5] {
        for f in [40.0, 150.0, 480.0, 2000.0] {
            let w = 2.0 * PI * f;
            let s = (w * sg.dt / 2.0).sin() / (w * sg.dt / 2.0);
            let expected = model.receptance(w, x, x + r as f64 * sg.dx).unwrap() * (s * s);
            let got = dft(&sg, e, r, f);
            // The taper's precursor, lumped at t = 0, shows as 2–4 % above 2 kHz.
            let tol = if f < 2000.0 { 0.02 } else { 0.05 };
            assert!(
                (got - expected).norm() < tol * expected.norm(),
                "r={r} f={f}: {got} vs {expected}"
            );
        }
    }
}

#[test]
fn lumped_green_function_returns_its_closed_form_receptance() {
    let track = TrackConfig {
        kind: TrackKind::Lumped,
        ..TrackConfig::default()
    };
    let sim = SimulationConfig {
        green_energy_tolerance: 1e-8,
        ..SimulationConfig::default()
    };
    let sg = set(&track, &sim);
    for f in [0.0, 20.0, 124.0, 700.0, 2000.0] {
        let w = 2.0 * PI * f;
        let exact = C64::new(150e6 - w * w * 245.0, w * 55.4e3).inv();
        let s = if f == 0.0 {
            1.0
        } else {
            (w * sg.dt / 2.0).sin() / (w * sg.dt / 2.0)
        };
        let got = dft(&sg, 0, 0, f);
        // The band-limited response has a small precursor (t < 0) that the causal
        // function leaves out; at 2 kHz, where the receptance is small, it shows at 1–2 %.
        assert!(
            (got - exact * (s * s)).norm() < 0.02 * exact.norm(),
            "f={f}: {got} vs {exact}"
        );
    }
}

#[test]
fn static_response_equals_the_static_compliance_and_nothing_precedes_t0() {
    let (track, sim) = short();
    let sg = set(&track, &sim);
    let model = TrackModel::from_config(&track, Path::new("."), "t").unwrap();
    assert!(
        sg.info.static_error < 2e-3,
        "raw truncation static error {}",
        sg.info.static_error
    );
    assert!(
        sg.info.noncausal_energy < 1e-3,
        "energy before t = 0: {}",
        sg.info.noncausal_energy
    );
    assert!(
        sg.info.energy_left_out <= 1e-6 * 1.0001,
        "energy left out {} above the tolerance",
        sg.info.energy_left_out
    );
    for e in [0, sg.n_exc / 2, sg.n_exc - 1] {
        let x = sg.x_exc(e);
        let a0 = model.receptance(0.0, x, x).unwrap().re;
        assert!((sg.static_point[e] - a0).abs() < 1e-12 * a0);
        // A slow contact: the moving function's sum is the static compliance.
        let mg = MovingGreen::from_stationary(&sg, 1e-9, 1.0);
        assert!(
            (mg.static_compliance(x) - a0).abs() < 1e-6 * a0,
            "{} vs {a0}",
            mg.static_compliance(x)
        );
        // The point function starts at t = 0 (its negative-time part is the precursor
        // measured by `noncausal_energy` above).
        assert_eq!(sg.function(e, 0).start, 0);
    }
}

#[test]
fn moving_function_samples_the_stationary_set_along_the_path() {
    let (track, sim) = short();
    let sg = set(&track, &sim);
    // At V = dx / (40 Δt) (below v_max, so every lag it samples is stored) the contact
    // reaches node offset r at lag 40 r.
    let v = sg.dx / (40.0 * sg.dt);
    assert!(v < sim.green_max_speed_kmh / 3.6);
    for sign in [1.0, -1.0] {
        let mg = MovingGreen::from_stationary(&sg, v, sign);
        let e = sg.n_exc / 2;
        for r in 0..4 {
            let m = 40 * r;
            let expected = sg.value(e, sign as isize * r as isize, m);
            assert!(expected != 0.0);
            assert!((mg.at(sg.x_exc(e), m) - expected).abs() <= 1e-6 * expected.abs());
        }
        // Halfway between two lags the value is interpolated between the two offsets.
        let m = 60;
        let mid = 0.5 * (sg.value(e, sign as isize, m) + sg.value(e, 2 * sign as isize, m));
        assert!((mg.at(sg.x_exc(e), m) - mid).abs() <= 1e-6 * mid.abs().max(1e-30));
    }
}

/// The moving function's rows are, bit for bit, the per-lag definition
/// G(x_e, m) = h(x_e + sVmΔt, x_e, m) with the linear weight between offsets, plus the
/// static remainder (the faster construction looks the stored functions up once per
/// offset instead of once per lag).
#[test]
fn moving_function_rows_are_the_per_lag_definition_bit_for_bit() {
    let (track, sim) = short();
    let sg = set(&track, &sim);
    for (v, sign) in [(27.7, 1.0), (55.5, -1.0), (sg.dx / (40.0 * sg.dt), 1.0)] {
        let mg = MovingGreen::from_stationary(&sg, v, sign);
        let step = sign * v * sg.dt / sg.dx;
        for e in [0, sg.n_exc / 3, sg.n_exc - 1] {
            let mut row: Vec<f64> = (0..sg.n_lags)
                .map(|m| {
                    let q = step * m as f64;
                    let r0 = q.floor();
                    let w = q - r0;
                    let a = sg.value(e, r0 as isize, m);
                    if w == 0.0 {
                        a
                    } else {
                        a + w * (sg.value(e, r0 as isize + 1, m) - a)
                    }
                })
                .collect();
            let stored: f64 = (0..sg.n_lags).map(|m| sg.value(e, 0, m)).sum();
            green::moving::add_static_remainder(&mut row, sg.static_point[e] - stored);
            let got = &mg.rows[e * mg.n_lags..(e + 1) * mg.n_lags];
            assert!(
                got.iter()
                    .zip(&row)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "row {e} at {v} m/s, sign {sign}"
            );
        }
    }
}

#[test]
fn the_set_does_not_depend_on_the_thread_count_and_round_trips_through_bytes() {
    let (track, sim) = short();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| set(&track, &sim));
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| set(&track, &sim));
    let bytes = one.to_bytes();
    assert_eq!(bytes, two.to_bytes());
    let back = StationaryGreen::from_bytes(&bytes).unwrap();
    assert_eq!(back.info, one.info);
    assert_eq!(back.static_point, one.static_point);
    assert_eq!(back, one);
    assert!(StationaryGreen::from_bytes(&bytes[..bytes.len() - 4]).is_err());
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(StationaryGreen::from_bytes(&longer).is_err());
}

#[test]
fn cache_hit_is_bit_identical_and_the_key_follows_exactly_the_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::open(dir.path()).unwrap();
    let (track, sim) = short();
    let s = GreenSettings::from_simulation(&sim);
    let (a, o1) = green::load_or_build(&cache, &track, &s, Path::new("."), "t").unwrap();
    let (b, o2) = green::load_or_build(&cache, &track, &s, Path::new("."), "t").unwrap();
    assert!(matches!(o1, Outcome::Built));
    assert!(matches!(o2, Outcome::Hit));
    assert_eq!(a.to_bytes(), b.to_bytes());
    let key =
        |t: &TrackConfig, s: &GreenSettings| green::cache_inputs(t, s, Path::new(".")).unwrap();
    let base = key(&track, &s);
    // Changes that matter.
    assert_ne!(
        base,
        key(
            &TrackConfig {
                pad_stiffness_kn_per_mm: 120.0,
                ..track.clone()
            },
            &s
        )
    );
    assert_ne!(
        base,
        key(
            &TrackConfig {
                elements_per_bay: 12,
                ..track.clone()
            },
            &s
        )
    );
    assert_ne!(
        base,
        key(
            &track,
            &GreenSettings {
                dt: 1e-5,
                ..s.clone()
            }
        )
    );
    // Changes that do not: the lumped parameters of an FE track, anything outside the
    // track and the Green's settings (speed, dip angle, contact, …).
    assert_eq!(
        base,
        key(
            &TrackConfig {
                lumped_mass_kg: 1.0,
                ..track.clone()
            },
            &s
        )
    );
    let mut study = StudyFile {
        track: track.clone(),
        simulation: sim.clone(),
        ..StudyFile::default()
    };
    study.vehicle.speed_kmh = 240.0;
    study.crossing.dip_angle_mrad = 24.0;
    assert_eq!(
        base,
        key(
            &study.track,
            &GreenSettings::from_simulation(&study.simulation)
        )
    );
    // A corrupted entry is detected and rebuilt, never used.
    corrupt_entry(dir.path(), green::CACHE_KIND, 0x40);
    let (c, o3) = green::load_or_build(&cache, &track, &s, Path::new("."), "t").unwrap();
    assert!(matches!(o3, Outcome::Rebuilt { .. }), "{o3:?}");
    assert_eq!(c.to_bytes(), a.to_bytes());
}
