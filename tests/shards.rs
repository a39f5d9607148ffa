//! Shards and the cluster path without a cluster: every job in exactly one shard (a property
//! test over random grids), the tables completed by `railimpact consolidate` after shards
//! that died before their own consolidation, and `railimpact slurm` (the scripts it prints,
//! bad input, submission through a stand-in `sbatch`). The same path on a real Slurm:
//! `scripts/test-slurm`.

use std::collections::{BTreeSet, HashMap};
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use proptest::prelude::*;
use railimpact::engine::{self, slurm};
use railimpact::store::{parts::read_consolidated_runs, RunRow, FORCE_FILE, PARTS_DIR};
use railimpact::study;

mod common;
use common::railimpact;

/// Six jobs on the lumped track, two per shard of three.
const STUDY: &str = r#"[study]
name = "shards"

[grid]
speed_kmh = [60, 100, 140]
move = ["facing", "trailing"]

[track]
kind = "lumped"

[simulation]
section_length_m = 1.0
green_duration_s = 0.1
"#;

fn jobs_of(text: &str) -> Vec<study::Job> {
    let loaded = study::parse_study_str(text, "s.toml", Path::new(".")).unwrap();
    study::expand(&loaded).unwrap()
}

/// A study text with the given grid values (speeds, dip angles, moves, pad stiffnesses).
fn grid_study(speeds: &[u32], dips: &[u32], moves: &[&str], pads: &[u32]) -> String {
    let list = |v: &[u32]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let moves: Vec<String> = moves.iter().map(|m| format!("\"{m}\"")).collect();
    format!(
        "[study]\nname = \"p\"\n\n[grid]\nspeed_kmh = [{}]\ndip_angle_mrad = [{}]\n\
         move = [{}]\ntrack.pad_stiffness_kn_per_mm = [{}]\n",
        list(speeds),
        list(dips),
        moves.join(", "),
        list(pads)
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// For N = 1…7, the shards `run --shard I/N` selects hold every job exactly once, in
    /// study order, and shard I holds the jobs `railimpact slurm` assigns to task I.
    #[test]
    fn every_job_is_in_exactly_one_shard(
        speeds in proptest::collection::btree_set(40u32..250, 1..5),
        dips in proptest::collection::btree_set(5u32..40, 1..3),
        both_moves in any::<bool>(),
        pads in proptest::collection::btree_set(100u32..2000, 1..3),
    ) {
        let speeds: Vec<u32> = speeds.into_iter().collect();
        let dips: Vec<u32> = dips.into_iter().collect();
        let pads: Vec<u32> = pads.into_iter().collect();
        let moves: &[&str] = if both_moves { &["facing", "trailing"] } else { &["facing"] };
        let jobs = jobs_of(&grid_study(&speeds, &dips, moves, &pads));
        prop_assert_eq!(jobs.len(), speeds.len() * dips.len() * moves.len() * pads.len());
        for n in 1..=7 {
            let mut seen: HashMap<&str, usize> = HashMap::new();
            for i in 1..=n {
                let shard = engine::select_shard(&jobs, Some((i, n))).unwrap();
                let positions: Vec<usize> = shard
                    .iter()
                    .map(|j| jobs.iter().position(|k| k.id == j.id).unwrap())
                    .collect();
                prop_assert!(positions.windows(2).all(|w| w[0] < w[1]), "study order");
                for j in shard {
                    *seen.entry(j.id.as_str()).or_default() += 1;
                    prop_assert_eq!(engine::shard_of(j.index, n), i);
                }
            }
            prop_assert_eq!(seen.len(), jobs.len(), "N = {}: a job in no shard", n);
            prop_assert!(seen.values().all(|&c| c == 1), "N = {}: a job in two shards", n);
            // With nothing done, the array holds exactly the shards that have a job.
            let tasks = slurm::shards_to_run(&jobs, n, &BTreeSet::new());
            prop_assert_eq!(tasks, (1..=n.min(jobs.len())).collect::<Vec<_>>());
        }
    }
}

fn ok(out: &Output) -> String {
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `railimpact run` of one shard; `die_at_consolidation`: the process fails where its
/// consolidation writes the tables (as a node killed then would), after its parts.
fn run_shard(study: &Path, out: &Path, cache: &Path, shard: &str, die_at_consolidation: bool) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_railimpact"));
    cmd.args([
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .args(["--shard", shard, "--threads", "1", "--quiet", "--no-plots"])
    .env("RAILIMPACT_CACHE", cache);
    if die_at_consolidation {
        cmd.env("RAILIMPACT_FAULT", "enospc@consolidate.tables#1");
    }
    let r = cmd.output().unwrap();
    let code = r.status.code();
    if die_at_consolidation {
        assert_ne!(code, Some(0), "the consolidation should have failed");
    } else {
        assert_eq!(code, Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    }
}

/// The rows of `runs.parquet` without their wall times.
fn rows(dir: &Path) -> Vec<RunRow> {
    let mut rows = read_consolidated_runs(dir).unwrap();
    for r in &mut rows {
        r.elapsed_s = 0.0;
    }
    rows
}

fn parts_of(dir: &Path) -> usize {
    fs::read_dir(dir.join(PARTS_DIR))
        .map(|d| {
            d.filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".runs.parquet")
            })
            .count()
        })
        .unwrap_or(0)
}

fn status(out: &Path, cache: &Path) -> (Option<i32>, String) {
    let r = railimpact(
        &["status", out.to_str().unwrap(), "--shards", "3", "--all"],
        cache,
    );
    (
        r.status.code(),
        String::from_utf8_lossy(&r.stdout).into_owned(),
    )
}

#[test]
fn consolidation_after_dead_shards_completes_the_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("shards.toml");
    fs::write(&study, STUDY).unwrap();
    let cache = tmp.path().join("cache");
    let single = tmp.path().join("single");
    ok(&railimpact(
        &[
            "run",
            study.to_str().unwrap(),
            "--out",
            single.to_str().unwrap(),
            "--quiet",
            "--no-plots",
        ],
        &cache,
    ));

    // Shard 1 completes; shard 3 dies after its jobs, before its consolidation; shard 2
    // never runs.
    let out = tmp.path().join("out");
    run_shard(&study, &out, &cache, "1/3", false);
    run_shard(&study, &out, &cache, "3/3", true);
    assert_eq!(parts_of(&out), 2, "shard 3's jobs are parts");
    assert_eq!(rows(&out).len(), 2, "the tables hold shard 1 only");

    // The dependent job: consolidate, then status.
    let text = ok(&railimpact(
        &["consolidate", out.to_str().unwrap(), "--no-plots"],
        &cache,
    ));
    assert!(
        text.contains("4 jobs (4 ok, 0 failed), 2 from parts"),
        "{text}"
    );
    assert_eq!(parts_of(&out), 0);
    assert_eq!(rows(&out).len(), 4);
    let (code, text) = status(&out, &cache);
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("shard 1/3: 2 jobs, 2 done")
            && text.contains("shard 2/3: 2 jobs, 0 done, 0 failed, 2 pending")
            && text.contains("shard 3/3: 2 jobs, 2 done"),
        "{text}"
    );
    let jobs = jobs_of(STUDY);
    let shard2: Vec<&str> = engine::select_shard(&jobs, Some((2, 3)))
        .unwrap()
        .iter()
        .map(|j| j.id.as_str())
        .collect();
    for id in &shard2 {
        assert!(text.contains(&format!("pending {id}")), "{id}: {text}");
    }
    // Consolidating again changes nothing.
    let again = ok(&railimpact(
        &["consolidate", out.to_str().unwrap(), "--no-plots"],
        &cache,
    ));
    assert!(again.contains("already"), "{again}");

    // The resubmitted shard dies the same way; the dependent job completes the tables.
    run_shard(&study, &out, &cache, "2/3", true);
    ok(&railimpact(
        &["consolidate", out.to_str().unwrap(), "--no-plots"],
        &cache,
    ));
    let (code, text) = status(&out, &cache);
    assert_eq!(code, Some(0), "{text}");
    assert_eq!(rows(&out), rows(&single), "runs.parquet row for row");
    assert_eq!(
        fs::read(out.join(FORCE_FILE)).unwrap(),
        fs::read(single.join(FORCE_FILE)).unwrap(),
        "force.parquet byte for byte"
    );
}

