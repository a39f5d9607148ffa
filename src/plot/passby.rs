//! The pass-by figures (passby.parquet, passby_history.parquet; docs/noise.md, "Pass-by"):
//!
//! - `passby_<speed>kmh`: L_AF(t) of the whole sound at the receiver during the pass-by of
//!   the study's train, one line per sweep series (dip angle, and wheel / contact / swept
//!   fields when they vary), facing and trailing moves as panels, each impact's L_AF,max
//!   marked by a circle at its moment; near-black dotted: the rolling noise alone (of the
//!   first series). One figure per speed, at most [`style::MAX_FIGURES_PER_KIND`] speeds
//!   (evenly spread), at most [`style::MAX_LINES`] series per panel.
//! - `passby_max_speed`: the pass-by's L_AF,max against speed on a logarithmic axis, one line
//!   per dip angle (series), moves as panels, with the rolling noise's own maximum (near-black
//!   squares): the figure of [`super::noise_speed`] on the pass-by's maxima.

use std::collections::HashMap;
use std::path::Path;

use super::axis::Axis;
use super::data::JobIndex;
use super::group::{moves, num, series_key, series_label, Varies};
use super::lines::{panels_on, Layout, Line, LineFigure, Marker, Stroke};
use super::series::{extent, padded, speeds_to_draw};
use super::style;
use crate::store::parquet_io::read;
use crate::store::passby::{
    passby_from_batch, passby_history_from_batch, passby_history_schema, passby_schema,
    PassByHistory, PassByRow, PASSBY_FILE, PASSBY_HISTORY_FILE,
};
use crate::store::RunRow;

/// Name of the time-history figures in the list of figures not drawn.
pub const HISTORY_FIGURE: &str = "pass-by L_AF(t) with the impacts marked";
/// Name of the maximum-level figure in the list of figures not drawn.
pub const MAX_FIGURE: &str = "pass-by maximum level L_AF,max against speed";
/// File stem of the maximum-level figure.
pub const MAX_STEM: &str = "passby_max_speed";
pub const MAX_TITLE: &str = "Pass-by maximum level against speed";
pub const MAX_CAPTION: &str = "Maximum A-weighted level with time weighting F, L_AF,max, of \
the study's train passing the crossing (passby.parquet, pass-by rows) against train speed on \
a logarithmic axis, one line per dip angle, facing and trailing moves as panels; near-black \
with squares: the maximum of the rolling noise alone.";

/// The pass-by tables of a results folder: the rows of each job, and the history's row
/// groups per job (read when a figure draws the job).
pub struct PassByTables {
    events: HashMap<String, Vec<PassByRow>>,
    history: Option<JobIndex>,
}

impl PassByTables {
    /// Reads `passby.parquet` and indexes `passby_history.parquet` of `dir`; Err: why not.
    pub fn open(dir: &Path) -> Result<Self, String> {
        let path = dir.join(PASSBY_FILE);
        if !path.is_file() {
            return Err(format!("{PASSBY_FILE} is missing"));
        }
        let unreadable = |e: crate::Error| format!("{PASSBY_FILE} is unreadable: {e}");
        let mut events: HashMap<String, Vec<PassByRow>> = HashMap::new();
        for b in read(&path, None, &passby_schema()).map_err(unreadable)? {
            for (id, row) in passby_from_batch(&b).map_err(unreadable)? {
                events.entry(id).or_default().push(row);
            }
        }
        let history = JobIndex::open(&dir.join(PASSBY_HISTORY_FILE)).ok();
        Ok(Self { events, history })
    }

    /// The pass-by row (impact_index null) of `job_id`.
    pub fn total(&self, job_id: &str) -> Option<&PassByRow> {
        self.events
            .get(job_id)?
            .iter()
            .find(|r| r.impact_index.is_none())
    }

    /// The impact rows of `job_id`.
    pub fn impacts(&self, job_id: &str) -> Vec<&PassByRow> {
        self.events
            .get(job_id)
            .map(|rows| rows.iter().filter(|r| r.impact_index.is_some()).collect())
            .unwrap_or_default()
    }

