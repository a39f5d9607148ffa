//! Field-like spread (docs/field_spread.md): sampled grid axes, hollow-worn wheels on one
//! designed crossing, and the percentile summary.

mod common;

use std::fs;
use std::path::Path;
use std::process::Command;

use railimpact::pipeline::JobCrossing;
use railimpact::study::{expand, job_id, parse_study_str};

fn jobs_of(text: &str) -> Vec<railimpact::study::Job> {
    let loaded = parse_study_str(text, "s.toml", Path::new(".")).unwrap();
    expand(&loaded).unwrap()
}

const SAMPLED: &str = r#"
[grid]
speed_kmh = [60, 100]
"vehicle.lateral_shift_mm" = { normal = { mean = 0, sd = 2.5 }, n = 5, seed = 7 }
"vehicle.wheel_profile" = { choice = { values = ["S1002"] }, n = 3, seed = 1 }
"#;

#[test]
fn sampled_axes_cross_the_lists_with_reproducible_draws_and_ids() {
    let a = jobs_of(SAMPLED);
    assert_eq!(a.len(), 2 * 5 * 3);
    // Same file → same jobs (ids and values); every job its own id, even where the
    // drawn values repeat (choice over one value).
    let b = jobs_of(SAMPLED);
    let ids = |j: &[railimpact::study::Job]| j.iter().map(|j| j.id.clone()).collect::<Vec<_>>();
    assert_eq!(ids(&a), ids(&b));
    assert_eq!(
        a.iter()
            .map(|j| j.file.vehicle.lateral_shift_mm)
            .collect::<Vec<_>>(),
        b.iter()
            .map(|j| j.file.vehicle.lateral_shift_mm)
            .collect::<Vec<_>>()
    );
    let mut unique = ids(&a);
    unique.sort();
    unique.dedup();
    assert_eq!(
        unique.len(),
        a.len(),
        "draws of equal values are separate jobs"
    );
    // The sample index is part of the identity: not the plain job id of the parameters.
    assert!(a.iter().all(|j| j.id != job_id(&j.file)));
    // Draw k is the same value in every combination of the other axes.
    for j in &a {
        let k = j
            .samples
            .iter()
            .find(|(p, _)| p == "vehicle.lateral_shift_mm")
            .unwrap()
            .1;
        let first = a
            .iter()
            .find(|o| {
                o.samples
                    .iter()
                    .any(|(p, i)| p == "vehicle.lateral_shift_mm" && *i == k)
            })
            .unwrap();
        assert_eq!(
            j.file.vehicle.lateral_shift_mm,
            first.file.vehicle.lateral_shift_mm
        );
    }
    let shifts: Vec<f64> = (0..5)
        .map(|k| a[k * 3].file.vehicle.lateral_shift_mm)
        .collect();
    assert!(shifts.windows(2).all(|w| w[0] != w[1]), "{shifts:?}");
    // Another seed draws other values.
    let c = jobs_of(&SAMPLED.replace("seed = 7", "seed = 8"));
    assert_ne!(
        c[0].file.vehicle.lateral_shift_mm,
        a[0].file.vehicle.lateral_shift_mm
    );
    // A study without sampled axes keeps its plain ids.
    let plain = jobs_of("[grid]\nspeed_kmh = [60, 100]\n");
    assert!(plain
        .iter()
        .all(|j| j.id == job_id(&j.file) && j.samples.is_empty()));
}

#[test]
fn bad_distribution_tables_exit_2_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            "{ normal = { mean = 0, sd = -1 }, n = 5, seed = 1 }",
            "grid.vehicle.lateral_shift_mm.normal.sd",
        ),
        (
            "{ normal = { mean = 0, sd = 1 }, n = 0, seed = 1 }",
            "grid.vehicle.lateral_shift_mm.n",
        ),
        (
            "{ gauss = { mean = 0, sd = 1 }, n = 5, seed = 1 }",
            "grid.vehicle.lateral_shift_mm",
        ),
        (
            "{ normal = { mean = 0, sd = 1 }, n = 5 }",
            "grid.vehicle.lateral_shift_mm.seed",
        ),
    ];
    // A good one: `check` says the axis is drawn.
    let path = tmp.path().join("good.toml");
    fs::write(
        &path,
        "[grid]\n\"vehicle.lateral_shift_mm\" = { normal = { mean = 0, sd = 1 }, n = 4, seed = 1 }\n",
    )
    .unwrap();
    let out = common::railimpact(&["check", path.to_str().unwrap()], tmp.path());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("vehicle_lateral_shift_mm (4 draws)"),
        "{text}"
    );
    for (axis, field) in cases {
        let path = tmp.path().join("s.toml");
        fs::write(
            &path,
            format!("[grid]\n\"vehicle.lateral_shift_mm\" = {axis}\n"),
        )
        .unwrap();
        let out = common::railimpact(&["check", path.to_str().unwrap()], tmp.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{axis}: {err}");
        assert!(
            err.contains(field) && err.contains("s.toml"),
            "{axis}: {err}"
        );
    }
}

