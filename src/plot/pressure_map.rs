//! Figure `pressure` (one NORM geometry) or `pressure_<dip>mrad`: the normal contact
//! pressure at the wing-to-nose transition, for studies with jobs on `contact = "norm"`.
//!
//! The wheel stands at the transition x_t of the quasi-static trajectory (its dip estimate,
//! [`super::crossing`]; `crossing.transition_x_m` when there is none) under the static
//! load F0, on both rails at once: Kalker's NORM on the half-space
//! ([`ContactGeometry::solve_growing`], prescribed total force, the grids grown until the
//! patches lie inside them) with the study's contact settings
//! ([`crate::pipeline::crossing::table_settings`]: E, ν, cell size `contact.grid_mm`,
//! R0, lateral shift). One solve, milliseconds.
//!
//! The map: lateral position y (mm, + towards the field side) across, longitudinal position
//! x − x_t (mm, + in the facing direction) up, one scale for both (a patch keeps its shape);
//! loaded cells coloured by pressure (MPa, [`style::heat_color`], 0 to the peak) with the
//! colour bar on the right; thin grey outlines: the potential-contact grids solved. Each
//! rail's patch is labelled with its force and peak pressure.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::canvas::{fail, Draw, DrawResult};
use super::chart::{framed, Frame};
use super::group::num;
use super::style;
use crate::contact::table::approach_guess;
use crate::contact::{ContactGeometry, Prescribed, RailLoad, TableSettings};
use crate::geometry::crossing::CrossingSurface;
use crate::geometry::Profile;

/// Name in the list of figures not drawn.
pub const FIGURE: &str = "contact pressure map at the transition";

/// One loaded cell (mm, MPa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Track position of the cell centre (mm from the TCP).
    pub x_mm: f64,
    /// Lateral position of the cell centre (mm).
    pub y_mm: f64,
    pub pressure_mpa: f64,
}

/// The solved pressure at one wheel position.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureMap {
    /// Wheel centre (m from the TCP).
    pub x_m: f64,
    /// Prescribed total force (N).
    pub force_n: f64,
    /// Loaded cells (pressure > 0).
    pub cells: Vec<Cell>,
    /// Cell size along x and y (mm).
    pub cell_mm: (f64, f64),
    /// Potential-contact grids solved: (x0, x1, y0, y1) in mm (cell edges).
    pub grids: Vec<(f64, f64, f64, f64)>,
    /// `[wing, nose]` loads.
    pub rails: [RailLoad; 2],
}

impl PressureMap {
    /// Highest cell pressure (MPa).
    pub fn peak_mpa(&self) -> f64 {
        self.cells
            .iter()
            .map(|c| c.pressure_mpa)
            .fold(0.0, f64::max)
    }

    /// Σ p·ΔA over the loaded cells (N).
    pub fn total_force_n(&self) -> f64 {
        let da = self.cell_mm.0 * self.cell_mm.1 * 1e-6;
        self.cells.iter().map(|c| c.pressure_mpa * 1e6 * da).sum()
    }
}

