//! The engine end to end on small studies: tables and their rows, resume (rerun, shards),
//! failure isolation, sharing of the Green's function sets, determinism across thread
//! counts. Studies are written into temporary folders; each test has its own cache.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use railimpact::cache::Cache;
use railimpact::engine::{available_threads, plot_after_run, run_study, RunOptions, RunReport};
use railimpact::store::decode::{force_from_batch, runs_from_batch};
use railimpact::store::parquet_io::{open, read, row_group_jobs};
use railimpact::store::{
    ExtraValue, ForceRows, JobStatus, PassByRow, RunRow, FORCE_FILE, PASSBY_FILE,
    PASSBY_HISTORY_FILE, RUNS_FILE, SPECTRA_FILE, SUMMARY_FILE,
};
use railimpact::study::{expand, load_study, parse_study_str, LoadedStudy};
mod common;
use common::manifest;

/// A study on the lumped track with a 1 m section (fast); `crossing` and `sim` are extra
/// lines of those tables.
fn lumped(name: &str, grid: &str, crossing: &str, sim: &str) -> String {
    format!(
        r#"[study]
name = "{name}"

[grid]
{grid}

[track]
kind = "lumped"

[crossing]
kind = "profile-1d"
{crossing}

[simulation]
section_length_m = 1.0
green_duration_s = 0.1
{sim}
"#
    )
}

/// Writes `text` as `<dir>/<name>.toml` and loads it.
fn study(dir: &Path, name: &str, text: &str) -> LoadedStudy {
    let path = dir.join(format!("{name}.toml"));
    fs::write(&path, text).unwrap();
    load_study(&path).unwrap()
}

fn opts(out: &Path, cache: &Arc<Cache>, threads: usize) -> RunOptions {
    RunOptions {
        out_dir: out.to_path_buf(),
        cache: Arc::clone(cache),
        threads,
        shard: None,
        quiet: true,
    }
}

fn cache(dir: &Path) -> Arc<Cache> {
    Arc::new(Cache::open(dir).unwrap())
}

fn run(loaded: &LoadedStudy, o: &RunOptions) -> RunReport {
    let r = run_study(loaded, o).unwrap();
    assert_eq!(r.total, r.ok + r.failed + r.skipped, "{r:?}");
    r
}

fn runs(out: &Path) -> Vec<RunRow> {
    let path = out.join(RUNS_FILE);
    let schema = open(&path).unwrap().schema().clone();
    read(&path, None, &schema)
        .unwrap()
        .iter()
        .flat_map(|b| runs_from_batch(b).unwrap())
        .collect()
}

/// The force rows of each job, in file order.
fn forces(out: &Path) -> Vec<(String, ForceRows)> {
    let path = out.join(FORCE_FILE);
    let schema = open(&path).unwrap().schema().clone();
    let mut all: Vec<(String, ForceRows)> = Vec::new();
    for (i, job) in row_group_jobs(&path).unwrap().into_iter().enumerate() {
        for b in read(&path, Some(vec![i]), &schema).unwrap() {
            let f = force_from_batch(&b).unwrap();
            match all.last_mut() {
                Some((id, rows)) if *id == job => {
                    rows.t_s.extend(f.t_s);
                    rows.x_m.extend(f.x_m);
                    rows.force_n.extend(f.force_n);
                    rows.force_wing_n.extend(f.force_wing_n);
                    rows.force_nose_n.extend(f.force_nose_n);
                    rows.wheel_z_m.extend(f.wheel_z_m);
                    rows.rail_z_m.extend(f.rail_z_m);
                }
                _ => all.push((job.clone(), f)),
            }
        }
    }
    all
}

fn extra<'a>(row: &'a RunRow, name: &str) -> Option<&'a ExtraValue> {
    row.extra.iter().find(|(n, _)| n == name).map(|(_, v)| v)
}

fn ids(loaded: &LoadedStudy) -> Vec<String> {
    expand(loaded).unwrap().into_iter().map(|j| j.id).collect()
}

