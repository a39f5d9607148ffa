//! The result store end to end: parts → consolidated tables read back with the parquet
//! Arrow reader (values equal), crash safety (leftover temporary files, truncated and
//! half-written parts), determinism (any write order → identical bytes; consolidating
//! again from the tables alone → identical bytes), the committed schema files, and the
//! Python read-back (pyarrow, polars, pandas, DuckDB) through `tests/python`.

mod common;

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use arrow_array::cast::AsArray;
use arrow_array::types::Float64Type;
use arrow_array::Array;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use railimpact::store::decode::{force_from_batch, runs_from_batch, spectra_from_batch};
use railimpact::store::parquet_io::row_group_jobs;
use railimpact::store::passby::{
    passby_from_batch, passby_history_from_batch, passby_history_schema, passby_schema,
    PASSBY_COLUMNS, PASSBY_HISTORY_COLUMNS,
};
use railimpact::store::schema::{FORCE_COLUMNS, RUNS_COLUMNS, SPECTRA_COLUMNS};
use railimpact::store::*;
use serde_json::{json, Value};

const ORDER: [&str; 4] = [
    "00c0ffee00000001",
    "00c0ffee00000002",
    "00c0ffee00000003",
    "00c0ffee00000004",
];

fn extra_decl() -> Vec<ExtraColumn> {
    vec![
        ("track_pad_stiffness_kn_per_mm".into(), ValueType::Float64),
        ("track_bays".into(), ValueType::Int64),
    ]
}

/// Job `k` of the test study; job 2 (index 2) failed.
fn job(k: usize) -> (RunRow, ForceRows, Vec<SpectrumRow>) {
    let id = ORDER[k].to_string();
    let failed = k == 2;
    let n = if failed { 0 } else { 40 + 7 * k };
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 2.5e-5).collect();
    let force: Vec<f64> = t
        .iter()
        .map(|t| 9.0e4 + 3.0e4 * (2e3 * t).sin() + k as f64)
        .collect();
    let f = ForceRows {
        x_m: t.iter().map(|t| -5.0 + 27.7 * t).collect(),
        force_wing_n: force
            .iter()
            .enumerate()
            .map(|(i, f)| (k == 0 && i < n / 2).then_some(f * 0.75))
            .collect(),
        force_nose_n: force
            .iter()
            .enumerate()
            .map(|(i, f)| (k == 0 && i < n / 2).then_some(f * 0.25))
            .collect(),
        wheel_z_m: t.iter().map(|t| -1.0e-4 * (1e3 * t).cos()).collect(),
        rail_z_m: t
            .iter()
            .map(|t| -7.0e-5 * (1e3 * t).cos() + 1e-12)
            .collect(),
        force_n: force.clone(),
        t_s: t,
    };
    let peak = force.iter().cloned().fold(f64::NAN, f64::max);
    let spectra = if failed {
        vec![]
    } else {
        ["contact_force", "contact_force_a"]
            .iter()
            .flat_map(|q| {
                [50.0, 63.0, 80.0, 100.0, 125.0].map(|b| SpectrumRow {
                    quantity: q.to_string(),
                    band_hz: b,
                    level_db: 100.0 + b / 7.0 - k as f64,
                    reference: "1 N".into(),
                })
            })
            .collect()
    };
    let mut extra = vec![(
        "track_pad_stiffness_kn_per_mm".to_string(),
        ExtraValue::Float64(40.0 + 20.0 * k as f64),
    )];
    if k != 1 {
        extra.push(("track_bays".into(), ExtraValue::Int64(60 + k as i64))); // null for job 1
    }
    extra.push((
        "crossing_kind".into(),
        ExtraValue::Utf8(["generic", "profile-1d"][k % 2].into()),
    ));
    let ok = |v: f64| (!failed).then_some(v);
    let row = RunRow {
        job_id: id,
        study: "readback".into(),
        speed_kmh: 80.0 + 20.0 * k as f64,
        dip_angle_mrad: 6.0 * (k + 1) as f64,
        r#move: ["facing", "trailing"][k % 2].into(),
        wheel: "rigid".into(),
        contact: "hertz".into(),
        static_load_n: 9.0e4,
        peak_force_n: ok(peak),
        peak_force_ratio: ok(peak / 9.0e4),
        min_force_n: ok(6.0e4 + 0.1),
        loss_of_contact: (!failed).then_some(k == 3),
        loss_of_contact_s: ok(if k == 3 { 1.25e-4 } else { 0.0 }),
        peak_position_m: ok(0.3 + 0.01 * k as f64),
        impact_noise_dba: ok(95.5 + k as f64),
        rolling_noise_dba: if k == 1 { None } else { ok(88.25) },
        status: if failed {
            JobStatus::Failed
        } else {
            JobStatus::Ok
        },
        error: failed.then(|| "numerical: contact solve did not converge, x = 0.31 m".to_string()),
        elapsed_s: 1.5 + k as f64,
        model_version: railimpact::MODEL_VERSION.into(),
        warnings: String::new(),
        effective_dip_angle_mrad: None,
        extra,
    };
    (row, f, spectra)
}

