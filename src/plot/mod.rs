//! Figures and an HTML report of a results folder.
//!
//! [`plot_results`]`(dir)` reads whatever tables `dir` holds (see [`data`]) and writes,
//! into `dir/plots/`, each figure as PNG and SVG plus a self-contained `report.html`
//! (study, resolved parameters, job table, figures linked by relative path, and what is
//! missing and why). Figures, and what each needs:
//!
//! - `force_<speed>kmh_<dip>mrad` ([`force_history`], force.parquet): contact force
//!   against position per job group, moves (and wheel / contact models) overlaid, with
//!   the wing and nose contact bands beneath;
//! - `peak_force_ratio` ([`peak_ratio`]), `min_force` ([`min_force`]) and
//!   `loss_of_contact` ([`loss_duration`], only when some job lost contact), runs.parquet:
//!   against speed, one line per dip angle, facing and trailing panels ([`speed_sweep`]);
//! - `force_spectrum_<speed>kmh`, `roughness_<speed>kmh` (with the ISO 3095 limit) and
//!   `noise_spectrum_<speed>kmh` (impact with rolling noise) ([`spectra`], spectra.parquet
//!   quantities `contact_force`, `equivalent_roughness`, `impact_pressure_a`,
//!   `rolling_pressure_a`): one-third octave spectra, one figure per speed;
//! - `noise_speed` ([`noise_speed`], runs.parquet `impact_noise_dba`,
//!   `rolling_noise_dba`): overall dB(A) against speed on a logarithmic axis;
//! - `passby_<speed>kmh` and `passby_max_speed` ([`passby`], passby.parquet and
//!   passby_history.parquet): the pass-by's L_AF(t) with the impacts marked, and its
//!   L_AF,max against speed per dip angle;
//! - `spread_ecdf`, `dip_shift` ([`spread`], runs.parquet, studies with a sampled axis):
//!   distributions of peak force and impact noise per group of the other parameters, and
//!   the effective dip angle against the lateral shift;
//! - `trajectory` / `trajectory_<dip>mrad` ([`trajectory`], computed from
//!   study.resolved.toml by [`crossing`]): the quasi-static trajectory and its estimated dip
//!   angle, one per crossing geometry;
//! - `mobility` ([`mobility`], study.resolved.toml; the flexible wheel only when its modal
//!   model is in the cache, [`PlotOptions::cache_root`]): rail, wheel and contact mobilities;
//! - `pressure` / `pressure_<dip>mrad` ([`pressure_map`], study.resolved.toml, when some ok
//!   job used `contact = "norm"`): NORM pressure at the transition under F0.
//!
//! The computed figures (trajectory, mobility, pressure) take a few seconds per crossing
//! geometry at most. A partial or failed study draws what exists: a figure that cannot be
//! drawn is a [`Missing`] entry (in the report and in the returned [`PlotReport`]), never an
//! error. Errors: `dir` missing or without `runs.parquet` ([`crate::Error::Input`] naming
//! the path); the plots folder cannot be written ([`crate::Error::Io`]).
//! The tables are read once ([`data::load`]; a data table's footer once, each job's row
//! groups by the one figure that draws the job) and the figures are built and drawn on
//! the current rayon pool in a fixed order (`tasks.rs`): the files and the report are the
//! same for any number of threads.
//! Files are written to temporary names, fsynced and renamed; figures of an earlier plot
//! that were not drawn again are removed, so `plots/` holds exactly what the report shows.
//! Drawing holds the results folder's lock ([`crate::store::lock_results`]), so runs and
//! plots of one folder take turns.
//! All figures share one style ([`style`]); each figure is one small file.

pub mod axis;
pub mod calibration;
pub mod canvas;
pub mod chart;
pub mod crossing;
pub mod data;
pub mod force_history;
pub mod group;
pub mod lines;
pub mod loss_duration;
pub mod min_force;
pub mod mobility;
pub mod noise_speed;
pub mod passby;
pub mod peak_ratio;
pub mod pressure_map;
pub mod report;
pub mod resolved;
pub mod series;
pub mod spectra;
pub mod speed_sweep;
pub mod spread;
mod stages;
pub mod style;
mod tasks;
pub mod trajectory;