fn files(out: &Path) -> Vec<Vec<u8>> {
    ["runs.parquet", "force.parquet", "spectra.parquet"]
        .map(|f| fs::read(out.join(f)).unwrap())
        .to_vec()
}

/// Rows without their wall times.
fn timeless(mut rows: Vec<RunRow>) -> Vec<RunRow> {
    for r in &mut rows {
        r.elapsed_s = 0.0;
    }
    rows
}

#[test]
fn a_grid_runs_into_tables_and_a_rerun_skips_every_job() {
    let tmp = tempfile::tempdir().unwrap();
    let text = lumped(
        "grid",
        "speed_kmh = [60, 100]\n\"track.lumped_mass_kg\" = [200, 300]",
        "",
        "output_every = 1",
    );
    let loaded = study(tmp.path(), "grid", &text);
    let out = tmp.path().join("out");
    let c = cache(&tmp.path().join("cache"));
    let r = run(&loaded, &opts(&out, &c, 2));
    assert_eq!((r.total, r.ok, r.failed, r.skipped), (4, 4, 0, 0));
    assert!(r.all_ok());

    // runs.parquet: one row per job, in study order (last axis fastest).
    let rows = runs(&out);
    assert_eq!(
        rows.iter().map(|r| r.job_id.clone()).collect::<Vec<_>>(),
        ids(&loaded)
    );
    let speeds: Vec<f64> = rows.iter().map(|r| r.speed_kmh).collect();
    assert_eq!(speeds, [60.0, 60.0, 100.0, 100.0]);
    let masses: Vec<_> = rows
        .iter()
        .map(|r| extra(r, "track_lumped_mass_kg").cloned())
        .collect();
    let m = |x| Some(ExtraValue::Float64(x));
    assert_eq!(masses, [m(200.0), m(300.0), m(200.0), m(300.0)]);
    for row in &rows {
        assert_eq!(row.status, JobStatus::Ok, "{row:?}");
        assert_eq!(row.error, None);
        assert_eq!(row.study, "grid");
        assert_eq!(
            (
                row.r#move.as_str(),
                row.wheel.as_str(),
                row.contact.as_str()
            ),
            ("facing", "rigid", "hertz")
        );
        assert_eq!(row.static_load_n, 1e5);
        assert_eq!(row.dip_angle_mrad, 12.0);
        assert_eq!(row.model_version, railimpact::MODEL_VERSION);
        assert_eq!((row.impact_noise_dba, row.rolling_noise_dba), (None, None));
        assert!(row.elapsed_s >= 0.0);
    }

    // force.parquet: every step (output_every = 1); the summary is that history's.
    let histories = forces(&out);
    assert_eq!(histories.len(), 4);
    for ((id, f), row) in histories.iter().zip(&rows) {
        assert_eq!(*id, row.job_id);
        let v = row.speed_kmh / 3.6;
        let steps = (1.0 / (v * 20e-6) + 1e-9).floor() as usize + 1;
        assert_eq!(f.len(), steps);
        assert!((f.t_s[1] - 20e-6).abs() < 1e-15);
        assert!((f.x_m[0] + 0.5).abs() < 1e-12, "facing starts at −L/2");
        let (k, peak) = f
            .force_n
            .iter()
            .enumerate()
            .fold((0, f64::MIN), |a, (i, &x)| if x > a.1 { (i, x) } else { a });
        let min = f.force_n.iter().copied().fold(f64::MAX, f64::min);
        assert_eq!(row.peak_force_n, Some(peak));
        assert_eq!(row.peak_position_m, Some(f.x_m[k]));
        assert_eq!(row.min_force_n, Some(min));
        assert_eq!(row.peak_force_ratio, Some(peak / 1e5));
        assert!(
            min < 1e5 && peak > 1e5,
            "the dip unloads, then loads the wheel"
        );
    }
    // The dip's impact grows with speed (P2 force ∝ α·V).
    assert!(rows[2].peak_force_n > rows[0].peak_force_n);
    assert!(rows[3].peak_force_n > rows[1].peak_force_n);

    // The resolved study reproduces the study; the manifest counts the jobs.
    let resolved = fs::read_to_string(out.join("study.resolved.toml")).unwrap();
    let back = parse_study_str(&resolved, "resolved", tmp.path()).unwrap();
    assert_eq!(back.file, loaded.file);
    let m = manifest(&out);
    assert_eq!(m["study"], "grid");
    assert_eq!(m["model_version"], railimpact::MODEL_VERSION);
    assert_eq!(
        m["jobs"],
        serde_json::json!({"total": 4, "ok": 4, "failed": 0, "cached": 0})
    );
    assert_eq!(m["threads"], 2);
    // Two masses, one set each, each set serving two speeds.
    assert_eq!(m["cache"]["misses"], 2);
    assert_eq!(m["cache"]["hits"], 2);
    // Consolidation consumed the parts.
    let parts: Vec<_> = fs::read_dir(out.join("parts"))
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            name.ends_with(".parquet").then_some(name)
        })
        .collect();
    assert!(parts.is_empty(), "{parts:?}");

    // Rerun: nothing runs and nothing is written (tables and manifest stay as they were).
    let before = files(&out);
    let manifest_before = fs::read(out.join("manifest.json")).unwrap();
    let r = run(&loaded, &opts(&out, &c, 2));
    assert_eq!((r.total, r.ok, r.failed, r.skipped), (4, 0, 0, 4));
    assert_eq!(r.cache.hits + r.cache.misses, 0);
    assert!(!r.tables_written);
    assert_eq!(files(&out), before);
    assert_eq!(
        fs::read(out.join("manifest.json")).unwrap(),
        manifest_before
    );
    assert_eq!(manifest(&out)["jobs"]["cached"], 0);
}