/// The pass-by rows of job `k`: none for the failed job 2 and for job 3 (a lumped track),
/// 2 + k impacts and the pass-by row otherwise; its history of 5 + k values, silent impacts
/// first (null).
fn passby(k: usize) -> PassByRows {
    if k >= 2 {
        return PassByRows::default();
    }
    let n = 2 + k;
    let mut events: Vec<PassByRow> = (0..n)
        .map(|i| PassByRow {
            impact_index: Some(i as i64),
            time_s: Some(0.125 * i as f64),
            max_time_s: 0.125 * i as f64 + 0.001,
            laf_max_dba: 90.5 + i as f64,
            sel_dba: 80.25 - k as f64,
            rolling_laf_dba: Some(71.0 + 0.1 * i as f64),
            prominence_db: Some(19.5 + 0.9 * i as f64),
            onset_rate_db_per_s: Some(1.5e4),
            level_difference_db: Some(if i == 0 { 0.0 } else { 18.0 }),
            predicted_prominence: (i != 0).then_some(15.0),
            impulsiveness_db: if i == 0 { 0.0 } else { 18.0 },
            laeq_dba: None,
            pass_time_s: None,
            rolling_sel_dba: None,
            impacts_sel_dba: None,
        })
        .collect();
    events.push(PassByRow {
        impact_index: None,
        time_s: None,
        max_time_s: 0.251,
        laf_max_dba: 92.5,
        sel_dba: 85.0,
        rolling_laf_dba: Some(72.0),
        prominence_db: None,
        onset_rate_db_per_s: None,
        level_difference_db: None,
        predicted_prominence: Some(15.0),
        impulsiveness_db: 18.0,
        laeq_dba: Some(83.0),
        pass_time_s: Some(2.7),
        rolling_sel_dba: Some(78.0),
        impacts_sel_dba: Some(84.0),
    });
    let m = 5 + k;
    PassByRows {
        events,
        history: PassByHistory {
            time_s: (0..m).map(|i| -1.0 + 0.01 * (i + 1) as f64).collect(),
            laf_dba: (0..m).map(|i| Some(70.0 + i as f64)).collect(),
            laf_rolling_dba: (0..m).map(|i| Some(70.0 + 0.5 * i as f64)).collect(),
            laf_impact_dba: (0..m).map(|i| (i > 1).then_some(60.0 + i as f64)).collect(),
        },
    }
}

fn write_jobs(dir: &Path, ks: &[usize]) {
    for &k in ks {
        let (r, f, s) = job(k);
        write_job_part_with(dir, &r, &f, &s, &passby(k)).unwrap();
    }
}

fn order() -> Vec<String> {
    ORDER.iter().map(|s| s.to_string()).collect()
}

fn read_all(path: &Path) -> Vec<arrow_array::RecordBatch> {
    let file = fs::File::open(path).unwrap();
    ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect()
}

fn bytes(dir: &Path) -> [Vec<u8>; 5] {
    [
        RUNS_FILE,
        FORCE_FILE,
        SPECTRA_FILE,
        PASSBY_FILE,
        PASSBY_HISTORY_FILE,
    ]
    .map(|f| fs::read(dir.join(f)).unwrap())
}

