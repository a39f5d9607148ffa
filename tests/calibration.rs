//! Track calibration (`railimpact track calibrate`, docs/calibration.md): recovery of known
//! `[track]` values from the model's own responses (noise-free within 0.5 %, with 1 dB of
//! seeded noise within the reported standard errors for several seeds), a field the
//! response does not depend on reported as not identifiable, bad measured files and start
//! values outside their bounds refused with exit code 2, and the worked example's data
//! (`studies/data/calibration/`) regenerated exactly from the model and its seeds.

use std::fs;
use std::path::Path;

use num_complex::Complex64 as C64;
use railimpact::store::{write_csv, write_table, Column};
use railimpact::study::{TrackConfig, TrackKind};
use railimpact::track::calibrate::{
    self, response, synthetic, Calibration, Fit, Measured, Positions, Quantity,
};
use railimpact::track::SectionShape;
mod common;
use common::railimpact;

/// A short uniform FE track: quick to solve, the same physics.
fn short_track() -> TrackConfig {
    TrackConfig {
        bays: 24,
        tcp_sleeper: 12,
        elements_per_bay: 4,
        crossing_panel: false,
        ..TrackConfig::default()
    }
}

/// The known values the synthetic data are made with.
const TRUE: [(&str, f64); 4] = [
    ("pad_stiffness_kn_per_mm", 120.0),
    ("pad_damping_ns_per_mm", 15.0),
    ("ballast_stiffness_kn_per_mm", 80.0),
    ("ballast_damping_ns_per_mm", 45.0),
];

fn with_values(base: &TrackConfig, values: &[(&str, f64)]) -> TrackConfig {
    let mut c = base.clone();
    for (name, v) in values {
        let f = calibrate::params::field(name, "test").unwrap();
        (f.set)(&mut c, *v);
    }
    c
}

