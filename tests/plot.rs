//! Figures and report of a results folder (`railimpact::plot`): synthetic folders written
//! with the store's writers (closed-form force histories and spectra, one failed job), a
//! tiny engine run on the lumped track, partial and failed folders, the figures computed
//! from the resolved study (trajectory, mobilities, NORM pressure map), and the report in
//! a real headless Chromium (`RAILIMPACT_CHROMIUM`, see `scripts/browser`).
//!
//! PNGs are decoded with the `png` crate: their size must be the one the figure states
//! and they must not be blank. The report may link only files that exist.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

use railimpact::cache::Cache;
use railimpact::engine::{run_study, RunOptions};
use railimpact::plot::{plot_results, plot_results_with, style, PlotOptions, PlotReport};
use railimpact::store::{
    consolidate, write_job_part, write_manifest, write_text_atomic, CacheCounts, ForceRows,
    JobCounts, JobStatus, Manifest, RunRow, SpectrumRow, FORCE_FILE, RUNS_FILE, SPECTRA_FILE,
};
use railimpact::study::{expand, load_study};

const STUDY_TOML: &str = r#"# Resolved study: every default written out.
[study]
name = "synthetic"
description = "Plots of closed-form histories <checked & escaped>"

[grid]
speed_kmh = [100, 200]
dip_angle_mrad = [12, 24]
move = ["facing", "trailing"]

[track]
kind = "lumped"
pad_stiffness_kn_per_mm = 60.0
"#;

const F0: f64 = 1e5;

