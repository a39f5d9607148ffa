//! The pass-by figures (`railimpact::plot::passby`): a synthetic results folder with
//! pass-by tables (2 speeds × 2 dip angles × 2 moves) gives `passby_<speed>kmh` (L_AF(t),
//! the impacts marked at their maxima) and `passby_max_speed` (the pass-by rows' L_AF,max
//! against speed per dip angle), drawn in the report's Noise section at their stated size;
//! a folder without pass-by rows names why they are missing.

use std::fs;
use std::path::Path;

use railimpact::plot::passby::{history_figures, max_figure, PassByTables, MAX_FIGURE};
use railimpact::plot::{plot_results_with, PlotOptions, PlotReport};
use railimpact::store::{
    consolidate, write_job_part_with, write_text_atomic, ForceRows, JobStatus, PassByHistory,
    PassByRow, PassByRows, RunRow,
};

fn row(speed: f64, dip: f64, mv: &str) -> RunRow {
    RunRow {
        job_id: format!("p{}{}{}", speed as i64, dip as i64, &mv[..1]),
        study: "passby".into(),
        speed_kmh: speed,
        dip_angle_mrad: dip,
        r#move: mv.into(),
        wheel: "rigid".into(),
        contact: "hertz".into(),
        static_load_n: 1e5,
        peak_force_n: Some(2e5),
        peak_force_ratio: Some(2.0),
        min_force_n: Some(5e4),
        loss_of_contact: Some(false),
        loss_of_contact_s: Some(0.0),
        peak_position_m: Some(0.3),
        impact_noise_dba: Some(90.0),
        rolling_noise_dba: Some(80.0),
        effective_dip_angle_mrad: None,
        status: JobStatus::Ok,
        error: None,
        elapsed_s: 0.1,
        model_version: railimpact::MODEL_VERSION.into(),
        warnings: String::new(),
        extra: vec![],
    }
}

/// The pass-by L_AF,max of a job: 80 + dip/4 + 20 lg(v/100) dB(A), trailing 1 dB less.
fn laf_max(speed: f64, dip: f64, mv: &str) -> f64 {
    80.0 + dip / 4.0 + 20.0 * (speed / 100.0).log10() - if mv == "trailing" { 1.0 } else { 0.0 }
}