    /// The L_AF(t) history of `job_id` (None without one).
    pub fn history(&self, job_id: &str) -> Option<PassByHistory> {
        let batches = self
            .history
            .as_ref()?
            .batches(job_id, &passby_history_schema())?;
        let mut out = PassByHistory::default();
        for b in batches.ok()? {
            let h = passby_history_from_batch(&b).ok()?;
            out.time_s.extend(h.time_s);
            out.laf_dba.extend(h.laf_dba);
            out.laf_rolling_dba.extend(h.laf_rolling_dba);
            out.laf_impact_dba.extend(h.laf_impact_dba);
        }
        Some(out)
    }
}

/// Points of a history column (nulls skipped: the line is split there).
fn points(t: &[f64], v: &[Option<f64>]) -> Vec<(f64, f64)> {
    t.iter()
        .zip(v)
        .map(|(t, v)| (*t, v.unwrap_or(f64::NAN)))
        .collect()
}

/// One time-history figure: (stem, title, caption, figure).
pub type HistoryFigure = (String, String, String, LineFigure);

/// The time-history figures of the ok jobs `ok` with a pass-by; `color` is a job's palette
/// index. Err: why none can be drawn. The second value: a note when speeds were left out.
pub fn history_figures(
    tables: &PassByTables,
    ok: &[&RunRow],
    color: &dyn Fn(&RunRow) -> usize,
) -> Result<(Vec<HistoryFigure>, Option<String>), String> {
    let with: Vec<&RunRow> = ok
        .iter()
        .copied()
        .filter(|r| tables.total(&r.job_id).is_some())
        .collect();
    if with.is_empty() {
        return Err(format!(
            "{PASSBY_FILE} has no pass-by of an ok job (a lumped track radiates no noise)"
        ));
    }
    let varies = Varies::of(with.iter().copied());
    let (speeds, picked) = speeds_to_draw(&with, style::MAX_FIGURES_PER_KIND);
    let note = (picked.len() < speeds.len()).then(|| {
        format!(
            "{HISTORY_FIGURE}: drawn for {} of {} speeds (evenly spread)",
            picked.len(),
            speeds.len()
        )
    });
    let mut out = Vec::new();
    for v in picked {
        let mut panels = Vec::new();
        for m in moves(with.iter().copied()) {
            let mut at: Vec<&RunRow> = with
                .iter()
                .copied()
                .filter(|r| r.speed_kmh == v && r.r#move == m)
                .collect();
            if at.is_empty() {
                continue;
            }
            at.sort_by_key(|r| color(r));
            let mut seen: Vec<String> = Vec::new();
            at.retain(|r| {
                let k = series_key(r);
                let new = !seen.contains(&k);
                seen.push(k);
                new
            });
            at.truncate(style::MAX_LINES);
            let mut lines = Vec::new();
            for (i, r) in at.iter().enumerate() {
                let Some(h) = tables.history(&r.job_id) else {
                    continue;
                };
                if i == 0 {
                    lines.push(
                        Line::new(
                            "rolling noise alone",
                            style::INK,
                            points(&h.time_s, &h.laf_rolling_dba),
                        )
                        .stroke(Stroke::Dotted),
                    );
                }
                let c = style::series_color(color(r));
                let line = Line::new(series_label(r, varies), c, points(&h.time_s, &h.laf_dba));
                lines.push(if r.wheel == "flexible" {
                    line.stroke(Stroke::Dashed)
                } else {
                    line
                });
                for (k, e) in tables.impacts(&r.job_id).iter().enumerate() {
                    let label = if i == 0 && k == 0 {
                        "impacts: L_AF,max".to_string()
                    } else {
                        String::new()
                    };
                    lines.push(
                        Line::new(label, c, vec![(e.max_time_s, e.laf_max_dba)])
                            .marker(Marker::Circle(style::MARKER_PX)),
                    );
                }
            }
            if !lines.is_empty() {
                panels.push((format!("{m} move"), lines));
            }
        }
        if panels.is_empty() {
            continue;
        }
        let all = || {
            panels
                .iter()
                .flat_map(|(_, ls)| ls.iter().flat_map(|l| l.points.iter().copied()))
                .filter(|q| q.0.is_finite() && q.1.is_finite())
        };
        let (Some((t0, t1)), Some((l0, l1))) =
            (extent(all().map(|q| q.0)), extent(all().map(|q| q.1)))
        else {
            continue;
        };
        let x = Axis::linear(
            "Time from the train front's arrival at the impact position (s)",
            (t0, t1),
            style::X_TICKS,
        );
        let y = Axis::linear(
            "L_AF (dB(A) re 20 µPa)",
            padded(l0.max(l1 - 60.0), l1, 0.08),
            style::Y_TICKS,
        );
        let title = format!("Pass-by L_AF(t) at {} km/h", num(v));
        let caption = format!(
            "A-weighted sound pressure level with time weighting F at the receiver while the \
             train passes at {} km/h (passby_history.parquet, every 10 ms), one line per dip \
             angle, moves as panels; circles: each impact's L_AF,max (passby.parquet); dotted: \
             the rolling noise alone.",
            num(v)
        );
        let n = panels.len() as u32;
        let fig = LineFigure {
            title: title.clone(),
            size: (style::SPECTRUM_SIZE.0, 180 + 380 * n),
            layout: Layout::Column(vec![1; n as usize]),
            panels: panels_on(panels, &x, &y),
        };
        out.push((format!("passby_{}kmh", num(v)), title, caption, fig));
    }
    if out.is_empty() {
        return Err(format!("{PASSBY_HISTORY_FILE} has no rows for these jobs"));
    }
    Ok((out, note))
}

/// The maximum-level figure: [`super::noise_speed::build`] on runs rows whose impact level is
/// the pass-by's L_AF,max and whose rolling level is the rolling noise's maximum.
pub fn max_figure(
    tables: &PassByTables,
    ok: &[&RunRow],
    color: &dyn Fn(&RunRow) -> usize,
) -> Result<LineFigure, String> {
    let rows: Vec<RunRow> = ok
        .iter()
        .filter_map(|r| {
            let t = tables.total(&r.job_id)?;
            let mut c = (*r).clone();
            c.impact_noise_dba = Some(t.laf_max_dba);
            c.rolling_noise_dba = t.rolling_laf_dba;
            Some(c)
        })
        .collect();
    if rows.is_empty() {
        return Err(format!(
            "{PASSBY_FILE} has no pass-by of an ok job (a lumped track radiates no noise)"
        ));
    }
    let refs: Vec<&RunRow> = rows.iter().collect();
    let mut fig = super::noise_speed::build(&refs, color)?;
    fig.title = MAX_TITLE.into();
    for p in &mut fig.panels {
        p.y.desc = "L_AF,max of the pass-by (dB(A) re 20 µPa)".into();
        for l in &mut p.lines {
            if l.label.starts_with("rolling noise") {
                l.label = l.label.replacen("rolling noise", "rolling noise alone", 1);
            }
        }
    }
    Ok(fig)
}

/// Draws the pass-by figures of the results folder `dir` into `out` (section Noise); what
/// cannot be drawn becomes a missing entry, speeds left out a note.
pub(super) fn draw(
    dir: &Path,
    ok: &[&RunRow],
    colors: &super::Colors,
    out: &mut super::tasks::Out,
) {
    if ok.is_empty() {
        for f in [HISTORY_FIGURE, MAX_FIGURE] {
            out.miss(f, "no ok job in runs.parquet");
        }
        return;
    }
    let tables = match PassByTables::open(dir) {
        Ok(t) => t,
        Err(why) => {
            for f in [HISTORY_FIGURE, MAX_FIGURE] {
                out.miss(f, why.clone());
            }
            return;
        }
    };
    let color = |r: &RunRow| colors.series(r);
    match history_figures(&tables, ok, &color) {
        Ok((figs, note)) => {
            if let Some(n) = note {
                out.note(n);
            }
            for (stem, title, caption, fig) in figs {
                out.draw(fig, stem, title, caption, super::SECTION_NOISE);
            }
        }
        Err(why) => out.miss(HISTORY_FIGURE, why),
    }
    match max_figure(&tables, ok, &color) {
        Ok(fig) => out.draw(
            fig,
            MAX_STEM.into(),
            MAX_TITLE.into(),
            MAX_CAPTION.into(),
            super::SECTION_NOISE,
        ),
        Err(why) => out.miss(MAX_FIGURE, why),
    }
}