#[test]
fn one_and_two_threads_give_the_same_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let text = lumped(
        "det",
        "speed_kmh = [50, 90, 130]\nmove = [\"facing\", \"trailing\"]",
        "",
        "output_every = 3",
    );
    let loaded = study(tmp.path(), "det", &text);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let r1 = run(&loaded, &opts(&a, &cache(&tmp.path().join("ca")), 1));
    let r2 = run(&loaded, &opts(&b, &cache(&tmp.path().join("cb")), 2));
    assert_eq!((r1.ok, r2.ok), (6, 6));
    for table in [
        FORCE_FILE,
        SPECTRA_FILE,
        PASSBY_FILE,
        PASSBY_HISTORY_FILE,
        SUMMARY_FILE,
    ] {
        assert!(
            fs::read(a.join(table)).unwrap() == fs::read(b.join(table)).unwrap(),
            "{table} differs between 1 and 2 threads"
        );
    }
    assert_eq!(timeless(runs(&a)), timeless(runs(&b)));
    // The figures at the end of a run are drawn on the run's threads: the same files.
    let plot_opts = railimpact::plot::PlotOptions {
        cache_root: Some(tmp.path().join("ca")),
    };
    for (r, out) in [(&r1, &a), (&r2, &b)] {
        assert!(plot_after_run(r, out, &plot_opts).unwrap().is_some());
    }
    let figures = |out: &Path| {
        let mut f: Vec<(String, Vec<u8>)> = fs::read_dir(out.join("plots"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "png" || x == "svg"))
            .map(|p| (p.display().to_string(), fs::read(&p).unwrap()))
            .collect();
        f.sort();
        f.into_iter()
            .map(|(p, bytes)| (Path::new(&p).file_name().unwrap().to_owned(), bytes))
            .collect::<Vec<_>>()
    };
    let (fa, fb) = (figures(&a), figures(&b));
    assert!(fa.len() >= 8, "{} figure files", fa.len());
    assert!(fa == fb, "the figures differ between 1 and 2 threads");
    // Trailing runs from +L/2 towards −x.
    let f = forces(&a);
    assert!((f[1].1.x_m[0] - 0.5).abs() < 1e-12 && f[1].1.x_m[1] < f[1].1.x_m[0]);
    assert!((f[0].1.t_s[1] - 60e-6).abs() < 1e-15, "every third step");
}

