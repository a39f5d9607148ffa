//! The figures of the noise and geometry stages, for [`super::plot_results_with`]: spectra
//! per speed ([`super::spectra`]), noise against speed ([`super::noise_speed`]), and the
//! figures computed from the resolved study: trajectories ([`super::trajectory`]), pressure
//! maps ([`super::pressure_map`]) and mobilities ([`super::mobility`]). Each adds its
//! figures, or a missing entry with the reason, to the plot's collector; notes (subsets
//! drawn, parts left out) go to the report.

use std::path::Path;

use rayon::prelude::*;

use super::data::Results;
use super::group::num;
use super::resolved::{distinct, labels, Resolved};
use super::tasks::{Out, Sink};
use super::{
    crossing, mobility, noise_speed, pressure_map, series, spectra, spread, style, trajectory,
    Colors, SECTION_GEOMETRY, SECTION_NOISE, SECTION_SPECTRA, SECTION_SPEED,
};
use crate::store::RunRow;
use crate::study::ContactModel;
use crate::Result;

/// Why the spectra of `quantity` cannot be drawn, from the table alone (None: they may).
fn spectra_reason(res: &Results, quantity: &str, lumped_only: bool) -> Option<String> {
    match &res.spectra {
        Err(why) => Some(format!("{why}: no spectra")),
        Ok(t) if t.rows() == 0 => Some("spectra.parquet is empty: no noise results".into()),
        Ok(t) if !t.has_quantity(quantity) => {
            let hint = if lumped_only && quantity.contains("pressure") {
                " (the lumped track does not radiate: track.kind = \"lumped\")"
            } else {
                ""
            };
            Some(format!("spectra.parquet has no {quantity} rows{hint}"))
        }
        Ok(_) => None,
    }
}

pub(super) fn spectrum_figures(
    res: &Results,
    ok: &[&RunRow],
    colors: &Colors,
    lumped_only: bool,
    out: &mut Out,
) {
    for kind in [&spectra::FORCE, &spectra::ROUGHNESS, &spectra::NOISE] {
        if let Some(why) = spectra_reason(res, kind.quantity, lumped_only) {
            out.miss(kind.figure, why);
            continue;
        }
        let Ok(table) = &res.spectra else { continue };
        if ok.is_empty() {
            out.miss(kind.figure, "no ok job in runs.parquet");
            continue;
        }
        match spectra::plan(kind, ok, table, &|r| colors.series(r)) {
            Ok((plots, note)) => {
                if let Some(n) = note {
                    out.note(n);
                }
                for p in plots {
                    out.draw(p.figure, p.stem, p.title, p.caption, section_of(kind));
                }
            }
            Err(why) => out.miss(kind.figure, why),
        }
    }
}

/// The report section of a spectrum kind: noise spectra under "Noise".
fn section_of(kind: &spectra::Kind) -> &'static str {
    if kind.overlay == spectra::Overlay::Rolling {
        SECTION_NOISE
    } else {
        SECTION_SPECTRA
    }
}

pub(super) fn noise_speed_figure(ok: &[&RunRow], colors: &Colors, out: &mut Out) {
    if ok.is_empty() {
        out.miss(noise_speed::FIGURE, "no ok job in runs.parquet");
        return;
    }
    match noise_speed::build(ok, &|r| colors.series(r)) {
        Ok(fig) => out.draw(
            fig,
            noise_speed::STEM.into(),
            noise_speed::TITLE.into(),
            noise_speed::CAPTION.into(),
            SECTION_NOISE,
        ),
        Err(why) => out.miss(noise_speed::FIGURE, why),
    }
}

/// The figures of a study with sampled axes ([`spread`]); nothing (and no missing entry)
/// for other studies.
pub(super) fn spread_figures(ok: &[&RunRow], out: &mut Out) {
    if !spread::sampled(ok) {
        return;
    }
    let figs = [
        (
            spread::build_ecdf(ok),
            spread::ECDF_STEM,
            spread::ECDF_TITLE,
            spread::ECDF_CAPTION,
            spread::ECDF_FIGURE,
        ),
        (
            spread::build_dip(ok),
            spread::DIP_STEM,
            spread::DIP_TITLE,
            spread::DIP_CAPTION,
            spread::DIP_FIGURE,
        ),
    ];
    for (fig, stem, title, caption, figure) in figs {
        match fig {
            Ok(f) => out.draw(f, stem.into(), title.into(), caption.into(), SECTION_SPEED),
            Err(why) => out.miss(figure, why),
        }
    }
}