#[test]
fn consolidate_refuses_a_folder_that_is_not_a_results_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let r = railimpact(
        &["consolidate", tmp.path().to_str().unwrap(), "--no-plots"],
        &tmp.path().join("cache"),
    );
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("study.resolved.toml"));
}

/// `railimpact slurm` with `args` after the study; the stand-in `sbatch` folder first on
/// PATH when given.
fn slurm_cmd(dir: &Path, study: &Path, args: &[&str], sbatch_dir: Option<&Path>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_railimpact"));
    cmd.arg("slurm")
        .arg(study)
        .args(args)
        .current_dir(dir)
        .env("RAILIMPACT_CACHE", dir.join("cache"));
    if let Some(bin) = sbatch_dir {
        let path = std::env::var("PATH").unwrap_or_default();
        cmd.env("PATH", format!("{}:{path}", bin.display()));
    }
    cmd.output().unwrap()
}

#[test]
fn slurm_prints_a_submission_script_with_absolute_paths() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().canonicalize().unwrap();
    fs::write(dir.join("s.toml"), STUDY).unwrap();
    let text = ok(&slurm_cmd(
        &dir,
        Path::new("s.toml"),
        &["--tasks", "3", "--partition", "long", "--time", "02:00:00"],
        None,
    ));
    let bin = Path::new(env!("CARGO_BIN_EXE_railimpact"))
        .canonicalize()
        .unwrap();
    let out = dir.join("results/shards");
    for want in [
        format!(
            "exec '{}' run '{}'",
            bin.display(),
            dir.join("s.toml").display()
        ),
        format!("--out '{}'", out.display()),
        format!("--cache '{}'", dir.join("cache").display()),
        "'--array=1-3'".into(),
        "'--partition=long'".into(),
        "'--time=02:00:00'".into(),
        "'--cpus-per-task=2'".into(),
        r#"--shard "${SLURM_ARRAY_TASK_ID}/3""#.into(),
        r#"--threads "${SLURM_CPUS_PER_TASK:-2}""#.into(),
        r#"--dependency=afterany:"$array_id""#.into(),
        format!("'{}' consolidate '{}'", bin.display(), out.display()),
        format!("'{}' status '{}' --shards 3", bin.display(), out.display()),
        format!("'--output={}/slurm/shards-%A_%a.log'", out.display()),
    ] {
        assert!(text.contains(&want), "missing {want} in\n{text}");
    }
    assert!(!out.exists(), "printing writes nothing");
    // The printed script is valid bash.
    let check = Command::new("bash")
        .args(["-n", "-c", &text])
        .output()
        .unwrap();
    assert!(check.status.success(), "{text}");
}