/// Solves NORM for `wheel` over `surface` at x (m) under `force_n` (N) with `settings`.
pub fn compute(
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    settings: &TableSettings,
    x: f64,
    force_n: f64,
    origin: &str,
) -> Result<PressureMap, String> {
    let text = |e: crate::Error| e.to_string();
    let pair = settings.pair();
    let geom = ContactGeometry::new(
        surface,
        wheel,
        &settings.geometry,
        pair,
        settings.params(),
        origin,
    )
    .map_err(text)?;
    let touches = geom.touch(x);
    let (problem, sol) = geom
        .solve_growing(
            x,
            &touches,
            [true, true],
            Prescribed::Force(force_n),
            approach_guess(force_n, &pair),
            None,
        )
        .map_err(text)?
        .ok_or_else(|| format!("no rail can carry the wheel at x = {x} m"))?;
    let mut cells = Vec::new();
    let mut grids = Vec::new();
    let mut cell_mm = (0.0, 0.0);
    for (grid, s) in problem.patches.iter().zip(&sol.patches) {
        let spec = grid.grid.spec();
        cell_mm = (spec.dx * 1e3, spec.dy * 1e3);
        let (hx, hy) = (0.5 * spec.dx, 0.5 * spec.dy);
        grids.push((
            (spec.x(0) - hx) * 1e3,
            (spec.x(spec.nx - 1) + hx) * 1e3,
            (spec.y(0) - hy) * 1e3,
            (spec.y(spec.ny - 1) + hy) * 1e3,
        ));
        for (i, &p) in s.pressure.iter().enumerate() {
            if p > 0.0 {
                cells.push(Cell {
                    x_mm: spec.x(i % spec.nx) * 1e3,
                    y_mm: spec.y(i / spec.nx) * 1e3,
                    pressure_mpa: p * 1e-6,
                });
            }
        }
    }
    if cells.is_empty() {
        return Err(format!("NORM found no loaded cell at x = {x} m"));
    }
    Ok(PressureMap {
        x_m: x,
        force_n,
        cells,
        cell_mm,
        grids,
        rails: problem.rail_loads(&sol),
    })
}

/// The figure of one map.
pub struct PressureFigure {
    pub title: String,
    pub map: PressureMap,
}

/// Width of the colour-bar area (px).
const BAR_AREA: u32 = 190;