use std::collections::HashSet;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use data::Results;
use group::{force_groups, moves, series_key, Varies};
use speed_sweep::Metric;
use tasks::Out;

use crate::cache::Cache;
use crate::store::{JobStatus, RunRow};
use crate::study::TrackKind;
use crate::{Error, Result};

/// Folder of the figures inside a results folder.
pub const PLOTS_DIR: &str = "plots";
/// File name of the report inside the plots folder.
pub const REPORT_FILE: &str = "report.html";

/// Report sections, in order ([`SECTIONS`]).
pub const SECTION_FORCE: &str = "Contact force through the crossing";
pub const SECTION_SPEED: &str = "Against train speed";
pub const SECTION_SPECTRA: &str = "Spectra in one-third octave bands";
pub const SECTION_NOISE: &str = "Noise";
pub const SECTION_GEOMETRY: &str = "Crossing geometry, mobilities and contact";
/// Every report section, in page order.
pub const SECTIONS: [&str; 5] = [
    SECTION_FORCE,
    SECTION_SPEED,
    SECTION_SPECTRA,
    SECTION_NOISE,
    SECTION_GEOMETRY,
];

/// Settings of a plot.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PlotOptions {
    /// Cache folder where the jobs' crossings (trajectory and pressure figures) and the
    /// flexible wheel's modal model (the mobility figure) are looked for; None:
    /// [`Cache::default_root`] (`RAILIMPACT_CACHE`, else the platform cache).
    pub cache_root: Option<PathBuf>,
}

/// One figure drawn, as two files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// File stem (`force_100kmh_12mrad`).
    pub name: String,
    pub title: String,
    pub caption: String,
    /// Report section (one of [`SECTIONS`]).
    pub section: &'static str,
    /// Paths of the two files.
    pub png: PathBuf,
    pub svg: PathBuf,
    /// Canvas size in pixels (the PNG's width and height).
    pub size: (u32, u32),
}

/// A figure not drawn, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Missing {
    pub figure: String,
    pub reason: String,
}

/// What [`plot_results`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotReport {
    /// `dir/plots`.
    pub plots_dir: PathBuf,
    /// `dir/plots/report.html`.
    pub report: PathBuf,
    pub figures: Vec<Figure>,
    pub missing: Vec<Missing>,
    /// Other remarks: failed jobs left out, files absent (manifest, resolved study).
    pub notes: Vec<String>,
}

impl PlotReport {
    /// A few lines for the terminal: where the report is, how many figures, what is missing.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "plots: {} figures (PNG + SVG) in {}; report {}\n",
            self.figures.len(),
            self.plots_dir.display(),
            self.report.display()
        );
        for m in &self.missing {
            let _ = writeln!(s, "  not drawn: {}: {}", m.figure, m.reason);
        }
        for n in &self.notes {
            let _ = writeln!(s, "  note: {n}");
        }
        s
    }
}

/// Palette indices that stay the same across figures: overlays by (move, contact),
/// sweep series by dip angle / wheel / contact / extras, in study order.
struct Colors {
    overlays: Vec<String>,
    series: Vec<String>,
}