#[test]
fn slurm_refuses_a_bad_study_or_option_with_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let bad = STUDY.replace("kind = \"lumped\"", "kind = \"lumpy\"");
    fs::write(dir.join("bad.toml"), bad).unwrap();
    let r = slurm_cmd(dir, Path::new("bad.toml"), &["--tasks", "3"], None);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("track.kind"),
        "{err}"
    );
    assert!(r.stdout.is_empty(), "no script for a bad study");

    fs::write(dir.join("s.toml"), STUDY).unwrap();
    for (args, option) in [
        (&["--tasks", "0"][..], "--tasks"),
        (&["--tasks", "2", "--time", "2h"][..], "--time"),
        (
            &["--tasks", "2", "--cpus-per-task", "0"][..],
            "--cpus-per-task",
        ),
        (&["--tasks", "2", "--partition", "a b"][..], "--partition"),
        (&["--tasks", "2", "--out", "res%j"][..], "--out"),
    ] {
        let r = slurm_cmd(dir, Path::new("s.toml"), args, None);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(option), "{args:?}: {err}");
        assert!(r.stdout.is_empty());
    }
}

/// A stand-in `sbatch` that records each call (arguments, then the script) in `calls/`
/// and answers `--parsable` with job ids 41, 42, …
fn fake_sbatch(dir: &Path) -> std::path::PathBuf {
    let bin = dir.join("bin");
    fs::create_dir_all(&bin).unwrap();
    let calls = dir.join("calls");
    fs::create_dir_all(&calls).unwrap();
    let script = format!(
        "#!/usr/bin/env bash\nset -eu\nn=$(ls '{c}' | wc -l)\nid=$((41 + n / 2))\n\
         printf '%s\\n' \"$@\" > '{c}'/$id.args\ncat > '{c}'/$id.sh\necho \"$id;cluster\"\n",
        c = calls.display()
    );
    let path = bin.join("sbatch");
    fs::write(&path, script).unwrap();
    use std::os::unix::fs::PermissionsExt;
    fs::set_permissions(&path, fs::Permissions::from_mode(0o755)).unwrap();
    bin
}