#[test]
fn round_trip_through_parts_and_consolidation() {
    let dir = tempfile::tempdir().unwrap();
    write_jobs(dir.path(), &[3, 0, 2, 1]);
    let report = consolidate(dir.path(), &order(), &extra_decl()).unwrap();
    assert_eq!(
        (report.jobs, report.ok, report.failed, report.from_parts),
        (4, 3, 1, 4)
    );
    assert_eq!(report.parts_removed, 4);
    assert!(fs::read_dir(dir.path().join(PARTS_DIR))
        .unwrap()
        .all(|e| e.unwrap().file_name() == ".lock"));

    let runs = read_all(&dir.path().join(RUNS_FILE));
    let schema = runs[0].schema();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    let mut expected: Vec<&str> = RUNS_COLUMNS.iter().map(|c| c.name).collect();
    expected.extend([
        "track_pad_stiffness_kn_per_mm",
        "track_bays",
        "crossing_kind",
    ]);
    assert_eq!(
        names, expected,
        "fixed columns, then declared extras, then found ones by name"
    );
    let rows: Vec<RunRow> = runs
        .iter()
        .flat_map(|b| runs_from_batch(b).unwrap())
        .collect();
    for (k, row) in rows.iter().enumerate() {
        let mut want = job(k).0;
        // Declared float column: the stored value is float64, the found column keeps utf8.
        want.extra
            .sort_by_key(|(n, _)| expected.iter().position(|e| e == n));
        assert_eq!(row, &want, "job {k}");
    }
    // Raw check, independent of the row conversion: failed job has null physics.
    let peak = runs[0]
        .column_by_name("peak_force_n")
        .unwrap()
        .as_primitive::<Float64Type>();
    assert!(peak.is_null(2) && peak.is_valid(0));

    let force = read_all(&dir.path().join(FORCE_FILE));
    let meta = ParquetRecordBatchReaderBuilder::try_new(
        fs::File::open(dir.path().join(FORCE_FILE)).unwrap(),
    )
    .unwrap();
    assert_eq!(
        meta.metadata().num_row_groups(),
        3,
        "one row group per ok job, none for the failed one"
    );
    let mut got = ForceRows::default();
    let mut ids = Vec::new();
    for b in &force {
        let f = force_from_batch(b).unwrap();
        ids.extend(
            b.column(0)
                .as_string::<i32>()
                .iter()
                .map(|s| s.unwrap().to_string()),
        );
        got.t_s.extend(f.t_s);
        got.force_n.extend(f.force_n);
        got.force_wing_n.extend(f.force_wing_n);
        got.rail_z_m.extend(f.rail_z_m);
    }
    let mut want = ForceRows::default();
    let mut want_ids = Vec::new();
    for k in 0..4 {
        let (r, f, _) = job(k);
        want_ids.extend(std::iter::repeat_n(r.job_id, f.len()));
        want.t_s.extend(f.t_s);
        want.force_n.extend(f.force_n);
        want.force_wing_n.extend(f.force_wing_n);
        want.rail_z_m.extend(f.rail_z_m);
    }
    assert_eq!((ids, got), (want_ids, want));

    let spectra: Vec<SpectrumRow> = read_all(&dir.path().join(SPECTRA_FILE))
        .iter()
        .flat_map(|b| spectra_from_batch(b).unwrap())
        .collect();
    let want: Vec<SpectrumRow> = (0..4).flat_map(|k| job(k).2).collect();
    assert_eq!(spectra, want);

    // The pass-by tables: jobs 0 and 1 only, one row group each, in study order.
    let events: Vec<(String, PassByRow)> = read_all(&dir.path().join(PASSBY_FILE))
        .iter()
        .flat_map(|b| passby_from_batch(b).unwrap())
        .collect();
    let want: Vec<(String, PassByRow)> = (0..4)
        .flat_map(|k| {
            passby(k)
                .events
                .into_iter()
                .map(move |e| (ORDER[k].to_string(), e))
        })
        .collect();
    assert_eq!(events, want);
    assert_eq!(report.passby_rows, 7);
    let history: Vec<PassByHistory> = read_all(&dir.path().join(PASSBY_HISTORY_FILE))
        .iter()
        .map(|b| passby_history_from_batch(b).unwrap())
        .collect();
    let mut got = PassByHistory::default();
    for h in history {
        got.time_s.extend(h.time_s);
        got.laf_dba.extend(h.laf_dba);
        got.laf_rolling_dba.extend(h.laf_rolling_dba);
        got.laf_impact_dba.extend(h.laf_impact_dba);
    }
    let mut want = PassByHistory::default();
    for k in 0..4 {
        let h = passby(k).history;
        want.time_s.extend(h.time_s);
        want.laf_dba.extend(h.laf_dba);
        want.laf_rolling_dba.extend(h.laf_rolling_dba);
        want.laf_impact_dba.extend(h.laf_impact_dba);
    }
    assert_eq!(got, want);
    for file in [PASSBY_FILE, PASSBY_HISTORY_FILE] {
        assert_eq!(
            row_group_jobs(&dir.path().join(file)).unwrap(),
            [ORDER[0], ORDER[1]],
            "{file}"
        );
    }

    let done = completed_jobs(dir.path()).unwrap();
    assert_eq!(
        done.len(),
        4,
        "completed_jobs reads the consolidated table once parts are gone"
    );
    assert_eq!(done[ORDER[2]], JobStatus::Failed);
}

#[test]
fn empty_study_still_has_the_schemas() {
    let dir = tempfile::tempdir().unwrap();
    let report = consolidate(dir.path(), &[], &extra_decl()).unwrap();
    assert_eq!(report.jobs, 0);
    for (file, n) in [
        (RUNS_FILE, RUNS_COLUMNS.len() + 2),
        (FORCE_FILE, 8),
        (SPECTRA_FILE, 5),
        (PASSBY_FILE, PASSBY_COLUMNS.len()),
        (PASSBY_HISTORY_FILE, 5),
    ] {
        let b = ParquetRecordBatchReaderBuilder::try_new(
            fs::File::open(dir.path().join(file)).unwrap(),
        )
        .unwrap();
        assert_eq!(b.schema().fields().len(), n, "{file}");
        assert_eq!(b.metadata().file_metadata().num_rows(), 0);
    }
}