/// A job row; physics values from the closed-form history of [`history`].
fn row(speed: f64, dip: f64, mv: &str) -> (RunRow, ForceRows) {
    let id = format!("j{}{}{}", speed as i64, dip as i64, &mv[..1]);
    let f = history(speed, dip, mv);
    let (k, peak) = f
        .force_n
        .iter()
        .enumerate()
        .fold((0, f64::MIN), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
    let min = f.force_n.iter().copied().fold(f64::MAX, f64::min);
    let zero = f.force_n.iter().filter(|&&v| v == 0.0).count();
    let dt = f.t_s[1] - f.t_s[0];
    let r = RunRow {
        job_id: id,
        study: "synthetic".into(),
        speed_kmh: speed,
        dip_angle_mrad: dip,
        r#move: mv.into(),
        wheel: "rigid".into(),
        contact: "hertz".into(),
        static_load_n: F0,
        peak_force_n: Some(peak),
        peak_force_ratio: Some(peak / F0),
        min_force_n: Some(min),
        loss_of_contact: Some(zero > 0),
        loss_of_contact_s: Some(zero as f64 * dt),
        peak_position_m: Some(f.x_m[k]),
        impact_noise_dba: None,
        rolling_noise_dba: None,
        status: JobStatus::Ok,
        error: None,
        elapsed_s: 0.1,
        model_version: railimpact::MODEL_VERSION.into(),
        warnings: String::new(),
        effective_dip_angle_mrad: None,
        extra: vec![],
    };
    (r, f)
}

/// F0 plus a Gaussian impact at x = 0.3 m of height F0 · dip · speed / 1000, and for the
/// largest case (24 mrad, 200 km/h) 3 cm without contact after it; wing contact for
/// x < 0.32 m, nose contact for x > 0.28 m (load shared linearly between). Facing runs
/// from −2 to 2 m, trailing back.
fn history(speed: f64, dip: f64, mv: &str) -> ForceRows {
    let n = 4001;
    let v = speed / 3.6;
    let mut f = ForceRows::default();
    for i in 0..n {
        let s = -2.0 + 4.0 * i as f64 / (n - 1) as f64;
        let x = if mv == "facing" { s } else { -s };
        let mut force = F0 * (1.0 + dip * speed / 1000.0 * (-((x - 0.3) / 0.01).powi(2)).exp());
        if dip == 24.0 && speed == 200.0 && (0.33..0.36).contains(&x) {
            force = 0.0;
        }
        let share = ((x - 0.28) / 0.04).clamp(0.0, 1.0);
        f.t_s.push((s + 2.0) / v);
        f.x_m.push(x);
        f.force_n.push(force);
        f.force_wing_n
            .push((x < 0.32).then_some(force * (1.0 - share)));
        f.force_nose_n.push((x > 0.28).then_some(force * share));
        f.wheel_z_m.push(0.0);
        f.rail_z_m.push(-1e-3);
    }
    f
}

/// Nominal one-third octave bands of the synthetic spectra (Hz).
const BANDS: [f64; 25] = [
    20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0, 200.0, 250.0, 315.0, 400.0,
    500.0, 630.0, 800.0, 1000.0, 1250.0, 1600.0, 2000.0, 2500.0, 3150.0, 4000.0, 5000.0,
];

/// Closed-form spectra of a job (every quantity of the noise stage, or without the
/// radiated ones when `radiating` is false), and its overall levels (impact, rolling).
fn noise(speed: f64, dip: f64, radiating: bool) -> (Vec<SpectrumRow>, f64, f64) {
    let lg = |v: f64| v.log10();
    let a = |f: f64| -20.0 * (lg(f) - 3.1).powi(2); // an A-weighting-like curve
    let mut out = Vec::new();
    let mut push = |q: &str, r: &str, level: &dyn Fn(f64) -> f64| {
        out.extend(BANDS.iter().map(|&f| SpectrumRow {
            quantity: q.into(),
            band_hz: f,
            level_db: level(f),
            reference: r.into(),
        }))
    };
    let v = 20.0 * lg(speed / 100.0);
    push("contact_force", "1 N", &|f| {
        100.0 + dip + v - 10.0 * lg(f / 100.0)
    });
    push("equivalent_roughness", "1 um", &|f| {
        15.0 + dip / 2.0 - 15.0 * lg(f / 100.0)
    });
    if radiating {
        let impact = |f: f64| 85.0 + dip / 2.0 + v - 30.0 * (lg(f) - 3.0).powi(2);
        let rolling = |f: f64| 75.0 + 1.5 * v - 30.0 * (lg(f) - 3.0).powi(2);
        push("impact_pressure", "20 uPa", &impact);
        push("impact_pressure_a", "20 uPa", &|f| impact(f) + a(f));
        push("rolling_pressure", "20 uPa", &rolling);
        push("rolling_pressure_a", "20 uPa", &|f| rolling(f) + a(f));
    }
    (out, 90.0 + dip / 4.0 + v, 80.0 + 1.5 * v)
}

/// A consolidated results folder: 8 ok jobs (2 speeds × 2 dip angles × 2 moves) and one
/// failed job, empty spectra, the resolved study and a manifest.
fn synthetic(dir: &Path) -> Vec<RunRow> {
    synthetic_with(dir, None)
}

/// As [`synthetic`], with the noise stage's spectra and overall levels when `radiating`
/// is given (Some(false): contact force and equivalent roughness only, as on the lumped
/// track).
fn synthetic_with(dir: &Path, radiating: Option<bool>) -> Vec<RunRow> {
    let mut rows = Vec::new();
    for speed in [100.0, 200.0] {
        for dip in [12.0, 24.0] {
            for mv in ["facing", "trailing"] {
                let (mut r, f) = row(speed, dip, mv);
                let spectra = match radiating {
                    None => Vec::new(),
                    Some(rad) => {
                        let (s, impact, rolling) = noise(speed, dip, rad);
                        if rad {
                            r.impact_noise_dba = Some(impact);
                            r.rolling_noise_dba = Some(rolling);
                        }
                        s
                    }
                };
                write_job_part(dir, &r, &f, &spectra).unwrap();
                rows.push(r);
            }
        }
    }
    let (mut failed, _) = row(150.0, 12.0, "facing");
    failed.job_id = "failedjob".into();
    failed.status = JobStatus::Failed;
    failed.error = Some("contact: no convergence".into());
    for v in [
        &mut failed.peak_force_n,
        &mut failed.peak_force_ratio,
        &mut failed.min_force_n,
        &mut failed.loss_of_contact_s,
        &mut failed.peak_position_m,
    ] {
        *v = None;
    }
    failed.loss_of_contact = None;
    write_job_part(dir, &failed, &ForceRows::default(), &[]).unwrap();
    rows.push(failed);
    let order: Vec<String> = rows.iter().map(|r| r.job_id.clone()).collect();
    consolidate(dir, &order, &[]).unwrap();
    write_text_atomic(&dir.join("study.resolved.toml"), STUDY_TOML).unwrap();
    let now = SystemTime::now();
    write_manifest(
        dir,
        &Manifest {
            study: "synthetic".into(),
            model_version: railimpact::MODEL_VERSION.into(),
            start_time: now,
            end_time: now,
            jobs: JobCounts {
                total: 9,
                ok: 8,
                failed: 1,
                cached: 0,
            },
            cache: CacheCounts::default(),
            threads: 1,
        },
    )
    .unwrap();
    rows
}

/// Width, height and RGB(A) samples of a PNG file, decoded.
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>, usize) {
    let decoder = png::Decoder::new(std::io::BufReader::new(fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let channels = info.color_type.samples();
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", path.display());
    (info.width, info.height, buf, channels)
}

/// Variance of the luma and the share of pixels that differ from the most common colour
/// (the background).
fn contrast(rgb: &[u8], channels: usize) -> (f64, f64) {
    let px: Vec<&[u8]> = rgb.chunks_exact(channels).collect();
    let luma: Vec<f64> = px
        .iter()
        .map(|p| {
            if channels >= 3 {
                0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64
            } else {
                p[0] as f64
            }
        })
        .collect();
    let mean = luma.iter().sum::<f64>() / luma.len() as f64;
    let var = luma.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / luma.len() as f64;
    let mut counts = std::collections::HashMap::new();
    for p in &px {
        *counts.entry(&p[..channels.min(3)]).or_insert(0usize) += 1;
    }
    let background = counts.values().copied().max().unwrap_or(0);
    (var, 1.0 - background as f64 / px.len() as f64)
}

/// Checks every figure's PNG (stated size, not blank) and SVG (stated size).
fn check_figures(report: &PlotReport) {
    for f in &report.figures {
        let (w, h, rgb, ch) = decode_png(&f.png);
        assert_eq!((w, h), f.size, "{}", f.png.display());
        let (var, inked) = contrast(&rgb, ch);
        assert!(
            var > 0.0 && inked > 0.01,
            "{} looks blank: variance {var}, inked {inked}",
            f.name
        );
        let svg = fs::read_to_string(&f.svg).unwrap();
        let head = format!("<svg width=\"{}\" height=\"{}\"", f.size.0, f.size.1);
        assert!(
            svg.starts_with(&head),
            "{}: {}",
            f.svg.display(),
            &svg[..80.min(svg.len())]
        );
        assert!(svg.trim_end().ends_with("</svg>"));
    }
}

/// Every `src="…"` and `href="…"` of the page, fragments (`#…`) left out.
fn references(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["src=\"", "href=\""] {
        let mut rest = html;
        while let Some(i) = rest.find(attr) {
            rest = &rest[i + attr.len()..];
            let end = rest.find('"').unwrap();
            if !rest[..end].starts_with('#') {
                out.push(rest[..end].to_string());
            }
            rest = &rest[end..];
        }
    }
    out
}

/// The report links only existing files, by relative path inside plots/, and links
/// every figure drawn.
fn check_report_links(report: &PlotReport) -> String {
    let html = fs::read_to_string(&report.report).unwrap();
    let refs = references(&html);
    for r in &refs {
        assert!(
            !r.contains("://") && !r.starts_with('/'),
            "not relative: {r}"
        );
        let p = report.plots_dir.join(r);
        assert!(p.is_file(), "report links {r}, which does not exist");
    }
    for f in &report.figures {
        for file in [&f.png, &f.svg] {
            let name = file.file_name().unwrap().to_str().unwrap();
            assert!(
                refs.iter().any(|r| r == name),
                "{name} is not in the report"
            );
        }
    }
    html
}

fn names(report: &PlotReport) -> BTreeSet<String> {
    report.figures.iter().map(|f| f.name.clone()).collect()
}

fn figure_files(dir: &Path) -> BTreeSet<String> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
        .collect()
}

/// Plots `dir` looking for the flexible wheel in an empty cache (the machine's cache does
/// not change what is drawn).
fn plot(dir: &Path) -> PlotReport {
    let opts = PlotOptions {
        cache_root: Some(dir.join("no-cache-here")),
    };
    plot_results_with(dir, &opts).unwrap()
}

/// The size a figure of this name states.
fn stated(name: &str) -> (u32, u32) {
    let starts = |p: &str| name.starts_with(p);
    if starts("force_spectrum") || starts("roughness_") || starts("noise_") {
        style::SPECTRUM_SIZE
    } else if starts("force_") {
        style::FORCE_SIZE
    } else if starts("trajectory") {
        style::TRAJECTORY_SIZE
    } else if starts("mobility") {
        style::MOBILITY_SIZE
    } else if starts("pressure") {
        style::PRESSURE_SIZE
    } else {
        style::SWEEP_SIZE
    }
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn missing<'a>(report: &'a PlotReport, figure: &str) -> &'a str {
    &report
        .missing
        .iter()
        .find(|m| m.figure == figure)
        .unwrap_or_else(|| panic!("{figure} not listed as missing: {}", report.summary()))
        .reason
}