/// Four impacts 0.5 s apart on a rolling level 70 dB(A); L_AF decays 34.7 dB/s after each.
fn passby(speed: f64, dip: f64, mv: &str) -> PassByRows {
    let top = laf_max(speed, dip, mv);
    let rolling = 70.0 + 10.0 * (speed / 100.0).log10();
    let impacts: Vec<f64> = (0..4).map(|i| 0.5 * i as f64).collect();
    let time_s: Vec<f64> = (0..300).map(|i| -0.5 + 0.01 * (i + 1) as f64).collect();
    let impact_at = |t: f64| {
        impacts
            .iter()
            .filter(|&&ti| t >= ti)
            .map(|ti| top - 34.7 * (t - ti))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let add = |a: f64, b: f64| 10.0 * (10f64.powf(a / 10.0) + 10f64.powf(b / 10.0)).log10();
    let mut events: Vec<PassByRow> = impacts
        .iter()
        .enumerate()
        .map(|(i, &t)| PassByRow {
            impact_index: Some(i as i64),
            time_s: Some(t),
            max_time_s: t + 0.001,
            laf_max_dba: top,
            sel_dba: top - 10.0,
            rolling_laf_dba: Some(rolling),
            prominence_db: Some(top - rolling),
            onset_rate_db_per_s: Some(1e4),
            level_difference_db: Some(top - rolling),
            predicted_prominence: Some(14.0),
            impulsiveness_db: 16.2,
            laeq_dba: None,
            pass_time_s: None,
            rolling_sel_dba: None,
            impacts_sel_dba: None,
        })
        .collect();
    events.push(PassByRow {
        impact_index: None,
        time_s: None,
        max_time_s: 0.001,
        laf_max_dba: top + 0.5,
        sel_dba: top - 4.0,
        rolling_laf_dba: Some(rolling),
        prominence_db: None,
        onset_rate_db_per_s: None,
        level_difference_db: None,
        predicted_prominence: Some(14.0),
        impulsiveness_db: 16.2,
        laeq_dba: Some(top - 6.0),
        pass_time_s: Some(75.0 / (speed / 3.6)),
        rolling_sel_dba: Some(rolling + 3.0),
        impacts_sel_dba: Some(top - 5.0),
    });
    PassByRows {
        events,
        history: PassByHistory {
            laf_dba: time_s
                .iter()
                .map(|&t| Some(add(impact_at(t), rolling)))
                .collect(),
            laf_rolling_dba: time_s.iter().map(|_| Some(rolling)).collect(),
            laf_impact_dba: time_s
                .iter()
                .map(|&t| impact_at(t))
                .map(|l| l.is_finite().then_some(l))
                .collect(),
            time_s,
        },
    }
}

fn folder(dir: &Path, with_passby: bool) -> Vec<RunRow> {
    let mut rows = Vec::new();
    for speed in [100.0, 200.0] {
        for dip in [12.0, 24.0] {
            for mv in ["facing", "trailing"] {
                let r = row(speed, dip, mv);
                let p = if with_passby {
                    passby(speed, dip, mv)
                } else {
                    PassByRows::default()
                };
                write_job_part_with(dir, &r, &ForceRows::default(), &[], &p).unwrap();
                rows.push(r);
            }
        }
    }
    let order: Vec<String> = rows.iter().map(|r| r.job_id.clone()).collect();
    consolidate(dir, &order, &[]).unwrap();
    write_text_atomic(
        &dir.join("study.resolved.toml"),
        "[study]\nname = \"passby\"\n\n[track]\nkind = \"lumped\"\n",
    )
    .unwrap();
    rows
}

fn plot(dir: &Path) -> PlotReport {
    let opts = PlotOptions {
        cache_root: Some(dir.join("no-cache-here")),
    };
    plot_results_with(dir, &opts).unwrap()
}

#[test]
fn pass_by_figures_show_the_history_with_impacts_and_the_maximum_against_speed() {
    let tmp = tempfile::tempdir().unwrap();
    let tmp = match std::env::var_os("RAILIMPACT_PASSBY_PLOT_KEEP") {
        Some(keep) => {
            let _ = fs::remove_dir_all(&keep);
            fs::create_dir_all(&keep).unwrap();
            tempfile::TempDir::new_in(keep).unwrap()
        }
        None => tmp,
    };
    let rows = folder(tmp.path(), true);
    let ok: Vec<&RunRow> = rows.iter().collect();
    let tables = PassByTables::open(tmp.path()).unwrap();

    // The maximum against speed: one line per dip angle and move panel, the pass-by rows'
    // L_AF,max at each speed.
    let fig = max_figure(&tables, &ok, &|r| (r.dip_angle_mrad / 12.0) as usize).unwrap();
    assert_eq!(fig.panels.len(), 2);
    for (panel, mv) in fig.panels.iter().zip(["facing", "trailing"]) {
        assert!(panel.y.desc.contains("L_AF,max"), "{}", panel.y.desc);
        for dip in [12.0, 24.0] {
            let line = panel
                .lines
                .iter()
                .find(|l| l.label.starts_with(&format!("{dip} mrad")))
                .unwrap_or_else(|| panic!("{mv} {dip}: {:?}", panel.lines));
            let want: Vec<(f64, f64)> = [100.0, 200.0]
                .iter()
                .map(|&v| (v, laf_max(v, dip, mv) + 0.5))
                .collect();
            assert_eq!(line.points, want, "{mv} {dip}");
        }
        assert!(panel.lines.iter().any(|l| l.label == "rolling noise alone"));
    }

    // The history: one figure per speed, the impacts marked at their maxima.
    let (figs, note) =
        history_figures(&tables, &ok, &|r| (r.dip_angle_mrad / 12.0) as usize).unwrap();
    assert!(note.is_none());
    let stems: Vec<&str> = figs.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(stems, ["passby_100kmh", "passby_200kmh"]);
    let facing = &figs[0].3.panels[0];
    let marks: Vec<(f64, f64)> = facing
        .lines
        .iter()
        .filter(|l| l.points.len() == 1)
        .map(|l| l.points[0])
        .collect();
    assert_eq!(marks.len(), 8, "4 impacts × 2 dip angles");
    assert!(
        marks.contains(&(1.501, laf_max(100.0, 24.0, "facing"))),
        "{marks:?}"
    );

    // Drawn into the report's Noise section, PNG at the stated size.
    let report = plot(tmp.path());
    for name in ["passby_100kmh", "passby_200kmh", "passby_max_speed"] {
        let f = report
            .figures
            .iter()
            .find(|f| f.name == name)
            .unwrap_or_else(|| panic!("{name}: {}", report.summary()));
        assert_eq!(f.section, railimpact::plot::SECTION_NOISE);
        let decoder = png::Decoder::new(std::io::BufReader::new(fs::File::open(&f.png).unwrap()));
        let info = decoder.read_info().unwrap().info().clone();
        assert_eq!((info.width, info.height), f.size, "{name}");
        let svg = fs::read_to_string(&f.svg).unwrap();
        assert!(svg.contains("dB(A)") && svg.contains("mrad"), "{name}");
    }
    let html = fs::read_to_string(&report.report).unwrap();
    assert!(html.contains("passby_max_speed.png") && html.contains("passby_100kmh.svg"));
}

#[test]
fn without_pass_by_rows_the_figures_are_missing_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    folder(tmp.path(), false);
    let report = plot(tmp.path());
    let reason = &report
        .missing
        .iter()
        .find(|m| m.figure == MAX_FIGURE)
        .unwrap_or_else(|| panic!("{}", report.summary()))
        .reason;
    assert!(reason.contains("passby.parquet"), "{reason}");
    assert!(!report.figures.iter().any(|f| f.name.starts_with("passby")));
}
