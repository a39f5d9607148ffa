//! The binary end to end: exit codes (0 ok, 1 some job failed, 2 bad input), bad input
//! writes nothing, `check` lists the jobs, `track receptance` writes its table.

use std::fs;
use std::process::Command;
mod common;
use common::{manifest, railimpact};

const LUMPED: &str = r#"[study]
name = "cli"

[grid]
speed_kmh = [60, 120]

[track]
kind = "lumped"

[simulation]
section_length_m = 1.0
green_duration_s = 0.1
"#;

#[test]
fn a_good_study_runs_and_reruns_with_exit_0() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    fs::write(&study, LUMPED).unwrap();
    let out = dir.path().join("out");
    let args = [
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--threads",
        "2",
    ];
    let first = railimpact(&args, &dir.path().join("cache"));
    assert_eq!(
        first.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    for f in [
        "runs.parquet",
        "force.parquet",
        "spectra.parquet",
        "manifest.json",
        "study.resolved.toml",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let runs = fs::read(out.join("runs.parquet")).unwrap();
    let manifest_before = fs::read(out.join("manifest.json")).unwrap();
    let again = railimpact(&args, &dir.path().join("cache"));
    assert_eq!(again.status.code(), Some(0));
    // A finished study reruns without writing: the manifest is the first run's.
    let manifest = manifest(&out);
    assert_eq!(manifest["jobs"]["cached"], 0, "{manifest}");
    assert_eq!(
        fs::read(out.join("manifest.json")).unwrap(),
        manifest_before
    );
    assert_eq!(fs::read(out.join("runs.parquet")).unwrap(), runs);
}

#[test]
fn bad_input_exits_2_names_file_field_and_reason_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "negative stiffness",
            LUMPED.replace(
                "kind = \"lumped\"",
                "kind = \"lumped\"\nlumped_stiffness_mn_per_m = -1",
            ),
            "track.lumped_stiffness_mn_per_m",
        ),
        (
            "unknown field",
            LUMPED.replace(
                "kind = \"lumped\"",
                "kind = \"lumped\"\nlumped_mas_kg = 200",
            ),
            "did you mean `lumped_mass_kg`",
        ),
        (
            "malformed TOML",
            LUMPED.replace("[grid]", "[grid"),
            "invalid TOML",
        ),
        (
            "wrong type",
            LUMPED.replace("[60, 120]", "[60, \"fast\"]"),
            "grid.speed_kmh[1]",
        ),
        (
            "section longer than the track",
            LUMPED
                .replace("kind = \"lumped\"", "kind = \"fe\"")
                .replace("section_length_m = 1.0", "section_length_m = 100.0"),
            "simulation.section_length_m",
        ),
    ];
    for (what, text, needle) in cases {
        let study = dir.path().join("bad.toml");
        fs::write(&study, &text).unwrap();
        let out = dir.path().join("out-bad");
        let r = railimpact(
            &[
                "run",
                study.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            &dir.path().join("cache"),
        );
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains("bad.toml") && err.contains(needle),
            "{what}: {err}"
        );
        assert!(!out.exists(), "{what}: wrote {}", out.display());
    }
    let r = railimpact(
        &["check", dir.path().join("missing.toml").to_str().unwrap()],
        &dir.path().join("cache"),
    );
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("missing.toml"));
    let r = railimpact(
        &["run", "x.toml", "--shard", "3/2"],
        &dir.path().join("cache"),
    );
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn a_failed_job_exits_1_and_the_others_are_written() {
    let dir = tempfile::tempdir().unwrap();
    // No rail beyond x = 0.8 m: the trailing run, which starts at +1 m, has nothing under
    // the wheel and fails; the facing run succeeds (it loses contact at the end).
    fs::write(
        dir.path().join("short.csv"),
        "x_m,wing_z_m,nose_z_m\n-2,0,\n0.8,0,\n0.9,,\n3,,\n",
    )
    .unwrap();
    let text = LUMPED
        .replace("speed_kmh = [60, 120]", "move = [\"facing\", \"trailing\"]")
        .replace(
            "[simulation]",
            "[crossing]\nkind = \"profile-1d\"\ntable = \"short.csv\"\n\n[simulation]\nsection_center_m = 0.5",
        );
    let study = dir.path().join("s.toml");
    fs::write(&study, text).unwrap();
    let out = dir.path().join("out");
    let r = railimpact(
        &[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        &dir.path().join("cache"),
    );
    assert_eq!(
        r.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let manifest = manifest(&out);
    assert_eq!(manifest["jobs"]["failed"], 1, "{manifest}");
    assert_eq!(manifest["jobs"]["ok"], 1, "{manifest}");
    // `status` reads the same folder: one done, one failed with its error, exit 1; per
    // shard of two, each shard holds one of them.
    let st = railimpact(
        &["status", out.to_str().unwrap(), "--shards", "2"],
        &dir.path().join("cache"),
    );
    let text = String::from_utf8_lossy(&st.stdout);
    assert_eq!(st.status.code(), Some(1), "{text}");
    assert!(
        text.contains("2 jobs, 1 done, 1 failed, 0 pending"),
        "{text}"
    );
    assert!(
        text.contains("shard 1/2: 1 jobs") && text.contains("shard 2/2: 1 jobs"),
        "{text}"
    );
    let failed: Vec<&str> = text.lines().filter(|l| l.starts_with("failed ")).collect();
    assert_eq!(failed.len(), 1, "{text}");
    assert!(
        failed[0].len() > "failed  ".len() + 20,
        "the error is shown: {text}"
    );
    assert!(text.trim_end().ends_with("incomplete"), "{text}");
}

#[test]
fn status_follows_a_sharded_run_to_completion() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    fs::write(&study, LUMPED).unwrap();
    let (out, cache) = (dir.path().join("out"), dir.path().join("cache"));
    let run = |shard: &str| {
        let r = railimpact(
            &[
                "run",
                study.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--quiet",
                "--shard",
                shard,
            ],
            &cache,
        );
        assert_eq!(
            r.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&r.stderr)
        );
    };
    let status = |cache: &std::path::Path| {
        let st = railimpact(&["status", out.to_str().unwrap(), "--shards", "2"], cache);
        (
            st.status.code(),
            String::from_utf8_lossy(&st.stdout).into_owned(),
        )
    };
    // Not a results folder: exit 2 naming it.
    let st = railimpact(&["status", dir.path().to_str().unwrap()], &cache);
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("study.resolved.toml"));
    run("1/2");
    let (code, text) = status(&cache);
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("2 jobs, 1 done, 0 failed, 1 pending"),
        "{text}"
    );
    assert!(
        text.contains("shard 1/2: 1 jobs, 1 done")
            && text.contains("shard 2/2: 1 jobs, 0 done, 0 failed, 1 pending"),
        "{text}"
    );
    assert_eq!(
        text.lines().filter(|l| l.starts_with("pending ")).count(),
        1,
        "{text}"
    );
    // The lumped track's Green's set is shared by both speeds: in the run's cache, nothing
    // is missing; an empty cache lacks it.
    assert!(!text.contains("missing cache entry"), "{text}");
    let empty = dir.path().join("empty-cache");
    fs::create_dir(&empty).unwrap();
    let (_, text) = status(&empty);
    assert!(text.contains("missing cache entry green/"), "{text}");
    run("2/2");
    let (code, text) = status(&cache);
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains("2 jobs, 2 done, 0 failed, 0 pending"),
        "{text}"
    );
    assert!(
        text.trim_end().ends_with("complete") && !text.contains("incomplete"),
        "{text}"
    );
}