#[test]
fn leftover_temp_files_are_ignored_and_stale_ones_removed() {
    let dir = tempfile::tempdir().unwrap();
    write_jobs(dir.path(), &[0]);
    let parts = dir.path().join(PARTS_DIR);
    // A temp of a live writer (this process) and one of a killed local process.
    let live = railimpact::io::atomic::temp_path(&parts.join(format!("{}.runs.parquet", ORDER[1])));
    fs::write(&live, b"PAR1 half a file").unwrap();
    let host = live
        .file_name()
        .unwrap()
        .to_str()
        .unwrap()
        .split('~')
        .nth(1)
        .unwrap()
        .to_string();
    let dead = parts.join(format!(
        ".tmp~{host}~{}~0~{}.force.parquet",
        1 << 23,
        ORDER[3]
    ));
    fs::write(&dead, b"PAR1 half").unwrap();
    let done = completed_jobs(dir.path()).unwrap();
    assert_eq!(done.keys().collect::<Vec<_>>(), vec![ORDER[0]]);
    assert!(live.exists() && !dead.exists());
    let report = consolidate(dir.path(), &order(), &[]).unwrap();
    assert_eq!((report.jobs, report.incomplete_parts.len()), (1, 0));
    assert!(
        live.exists(),
        "a live writer's temporary file is never deleted"
    );
}

#[test]
fn truncated_or_half_written_parts_are_incomplete() {
    let dir = tempfile::tempdir().unwrap();
    write_jobs(dir.path(), &[0, 1, 3]);
    let force0 = dir
        .path()
        .join(PARTS_DIR)
        .join(format!("{}.force.parquet", ORDER[0]));
    let len = fs::metadata(&force0).unwrap().len();
    fs::OpenOptions::new()
        .write(true)
        .open(&force0)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    // Killed between the data files and the runs file (the commit marker).
    fs::remove_file(
        dir.path()
            .join(PARTS_DIR)
            .join(format!("{}.runs.parquet", ORDER[1])),
    )
    .unwrap();
    let done = completed_jobs(dir.path()).unwrap();
    assert_eq!(done.keys().collect::<Vec<_>>(), vec![ORDER[3]]);
    let scan = scan_parts(dir.path()).unwrap();
    assert_eq!(
        scan.incomplete,
        vec![ORDER[0].to_string(), ORDER[1].to_string()]
    );

    let report = consolidate(dir.path(), &order(), &extra_decl()).unwrap();
    assert_eq!(report.jobs, 1);
    assert_eq!(
        report.incomplete_parts,
        vec![ORDER[0].to_string(), ORDER[1].to_string()]
    );
    assert!(
        force0.exists(),
        "fresh incomplete parts are kept (a writer may still be on them)"
    );
    // Re-running the job replaces the broken part; the next consolidation picks it up.
    write_jobs(dir.path(), &[0, 1]);
    let report = consolidate(dir.path(), &order(), &extra_decl()).unwrap();
    assert_eq!(
        (report.jobs, report.from_parts, report.from_existing),
        (3, 2, 1)
    );
    assert!(report.incomplete_parts.is_empty());
}

/// Consolidation copies a part's encoded chunks without decoding them: a part whose data
/// file has another table's schema must not be copied into the force table but treated as
/// unreadable, the job keeping its earlier rows.
#[test]
fn a_part_with_another_tables_schema_is_unreadable_and_the_earlier_rows_stay() {
    let dir = tempfile::tempdir().unwrap();
    write_jobs(dir.path(), &[0, 1, 3]);
    consolidate(dir.path(), &order(), &extra_decl()).unwrap();
    let before = bytes(dir.path());
    // Job 0 run again, but its force part holds a spectra table (a valid Parquet file).
    write_jobs(dir.path(), &[0]);
    let force0 = dir
        .path()
        .join(PARTS_DIR)
        .join(format!("{}.force.parquet", ORDER[0]));
    let spectra0 = dir
        .path()
        .join(PARTS_DIR)
        .join(format!("{}.spectra.parquet", ORDER[0]));
    fs::copy(&spectra0, &force0).unwrap();
    let report = consolidate(dir.path(), &order(), &extra_decl()).unwrap();
    assert_eq!(report.incomplete_parts, vec![ORDER[0].to_string()]);
    assert_eq!(
        (report.jobs, report.from_parts, report.from_existing),
        (3, 0, 3)
    );
    assert_eq!(
        bytes(dir.path()),
        before,
        "the earlier rows of job 0, copied from the tables, byte for byte"
    );
    assert!(
        force0.exists(),
        "a fresh unreadable part is kept for its writer"
    );
}