#[test]
fn slurm_submits_the_array_then_the_dependent_job_and_only_unfinished_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().canonicalize().unwrap();
    fs::write(dir.join("s.toml"), STUDY).unwrap();
    let bin = fake_sbatch(&dir);
    let out = dir.join("res");
    let args = ["--tasks", "3", "--out", "res", "--no-plots", "--submit"];
    let text = ok(&slurm_cmd(&dir, Path::new("s.toml"), &args, Some(&bin)));
    assert!(
        text.contains("submitted array job 41 (tasks 1-3) and consolidation job 42 (afterany:41)"),
        "{text}"
    );
    let calls = dir.join("calls");
    let array_args = fs::read_to_string(calls.join("41.args")).unwrap();
    let dep_args = fs::read_to_string(calls.join("42.args")).unwrap();
    assert!(array_args.lines().any(|l| l == "--parsable"));
    assert!(
        array_args.lines().any(|l| l == "--array=1-3"),
        "{array_args}"
    );
    assert!(
        dep_args.lines().any(|l| l == "--dependency=afterany:41"),
        "{dep_args}"
    );
    let consolidate = fs::read_to_string(calls.join("42.sh")).unwrap();
    assert!(consolidate.contains(" consolidate ") && consolidate.contains("--no-plots"));
    assert!(
        out.join("slurm").is_dir(),
        "the log folder is made before submitting"
    );

    // Shard 2 completed (as by its array task): a resubmission holds shards 1 and 3.
    run_shard(&dir.join("s.toml"), &out, &dir.join("cache"), "2/3", false);
    fs::remove_dir_all(&calls).unwrap();
    fs::create_dir_all(&calls).unwrap();
    let text = ok(&slurm_cmd(&dir, Path::new("s.toml"), &args, Some(&bin)));
    assert!(text.contains("(tasks 1,3)"), "{text}");
    let array_args = fs::read_to_string(calls.join("41.args")).unwrap();
    assert!(
        array_args.lines().any(|l| l == "--array=1,3"),
        "{array_args}"
    );

    // A failing sbatch is an error, not a silent success.
    fs::write(
        bin.join("sbatch"),
        "#!/bin/sh\necho 'no partition' >&2\nexit 1\n",
    )
    .unwrap();
    let r = slurm_cmd(&dir, Path::new("s.toml"), &args, Some(&bin));
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("no partition"));
}

/// The process state letter from `/proc/<pid>/stat` (`T`: stopped).
fn proc_state(pid: u32) -> Option<char> {
    let stat = fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    stat.rsplit_once(") ")?.1.chars().next()
}

/// A results folder with two jobs in the tables and two in parts (shard 3 died before its
/// consolidation).
fn folder_with_parts(tmp: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let study = tmp.join("shards.toml");
    fs::write(&study, STUDY).unwrap();
    let (out, cache) = (tmp.join("out"), tmp.join("cache"));
    run_shard(&study, &out, &cache, "1/3", false);
    run_shard(&study, &out, &cache, "3/3", true);
    assert_eq!(parts_of(&out), 2);
    (out, cache)
}