#[test]
fn a_failing_job_is_recorded_and_the_others_go_on() {
    let tmp = tempfile::tempdir().unwrap();
    // The wing carries the wheel up to x = 0.8 m, no rail is present beyond. With the
    // section centred at 0.5 m, facing runs 0 → 1 m and loses the rail (no error: the
    // wheel flies); trailing starts at x = 1 m, where no rail carries the wheel.
    fs::write(
        tmp.path().join("gap.csv"),
        "x_m,wing_z_m,nose_z_m\n-2,0,\n0.8,0,\n0.9,,\n3,,\n",
    )
    .unwrap();
    let text = lumped(
        "fail",
        "move = [\"facing\", \"trailing\"]",
        "table = \"gap.csv\"",
        "section_center_m = 0.5",
    );
    let loaded = study(tmp.path(), "fail", &text);
    let out = tmp.path().join("out");
    let c = cache(&tmp.path().join("cache"));
    let r = run(&loaded, &opts(&out, &c, 2));
    assert_eq!((r.total, r.ok, r.failed, r.skipped), (2, 1, 1, 0));
    assert!(!r.all_ok());
    let rows = runs(&out);
    let (ok, bad) = (&rows[0], &rows[1]);
    assert_eq!(
        (ok.r#move.as_str(), bad.r#move.as_str()),
        ("facing", "trailing")
    );
    assert_eq!(ok.status, JobStatus::Ok);
    assert_eq!(ok.loss_of_contact, Some(true), "no rail beyond 0.9 m");
    assert!(ok.loss_of_contact_s.unwrap() > 0.0);
    assert_eq!(bad.status, JobStatus::Failed);
    let e = bad.error.as_deref().unwrap();
    assert!(e.contains("no rail carries the wheel"), "{e}");
    assert_eq!(
        (bad.peak_force_n, bad.min_force_n, bad.loss_of_contact),
        (None, None, None)
    );
    let f = forces(&out);
    assert!(f
        .iter()
        .all(|(id, rows)| *id != bad.job_id || rows.is_empty()));
    assert!(f
        .iter()
        .any(|(id, rows)| *id == ok.job_id && !rows.is_empty()));
    // The history records the rails: the wing's force while it is there, null after.
    let (_, hist) = f.iter().find(|(id, _)| *id == ok.job_id).unwrap();
    assert!(hist.force_nose_n.iter().all(Option::is_none));
    let last = hist.len() - 1;
    assert_eq!(hist.force_wing_n[last], None);
    assert_eq!(hist.force_n[last], 0.0);
    assert_eq!(hist.force_wing_n[0], Some(hist.force_n[0]));
    let m = manifest(&out);
    assert_eq!(m["jobs"]["failed"], 1);

    // A rerun retries the failed job only.
    let r = run(&loaded, &opts(&out, &c, 2));
    assert_eq!((r.total, r.ok, r.failed, r.skipped), (2, 0, 1, 1));
    assert_eq!(runs(&out).len(), 2);
}

#[test]
fn jobs_of_one_track_share_one_green_function_set() {
    let tmp = tempfile::tempdir().unwrap();
    // Neither field changes the lumped track's set: four jobs, one set.
    let text = lumped(
        "share",
        "\"simulation.output_every\" = [1, 2]\n\"track.crossing_panel\" = [true, false]",
        "",
        "",
    );
    let loaded = study(tmp.path(), "share", &text);
    let out = tmp.path().join("out");
    let cache_dir = tmp.path().join("cache");
    let c = cache(&cache_dir);
    let r = run(&loaded, &opts(&out, &c, 2));
    assert_eq!(r.ok, 4);
    assert_eq!((r.cache.misses, r.cache.hits), (1, 3), "{:?}", r.cache);
    assert_eq!(fs::read_dir(cache_dir.join("green")).unwrap().count(), 1);
    // Typed extra columns, and output_every thins the history.
    let rows = runs(&out);
    let every: Vec<_> = rows
        .iter()
        .map(|r| extra(r, "simulation_output_every"))
        .collect();
    let panel: Vec<_> = rows
        .iter()
        .map(|r| extra(r, "track_crossing_panel"))
        .collect();
    use ExtraValue::{Bool, Int64};
    assert_eq!(
        every,
        [
            Some(&Int64(1)),
            Some(&Int64(1)),
            Some(&Int64(2)),
            Some(&Int64(2))
        ]
    );
    assert_eq!(
        panel,
        [
            Some(&Bool(true)),
            Some(&Bool(false)),
            Some(&Bool(true)),
            Some(&Bool(false))
        ]
    );
    let f = forces(&out);
    let n = f[0].1.len();
    assert_eq!(f[2].1.len(), n.div_ceil(2));
    assert_eq!(f[2].1.force_n[1], f[0].1.force_n[2]);
    // The same physics whatever the stored steps and the unused panel flag.
    assert_eq!(rows[0].peak_force_n, rows[1].peak_force_n);

    // Another results folder, same cache: one hit on disk, three in memory.
    let r = run(&loaded, &opts(&tmp.path().join("again"), &c, 2));
    assert_eq!((r.cache.misses, r.cache.hits), (0, 4), "{:?}", r.cache);
}

#[test]
fn an_fe_track_builds_its_set_once_and_is_deterministic() {
    let tmp = tempfile::tempdir().unwrap();
    let text = r#"[study]
name = "fe"

[grid]
move = ["facing", "trailing"]

[track]
bays = 30
tcp_sleeper = 15
panel_first_sleeper = 8
panel_last_sleeper = 22

[simulation]
section_length_m = 1.0
lead_in_m = 0.3
green_duration_s = 0.1
green_energy_tolerance = 1e-3
"#;
    let loaded = study(tmp.path(), "fe", text);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let r = run(&loaded, &opts(&a, &cache(&tmp.path().join("ca")), 2));
    assert_eq!((r.ok, r.failed), (2, 0));
    // One Green's set and one crossing (the default generic one: its design for the design
    // wheel, then the job's wheel on it) built, the set shared.
    assert_eq!((r.cache.misses, r.cache.hits), (3, 1), "{:?}", r.cache);
    let rows = runs(&a);
    for row in &rows {
        let peak = row.peak_force_n.unwrap();
        assert!(peak > 1e5 && peak < 1e6, "{row:?}");
    }
    // A fresh cache and one thread: the set is built again, the tables are the same.
    let r = run(&loaded, &opts(&b, &cache(&tmp.path().join("cb")), 1));
    assert_eq!((r.ok, r.cache.misses), (2, 3));
    assert_eq!(
        fs::read(a.join(FORCE_FILE)).unwrap(),
        fs::read(b.join(FORCE_FILE)).unwrap()
    );
    assert_eq!(timeless(runs(&a)), timeless(rows.clone()));
    assert_eq!(timeless(runs(&b)), timeless(runs(&a)));
    // The noise spectra and the default train's pass-by (10 impacts and the pass-by row per
    // job): the same bytes whatever the thread count.
    for f in [SPECTRA_FILE, PASSBY_FILE, PASSBY_HISTORY_FILE] {
        assert_eq!(
            fs::read(a.join(f)).unwrap(),
            fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let schema = railimpact::store::passby::passby_schema();
    let events: Vec<(String, PassByRow)> = read(&a.join(PASSBY_FILE), None, &schema)
        .unwrap()
        .iter()
        .flat_map(|b| railimpact::store::passby::passby_from_batch(b).unwrap())
        .collect();
    assert_eq!(events.len(), 2 * 11);
    for row in &rows {
        let mine: Vec<&PassByRow> = events
            .iter()
            .filter(|(id, _)| *id == row.job_id)
            .map(|(_, e)| e)
            .collect();
        let (train, impacts) = mine.split_last().unwrap();
        assert_eq!(train.impact_index, None);
        assert_eq!(
            impacts.iter().map(|e| e.impact_index).collect::<Vec<_>>(),
            (0..10).map(Some).collect::<Vec<_>>()
        );
        let loudest = impacts
            .iter()
            .map(|e| e.laf_max_dba)
            .fold(f64::MIN, f64::max);
        assert!(train.laf_max_dba >= loudest - 1e-9, "{train:?}");
        // Each impact's L_AE is the job's impact level over 0.125 s: + 10 lg 0.125.
        let want = row.impact_noise_dba.unwrap() + 10.0 * 0.125f64.log10();
        assert!(
            impacts.iter().all(|e| (e.sel_dba - want).abs() < 1e-6),
            "{want}"
        );
    }
}

#[test]
fn a_shard_runs_its_jobs_and_a_full_run_resumes_after_it() {
    let tmp = tempfile::tempdir().unwrap();
    let text = lumped(
        "shard",
        "speed_kmh = [60, 80]\ndip_angle_mrad = [6, 12]",
        "",
        "",
    );
    let loaded = study(tmp.path(), "shard", &text);
    let all = ids(&loaded);
    let out = tmp.path().join("out");
    let c = cache(&tmp.path().join("cache"));
    let mut o = opts(&out, &c, 2);
    o.shard = Some((1, 2));
    let r = run(&loaded, &o);
    assert_eq!((r.total, r.ok, r.skipped), (2, 2, 0));
    let got: Vec<String> = runs(&out).into_iter().map(|r| r.job_id).collect();
    assert_eq!(got, [all[0].clone(), all[2].clone()]);
    // The full run skips the shard's jobs and puts all four in study order.
    let r = run(&loaded, &opts(&out, &c, 2));
    assert_eq!((r.total, r.ok, r.skipped), (4, 2, 2));
    let got: Vec<String> = runs(&out).into_iter().map(|r| r.job_id).collect();
    assert_eq!(got, all);
    let dips: Vec<f64> = runs(&out).iter().map(|r| r.dip_angle_mrad).collect();
    assert_eq!(dips, [6.0, 12.0, 6.0, 12.0]);
    // Bad shards are usage errors.
    for bad in [(0, 2), (3, 2), (1, 0)] {
        o.shard = Some(bad);
        let e = run_study(&loaded, &o).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("--shard"), "{e}");
    }
}

#[test]
fn resolved_paths_are_absolute_and_swept_strings_are_columns() {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(
        tmp.path().join("v.csv"),
        "x_m,wing_z_m,nose_z_m\n-1,0,\n0.3,-0.002,-0.002\n1,,0\n",
    )
    .unwrap();
    let text = lumped("paths", "\"crossing.table\" = [\"v.csv\"]", "", "");
    fs::write(tmp.path().join("paths.toml"), &text).unwrap();
    // Loaded through a relative path, as `railimpact run studies/x.toml` does.
    let cwd = std::env::current_dir().unwrap();
    let mut rel = PathBuf::new();
    for _ in 1..cwd.components().count() {
        rel.push("..");
    }
    let rel = rel.join(tmp.path().strip_prefix("/").unwrap());
    let loaded = load_study(&rel.join("paths.toml")).unwrap();
    assert!(loaded.dir.is_relative());
    let out = tmp.path().join("out");
    let r = run(&loaded, &opts(&out, &cache(&tmp.path().join("cache")), 1));
    assert_eq!(r.ok, 1);
    let row = &runs(&out)[0];
    assert_eq!(
        extra(row, "crossing_table"),
        Some(&ExtraValue::Utf8("v.csv".into()))
    );
    let resolved = fs::read_to_string(out.join("study.resolved.toml")).unwrap();
    let back = parse_study_str(&resolved, "resolved", Path::new("/nowhere")).unwrap();
    let table = back.file.grid["crossing.table"][0].as_str().unwrap();
    let table = PathBuf::from(table);
    assert!(
        table.is_absolute() && table.is_file(),
        "{}",
        table.display()
    );
}

#[test]
fn there_is_at_least_one_thread() {
    assert!(available_threads() >= 1);
}