fn log_grid(n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// The model response of `cfg` at `at`, with `sigma_db` of noise from `seed`.
fn synthetic_measured(
    cfg: &TrackConfig,
    at: Positions,
    freqs: &[f64],
    sigma_db: f64,
    seed: u64,
) -> Measured {
    let shape = SectionShape::from_config(cfg, Path::new("."), "test").unwrap();
    let track = response::track_of(cfg, &shape).unwrap();
    let grid = response::Grid::new(&[freqs]);
    let h = response::responses(&track, &grid, &[at]).unwrap().remove(0);
    let h = if sigma_db > 0.0 {
        synthetic::with_noise(&h, sigma_db, seed)
    } else {
        h
    };
    Measured {
        file: format!("synthetic seed {seed}"),
        quantity: at.quantity,
        freq_hz: freqs.to_vec(),
        magnitude: h.iter().map(|v| v.norm()).collect(),
        phase: Some(h.iter().map(|v| v.arg()).collect()),
    }
}

fn point(x: f64, q: Quantity) -> Positions {
    Positions {
        x_excitation: x,
        x_response: x,
        quantity: q,
    }
}

/// Fits the fields of [`TRUE`] from the defaults to a point and a transfer mobility.
fn fit_short(sigma_db: f64, seed: u64, phase: bool) -> Fit {
    let start = short_track();
    let truth = with_values(&start, &TRUE);
    let freqs = log_grid(120, 20.0, 2000.0);
    let p = point(0.0, Quantity::Mobility);
    let t = Positions {
        x_response: 0.6,
        ..p
    };
    let responses = vec![
        (synthetic_measured(&truth, p, &freqs, sigma_db, seed), p),
        (
            synthetic_measured(&truth, t, &freqs, sigma_db, seed + 1000),
            t,
        ),
    ];
    calibrate::calibrate(&Calibration {
        track: &start,
        study_dir: Path::new("."),
        origin: "test.toml",
        fit: TRUE.iter().map(|(n, _)| n.to_string()).collect(),
        bounds: vec![],
        responses,
        phase,
        nelder_mead: false,
    })
    .unwrap()
}

#[test]
fn noise_free_data_give_back_the_known_values_within_half_a_percent() {
    for phase in [false, true] {
        let fit = fit_short(0.0, 0, phase);
        for (i, (name, v)) in TRUE.iter().enumerate() {
            let err = (fit.values[i] / v - 1.0).abs();
            assert!(
                err < 0.005,
                "{name}: fitted {} for {v} (phase {phase})",
                fit.values[i]
            );
            assert!(fit.uncertainty.identifiable[i], "{name}");
        }
        assert!(fit.objective < 1e-6 * fit.objective_start, "{fit:?}");
    }
}

#[test]
fn the_crossing_panels_section_scale_is_recovered_from_a_point_mobility_on_it() {
    // A panel whose rail is 80 % stiffer over ±1.2 m around x = 0 (a section table), the
    // truth at 1.3 times that change; the fit starts from 1.
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("panel.csv");
    std::fs::write(&table, "x_m,factor\n-1.2,1\n-0.3,1.8\n0.3,1.8\n1.2,1\n").unwrap();
    let start = TrackConfig {
        section_table: Some(table.display().to_string()),
        ..short_track()
    };
    let truth = with_values(&start, &[("panel_section_scale", 1.3)]);
    let freqs = log_grid(120, 100.0, 3000.0);
    let p = point(0.0, Quantity::Receptance);
    let fit = calibrate::calibrate(&Calibration {
        track: &start,
        study_dir: Path::new("."),
        origin: "test.toml",
        fit: vec!["panel_section_scale".into()],
        bounds: vec![],
        responses: vec![(synthetic_measured(&truth, p, &freqs, 0.0, 0), p)],
        phase: false,
        nelder_mead: false,
    })
    .unwrap();
    assert!((fit.values[0] / 1.3 - 1.0).abs() < 0.005, "{fit:?}");
    assert!(fit.uncertainty.identifiable[0], "{fit:?}");
}

#[test]
fn noisy_data_give_back_the_known_values_within_their_standard_errors() {
    let mut z2 = Vec::new();
    for seed in [1, 2, 3, 4] {
        let fit = fit_short(1.0, seed, false);
        let s = fit.uncertainty.s2.sqrt();
        // The noise is 1 dB: the residual's estimate of it must say so.
        assert!((s - 1.0).abs() < 0.15, "seed {seed}: s = {s} dB");
        for (i, (name, v)) in TRUE.iter().enumerate() {
            let se = fit.standard_error(i);
            let rel = fit.uncertainty.relative_se(i);
            assert!(
                rel > 0.0 && rel < 0.2,
                "seed {seed}, {name}: relative SE {rel}"
            );
            let z = (fit.values[i] - v) / se;
            assert!(
                z.abs() < 3.0,
                "seed {seed}, {name}: fitted {} ± {se} for {v} (z = {z:.2})",
                fit.values[i]
            );
            z2.push(z * z);
        }
    }
    // The errors are as large as the standard errors say, not much smaller: the RMS of
    // the 16 normalised errors is 1 within its sampling spread (χ² with 16 degrees of
    // freedom: 0.62 … 1.37 at 95 %; 1.07 for these seeds, 0.44 with the covariance's
    // sandwich replaced by s²(JᵀWJ)⁻¹).
    let rms = (z2.iter().sum::<f64>() / z2.len() as f64).sqrt();
    assert!(
        (0.6..1.6).contains(&rms),
        "RMS of the normalised errors {rms}"
    );
}

#[test]
fn the_lumped_track_is_recovered_with_its_phase() {
    let start = TrackConfig {
        kind: TrackKind::Lumped,
        ..TrackConfig::default()
    };
    let truth = with_values(
        &start,
        &[
            ("lumped_mass_kg", 180.0),
            ("lumped_stiffness_mn_per_m", 90.0),
            ("lumped_damping_kns_per_m", 70.0),
        ],
    );
    let freqs = log_grid(150, 10.0, 1000.0);
    let p = point(0.0, Quantity::Receptance);
    // The trust region, and the Nelder–Mead fallback on its own.
    for nelder_mead in [false, true] {
        let fit = calibrate::calibrate(&Calibration {
            track: &start,
            study_dir: Path::new("."),
            origin: "test.toml",
            fit: vec![],
            bounds: vec![],
            responses: vec![(synthetic_measured(&truth, p, &freqs, 0.0, 0), p)],
            phase: true,
            nelder_mead,
        })
        .unwrap();
        let want_method = if nelder_mead {
            calibrate::Method::NelderMead
        } else {
            calibrate::Method::TrustRegion
        };
        assert_eq!(fit.method, want_method);
        for (v, want) in fit.values.iter().zip([180.0, 90.0, 70.0]) {
            assert!(
                (v / want - 1.0).abs() < 0.005,
                "{nelder_mead}: {:?}",
                fit.values
            );
        }
    }
}

#[test]
fn a_field_the_response_does_not_depend_on_is_not_identifiable() {
    // A uniform track (no crossing panel) does not use the panel's sleeper mass, and an FE
    // track does not use the lumped mass.
    let start = short_track();
    let truth = with_values(&start, &TRUE[..1]);
    let freqs = log_grid(80, 20.0, 2000.0);
    let p = point(0.0, Quantity::Receptance);
    let fit = calibrate::calibrate(&Calibration {
        track: &start,
        study_dir: Path::new("."),
        origin: "test.toml",
        fit: vec![
            "pad_stiffness_kn_per_mm".into(),
            "panel_sleeper_mass_kg".into(),
            "lumped_mass_kg".into(),
        ],
        bounds: vec![],
        responses: vec![(synthetic_measured(&truth, p, &freqs, 1.0, 9), p)],
        phase: false,
        nelder_mead: false,
    })
    .unwrap();
    assert_eq!(fit.uncertainty.identifiable, vec![true, false, false]);
    for i in [1, 2] {
        assert!(
            fit.uncertainty.why_not[i].contains("does not depend"),
            "{}",
            fit.uncertainty.why_not[i]
        );
        assert!(fit.standard_error(i).is_nan());
    }
    assert!((fit.values[0] / 120.0 - 1.0).abs() < 3.0 * fit.uncertainty.relative_se(0));
    let toml = calibrate::fitted_toml(&fit, "test.toml").unwrap();
    assert!(
        toml.contains("panel_sleeper_mass_kg = 300.000000, NOT IDENTIFIABLE"),
        "{toml}"
    );
}

/// One factorisation per frequency serves every response: the responses of one call equal
/// those of separate calls.
#[test]
fn responses_of_one_call_equal_separate_calls() {
    let cfg = short_track();
    let shape = SectionShape::uniform();
    let track = response::track_of(&cfg, &shape).unwrap();
    let f1 = log_grid(30, 20.0, 2000.0);
    let f2 = log_grid(17, 50.0, 1500.0);
    let a = point(0.0, Quantity::Mobility);
    let b = Positions {
        x_excitation: 0.6,
        x_response: -0.3,
        quantity: Quantity::Accelerance,
    };
    let both = response::responses(&track, &response::Grid::new(&[&f1, &f2]), &[a, b]).unwrap();
    let one = response::responses(&track, &response::Grid::new(&[&f1]), &[a]).unwrap();
    let two = response::responses(&track, &response::Grid::new(&[&f2]), &[b]).unwrap();
    assert_eq!(both[0], one[0]);
    assert_eq!(both[1], two[0]);
    // Accelerance = −ω² α of the receptance the track model gives.
    let alpha = track
        .receptance(2.0 * std::f64::consts::PI * f2[3], 0.6, -0.3)
        .unwrap();
    let om = 2.0 * std::f64::consts::PI * f2[3];
    assert!((both[1][3] - (-om * om) * alpha).norm() < 1e-12 * both[1][3].norm());
}

// ---------------------------------------------------------------------------------------
// The binary: bad measured files, bounds.

const STUDY: &str = r#"[study]
name = "calibration-test"

[track]
bays = 24
tcp_sleeper = 12
elements_per_bay = 4
crossing_panel = false

[simulation]
section_length_m = 1.0
"#;

fn setup() -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    fs::write(&study, STUDY).unwrap();
    (dir, study.to_str().unwrap().to_string())
}