fn svg_of(report: &PlotReport, name: &str) -> String {
    let f = report
        .figures
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("{name} not drawn: {}", report.summary()));
    fs::read_to_string(&f.svg).unwrap()
}

/// Every file of the plots folder `dir`, by name, with its bytes.
fn plot_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, fs::read(&p).unwrap())
        })
        .collect();
    files.sort();
    files
}

#[test]
fn one_and_two_threads_draw_the_same_files_and_report() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic_with(tmp.path(), Some(true));
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let report = pool.install(|| plot(tmp.path()));
        (report, plot_files(&tmp.path().join("plots")))
    };
    let (one, files_one) = on(1);
    let (two, files_two) = on(2);
    assert!(one.figures.len() >= 15, "{}", one.summary());
    // The figures, missing entries and notes in the same order, hence the same report.
    assert_eq!(one, two);
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&files_one), names(&files_two));
    for ((name, a), (_, b)) in files_one.iter().zip(&files_two) {
        assert!(a == b, "{name} differs between 1 and 2 threads");
    }
}

#[test]
fn a_complete_folder_gives_every_figure_at_its_stated_size() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic(tmp.path());
    let report = plot(tmp.path());
    let expected = set(&[
        "force_100kmh_12mrad",
        "force_100kmh_24mrad",
        "force_200kmh_12mrad",
        "force_200kmh_24mrad",
        "peak_force_ratio",
        "min_force",
        "loss_of_contact",
        "trajectory_12mrad",
        "trajectory_24mrad",
        "mobility",
    ]);
    assert_eq!(names(&report), expected, "{}", report.summary());
    for f in &report.figures {
        assert_eq!(f.size, stated(&f.name), "{}", f.name);
    }
    check_figures(&report);
    // Exactly the drawn figures are in plots/, and nothing else but the report.
    let files: BTreeSet<String> = expected
        .iter()
        .flat_map(|n| [format!("{n}.png"), format!("{n}.svg")])
        .collect();
    assert_eq!(figure_files(&report.plots_dir), files);
    assert_eq!(report.report, tmp.path().join("plots").join("report.html"));
    // No noise results: the spectra figures are missing, and say why.
    for figure in [
        "contact-force spectra (one-third octaves)",
        "equivalent roughness with the ISO 3095 limit",
        "impact and rolling noise spectra",
    ] {
        assert_eq!(
            missing(&report, figure),
            "spectra.parquet is empty: no noise results"
        );
    }
    assert_eq!(
        missing(&report, "overall impact noise dB(A) against speed"),
        "runs.parquet has no impact_noise_dba values: no noise results"
    );
    assert_eq!(
        missing(&report, "contact pressure map at the transition"),
        "no job used the NORM contact model"
    );
    assert!(
        report
            .notes
            .iter()
            .any(|n| n.contains("1 of 9 jobs failed")),
        "{:?}",
        report.notes
    );
}