impl Colors {
    fn of(ok: &[&RunRow]) -> Self {
        let mut contacts: Vec<&str> = Vec::new();
        let mut series: Vec<String> = Vec::new();
        for r in ok {
            if !contacts.contains(&r.contact.as_str()) {
                contacts.push(&r.contact);
            }
            let k = colour_key(r);
            if !series.contains(&k) {
                series.push(k);
            }
        }
        // Series by dip angle first (stable: study order among equal dip angles).
        let dip = |k: &String| {
            ok.iter()
                .find(|r| colour_key(r) == *k)
                .map_or(0.0, |r| r.dip_angle_mrad)
        };
        series.sort_by(|a, b| dip(a).total_cmp(&dip(b)));
        let overlays = moves(ok.iter().copied())
            .iter()
            .flat_map(|m| contacts.iter().map(move |c| format!("{m}|{c}")))
            .collect();
        Colors { overlays, series }
    }
    fn overlay(&self, r: &RunRow) -> usize {
        let k = format!("{}|{}", r.r#move, r.contact);
        self.overlays.iter().position(|o| *o == k).unwrap_or(0)
    }
    fn series(&self, r: &RunRow) -> usize {
        let k = colour_key(r);
        self.series.iter().position(|o| *o == k).unwrap_or(0)
    }
}

/// A series' colour: its [`series_key`] without the wheel model, which the figures show by
/// the line style (dashed: flexible), so a dip angle keeps its colour for both wheels.
fn colour_key(r: &RunRow) -> String {
    let mut c = r.clone();
    c.wheel = String::new();
    series_key(&c)
}

/// One task per force group: reading its jobs' time histories, building and drawing.
fn force_figures<'a>(res: &'a Results, ok: &[&'a RunRow], colors: &'a Colors, out: &mut Out<'a>) {
    let what = "contact force against position";
    let force = match &res.force {
        Ok(f) => f,
        Err(why) => {
            out.miss(what, format!("{why}: no time histories"));
            return;
        }
    };
    if ok.is_empty() {
        out.miss(what, "no ok job in runs.parquet");
        return;
    }
    let groups = force_groups(ok.iter().copied());
    let varies = Varies::of(ok.iter().copied());
    let stems: Vec<String> = groups
        .iter()
        .map(|g| {
            let same = |h: &&group::ForceGroup| {
                h.speed_kmh == g.speed_kmh && h.dip_angle_mrad == g.dip_angle_mrad
            };
            let index = (groups.iter().filter(same).count() > 1).then(|| {
                groups
                    .iter()
                    .filter(same)
                    .position(|h| std::ptr::eq(h, g))
                    .unwrap_or(0)
            });
            g.stem(index)
        })
        .collect();
    for (g, stem) in groups.into_iter().zip(stems) {
        let title = format!("Contact force: {}", g.title());
        if g.jobs.iter().all(|r| !force.has(&r.job_id)) {
            out.miss(title, "force.parquet has no rows for these jobs");
            continue;
        }
        out.task(
            move |s| match force_history::build(&g, force, varies, |r| colors.overlay(r)) {
                Ok(fig) => {
                    let caption = format!(
                        "Total vertical contact force against wheel position at {}; below, \
                         where the wing rail and the crossing nose carry load.",
                        g.title()
                    );
                    s.draw(&fig, stem, title, caption, SECTION_FORCE)
                }
                Err(why) => {
                    s.miss(title, why);
                    Ok(())
                }
            },
        );
    }
}

fn sweep_figure(
    metric: &Metric,
    stem: &str,
    caption: &str,
    ok: &[&RunRow],
    colors: &Colors,
    out: &mut Out,
) {
    if ok.is_empty() {
        out.miss(metric.title, "no ok job in runs.parquet");
        return;
    }
    match speed_sweep::build(metric, ok, |r| colors.series(r)) {
        Ok(fig) => out.draw(
            fig,
            stem.to_string(),
            metric.title.to_string(),
            caption.to_string(),
            SECTION_SPEED,
        ),
        Err(why) => out.miss(metric.title, why),
    }
}

/// Removes `*.png` / `*.svg` files of `dir` that are not in `keep` (figures of an
/// earlier plot of the folder that were not drawn this time).
fn remove_stale(dir: &Path, keep: &HashSet<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let figure_file = matches!(
            p.extension().and_then(|x| x.to_str()),
            Some("png") | Some("svg")
        );
        if figure_file && !keep.contains(&p) {
            let _ = fs::remove_file(&p);
        }
    }
}

/// Draws every figure the results folder `dir` allows and writes `dir/plots/report.html`;
/// see the module docs. The flexible wheel's modal model is looked for in the default
/// cache ([`plot_results_with`] to name another).
pub fn plot_results(dir: &Path) -> Result<PlotReport> {
    plot_results_with(dir, &PlotOptions::default())
}