/// Stems `<base>` for a single group, else `<base>_<dip>mrad` (+ `_<n>` among equal dips).
fn group_stems(base: &str, dips: &[f64]) -> Vec<String> {
    if dips.len() == 1 {
        return vec![base.to_string()];
    }
    dips.iter()
        .enumerate()
        .map(|(i, d)| {
            let equal: Vec<usize> = (0..dips.len()).filter(|&j| dips[j] == *d).collect();
            let stem = format!("{base}_{}mrad", num(*d));
            if equal.len() > 1 {
                let n = equal.iter().position(|&j| j == i).unwrap_or(0) + 1;
                format!("{stem}_{n}")
            } else {
                stem
            }
        })
        .collect()
}

/// What names a geometry group in titles: its dip angle (when it shapes the crossing)
/// and the swept fields that differ between groups.
fn geometry_what(f: &crate::study::StudyFile, label: &str) -> String {
    let mut what = if crossing::dip_shapes(f) {
        format!("dip angle {} mrad", num(f.crossing.dip_angle_mrad))
    } else {
        format!("{} crossing", f.crossing.kind.as_str())
    };
    if !label.is_empty() {
        what.push_str(&format!(", {label}"));
    }
    what
}

/// A pressure map computed, or why not: (figure name, the figure and its files' stem and
/// caption, or the reason).
type PressureOutcome = (
    String,
    std::result::Result<(pressure_map::PressureFigure, String, String), String>,
);

/// The trajectory figures and, when NORM ran, the pressure maps. The crossings and the
/// pressure maps are computed in parallel on the rayon pool (one per geometry, collected
/// in order); the figures are drawn with the others.
pub(super) fn geometry_figures(ok: &[&RunRow], rs: &Resolved, cache_root: &Path, out: &mut Out) {
    let origin = rs.origin();
    let cache = crate::cache::Cache::open(cache_root).ok();
    let build = |f: &crate::study::StudyFile| crossing::build(f, rs.dir(), &origin, cache.as_ref());
    let mut groups = distinct(&rs.jobs, |j| crossing::key(&j.file));
    if groups.len() > style::MAX_FIGURES_PER_KIND {
        groups.sort_by(|a, b| {
            a.1[0]
                .file
                .crossing
                .dip_angle_mrad
                .total_cmp(&b.1[0].file.crossing.dip_angle_mrad)
        });
        let keep = series::pick_even(groups.len(), style::MAX_FIGURES_PER_KIND);
        out.note(format!(
            "{}: drawn for {} of {} crossing geometries (evenly spread in dip angle)",
            trajectory::FIGURE,
            keep.len(),
            groups.len()
        ));
        groups = keep.into_iter().map(|i| groups[i].clone()).collect();
    }
    let names = labels(&groups, crossing::relevant_field);
    let dips: Vec<f64> = groups
        .iter()
        .map(|g| g.1[0].file.crossing.dip_angle_mrad)
        .collect();
    let stems = group_stems("trajectory", &dips);
    let geometries: Vec<_> = groups.par_iter().map(|g| build(&g.1[0].file)).collect();
    let mut built: Vec<(
        String,
        std::result::Result<crossing::CrossingGeometry, String>,
    )> = Vec::new();
    for ((((key, jobs), label), stem), g) in groups.iter().zip(&names).zip(stems).zip(geometries) {
        let f = &jobs[0].file;
        let what = geometry_what(f, label);
        match &g {
            Ok(g) => match trajectory::build(g, &what) {
                Ok(fig) => {
                    let caption = format!(
                        "Quasi-static wheel trajectory through the crossing ({what}): the rails' \
                         running-surface heights as the wheel sees them, the wheel's height in \
                         static equilibrium under F0, and the two lines whose change of slope is \
                         the estimated dip angle; below, the static load shared by wing rail and nose."
                    );
                    let title = fig.title.clone();
                    out.draw(fig, stem, title, caption, SECTION_GEOMETRY);
                }
                Err(why) => out.miss(format!("{} ({what})", trajectory::FIGURE), why),
            },
            Err(why) => out.miss(format!("{} ({what})", trajectory::FIGURE), why.clone()),
        }
        built.push((key.clone(), g));
    }

    if !ok.iter().any(|r| r.contact == "norm") {
        out.miss(pressure_map::FIGURE, "no job used the NORM contact model");
        return;
    }
    let norm: Vec<&crate::study::Job> = rs
        .jobs
        .iter()
        .filter(|j| j.file.contact.model == ContactModel::Norm)
        .collect();
    let groups = distinct(norm.iter().copied(), |j| {
        let c = &j.file.contact;
        format!(
            "{}|{}|{}|{}",
            crossing::key(&j.file),
            c.youngs_modulus_gpa,
            c.poisson_ratio,
            c.grid_mm
        )
    });
    if groups.len() > style::MAX_FIGURES_PER_KIND {
        out.note(format!(
            "{}: drawn for the first {} of {} NORM geometries",
            pressure_map::FIGURE,
            style::MAX_FIGURES_PER_KIND,
            groups.len()
        ));
    }
    let groups: Vec<_> = groups
        .into_iter()
        .take(style::MAX_FIGURES_PER_KIND)
        .collect();
    // The crossings of NORM groups without a trajectory figure, once per key.
    let mut missing: Vec<(String, &crate::study::StudyFile)> = Vec::new();
    for (_, jobs) in &groups {
        let key = crossing::key(&jobs[0].file);
        if !built.iter().any(|b| b.0 == key) && !missing.iter().any(|m| m.0 == key) {
            missing.push((key, &jobs[0].file));
        }
    }
    let more: Vec<_> = missing.par_iter().map(|(_, f)| build(f)).collect();
    built.extend(missing.into_iter().map(|m| m.0).zip(more));
    let names = labels(&groups, |p| {
        crossing::relevant_field(p) || p.starts_with("contact.")
    });
    let dips: Vec<f64> = groups
        .iter()
        .map(|g| g.1[0].file.crossing.dip_angle_mrad)
        .collect();
    let stems = group_stems("pressure", &dips);
    let todo: Vec<_> = groups.iter().zip(&names).zip(stems).collect();
    let maps: Vec<PressureOutcome> = todo
        .into_par_iter()
        .filter_map(|(((_, jobs), label), stem)| {
            let f = &jobs[0].file;
            let what = geometry_what(f, label);
            let figure = format!("{} ({what})", pressure_map::FIGURE);
            let key = crossing::key(f);
            let g = match built.iter().find(|b| b.0 == key).map(|b| &b.1)? {
                Ok(g) => g,
                Err(why) => return Some((figure, Err(why.clone()))),
            };
            Some((figure, pressure_figure(f, g, &origin, &what, stem)))
        })
        .collect();
    for (figure, map) in maps {
        match map {
            Ok((fig, stem, caption)) => {
                let title = fig.title.clone();
                out.draw(fig, stem, title, caption, SECTION_GEOMETRY);
            }
            Err(why) => out.miss(figure, why),
        }
    }
}