/// The generic crossing designed for the new S1002 at zero shift, met by `wheel`'s lines
/// of `[vehicle]`.
fn crossing(vehicle: &str) -> JobCrossing {
    let (vehicle, crossing) = vehicle.split_once("[crossing]").unwrap_or((vehicle, ""));
    let text = format!(
        "[crossing]\nkind = \"generic\"\ndip_angle_mrad = 12\n{crossing}\n[vehicle]\n{vehicle}\n"
    );
    let loaded = parse_study_str(&text, "s.toml", Path::new(".")).unwrap();
    JobCrossing::from_study(&loaded.file, &loaded.dir, "s.toml").unwrap()
}

fn dip(c: &JobCrossing) -> f64 {
    c.dip
        .as_ref()
        .expect("a usable transition")
        .estimated_dip_angle_mrad
}

#[test]
fn one_designed_crossing_many_wheels_and_hollow_wheels_dip_more() {
    let new = crossing("");
    let centred = crossing("wheel_hollow_depth_mm = 2.0\nwheel_hollow_width_mm = 40");
    let gauge_side = crossing(
        "wheel_hollow_depth_mm = 2.0\nwheel_hollow_width_mm = 40\nwheel_hollow_centre_mm = -15",
    );
    let shifted = crossing("lateral_shift_mm = 3.0");
    // Every wheel runs over the geometry designed for the design wheel.
    assert_eq!(new.design, centred.design);
    assert_eq!(new.design, gauge_side.design);
    assert_eq!(new.design, shifted.design);
    // The design wheel's own trajectory has the design's dip angle.
    assert!((dip(&new) - 12.0).abs() < 0.1, "{}", dip(&new));
    // On plain rail a band wider than the rail crown's contact carries the wheel on its flat
    // bottom: the datum sits lower by exactly the depth. A narrow deep band is held by its
    // edges: lower by less than the depth.
    let z0 = |c: &JobCrossing| c.heights.z[0][0].unwrap();
    let wide = crossing("wheel_hollow_depth_mm = 2.0\nwheel_hollow_width_mm = 100");
    assert!(
        ((z0(&new) - z0(&wide)) - 2e-3).abs() < 1e-8,
        "{} {}",
        z0(&new),
        z0(&wide)
    );
    let drop = z0(&new) - z0(&centred);
    assert!(drop > 0.0 && drop < 2e-3, "{drop}");
    // A band reaching the nose's first contact on the gauge side: the unworn field side
    // (the false flange) holds the wheel up on the wing rail while the worn band meets the
    // nose lower down, so the load passes later and the wheel dips more.
    assert!(
        dip(&gauge_side) > dip(&new) + 2.0,
        "gauge-side hollow {} new {}",
        dip(&gauge_side),
        dip(&new)
    );
    let xt = |c: &JobCrossing| c.dip.as_ref().unwrap().transition_x_m;
    assert!(
        xt(&gauge_side) > xt(&new) + 0.05,
        "{} {}",
        xt(&gauge_side),
        xt(&new)
    );
    // A band centred on the datum: at the transfer both contacts lie outside it (the wing's
    // on the field side, the nose's on the gauge side), so the dip barely changes.
    assert!((dip(&centred) - dip(&new)).abs() < 0.5, "{}", dip(&centred));
    // A shifted wheel sees another dip on the same crossing; designing for its own shift
    // gives the target back.
    assert!(
        (dip(&shifted) - dip(&new)).abs() > 0.05,
        "{}",
        dip(&shifted)
    );
    let own = crossing("lateral_shift_mm = 3.0\n[crossing]\ndesign_lateral_shift_mm = 3.0");
    assert_ne!(own.design, new.design);
    assert!((dip(&own) - 12.0).abs() < 0.1, "{}", dip(&own));
}

#[test]
fn a_folder_of_profiles_is_an_axis_and_measured_profiles_wear_too() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("profiles");
    fs::create_dir(&dir).unwrap();
    fs::copy(common::data("MBench_S1002_v3.prw"), dir.join("b_s1002.prw")).unwrap();
    fs::copy(common::data("circ_r100.prw"), dir.join("a_circle.prw")).unwrap();
    fs::write(dir.join("notes.md"), "not a profile").unwrap();
    let text = "[grid]\n\"vehicle.wheel_profile\" = { folder = \"profiles\" }\n";
    let loaded = parse_study_str(text, "s.toml", tmp.path()).unwrap();
    let jobs = expand(&loaded).unwrap();
    let profiles: Vec<&str> = jobs
        .iter()
        .map(|j| j.file.vehicle.wheel_profile.as_str())
        .collect();
    assert_eq!(profiles, ["profiles/a_circle.prw", "profiles/b_s1002.prw"]);
    // An empty or missing folder is refused, naming the field.
    fs::create_dir(tmp.path().join("empty")).unwrap();
    for folder in ["empty", "absent"] {
        let text = format!("[grid]\n\"vehicle.wheel_profile\" = {{ folder = \"{folder}\" }}\n");
        match parse_study_str(&text, "s.toml", tmp.path()) {
            Err(railimpact::Error::Input { field, .. }) => {
                assert_eq!(field, "grid.vehicle.wheel_profile.folder")
            }
            other => panic!("{folder}: {other:?}"),
        }
    }
    // The SIMPACK S1002 hollow-worn: the depth at the datum is the parameter.
    let p = railimpact::geometry::load_profile_as(
        common::data("MBench_S1002_v3.prw"),
        railimpact::geometry::ProfileKind::Wheel,
    )
    .unwrap();
    let worn = railimpact::geometry::wear::hollow_worn(&p, 1.5e-3, 0.05, 0.0).unwrap();
    let depth = worn.z_at(0.0).unwrap() - p.z_at(0.0).unwrap();
    assert!((depth - 1.5e-3).abs() < 1e-9, "{depth}");
}