#[test]
fn a_rerun_part_replaces_the_consolidated_row() {
    let dir = tempfile::tempdir().unwrap();
    write_jobs(dir.path(), &[0, 2]);
    consolidate(dir.path(), &order(), &extra_decl()).unwrap();
    let (mut r, f, s) = job(0);
    r.job_id = ORDER[2].into();
    write_job_part(dir.path(), &r, &f, &s).unwrap();
    assert_eq!(
        completed_jobs(dir.path()).unwrap()[ORDER[2]],
        JobStatus::Ok,
        "the part wins"
    );
    let report = consolidate(dir.path(), &order(), &extra_decl()).unwrap();
    assert_eq!(
        (
            report.ok,
            report.failed,
            report.from_parts,
            report.from_existing
        ),
        (2, 0, 1, 1)
    );
}

#[test]
fn consolidation_is_byte_identical_whatever_the_write_order() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    write_jobs(a.path(), &[0, 1, 2, 3]);
    std::thread::scope(|s| {
        for k in [3, 1, 0, 2] {
            let dir = b.path();
            s.spawn(move || write_jobs(dir, &[k]));
        }
    });
    // In two steps: two jobs consolidated first, the rest merged in later.
    write_jobs(c.path(), &[2, 0]);
    consolidate(c.path(), &order(), &extra_decl()).unwrap();
    write_jobs(c.path(), &[3, 1]);
    for d in [&a, &b, &c] {
        consolidate(d.path(), &order(), &extra_decl()).unwrap();
    }
    assert!(
        bytes(a.path()) == bytes(b.path()),
        "parallel writes in another order"
    );
    assert!(
        bytes(a.path()) == bytes(c.path()),
        "incremental consolidation"
    );
    let before = bytes(a.path());
    consolidate(a.path(), &order(), &extra_decl()).unwrap();
    assert!(
        before == bytes(a.path()),
        "consolidating the tables alone changes nothing"
    );
    // Jobs missing from the study order go last, sorted by id.
    let d = tempfile::tempdir().unwrap();
    write_jobs(d.path(), &[2, 0, 3, 1]);
    let partial: Vec<String> = vec![ORDER[2].into(), ORDER[0].into()];
    let report = consolidate(d.path(), &partial, &extra_decl()).unwrap();
    assert_eq!(report.unordered_jobs, 2);
    let rows = runs_from_batch(&read_all(&d.path().join(RUNS_FILE))[0]).unwrap();
    let ids: Vec<&str> = rows.iter().map(|r| r.job_id.as_str()).collect();
    assert_eq!(ids, [ORDER[2], ORDER[0], ORDER[1], ORDER[3]]);
}

/// Job `i` of the SIGKILL test: job `i % 4` under a fresh id.
fn kill_job(i: usize) -> (RunRow, ForceRows, Vec<SpectrumRow>) {
    let (mut r, mut f, s) = job(i % 4);
    r.job_id = format!("{:016x}", 0xdead_0000_u64 + i as u64);
    // Longer histories (about 1 MB per part) so that kills land inside writes too.
    let rep = |v: &mut Vec<f64>| *v = v.repeat(300);
    for v in [
        &mut f.t_s,
        &mut f.x_m,
        &mut f.force_n,
        &mut f.wheel_z_m,
        &mut f.rail_z_m,
    ] {
        rep(v);
    }
    f.force_wing_n = f.force_wing_n.repeat(300);
    f.force_nose_n = f.force_nose_n.repeat(300);
    (r, f, s)
}

const KILL_JOBS: usize = 400;

/// Helper process of `sigkill_loses_no_completed_job`: resumes the study in
/// `$RAILIMPACT_KILL_DIR` (skipping completed jobs) and prints `DONE <id>` after each part.
#[test]
#[ignore = "helper process, run by sigkill_loses_no_completed_job"]
fn kill_child_writer() {
    let dir =
        PathBuf::from(std::env::var_os("RAILIMPACT_KILL_DIR").expect("run by the parent test"));
    let done = completed_jobs(&dir).unwrap();
    for i in 0..KILL_JOBS {
        let (r, f, s) = kill_job(i);
        if !done.contains_key(&r.job_id) {
            write_job_part(&dir, &r, &f, &s).unwrap();
            println!("DONE {}", r.job_id);
        }
    }
}