#[test]
fn the_report_links_only_existing_files_and_shows_study_jobs_and_parameters() {
    let tmp = tempfile::tempdir().unwrap();
    let rows = synthetic(tmp.path());
    let report = plot_results(tmp.path()).unwrap();
    let html = check_report_links(&report);
    assert!(html.contains("<h1>Study synthetic</h1>"));
    assert!(html.contains("closed-form histories &lt;checked &amp; escaped&gt;"));
    for r in &rows {
        assert!(
            html.contains(&format!(">{}<", r.job_id)),
            "{} not in the job table",
            r.job_id
        );
    }
    assert!(
        html.contains("contact: no convergence"),
        "the failed job's error"
    );
    assert!(
        html.contains("pad_stiffness_kn_per_mm = 60.0"),
        "resolved parameters"
    );
    assert!(html.contains("spectra.parquet is empty: no noise results"));
    // The peak of the 200 km/h, 24 mrad facing job: F0 (1 + 24 · 0.2) = 580 kN.
    assert!(html.contains("<td>580.0</td>"), "peak force in kN");
}

#[test]
fn figures_carry_axis_units_and_legends() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic(tmp.path());
    let report = plot_results(tmp.path()).unwrap();
    let svg = |name: &str| {
        let f = report.figures.iter().find(|f| f.name == name).unwrap();
        fs::read_to_string(&f.svg).unwrap()
    };
    let ratio = svg("peak_force_ratio");
    for text in [
        "Train speed (km/h)",
        "Peak force / static load F0 (1)",
        "12 mrad",
        "24 mrad",
        "loss of contact",
        "facing move",
        "trailing move",
    ] {
        assert!(ratio.contains(text), "peak_force_ratio.svg lacks {text:?}");
    }
    let force = svg("force_200kmh_24mrad");
    for text in [
        "Contact force (kN)",
        "from the theoretical crossing point (m)",
        "facing: wing",
        "trailing: nose",
        "static load F0",
        "200 km/h, dip angle 24 mrad",
    ] {
        assert!(
            force.contains(text),
            "force_200kmh_24mrad.svg lacks {text:?}"
        );
    }
    assert!(svg("min_force").contains("Minimum contact force (kN)"));
    assert!(svg("loss_of_contact").contains("Time without contact (ms)"));
}