#[test]
fn check_lists_jobs_and_receptance_writes_its_columns() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    fs::write(&study, LUMPED).unwrap();
    let r = railimpact(
        &["check", study.to_str().unwrap()],
        &dir.path().join("cache"),
    );
    assert_eq!(r.status.code(), Some(0));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.contains("2 jobs"), "{text}");
    let r = railimpact(
        &[
            "track",
            "receptance",
            study.to_str().unwrap(),
            "--x",
            "0",
            "--n",
            "3",
            "--fmin",
            "10",
            "--fmax",
            "1000",
        ],
        &dir.path().join("cache"),
    );
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let csv = String::from_utf8_lossy(&r.stdout);
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("freq_hz,re_m_per_n,im_m_per_n,magnitude_db")
    );
    // Lumped track at 10 Hz: α ≈ 1/K = 1/150 MN/m → −163.5 dB re 1 m/N.
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (first[3] - 20.0 * (1.0f64 / 150e6).log10()).abs() < 0.1,
        "{first:?}"
    );
    let pq = dir.path().join("r.parquet");
    let r = railimpact(
        &[
            "track",
            "receptance",
            study.to_str().unwrap(),
            "--x",
            "0",
            "--out",
            pq.to_str().unwrap(),
        ],
        &dir.path().join("cache"),
    );
    assert_eq!(r.status.code(), Some(0));
    assert!(pq.is_file());
    let r = railimpact(
        &[
            "track",
            "receptance",
            study.to_str().unwrap(),
            "--x",
            "0",
            "--out",
            "r.xlsx",
        ],
        &dir.path().join("cache"),
    );
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn a_killed_run_loses_no_finished_job_and_the_next_run_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let speeds: Vec<String> = (0..40).map(|i| format!("{}", 40 + 5 * i)).collect();
    let text = LUMPED
        .replace(
            "speed_kmh = [60, 120]",
            &format!("speed_kmh = [{}]", speeds.join(", ")),
        )
        .replace(
            "green_duration_s = 0.1",
            "green_duration_s = 0.1\noutput_every = 1",
        );
    let study = dir.path().join("s.toml");
    fs::write(&study, text).unwrap();
    let out = dir.path().join("out");
    let cache = dir.path().join("cache");
    let mut child = Command::new(env!("CARGO_BIN_EXE_railimpact"))
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            "1",
        ])
        .env("RAILIMPACT_CACHE", &cache)
        .spawn()
        .unwrap();
    // Kill (SIGKILL) as soon as a few jobs are on disk.
    let parts = out.join("parts");
    let t0 = std::time::Instant::now();
    loop {
        let n = fs::read_dir(&parts)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .filter(|e| {
                        let name = e.file_name().to_string_lossy().into_owned();
                        name.ends_with(".runs.parquet") && !name.starts_with('.')
                    })
                    .count()
            })
            .unwrap_or(0);
        if n >= 3 || t0.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    // Nothing half-written is visible: every file in parts/ that is not a temporary is complete.
    let r = railimpact(
        &[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        &cache,
    );
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let manifest = manifest(&out);
    let cached = manifest["jobs"]["cached"].as_u64().unwrap();
    assert!(
        cached >= 3,
        "jobs finished before the kill were kept: {manifest}"
    );
    assert_eq!(
        manifest["jobs"]["ok"].as_u64().unwrap() + cached,
        40,
        "{manifest}"
    );
}