fn run(dir: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let out = railimpact(args, &dir.join("cache"));
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_measured_files_exit_2_naming_the_file_and_column() {
    let (dir, study) = setup();
    let cases: [(&str, &str, &[&str]); 6] = [
        (
            "no_freq.csv",
            "re_m_per_n,im_m_per_n\n1e-9,0\n2e-9,0\n",
            &["no_freq.csv", "freq_hz"],
        ),
        (
            "no_response.csv",
            "freq_hz,coherence\n10,1\n20,1\n",
            &["no_response.csv", "magnitude_db"],
        ),
        (
            "half_complex.csv",
            "freq_hz,re_m_per_n\n10,1e-9\n20,1e-9\n",
            &["half_complex.csv", "im_m_per_n"],
        ),
        (
            "negative.csv",
            "freq_hz,re_m_per_n,im_m_per_n\n-10,1e-9,0\n20,1e-9,0\n",
            &["negative.csv", "line 2", "freq_hz", "must be > 0"],
        ),
        (
            "nan.csv",
            "freq_hz,re_m_per_n,im_m_per_n\n10,1e-9,0\n20,NaN,0\n",
            &["nan.csv", "line 3", "re_m_per_n", "not a finite number"],
        ),
        (
            "unsorted.csv",
            "freq_hz,re_m_per_n,im_m_per_n\n10,1e-9,0\n30,1e-9,0\n20,1e-9,0\n",
            &["unsorted.csv", "line 4", "freq_hz", "increase"],
        ),
    ];
    for (name, text, want) in cases {
        let path = dir.path().join(name);
        fs::write(&path, text).unwrap();
        let (code, _, err) = run(
            dir.path(),
            &[
                "track",
                "calibrate",
                &study,
                "--measured",
                path.to_str().unwrap(),
            ],
        );
        assert_eq!(code, Some(2), "{name}: {err}");
        for w in want {
            assert!(err.contains(w), "{name}: `{w}` not in {err}");
        }
    }
    // Parquet: NaN is representable there and refused with the row and column.
    let pq = dir.path().join("nan.parquet");
    write_table(
        &pq,
        &[
            ("freq_hz", Column::F64(vec![10.0, 20.0, 30.0])),
            ("magnitude_db", Column::F64(vec![-160.0, f64::NAN, -161.0])),
        ],
    )
    .unwrap();
    let (code, _, err) = run(
        dir.path(),
        &[
            "track",
            "calibrate",
            &study,
            "--measured",
            pq.to_str().unwrap(),
            "--quantity",
            "receptance",
        ],
    );
    assert_eq!(code, Some(2), "{err}");
    for w in [
        "nan.parquet",
        "row 2, column magnitude_db",
        "not a finite number",
    ] {
        assert!(err.contains(w), "`{w}` not in {err}");
    }
    // magnitude_db without a stated quantity.
    let db = dir.path().join("db.csv");
    fs::write(&db, "freq_hz,magnitude_db\n10,-160\n20,-161\n").unwrap();
    let (code, _, err) = run(
        dir.path(),
        &[
            "track",
            "calibrate",
            &study,
            "--measured",
            db.to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("db.csv") && err.contains("--quantity"),
        "{err}"
    );
}

#[test]
fn a_start_value_outside_its_bounds_exits_2_naming_the_field() {
    let (dir, study) = setup();
    let rec = dir.path().join("rec.csv");
    let (code, _, err) = run(
        dir.path(),
        &[
            "track",
            "receptance",
            &study,
            "--x",
            "0",
            "--fmin",
            "20",
            "--fmax",
            "2000",
            "--n",
            "40",
            "--out",
            rec.to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    let (code, _, err) = run(
        dir.path(),
        &[
            "track",
            "calibrate",
            &study,
            "--measured",
            rec.to_str().unwrap(),
            "--x",
            "0",
            "--fit",
            "pad_stiffness_kn_per_mm",
            "--bound",
            "pad_stiffness_kn_per_mm=100:300",
        ],
    );
    assert_eq!(code, Some(2), "{err}");
    for w in [
        "s.toml",
        "track.pad_stiffness_kn_per_mm",
        "start value 60",
        "outside its bounds",
    ] {
        assert!(err.contains(w), "`{w}` not in {err}");
    }
}

/// The receptance table `track receptance` writes is accepted as it is, and a fit to the
/// study's own response writes the fitted table and the figure.
#[test]
fn the_receptance_table_is_accepted_and_the_fit_writes_its_table_and_figure() {
    let (dir, study) = setup();
    let truth = dir.path().join("truth.toml");
    fs::write(
        &truth,
        STUDY.replace("[track]\n", "[track]\npad_stiffness_kn_per_mm = 90.0\n"),
    )
    .unwrap();
    let rec = dir.path().join("rec.parquet");
    let (code, _, err) = run(
        dir.path(),
        &[
            "track",
            "receptance",
            truth.to_str().unwrap(),
            "--x",
            "0",
            "--fmin",
            "20",
            "--fmax",
            "2000",
            "--n",
            "60",
            "--out",
            rec.to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    let out = dir.path().join("fitted.toml");
    let (code, stdout, err) = run(
        dir.path(),
        &[
            "track",
            "calibrate",
            &study,
            "--measured",
            rec.to_str().unwrap(),
            "--x",
            "0",
            "--fit",
            "pad_stiffness_kn_per_mm",
            "--phase",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(0), "{err}\n{stdout}");
    assert!(
        stdout.contains("residual per one-third octave band"),
        "{stdout}"
    );
    let text = fs::read_to_string(&out).unwrap();
    let table: toml::Value = toml::from_str(&text).unwrap();
    let k = table["track"]["pad_stiffness_kn_per_mm"]
        .as_float()
        .unwrap();
    assert!((k / 90.0 - 1.0).abs() < 1e-4, "{k}");
    // The fitted table is a valid [track] table of a study.
    let again = dir.path().join("again.toml");
    fs::write(
        &again,
        format!("[study]\nname = \"again\"\n[simulation]\nsection_length_m = 1.0\n{text}"),
    )
    .unwrap();
    let (code, _, err) = run(dir.path(), &["check", again.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    for ext in ["png", "svg"] {
        assert!(
            dir.path().join(format!("fitted.{ext}")).is_file(),
            "fitted.{ext}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// The worked example's data.

/// The known values of the worked example (docs/calibration.md).
pub const EXAMPLE_TRUE: [(&str, f64); 5] = [
    ("pad_stiffness_kn_per_mm", 120.0),
    ("pad_damping_ns_per_mm", 15.0),
    ("ballast_stiffness_kn_per_mm", 80.0),
    ("ballast_damping_ns_per_mm", 45.0),
    ("sleeper_mass_kg", 130.0),
];

/// (file, excitation x, response x, seed) of the example's measured point and transfer
/// mobilities: 200 log-spaced frequencies 20 Hz – 2 kHz, 1 dB of noise.
const EXAMPLE_FILES: [(&str, f64, f64, u64); 2] = [
    ("point_mobility.csv", 0.0, 0.0, 1),
    ("transfer_mobility.csv", 0.0, 0.6, 2),
];

fn example_text(cfg: &TrackConfig, x: f64, xr: f64, seed: u64) -> String {
    let freqs = log_grid(200, 20.0, 2000.0);
    let at = Positions {
        x_excitation: x,
        x_response: xr,
        quantity: Quantity::Mobility,
    };
    let shape =
        SectionShape::from_config(cfg, Path::new("studies"), "studies/calibration.toml").unwrap();
    let track = response::track_of(cfg, &shape).unwrap();
    let h = response::responses(&track, &response::Grid::new(&[&freqs]), &[at])
        .unwrap()
        .remove(0);
    let h: Vec<C64> = synthetic::with_noise(&h, 1.0, seed);
    let mut buf = format!(
        "# Synthetic measured point/transfer mobility for the calibration example \
         (docs/calibration.md):\n# the model of studies/calibration.toml with {},\n\
         # excitation x = {x} m, response x = {xr} m, plus 1 dB of noise on the complex \
         logarithm, seed {seed}.\n# Regenerate: RAILIMPACT_REGENERATE=1 cargo test --test \
         calibration worked_example\n",
        EXAMPLE_TRUE
            .iter()
            .map(|(n, v)| format!("{n} = {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
    .into_bytes();
    write_csv(
        &mut buf,
        &[
            ("freq_hz", Column::F64(freqs)),
            ("re_m_per_ns", Column::F64(h.iter().map(|v| v.re).collect())),
            ("im_m_per_ns", Column::F64(h.iter().map(|v| v.im).collect())),
        ],
    )
    .unwrap();
    String::from_utf8(buf).unwrap()
}

/// The committed example files are the model's responses plus their seeded noise; with
/// `RAILIMPACT_REGENERATE=1` they are written afresh.
#[test]
fn worked_example_data_are_the_model_plus_seeded_noise() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let loaded = railimpact::study::load_study(&root.join("studies/calibration.toml")).unwrap();
    let cfg = with_values(&loaded.file.track, &EXAMPLE_TRUE);
    let regenerate = std::env::var_os("RAILIMPACT_REGENERATE").is_some();
    for (name, x, xr, seed) in EXAMPLE_FILES {
        let path = root.join("studies/data/calibration").join(name);
        let text = example_text(&cfg, x, xr, seed);
        if regenerate {
            fs::create_dir_all(path.parent().unwrap()).unwrap();
            fs::write(&path, &text).unwrap();
        }
        let committed = fs::read_to_string(&path).unwrap();
        assert!(
            committed == text,
            "{} differs from the model + noise",
            path.display()
        );
    }
}