#[test]
fn a_folder_without_force_table_still_draws_the_runs_figures_and_names_what_is_missing() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic(tmp.path());
    let first = plot(tmp.path());
    assert_eq!(first.figures.len(), 10, "{}", first.summary());
    fs::remove_file(tmp.path().join(FORCE_FILE)).unwrap();
    fs::remove_file(tmp.path().join("manifest.json")).unwrap();
    let report = plot(tmp.path());
    let expected = set(&[
        "peak_force_ratio",
        "min_force",
        "loss_of_contact",
        "trajectory_12mrad",
        "trajectory_24mrad",
        "mobility",
    ]);
    assert_eq!(names(&report), expected);
    check_figures(&report);
    let force = report
        .missing
        .iter()
        .find(|m| m.figure == "contact force against position")
        .expect("force figures listed as missing");
    assert!(
        force.reason.contains("force.parquet is missing"),
        "{}",
        force.reason
    );
    assert!(report.notes.iter().any(|n| n == "manifest.json is missing"));
    // The force figures of the first plot are gone: plots/ matches the report.
    assert!(figure_files(&report.plots_dir)
        .iter()
        .all(|f| !f.starts_with("force_")));
    let html = check_report_links(&report);
    assert!(html.contains("force.parquet is missing"));
    assert!(!html.contains("force_100kmh"));
}

#[test]
fn a_study_whose_jobs_all_failed_gives_a_report_without_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let (mut r, _) = row(100.0, 12.0, "facing");
    r.status = JobStatus::Failed;
    r.error = Some("numerical: singular matrix".into());
    r.peak_force_n = None;
    r.peak_force_ratio = None;
    r.min_force_n = None;
    r.loss_of_contact = None;
    r.loss_of_contact_s = None;
    r.peak_position_m = None;
    write_job_part(tmp.path(), &r, &ForceRows::default(), &[]).unwrap();
    consolidate(tmp.path(), &[r.job_id.clone()], &[]).unwrap();
    let report = plot_results(tmp.path()).unwrap();
    assert!(report.figures.is_empty(), "{}", report.summary());
    for what in [
        "contact force against position",
        "Peak contact force over static load",
    ] {
        let m = report.missing.iter().find(|m| m.figure == what).unwrap();
        assert_eq!(m.reason, "no ok job in runs.parquet");
    }
    let html = check_report_links(&report);
    assert!(html.contains("numerical: singular matrix"));
    assert!(!html.contains("<img"));
}

#[test]
fn a_missing_folder_or_runs_table_is_an_input_error_naming_the_path() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("no-such-study");
    let e = plot_results(&missing).unwrap_err();
    assert!(e.is_input(), "{e}");
    assert!(e.to_string().contains("no-such-study"), "{e}");

    let empty = tmp.path().join("empty");
    fs::create_dir_all(empty.join("parts")).unwrap();
    let e = plot_results(&empty).unwrap_err();
    assert!(e.is_input(), "{e}");
    let text = e.to_string();
    assert!(
        text.contains(&empty.join(RUNS_FILE).display().to_string()),
        "{text}"
    );
    assert!(
        text.contains("not consolidated") || text.contains("parts"),
        "{text}"
    );
    assert!(!empty.join("plots").exists(), "nothing written on error");
}

#[test]
fn an_engine_run_of_a_tiny_lumped_study_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("tiny.toml");
    fs::write(
        &study,
        "[study]\nname = \"tiny\"\n\n[grid]\nspeed_kmh = [60, 100]\nmove = [\"facing\", \
         \"trailing\"]\n\n[track]\nkind = \"lumped\"\n\n[simulation]\nsection_length_m = 1.0\n\
         green_duration_s = 0.1\n",
    )
    .unwrap();
    let loaded = load_study(&study).unwrap();
    let out = tmp.path().join("out");
    let opts = RunOptions {
        out_dir: out.clone(),
        cache: Arc::new(Cache::open(tmp.path().join("cache")).unwrap()),
        threads: 2,
        shard: None,
        quiet: true,
    };
    let run = run_study(&loaded, &opts).unwrap();
    assert_eq!(run.ok, expand(&loaded).unwrap().len(), "{run:?}");
    let report = plot_results(&out).unwrap();
    let got = names(&report);
    for name in [
        "force_60kmh_12mrad",
        "force_100kmh_12mrad",
        "peak_force_ratio",
        "min_force",
    ] {
        assert!(got.contains(name), "{name} not drawn: {}", report.summary());
    }
    check_figures(&report);
    check_report_links(&report);
}