/// [`plot_results`] with settings. The figures are drawn on the current rayon pool
/// (`tasks.rs`); the files and the report do not depend on its size.
pub fn plot_results_with(dir: &Path, opts: &PlotOptions) -> Result<PlotReport> {
    // Under the results folder's lock (taken by every consolidation too): two writers of
    // one folder draw in turn, each from complete tables, and the last draws every job.
    // A folder where no lock file can be made is drawn unlocked (its plots folder then
    // fails on its own if it cannot be written).
    let _lock = if dir.join(crate::store::RUNS_FILE).is_file() {
        crate::store::lock_results(dir).ok()
    } else {
        None
    };
    let res = data::load(dir)?;
    let plots_dir = dir.join(PLOTS_DIR);
    fs::create_dir_all(&plots_dir).map_err(|e| Error::io(&plots_dir, e))?;
    let all_ok: Vec<&RunRow> = res.ok_runs().collect();
    // A study with sampled axes: the per-job and per-series figures draw the first draw of
    // each sampled axis (one series per combination of the other parameters, not one per
    // draw); the spread figures draw every draw.
    let ok: Vec<&RunRow> = all_ok
        .iter()
        .copied()
        .filter(|r| spread::first_draw(r))
        .collect();
    let colors = Colors::of(&ok);
    let resolved = resolved::load(&res);
    let root = opts.cache_root.clone().unwrap_or_else(Cache::default_root);
    let mut out = Out::new(&plots_dir);
    for n in &res.notes {
        out.note(n.clone());
    }
    if ok.len() < all_ok.len() {
        out.note(format!(
            "sampled axes: the figures but the spread ones show draw 0 of each sampled axis \
             ({} of {} ok runs); summary.parquet and the spread figures cover every draw",
            ok.len(),
            all_ok.len()
        ));
    }
    force_figures(&res, &ok, &colors, &mut out);
    sweep_figure(
        &peak_ratio::METRIC,
        peak_ratio::STEM,
        peak_ratio::CAPTION,
        &ok,
        &colors,
        &mut out,
    );
    sweep_figure(
        &min_force::METRIC,
        min_force::STEM,
        min_force::CAPTION,
        &ok,
        &colors,
        &mut out,
    );
    if loss_duration::any_loss(ok.iter().copied()) {
        let m = &loss_duration::METRIC;
        sweep_figure(
            m,
            loss_duration::STEM,
            loss_duration::CAPTION,
            &ok,
            &colors,
            &mut out,
        );
    } else if !ok.is_empty() {
        out.miss(loss_duration::METRIC.title, "no job lost contact");
    }
    let lumped_only = resolved.as_ref().is_ok_and(|rs| {
        !rs.jobs.is_empty()
            && rs
                .jobs
                .iter()
                .all(|j| j.file.track.kind == TrackKind::Lumped)
    });
    stages::spectrum_figures(&res, &ok, &colors, lumped_only, &mut out);
    stages::noise_speed_figure(&ok, &colors, &mut out);
    passby::draw(dir, &ok, &colors, &mut out);
    stages::spread_figures(&all_ok, &mut out);
    match &resolved {
        Ok(rs) => {
            stages::geometry_figures(&ok, rs, &root, &mut out);
            stages::mobility_figure(rs, &root, &mut out);
        }
        Err(why) => {
            for figure in [trajectory::FIGURE, mobility::FIGURE, pressure_map::FIGURE] {
                out.miss(figure, why.clone());
            }
        }
    }
    let (figures, missing, mut notes) = out.finish()?;
    // Each figure file was fsynced and renamed into place; one fsync of the folder makes
    // the renames durable.
    crate::io::atomic::sync_dir(&plots_dir);

    let failed = res
        .runs
        .iter()
        .filter(|r| r.status == JobStatus::Failed)
        .count();
    if failed > 0 {
        notes.push(format!(
            "{failed} of {} jobs failed: they are in the job table, not in the figures",
            res.runs.len()
        ));
    }
    let keep: HashSet<PathBuf> = figures
        .iter()
        .flat_map(|f| [f.png.clone(), f.svg.clone()])
        .collect();
    remove_stale(&plots_dir, &keep);
    let report = plots_dir.join(REPORT_FILE);
    let html = report::html(&res, &figures, &missing, &notes);
    crate::store::write_text_atomic(&report, &html)?;
    Ok(PlotReport {
        plots_dir,
        report,
        figures,
        missing,
        notes,
    })
}