fn consolidate_cmd(out: &Path, cache: &Path) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_railimpact"));
    cmd.args(["consolidate", out.to_str().unwrap(), "--no-plots"])
        .env("RAILIMPACT_CACHE", cache)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    cmd
}

#[test]
fn the_lock_of_a_killed_consolidation_is_taken_over_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, cache) = folder_with_parts(tmp.path());
    // A consolidation killed while it holds the lock (stopped at its fault point, then
    // SIGKILLed) leaves the lock file behind, naming a pid that is gone.
    let mut child = consolidate_cmd(&out, &cache)
        .env("RAILIMPACT_FAULT", "stop@consolidate.tables#1")
        .spawn()
        .unwrap();
    let t = std::time::Instant::now();
    while proc_state(child.id()) != Some('T') {
        assert!(t.elapsed().as_secs() < 60, "never reached its fault point");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let lock = out.join(PARTS_DIR).join(".lock");
    let owner = fs::read_to_string(&lock).expect("a killed holder leaves its lock file");
    assert!(owner.contains(&format!("pid={} ", child.id())), "{owner}");

    // The next consolidation takes it over at once (the default timeout is minutes) and
    // says so on stderr.
    let t = std::time::Instant::now();
    let r = consolidate_cmd(&out, &cache).output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(0), "{err}");
    assert!(t.elapsed().as_secs() < 60);
    assert!(
        err.contains("taking over a stale lock") && err.contains("no longer runs"),
        "{err}"
    );
    assert_eq!(rows(&out).len(), 4);
    assert!(!lock.exists(), "released at the end");
}

#[test]
fn a_live_lock_makes_another_process_wait() {
    use railimpact::io::lock::{FileLock, LockOptions};
    let tmp = tempfile::tempdir().unwrap();
    let (out, cache) = folder_with_parts(tmp.path());
    // Held by this process with a 1 s timeout, its heartbeat running; the other process
    // uses the same timeout, and must still wait for the release, well past it.
    let opts = LockOptions::with_stale_after(std::time::Duration::from_secs(1));
    let held = FileLock::acquire(&out.join(PARTS_DIR).join(".lock"), opts).unwrap();
    let mut child = consolidate_cmd(&out, &cache)
        .env("RAILIMPACT_LOCK_TIMEOUT", "1")
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(4));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the other process went ahead while the lock was held"
    );
    assert_eq!(
        rows(&out).len(),
        2,
        "nothing consolidated under a held lock"
    );
    drop(held);
    let r = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(0), "{err}");
    assert!(err.contains("waiting for the lock"), "{err}");
    assert!(!err.contains("taking over"), "{err}");
    assert_eq!(rows(&out).len(), 4);
}

#[test]
fn a_runs_file_without_its_force_file_is_debris_and_a_part_being_written_is_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, cache) = folder_with_parts(tmp.path());
    let parts = out.join(PARTS_DIR);
    let mut ids: Vec<String> = fs::read_dir(&parts)
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            name.strip_suffix(".runs.parquet").map(str::to_owned)
        })
        .collect();
    ids.sort();
    let (debris, writing) = (&ids[0], &ids[1]);
    // What a consolidation leaves when it deletes a part's force file while a second writer
    // of that job replaces the other two; and a part whose runs file is not yet written.
    fs::remove_file(parts.join(format!("{debris}.force.parquet"))).unwrap();
    fs::remove_file(parts.join(format!("{writing}.runs.parquet"))).unwrap();
    let text = ok(&railimpact(
        &["consolidate", out.to_str().unwrap(), "--no-plots"],
        &cache,
    ));
    assert!(
        text.contains(&format!("incomplete parts kept: {writing}")),
        "{text}"
    );
    let left: BTreeSet<String> = fs::read_dir(&parts)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let expected: BTreeSet<String> = ["force", "spectra", "passby", "passby_history"]
        .iter()
        .map(|t| format!("{writing}.{t}.parquet"))
        .collect();
    assert_eq!(left, expected);
}