/// A writer killed with SIGKILL at arbitrary moments (five times, resuming in between)
/// loses no job it had reported complete, leaves no unreadable visible file, and the
/// folder consolidates to exactly the rows written.
#[test]
fn sigkill_loses_no_completed_job() {
    use std::io::{BufRead, BufReader};
    let dir = tempfile::tempdir().unwrap();
    let mut reported = Vec::new();
    for round in 0..5 {
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args([
                "--ignored",
                "--exact",
                "kill_child_writer",
                "--nocapture",
                "--test-threads=1",
            ])
            .env("RAILIMPACT_KILL_DIR", dir.path())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
        let mut seen = 0;
        while seen < 3 + 2 * round {
            let line = lines.next().expect("child ended early").unwrap();
            if let Some(id) = line.strip_prefix("DONE ") {
                reported.push(id.to_string());
                seen += 1;
            }
        }
        // Vary the moment of the kill (not a timing assertion: any moment must be safe).
        std::thread::sleep(std::time::Duration::from_micros(
            [0, 700, 2500, 300, 6000][round],
        ));
        // SAFETY: plain kill(2) of our own child.
        unsafe { libc::kill(child.id() as i32, libc::SIGKILL) };
        // Lines printed before the kill landed are completed jobs too.
        reported.extend(
            lines
                .map_while(|l| l.ok())
                .filter_map(|l| l.strip_prefix("DONE ").map(String::from)),
        );
        child.wait().unwrap();
        let hidden = fs::read_dir(dir.path().join(PARTS_DIR))
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with(".tmp~")
            })
            .count();
        let incomplete = scan_parts(dir.path()).unwrap().incomplete.len();
        let n = reported.len();
        eprintln!(
            "round {round}: killed after {n} jobs; temp files {hidden}, incomplete {incomplete}"
        );
        let done = completed_jobs(dir.path()).unwrap();
        for id in &reported {
            assert!(
                done.contains_key(id),
                "round {round}: job {id} was reported done but is lost"
            );
        }
        for e in fs::read_dir(dir.path().join(PARTS_DIR)).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_str().unwrap().to_string();
            if !name.starts_with('.') {
                assert!(
                    ParquetRecordBatchReaderBuilder::try_new(fs::File::open(&p).unwrap()).is_ok(),
                    "{name} is half written"
                );
            }
        }
    }
    let order: Vec<String> = (0..KILL_JOBS).map(|i| kill_job(i).0.job_id).collect();
    let report = consolidate(dir.path(), &order, &extra_decl()).unwrap();
    let rows = runs_from_batch(&read_all(&dir.path().join(RUNS_FILE))[0]).unwrap();
    assert_eq!(report.jobs, rows.len());
    assert!(rows.len() >= reported.len());
    for (i, row) in rows.iter().enumerate() {
        let mut want = kill_job(i).0; // completed jobs are a prefix of the study order
        want.extra.sort_by_key(|(n, _)| {
            [
                "track_pad_stiffness_kn_per_mm",
                "track_bays",
                "crossing_kind",
            ]
            .iter()
            .position(|e| e == n)
        });
        assert_eq!(row, &want);
    }
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Compares the committed `schemas/results.schema.json` with the Arrow schemas in code.
/// `RAILIMPACT_REGEN_SCHEMA=1` rewrites the file from the code (then review the diff).
#[test]
fn committed_results_schema_matches_the_arrow_schemas() {
    let path = repo().join("schemas/results.schema.json");
    let generated = serde_json::to_string_pretty(&results_schema_json()).unwrap() + "\n";
    if std::env::var_os("RAILIMPACT_REGEN_SCHEMA").is_some() {
        fs::write(&path, &generated).unwrap();
    }
    let file: Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
    let tables = [
        ("runs.parquet", runs_schema(&[])),
        ("force.parquet", force_schema()),
        ("spectra.parquet", spectra_schema()),
        ("passby.parquet", passby_schema()),
        ("passby_history.parquet", passby_history_schema()),
    ];
    for (table, schema) in tables {
        let cols = file["tables"][table]["columns"].as_array().unwrap();
        assert_eq!(cols.len(), schema.fields().len(), "{table}");
        for (c, f) in cols.iter().zip(schema.fields()) {
            assert_eq!(c["name"], f.name().as_str(), "{table}");
            let t = ValueType::from_arrow(f.data_type()).unwrap();
            assert_eq!(c["type"], t.as_str(), "{table}.{}", f.name());
            assert_eq!(c["nullable"], f.is_nullable(), "{table}.{}", f.name());
            assert_eq!(
                c["unit"].as_str(),
                f.metadata().get("unit").map(String::as_str),
                "{table}.{}",
                f.name()
            );
        }
    }
    assert_eq!(
        file,
        results_schema_json(),
        "run RAILIMPACT_REGEN_SCHEMA=1 cargo test --test store, review the diff"
    );
}