#[test]
fn noise_tables_give_spectra_per_speed_and_noise_against_speed() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic_with(tmp.path(), Some(true));
    let report = plot(tmp.path());
    let got = names(&report);
    for name in [
        "force_spectrum_100kmh",
        "force_spectrum_200kmh",
        "roughness_100kmh",
        "roughness_200kmh",
        "noise_spectrum_100kmh",
        "noise_spectrum_200kmh",
        "noise_speed",
    ] {
        assert!(got.contains(name), "{name} not drawn: {}", report.summary());
    }
    for f in &report.figures {
        assert_eq!(f.size, stated(&f.name), "{}", f.name);
    }
    check_figures(&report);
    let html = check_report_links(&report);
    for section in ["Spectra in one-third octave bands", "Noise"] {
        assert!(html.contains(&format!("<h2>{section}</h2>")), "{section}");
    }
    for figure in [
        "contact-force spectra (one-third octaves)",
        "impact and rolling noise spectra",
        "overall impact noise dB(A) against speed",
    ] {
        assert!(
            report.missing.iter().all(|m| m.figure != figure),
            "{figure}: {}",
            report.summary()
        );
    }
    let force = svg_of(&report, "force_spectrum_200kmh");
    for text in [
        "Contact force level (dB re 1 N)",
        "One-third octave band centre frequency (Hz)",
        "12 mrad",
        "24 mrad",
        "facing move",
        "trailing move",
        "1k",
    ] {
        assert!(force.contains(text), "force_spectrum lacks {text:?}");
    }
    let rough = svg_of(&report, "roughness_100kmh");
    assert!(rough.contains("ISO 3095 limit"));
    assert!(rough.contains("Equivalent roughness level (dB re 1 µm)"));
    let noise = svg_of(&report, "noise_spectrum_100kmh");
    assert!(noise.contains("rolling noise") && noise.contains("dB(A) re 20 µPa"));
    let speed = svg_of(&report, "noise_speed");
    for text in [
        "Train speed (km/h, logarithmic)",
        "Overall level (dB(A) re 20 µPa)",
        "rolling noise",
        "12 mrad",
    ] {
        assert!(speed.contains(text), "noise_speed lacks {text:?}");
    }
    // The job table shows the overall levels: 90 + 24/4 + 20 lg 2 = 102.0 dB(A).
    assert!(
        html.contains("<td>102.0</td>"),
        "impact noise in the job table"
    );
}

#[test]
fn without_spectra_the_spectrum_figures_are_missing_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic_with(tmp.path(), Some(true));
    fs::remove_file(tmp.path().join(SPECTRA_FILE)).unwrap();
    let report = plot(tmp.path());
    for figure in [
        "contact-force spectra (one-third octaves)",
        "equivalent roughness with the ISO 3095 limit",
        "impact and rolling noise spectra",
    ] {
        assert_eq!(
            missing(&report, figure),
            "spectra.parquet is missing: no spectra"
        );
    }
    // The overall levels are in runs.parquet: that figure is still drawn.
    assert!(names(&report).contains("noise_speed"));
    assert!(!names(&report).iter().any(|n| n.contains("spectrum")));
    let html = check_report_links(&report);
    assert!(html.contains("spectra.parquet is missing: no spectra"));

    // Contact force and roughness only (the lumped track radiates nothing).
    let lumped = tempfile::tempdir().unwrap();
    synthetic_with(lumped.path(), Some(false));
    let report = plot(lumped.path());
    let got = names(&report);
    assert!(got.contains("force_spectrum_100kmh") && got.contains("roughness_200kmh"));
    assert!(!got.iter().any(|n| n.starts_with("noise_")));
    let why = missing(&report, "impact and rolling noise spectra");
    assert!(
        why.contains("no impact_pressure_a rows") && why.contains("lumped track does not radiate"),
        "{why}"
    );
    check_figures(&report);
    check_report_links(&report);
}

