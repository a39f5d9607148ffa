//! Helpers shared by the integration tests (`mod common;` in a test file). Each test binary
//! uses a part of them, hence `dead_code` is allowed here.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use railimpact::contact::HertzContact;

/// A file of the test bank, `tests/data/<name>`.
pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The relative difference |a/b − 1|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

/// Runs the `railimpact` binary with `args`, its cache in `cache`.
pub fn railimpact(args: &[&str], cache: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railimpact"))
        .args(args)
        .env("RAILIMPACT_CACHE", cache)
        .output()
        .unwrap()
}

/// The `manifest.json` of a results folder.
pub fn manifest(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap()
}

/// The reference Hertz law: 1440 kN/mm linearised at the static load of 100 kN.
pub fn hertz() -> HertzContact {
    HertzContact::from_linear_stiffness(100e3, 1440e6).unwrap()
}

/// Semi-axis of a contact from the outermost two loaded cells on a half axis (s ≥ 0
/// increasing): the Hertzian p² is linear in s², extrapolated to zero.
pub fn edge(points: &[(f64, f64)]) -> f64 {
    let n = points.iter().rposition(|&(_, p)| p > 0.0).unwrap();
    let ((s1, p1), (s2, p2)) = (points[n - 1], points[n]);
    let (q1, q2) = (p1 * p1, p2 * p2);
    (s2 * s2 + q2 * (s2 * s2 - s1 * s1) / (q1 - q2)).sqrt()
}

/// An asymmetric V-shaped dip (down over 60 mm, up over 40 mm, slope `angle` down) at
/// 100 km/h, starting at 0.1 s: a crossing-like kinked excitation with broadband content.
pub fn dip(angle: f64) -> impl Fn(f64) -> f64 {
    let v = 100.0 / 3.6;
    move |t: f64| {
        let x = v * (t - 0.1);
        let depth = angle * 0.06;
        if x <= 0.0 || x >= 0.1 {
            0.0
        } else if x < 0.06 {
            -angle * x
        } else {
            -depth + depth * (x - 0.06) / 0.04
        }
    }
}

/// Flips one bit in the middle of the payload of the (only) entry of `kind` in the cache
/// at `root`, behind the cache's back.
pub fn corrupt_entry(root: &Path, kind: &str, mask: u8) {
    let entry = std::fs::read_dir(root.join(kind))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| !p.file_name().unwrap().to_str().unwrap().starts_with('.'))
        .unwrap();
    let data = entry.join("data.bin");
    let mut bytes = std::fs::read(&data).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= mask;
    std::fs::write(&data, &bytes).unwrap();
}

/// A crossing-like impact 0.36 s record at 20 µs under F0 = 100 kN (10 m at 100 km/h): a
/// 0.5 ms half-sine of 80 kN at 0.18 s followed by a 30 kN, 80 Hz (P2-like) decaying
/// oscillation and a 5 kN, 1.1 kHz ring-down: content in every band 50 Hz – 10 kHz.
pub fn impact_record() -> railimpact::interaction::SimulationResult {
    use std::f64::consts::PI;
    let (dt, f0) = (20e-6, 1e5);
    let n = (0.36_f64 / dt).round() as usize;
    let force_n = (0..n)
        .map(|i| {
            let s = i as f64 * dt - 0.18;
            let pulse = if (0.0..5e-4).contains(&s) {
                8e4 * (PI * s / 5e-4).sin()
            } else {
                0.0
            };
            let ring = if s > 0.0 {
                -3e4 * (-s / 0.01).exp() * (2.0 * PI * 80.0 * s).sin()
                    + 5e3 * (-s / 0.003).exp() * (2.0 * PI * 1100.0 * s).sin()
            } else {
                0.0
            };
            f0 + pulse + ring
        })
        .collect();
    railimpact::interaction::SimulationResult {
        force_n,
        dt_s: dt,
        static_load_n: f0,
        ..Default::default()
    }
}

/// The Python of the Parquet read-back tests: `RAILIMPACT_PYTHON`, else the venv's
/// (`RAILIMPACT_VENV`, default `.venv` of the repository) when it exists.
pub fn python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("RAILIMPACT_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let venv = std::env::var_os("RAILIMPACT_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv"));
    let p = venv.join("bin/python");
    p.exists().then_some(p)
}