#[test]
fn a_sampled_study_runs_into_a_percentile_summary_that_numpy_agrees_with() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("spread.toml");
    fs::write(
        &study,
        r#"[study]
name = "spread"
[grid]
move = ["facing", "trailing"]
"vehicle.static_load_kn" = { normal = { mean = 100, sd = 10 }, n = 7, seed = 3 }
[track]
kind = "lumped"
[crossing]
kind = "profile-1d"
[simulation]
section_length_m = 1.0
green_duration_s = 0.1
"#,
    )
    .unwrap();
    let out = tmp.path().join("out");
    let cache = tmp.path().join("cache");
    let run = common::railimpact(
        &[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        &cache,
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(out.join("summary.parquet").is_file());
    // The report draws the distributions; the dip figure needs a 3-D crossing.
    assert!(out.join("plots/spread_ecdf.png").is_file());
    assert!(!out.join("plots/dip_shift.png").exists());
    let s = common::railimpact(
        &[
            "summary",
            out.to_str().unwrap(),
            "--quantity",
            "peak_force_n",
            "--csv",
        ],
        &cache,
    );
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    let text = String::from_utf8_lossy(&s.stdout);
    let lines: Vec<&str> = text.lines().collect();
    // Header and one line per move: the sampled load is summarised, not a group.
    assert_eq!(lines.len(), 3, "{text}");
    assert!(lines[0].starts_with("speed_kmh,dip_angle_mrad,move,wheel,contact,quantity,count"));
    assert!(lines[1].contains(",facing,") && lines[1].contains(",peak_force_n,7,"));
    // One thread: the same jobs (draws), the same results.
    let out1 = tmp.path().join("out1");
    let one = common::railimpact(
        &[
            "run",
            study.to_str().unwrap(),
            "--out",
            out1.to_str().unwrap(),
            "--quiet",
            "--threads",
            "1",
            "--no-plots",
        ],
        &cache,
    );
    assert!(
        one.status.success(),
        "{}",
        String::from_utf8_lossy(&one.stderr)
    );
    let s1 = common::railimpact(&["summary", out1.to_str().unwrap(), "--csv"], &cache);
    let s2 = common::railimpact(&["summary", out.to_str().unwrap(), "--csv"], &cache);
    assert_eq!(s1.stdout, s2.stdout);
    let bad = common::railimpact(&["summary", tmp.path().to_str().unwrap()], &cache);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("runs.parquet"));

    let Some(py) = common::python() else {
        if std::env::var("RAILIMPACT_SKIP_PYTHON").as_deref() == Ok("1") {
            eprintln!("SKIPPED: Python percentile check (RAILIMPACT_SKIP_PYTHON=1)");
            return;
        }
        panic!("no Python venv: run scripts/pyenv or set RAILIMPACT_PYTHON");
    };
    let script = r#"
import sys, numpy as np, pyarrow.parquet as pq
d = sys.argv[1]
runs = pq.read_table(f"{d}/runs.parquet").to_pylist()
summ = pq.read_table(f"{d}/summary.parquet").to_pylist()
assert "vehicle_static_load_kn_sample" in runs[0], runs[0].keys()
assert "vehicle_static_load_kn" not in summ[0] and "move" in summ[0]
n = 0
for row in summ:
    vals = [r[row["quantity"]] for r in runs
            if r["move"] == row["move"] and r["status"] == "ok" and r[row["quantity"]] is not None]
    assert row["count"] == len(vals), row
    if not vals:
        continue
    want = [np.mean(vals), *np.percentile(vals, [5, 50, 95]), np.max(vals)]
    got = [row[k] for k in ("mean", "p5", "p50", "p95", "max")]
    assert np.allclose(got, want, rtol=1e-12, atol=0), (row["quantity"], got, want)
    n += 1
print(n)
"#;
    let py_out = Command::new(py)
        .args(["-c", script, out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        py_out.status.success(),
        "{}",
        String::from_utf8_lossy(&py_out.stderr)
    );
    let checked: usize = String::from_utf8_lossy(&py_out.stdout)
        .trim()
        .parse()
        .unwrap();
    assert!(checked >= 4, "{checked} quantities compared");
}