#[test]
fn trajectory_and_mobilities_are_computed_from_the_resolved_study() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic(tmp.path());
    let report = plot(tmp.path());
    let traj = svg_of(&report, "trajectory_24mrad");
    for text in [
        "Quasi-static trajectory: dip angle 24 mrad, estimated 2", // 24.xx or 23.xx
        "wheel (static, tread datum)",
        "wing rail (rigid heights)",
        "crossing nose (rigid heights)",
        "slopes fitted either side",
        "Height (mm)",
        "Contact force (kN)",
    ] {
        assert!(traj.contains(text), "trajectory lacks {text:?}");
    }
    let mob = svg_of(&report, "mobility");
    for text in [
        "rail at x_t = ",
        "m, lumped track",
        "rigid wheel",
        "contact spring, k_H = 1440 kN/mm",
        "Mobility magnitude |Y| (m/(N·s))",
        "Frequency (Hz)",
    ] {
        assert!(mob.contains(text), "mobility lacks {text:?}");
    }
    assert!(!mob.contains("flexible wheel"), "not in the (empty) cache");
    assert!(
        report
            .notes
            .iter()
            .any(|n| n.contains("flexible wheel mobility not drawn")
                && n.contains("no job used wheel = \"flexible\"")),
        "{:?}",
        report.notes
    );

    // The library calls behind the figures: the generic pair's V changes slope by exactly
    // the dip angle, and the lumped track's mobility is jω/(K + jωC − ω²M).
    let text = fs::read_to_string(tmp.path().join("study.resolved.toml")).unwrap();
    let study = railimpact::study::parse_study_str(&text, "s.toml", tmp.path()).unwrap();
    let jobs = expand(&study).unwrap();
    let f24 = &jobs
        .iter()
        .find(|j| j.file.crossing.dip_angle_mrad == 24.0)
        .unwrap()
        .file;
    let g = railimpact::plot::crossing::build(f24, tmp.path(), "s.toml", None).unwrap();
    let e = g.estimate.unwrap();
    assert!((e.estimated_dip_angle_mrad - 24.0).abs() < 0.5, "{e:?}");
    let freqs = [10.0, 50.0, 200.0, 1000.0];
    let y = railimpact::plot::mobility::track_mobility(f24, tmp.path(), "s.toml", &freqs).unwrap();
    let t = &f24.track;
    let (m, k, c) = (
        t.lumped_mass_kg,
        t.lumped_stiffness_mn_per_m * 1e6,
        t.lumped_damping_kns_per_m * 1e3,
    );
    for (f, y) in freqs.iter().zip(&y) {
        let w = 2.0 * std::f64::consts::PI * f;
        let exact =
            num_complex::Complex64::new(0.0, w) / num_complex::Complex64::new(k - w * w * m, w * c);
        assert!(
            (y - exact).norm() <= 1e-9 * exact.norm(),
            "{f} Hz: {y} vs {exact}"
        );
    }

    // Without the resolved study these figures are missing, and say why.
    fs::remove_file(tmp.path().join("study.resolved.toml")).unwrap();
    let report = plot(tmp.path());
    for figure in [
        "quasi-static trajectory and estimated dip angle",
        "track and wheel mobilities",
        "contact pressure map at the transition",
    ] {
        assert!(
            missing(&report, figure).starts_with("study.resolved.toml is missing"),
            "{figure}: {}",
            report.summary()
        );
    }
    assert!(!names(&report).iter().any(|n| n.starts_with("trajectory")));
    check_report_links(&report);
}

/// A results folder of one NORM job on the generic 3-D crossing (runs and force tables
/// from the closed-form history; the geometry is rebuilt from the resolved study).
fn norm_folder(dir: &Path) {
    let (mut r, f) = row(100.0, 12.0, "facing");
    r.contact = "norm".into();
    write_job_part(dir, &r, &f, &[]).unwrap();
    consolidate(dir, &[r.job_id.clone()], &[]).unwrap();
    write_text_atomic(
        &dir.join("study.resolved.toml"),
        "[study]\nname = \"norm\"\n\n[grid]\nspeed_kmh = [100]\ndip_angle_mrad = [12]\n\
         contact = [\"norm\"]\n\n[track]\nkind = \"lumped\"\n\n[crossing]\nkind = \"generic\"\n",
    )
    .unwrap();
}

#[test]
fn a_norm_study_gets_its_pressure_map_at_the_transition() {
    let tmp = tempfile::tempdir().unwrap();
    norm_folder(tmp.path());
    let report = plot(tmp.path());
    let got = names(&report);
    for name in ["pressure", "trajectory", "mobility"] {
        assert!(got.contains(name), "{name} not drawn: {}", report.summary());
    }
    for f in &report.figures {
        assert_eq!(f.size, stated(&f.name), "{}", f.name);
    }
    check_figures(&report);
    let html = check_report_links(&report);
    assert!(html.contains("<h2>Crossing geometry, mobilities and contact</h2>"));
    let svg = svg_of(&report, "pressure");
    for text in [
        "Contact pressure (MPa)",
        "Lateral position y (mm, + towards the field side)",
        "x − x_t along the track (mm)",
        "wing rail:",
        "crossing nose:",
    ] {
        assert!(svg.contains(text), "pressure map lacks {text:?}");
    }

    // The map carries the static load: Σ p ΔA = F0, shared by both rails at the transition.
    let text = fs::read_to_string(tmp.path().join("study.resolved.toml")).unwrap();
    let study = railimpact::study::parse_study_str(&text, "s.toml", tmp.path()).unwrap();
    let f = &expand(&study).unwrap()[0].file;
    let g = railimpact::plot::crossing::build(f, tmp.path(), "s.toml", None).unwrap();
    let x = g.estimate.as_ref().unwrap().transition_x_m;
    let (surface, wheel) = g.surface.as_ref().unwrap();
    let settings = railimpact::pipeline::crossing::table_settings(f);
    let map = railimpact::plot::pressure_map::compute(
        surface.as_ref(),
        wheel,
        &settings,
        x,
        1e5,
        "s.toml",
    )
    .unwrap();
    assert!(
        (map.total_force_n() - 1e5).abs() < 1e-3 * 1e5,
        "{}",
        map.total_force_n()
    );
    let rails: f64 = map.rails.iter().map(|r| r.force_n).sum();
    assert!((rails - 1e5).abs() < 1e-3 * 1e5, "{rails}");
    assert!(map.rails.iter().all(|r| r.force_n > 1e3), "{:?}", map.rails);
    assert!(map.peak_mpa() > 500.0 && map.peak_mpa() < 20_000.0);
}