/// The pressure map of the study file `f` on its crossing `g`, with its stem and caption.
fn pressure_figure(
    f: &crate::study::StudyFile,
    g: &crossing::CrossingGeometry,
    origin: &str,
    what: &str,
    stem: String,
) -> std::result::Result<(pressure_map::PressureFigure, String, String), String> {
    let Some((surface, wheel)) = &g.surface else {
        return Err("the profile-1d crossing has no 3-D rail surfaces".into());
    };
    let x = g
        .estimate
        .as_ref()
        .map_or(f.crossing.transition_x_m, |e| e.transition_x_m);
    let settings = crate::pipeline::crossing::table_settings(f);
    let map = pressure_map::compute(
        surface.as_ref(),
        wheel,
        &settings,
        x,
        g.static_load_n,
        origin,
    )?;
    let rails: Vec<String> = map
        .rails
        .iter()
        .zip(["wing rail", "crossing nose"])
        .filter(|(r, _)| r.force_n > 0.0)
        .map(|(r, n)| {
            format!(
                "{n} {:.1} kN over {:.0} mm², peak {:.0} MPa",
                r.force_n / 1e3,
                r.area_m2 * 1e6,
                r.p_max_pa / 1e6
            )
        })
        .collect();
    let caption = format!(
        "Normal contact pressure (NORM, half-space, {} mm cells) with the wheel at \
         the transition x_t = {:.3} m under the static load F0 = {} kN ({what}): {}. \
         Grey outlines: the potential-contact grids solved.",
        num(f.contact.grid_mm),
        x,
        num(g.static_load_n / 1e3),
        rails.join("; ")
    );
    let title = format!("Contact pressure at the transition: {what}");
    Ok((pressure_map::PressureFigure { title, map }, stem, caption))
}

/// The mobility figure, as a task (it computes the track's and the wheel's receptances).
pub(super) fn mobility_figure<'a>(rs: &'a Resolved, cache_root: &'a Path, out: &mut Out<'a>) {
    out.task(move |out| mobility_task(rs, cache_root, out));
}

fn mobility_task(rs: &Resolved, cache_root: &Path, out: &mut Sink) -> Result<()> {
    match mobility::build(rs, cache_root) {
        Ok((fig, left_out)) => {
            let mut caption = "Point mobility magnitudes at the contact: the rail at the \
                               transition (where the noise stage puts the impact), the wheel \
                               (rigid on its primary suspension, solid; flexible with its \
                               axisymmetric FE modes, dashed) and the Hertzian contact spring \
                               (dotted grey)."
                .to_string();
            for n in &left_out {
                caption.push_str(&format!(" Not drawn: {n}."));
            }
            for n in left_out {
                out.note(n);
            }
            out.draw(
                &fig,
                mobility::STEM.into(),
                mobility::TITLE.into(),
                caption,
                SECTION_GEOMETRY,
            )
        }
        Err(why) => {
            out.miss(mobility::FIGURE, why);
            Ok(())
        }
    }
}