impl PressureFigure {
    /// The drawn ranges (mm): y across, x − x_w up, one scale, around the loaded cells.
    fn ranges(&self, w_px: f64, h_px: f64) -> ((f64, f64), (f64, f64)) {
        let xw = self.map.x_m * 1e3;
        let (hx, hy) = (0.5 * self.map.cell_mm.0, 0.5 * self.map.cell_mm.1);
        let fold = |f: &dyn Fn(&Cell) -> f64| {
            self.map
                .cells
                .iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
                    (a.0.min(v), a.1.max(v))
                })
        };
        let (y0, y1) = fold(&|c| c.y_mm);
        let (x0, x1) = fold(&|c| c.x_mm - xw);
        let pad = 4.0;
        let (mut a0, mut a1) = (y0 - hy - pad, y1 + hy + pad);
        let (mut b0, mut b1) = (x0 - hx - pad, x1 + hx + pad);
        // One scale: widen the range that is short for its side.
        let (sa, sb) = (a1 - a0, b1 - b0);
        if sa / w_px > sb / h_px {
            let need = sa / w_px * h_px;
            let m = 0.5 * (b0 + b1);
            (b0, b1) = (m - 0.5 * need, m + 0.5 * need);
        } else {
            let need = sb / h_px * w_px;
            let m = 0.5 * (a0 + a1);
            (a0, a1) = (m - 0.5 * need, m + 0.5 * need);
        }
        ((a0, a1), (b0, b1))
    }

    fn map_panel<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let (w, h) = area.dim_in_pixel();
        let cap = style::CAPTION_PX as u32 + 12;
        let plot_w = w.saturating_sub(style::Y_LABEL_AREA_SWEEP + 2 * style::MARGIN) as f64;
        let plot_h = h.saturating_sub(style::X_LABEL_AREA + 2 * style::MARGIN + cap) as f64;
        let ((a0, a1), (b0, b1)) = self.ranges(plot_w.max(1.0), plot_h.max(1.0));
        let mut chart = framed(
            area,
            &Frame {
                caption: "Normal pressure on the rails (wheel centre at x_t)",
                x: (a0, a1),
                y: (b0, b1),
                x_desc: "Lateral position y (mm, + towards the field side)",
                y_desc: "x − x_t along the track (mm)",
                y_label_area: style::Y_LABEL_AREA_SWEEP,
            },
        )?;
        let xw = self.map.x_m * 1e3;
        let clip = |v: f64, lo: f64, hi: f64| v.clamp(lo, hi);
        chart
            .draw_series(self.map.grids.iter().map(|&(x0, x1, y0, y1)| {
                Rectangle::new(
                    [
                        (clip(y0, a0, a1), clip(x0 - xw, b0, b1)),
                        (clip(y1, a0, a1), clip(x1 - xw, b0, b1)),
                    ],
                    style::REFERENCE.stroke_width(1),
                )
            }))
            .map_err(fail)?;
        let peak = self.map.peak_mpa().max(f64::MIN_POSITIVE);
        let (hx, hy) = (0.5 * self.map.cell_mm.0, 0.5 * self.map.cell_mm.1);
        chart
            .draw_series(self.map.cells.iter().map(|c| {
                let (x, y) = (c.x_mm - xw, c.y_mm);
                Rectangle::new(
                    [(y - hy, x - hx), (y + hy, x + hx)],
                    style::heat_color(c.pressure_mpa / peak).filled(),
                )
            }))
            .map_err(fail)?;
        // Patch labels above each rail's loaded cells, reaching inwards from the patch's
        // outer edge so that they stay inside the plot.
        let mid = 0.5 * (a0 + a1);
        for (rail, name) in self.map.rails.iter().zip(["wing rail", "crossing nose"]) {
            if rail.force_n <= 0.0 || !rail.y_m.is_finite() {
                continue;
            }
            let y = rail.y_m * 1e3;
            let near: Vec<&Cell> = self
                .map
                .cells
                .iter()
                .filter(|c| (c.y_mm - y).abs() < 15.0)
                .collect();
            let top = near
                .iter()
                .map(|c| c.x_mm - xw + hx)
                .fold(f64::NEG_INFINITY, f64::max);
            let top = if top.is_finite() { top } else { 0.0 };
            let (anchor, at) = if y < mid {
                let left = near.iter().map(|c| c.y_mm - hy).fold(y, f64::min);
                (HPos::Left, left.max(a0))
            } else {
                let right = near.iter().map(|c| c.y_mm + hy).fold(y, f64::max);
                (HPos::Right, right.min(a1))
            };
            let label = style::text(style::TICK_PX).pos(Pos::new(anchor, VPos::Bottom));
            let text = format!(
                "{name}: {:.1} kN, peak {:.0} MPa",
                rail.force_n / 1e3,
                rail.p_max_pa / 1e6
            );
            chart
                .draw_series(std::iter::once(Text::new(
                    text,
                    (at, (top + 0.8).min(b1)),
                    label,
                )))
                .map_err(fail)?;
        }
        Ok(())
    }

    fn bar<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let peak = self.map.peak_mpa().max(1e-9);
        let cap = style::CAPTION_PX as u32 + 12;
        let mut chart = ChartBuilder::on(area)
            .margin(style::MARGIN)
            .margin_top(style::MARGIN + cap)
            .x_label_area_size(style::X_LABEL_AREA)
            .right_y_label_area_size(110)
            .build_cartesian_2d(0.0..1.0, 0.0..peak)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(0)
            .y_labels(style::Y_TICKS)
            .label_style(style::text(style::TICK_PX))
            .y_label_formatter(&|v| num(v.round()))
            .axis_desc_style(style::text(style::AXIS_PX))
            .y_desc("Contact pressure (MPa)")
            .draw()
            .map_err(fail)?;
        let n = 128;
        chart
            .draw_series((0..n).map(|i| {
                let (a, b) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
                Rectangle::new(
                    [(0.0, a * peak), (1.0, b * peak)],
                    style::heat_color(0.5 * (a + b)).filled(),
                )
            }))
            .map_err(fail)?;
        Ok(())
    }
}

impl Draw for PressureFigure {
    fn size(&self) -> (u32, u32) {
        style::PRESSURE_SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = root
            .titled(&self.title, style::bold(style::TITLE_PX))
            .map_err(fail)?;
        let (w, _) = body.dim_in_pixel();
        let (map, bar) = body.split_horizontally(w.saturating_sub(BAR_AREA));
        self.map_panel(&map)?;
        self.bar(&bar)
    }
}