/// `schemas/results.md` documents every column with the type, nullability and unit of the code.
#[test]
fn results_md_documents_every_column() {
    let md = fs::read_to_string(repo().join("schemas/results.md")).unwrap();
    let rows: HashMap<(String, String), Vec<String>> = {
        let mut table = String::new();
        let mut out = HashMap::new();
        for line in md.lines() {
            if let Some(h) = line.strip_prefix("## `") {
                table = h.trim_end_matches('`').to_string();
            } else if line.starts_with("| `") {
                let cells: Vec<String> = line
                    .split('|')
                    .map(|c| c.trim().trim_matches('`').to_string())
                    .collect();
                out.insert((table.clone(), cells[1].clone()), cells[2..].to_vec());
            }
        }
        out
    };
    for (table, specs) in [
        ("runs.parquet", RUNS_COLUMNS),
        ("force.parquet", FORCE_COLUMNS),
        ("spectra.parquet", SPECTRA_COLUMNS),
        ("passby.parquet", PASSBY_COLUMNS),
        ("passby_history.parquet", PASSBY_HISTORY_COLUMNS),
    ] {
        for c in specs {
            let cells = rows
                .get(&(table.to_string(), c.name.to_string()))
                .unwrap_or_else(|| panic!("{table}: {} missing", c.name));
            assert_eq!(cells[0], c.kind.as_str(), "{table}.{}", c.name);
            assert_eq!(
                cells[1],
                if c.nullable { "yes" } else { "no" },
                "{table}.{}",
                c.name
            );
            assert_eq!(cells[2], c.unit.unwrap_or(""), "{table}.{}", c.name);
        }
    }
}

/// The expected values of the study folder, as JSON for tests/python.
fn expected_json(extra: &[ExtraColumn]) -> Value {
    let jobs: Vec<_> = (0..4).map(job).collect();
    let opt = |v: Option<f64>| v.map_or(Value::Null, |x| json!(x));
    let runs: Vec<Value> = jobs
        .iter()
        .map(|(r, _, _)| {
            let mut o = json!({
                "job_id": r.job_id, "study": r.study, "speed_kmh": r.speed_kmh,
                "dip_angle_mrad": r.dip_angle_mrad, "move": r.r#move, "wheel": r.wheel,
                "contact": r.contact, "static_load_n": r.static_load_n,
                "peak_force_n": opt(r.peak_force_n), "peak_force_ratio": opt(r.peak_force_ratio),
                "min_force_n": opt(r.min_force_n), "loss_of_contact": r.loss_of_contact,
                "loss_of_contact_s": opt(r.loss_of_contact_s),
                "peak_position_m": opt(r.peak_position_m),
                "impact_noise_dba": opt(r.impact_noise_dba),
                "rolling_noise_dba": opt(r.rolling_noise_dba),
                "status": r.status.as_str(), "error": r.error, "elapsed_s": r.elapsed_s,
                "model_version": r.model_version, "warnings": r.warnings,
                "effective_dip_angle_mrad": opt(r.effective_dip_angle_mrad),
            });
            for (name, _) in extra {
                let v = r.extra.iter().find(|(n, _)| n == name).map(|(_, v)| v);
                o[name] = match v {
                    None => Value::Null,
                    Some(ExtraValue::Float64(x)) => json!(x),
                    Some(ExtraValue::Int64(i)) => json!(i),
                    Some(ExtraValue::Utf8(s)) => json!(s),
                    Some(ExtraValue::Bool(b)) => json!(b),
                };
            }
            o
        })
        .collect();
    let mut force: Value = FORCE_COLUMNS
        .iter()
        .map(|c| (c.name.to_string(), json!([])))
        .collect();
    for (r, f, _) in &jobs {
        let push =
            |force: &mut Value, k: &str, v: Vec<Value>| force[k].as_array_mut().unwrap().extend(v);
        push(&mut force, "job_id", vec![json!(r.job_id); f.len()]);
        for (k, v) in [
            ("t_s", &f.t_s),
            ("x_m", &f.x_m),
            ("force_n", &f.force_n),
            ("wheel_z_m", &f.wheel_z_m),
            ("rail_z_m", &f.rail_z_m),
        ] {
            push(&mut force, k, v.iter().map(|x| json!(x)).collect());
        }
        push(
            &mut force,
            "force_wing_n",
            f.force_wing_n.iter().map(|x| opt(*x)).collect(),
        );
        push(
            &mut force,
            "force_nose_n",
            f.force_nose_n.iter().map(|x| opt(*x)).collect(),
        );
    }
    let spectra: Vec<Value> = jobs
        .iter()
        .flat_map(|(r, _, s)| {
            s.iter().map(|b| {
                json!({"job_id": r.job_id, "quantity": b.quantity, "band_hz": b.band_hz,
                       "level_db": b.level_db, "reference": b.reference})
            })
        })
        .collect();
    let extra_columns: Vec<Value> = extra
        .iter()
        .map(|(n, t)| json!({"name": n, "type": t.as_str()}))
        .collect();
    let passby_rows: Vec<Value> = (0..4)
        .flat_map(|k| {
            passby(k).events.into_iter().map(move |e| {
                json!({"job_id": ORDER[k], "impact_index": e.impact_index, "time_s": e.time_s,
                       "max_time_s": e.max_time_s, "laf_max_dba": e.laf_max_dba,
                       "sel_dba": e.sel_dba, "rolling_laf_dba": e.rolling_laf_dba,
                       "prominence_db": e.prominence_db,
                       "onset_rate_db_per_s": e.onset_rate_db_per_s,
                       "level_difference_db": e.level_difference_db,
                       "predicted_prominence": e.predicted_prominence,
                       "impulsiveness_db": e.impulsiveness_db, "laeq_dba": e.laeq_dba,
                       "pass_time_s": e.pass_time_s, "rolling_sel_dba": e.rolling_sel_dba,
                       "impacts_sel_dba": e.impacts_sel_dba})
            })
        })
        .collect();
    let history: Vec<Value> = (0..4)
        .flat_map(|k| {
            let h = passby(k).history;
            (0..h.len())
                .map(|i| {
                    json!({"job_id": ORDER[k], "time_s": h.time_s[i], "laf_dba": h.laf_dba[i],
                           "laf_rolling_dba": h.laf_rolling_dba[i],
                           "laf_impact_dba": h.laf_impact_dba[i]})
                })
                .collect::<Vec<_>>()
        })
        .collect();
    json!({"runs": runs, "force": force, "spectra": spectra, "extra_columns": extra_columns,
           "passby": passby_rows, "passby_history": history,
           "manifest": {"study": "readback", "start_time": "2009-02-13T23:31:30Z",
                        "jobs": {"total": 4, "ok": 3, "failed": 1, "cached": 0}}})
}