#[test]
fn the_flexible_wheel_is_drawn_when_its_modal_model_is_cached() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("results");
    synthetic(&dir);
    // A coarse wheel model, so that building it for the test takes a moment.
    let text =
        format!("{STUDY_TOML}\n[vehicle]\nwheel_modes_max_hz = 1500.0\nwheel_mesh_size_m = 0.04\n");
    write_text_atomic(&dir.join("study.resolved.toml"), &text).unwrap();
    let study = railimpact::study::parse_study_str(&text, "s.toml", &dir).unwrap();
    let cache_root = tmp.path().join("cache");
    let opts = PlotOptions {
        cache_root: Some(cache_root.clone()),
    };
    let before = plot_results_with(&dir, &opts).unwrap();
    assert!(!svg_of(&before, "mobility").contains("flexible wheel"));
    let cache = Cache::open(&cache_root).unwrap();
    railimpact::wheel::flexible_from_study(&cache, &study.file.vehicle, &dir, "s.toml").unwrap();
    let report = plot_results_with(&dir, &opts).unwrap();
    let mob = svg_of(&report, "mobility");
    assert!(mob.contains("flexible wheel") && mob.contains("rigid wheel"));
    assert!(
        report
            .notes
            .iter()
            .all(|n| !n.contains("flexible wheel mobility not drawn")),
        "{:?}",
        report.notes
    );
    check_figures(&report);
}

/// Runs `cmd` to completion, killing it after `limit` (a guard against a hung browser,
/// not a timing assertion).
fn run_bounded(cmd: &mut Command, limit: Duration) -> std::process::Output {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {cmd:?}: {e}"));
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "{cmd:?} did not finish in {limit:?}; stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

fn chromium(bin: &Path, profile: &Path) -> Command {
    let mut c = Command::new(bin);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

#[test]
fn the_report_renders_in_headless_chromium() {
    let bin = match std::env::var_os("RAILIMPACT_CHROMIUM") {
        Some(b) if !b.is_empty() => PathBuf::from(b),
        _ => {
            if std::env::var("RAILIMPACT_SKIP_BROWSER").as_deref() == Ok("1") {
                eprintln!("RAILIMPACT_SKIP_BROWSER=1: the headless-browser check is skipped");
                return;
            }
            panic!(
                "RAILIMPACT_CHROMIUM is not set: run with RAILIMPACT_CHROMIUM=\"$(scripts/browser)\" \
                 (installs Debian's chromium), or set RAILIMPACT_SKIP_BROWSER=1 to skip this check"
            );
        }
    };
    let tmp = tempfile::tempdir().unwrap();
    let results = tmp.path().join("results");
    synthetic(&results);
    let report = plot_results(&results).unwrap();
    let url = format!("file://{}", report.report.canonicalize().unwrap().display());
    let limit = Duration::from_secs(120);

    let shot = tmp.path().join("screenshot.png");
    let out = run_bounded(
        chromium(&bin, &tmp.path().join("profile1"))
            .arg(format!("--screenshot={}", shot.display()))
            .arg("--window-size=1200,900")
            .arg(&url),
        limit,
    );
    assert!(
        out.status.success() && shot.is_file(),
        "chromium failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let (w, h, rgb, ch) = decode_png(&shot);
    assert_eq!((w, h), (1200, 900), "screenshot size");
    let (var, inked) = contrast(&rgb, ch);
    assert!(
        var > 0.0 && inked > 0.02,
        "the screenshot is blank: variance {var}, inked {inked}"
    );

    // The page loaded without broken images: the report's script marks the body.
    let out = run_bounded(
        chromium(&bin, &tmp.path().join("profile2"))
            .arg("--dump-dom")
            .arg(&url),
        limit,
    );
    assert!(
        out.status.success(),
        "chromium --dump-dom failed: {}",
        out.status
    );
    let dom = String::from_utf8_lossy(&out.stdout);
    assert!(
        dom.contains("<h1>Study synthetic</h1>"),
        "the page did not load"
    );
    assert!(
        dom.contains("data-images=\"ok\""),
        "images did not load: {}",
        dom.lines()
            .find(|l| l.contains("<body"))
            .unwrap_or("(no body)")
    );
}