/// Writes a study folder and runs `pytest tests/python` on it with the venv's python.
#[test]
fn python_readers_see_the_documented_tables() {
    let Some(py) = common::python() else {
        if std::env::var("RAILIMPACT_SKIP_PYTHON").as_deref() == Ok("1") {
            eprintln!("SKIPPED: Python read-back (RAILIMPACT_SKIP_PYTHON=1)");
            return;
        }
        panic!(
            "no Python venv for the read-back test: run scripts/pyenv (or set RAILIMPACT_PYTHON \
             to a python with pyarrow, polars, pandas, duckdb and pytest; \
             RAILIMPACT_SKIP_PYTHON=1 skips this test)"
        );
    };
    let tmp = tempfile::tempdir().unwrap();
    // RAILIMPACT_READBACK_KEEP=DIR writes the folder there (kept, for debugging).
    let keep = std::env::var_os("RAILIMPACT_READBACK_KEEP").map(PathBuf::from);
    let dir = keep.as_deref().unwrap_or(tmp.path());
    let _ = fs::remove_dir_all(dir.join(PARTS_DIR));
    write_jobs(dir, &[1, 3, 0, 2]);
    consolidate(dir, &order(), &extra_decl()).unwrap();
    let t0 = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_234_567_890);
    let manifest = Manifest {
        study: "readback".into(),
        model_version: railimpact::MODEL_VERSION.into(),
        start_time: t0,
        end_time: t0 + std::time::Duration::from_secs(90),
        jobs: JobCounts {
            total: 4,
            ok: 3,
            failed: 1,
            cached: 0,
        },
        cache: CacheCounts {
            hits: 2,
            misses: 1,
            bytes: 4096,
        },
        threads: 2,
    };
    write_manifest(dir, &manifest).unwrap();
    let mut extra = extra_decl();
    extra.push(("crossing_kind".into(), ValueType::Utf8));
    let expected = dir.join("expected.json");
    fs::write(
        &expected,
        serde_json::to_string_pretty(&expected_json(&extra)).unwrap(),
    )
    .unwrap();
    let out = Command::new(&py)
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "tests/python",
        ])
        .current_dir(repo())
        .env("RAILIMPACT_RESULTS_DIR", dir)
        .env("RAILIMPACT_EXPECTED", &expected)
        .env(
            "RAILIMPACT_RESULTS_SCHEMA",
            repo().join("schemas/results.schema.json"),
        )
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e} (run scripts/pyenv)", py.display()));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "pytest failed:\n{text}");
    assert!(
        text.contains("passed") && !text.contains("skipped"),
        "pytest ran nothing:\n{text}"
    );
    eprintln!("pytest tests/python: {}", text.lines().last().unwrap_or(""));
}
