//! Figure `trajectory` (one crossing geometry) or `trajectory_<dip>mrad` (one per geometry):
//! the quasi-static wheel trajectory through the crossing with the estimated dip angle
//! (geometry from [`super::crossing`]).
//!
//! - Upper panel, heights in mm against x in m: the rigid running-surface heights of the
//!   wing rail and the crossing nose as the wheel sees them (thin), the wheel's tread-datum
//!   height in static equilibrium under F0 (thick black), the transition x_t (where the
//!   nose takes over) and two grey dashed lines fitted over [`DIP_FIT_WINDOW_M`] either
//!   side of the two-contact zone, as [`crate::trajectory::estimate_dip`] fits
//!   them: their slope change is the estimated dip angle; a red dot at every kink of the
//!   trajectory ([`crate::trajectory::kinks`]: a slope change above 0.5 mrad
//!   within 50 mm), the dip itself among them.
//! - Lower panel: the static load shared by wing rail and nose (kN).

use super::axis::Axis;
use super::crossing::CrossingGeometry;
use super::group::num;
use super::lines::{Layout, Line, LineFigure, Marker, Panel, Stroke};
use super::series::{extent, padded};
use super::style;
use crate::geometry::line_fit::fit_line;
use crate::trajectory::{TrajectoryRow, DIP_FIT_WINDOW_M};

/// Name in the list of figures not drawn.
pub const FIGURE: &str = "quasi-static trajectory and estimated dip angle";

/// The two-contact zone around `xt`: the run of rows with both rails loaded next to it
/// (row resolution), or (xt, xt).
fn two_contact(rows: &[TrajectoryRow], xt: f64) -> (f64, f64) {
    let both = |r: &TrajectoryRow| r.wing_force_n > 0.0 && r.nose_force_n > 0.0;
    let Some(k) = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| both(r))
        .min_by(|a, b| (a.1.x_m - xt).abs().total_cmp(&(b.1.x_m - xt).abs()))
        .map(|(i, _)| i)
        .filter(|&i| (rows[i].x_m - xt).abs() < 0.01)
    else {
        return (xt, xt);
    };
    let (mut a, mut b) = (k, k);
    while a > 0 && both(&rows[a - 1]) {
        a -= 1;
    }
    while b + 1 < rows.len() && both(&rows[b + 1]) {
        b += 1;
    }
    (rows[a].x_m, rows[b].x_m)
}

/// Builds the figure of one geometry; `what` names it in the title ("dip angle 12 mrad").
pub fn build(g: &CrossingGeometry, what: &str) -> Result<LineFigure, String> {
    let mm = |z: f64| z * 1e3;
    let xs = &g.heights.x;
    let rail = |k: usize| -> Vec<(f64, f64)> {
        xs.iter()
            .zip(&g.heights.z[k])
            .map(|(&x, z)| (x, z.map_or(f64::NAN, mm)))
            .collect()
    };
    let (wing, nose) = (rail(0), rail(1));
    let wheel: Vec<(f64, f64)> = g.rows.iter().map(|r| (r.x_m, mm(r.wheel_z_m))).collect();
    let (x0, x1) = extent(xs.iter().copied()).ok_or("no trajectory rows")?;
    // Heights around the wheel's: a rail that falls away from the wheel (the wing rail
    // beyond the tread, the nose's tip) leaves the panel rather than flatten the V.
    let (w0, w1) =
        extent(wheel.iter().map(|p| p.1)).ok_or("no rail under the wheel in the window")?;
    let depth = (w1 - w0).max(0.5);
    let all = wing.iter().chain(&nose).chain(&wheel).map(|p| p.1);
    let (z0, z1) = extent(all).ok_or("no rail under the wheel in the window")?;
    let (z0, z1) = (z0.max(w0 - 1.5 * depth), z1.min(w1 + 0.5 * depth));
    let (wing_c, nose_c) = (style::series_color(1), style::series_color(0));
    let mut lines = vec![
        Line::new("wing rail (rigid heights)", wing_c, wing).width(1),
        Line::new("crossing nose (rigid heights)", nose_c, nose).width(1),
    ];
    let mut title = format!("Quasi-static trajectory: {what}");
    let y = Axis::linear("Height (mm)", padded(z0, z1, 0.08), style::Y_TICKS);
    // The wheel under the reference lines, so that the fitted slopes show on it.
    lines.push(Line::new("wheel (static, tread datum)", style::INK, wheel).width(3));
    match &g.estimate {
        Ok(e) => {
            let xt = e.transition_x_m;
            title.push_str(&format!(
                ", estimated {:.2} mrad",
                e.estimated_dip_angle_mrad
            ));
            let (xa, xb) = two_contact(&g.rows, xt);
            let pts = |lo: f64, hi: f64| -> Vec<(f64, f64)> {
                g.rows
                    .iter()
                    .filter(|r| r.x_m >= lo - 1e-9 && r.x_m <= hi + 1e-9 && r.wheel_z_m.is_finite())
                    .map(|r| (r.x_m, mm(r.wheel_z_m)))
                    .collect()
            };
            let w = DIP_FIT_WINDOW_M;
            // Each line over its window and twice as far out, and a little past x_t.
            let fits = [
                (fit_line(&pts(xa - w, xa)), xa - 3.0 * w, xt + 0.3 * w),
                (fit_line(&pts(xb, xb + w)), xt - 0.3 * w, xb + 3.0 * w),
            ];
            for (i, (fit, a, b)) in fits.into_iter().enumerate() {
                if let Some(fit) = fit {
                    let label = if i == 0 {
                        format!(
                            "slopes fitted either side: dip {:.2} mrad",
                            e.estimated_dip_angle_mrad
                        )
                    } else {
                        String::new()
                    };
                    lines.push(
                        Line::new(
                            label,
                            style::REFERENCE,
                            vec![(a, fit.at(a)), (b, fit.at(b))],
                        )
                        .stroke(Stroke::Dashed),
                    );
                }
            }
            lines.push(
                Line::new(
                    format!("transition x_t = {:.3} m", xt),
                    style::REFERENCE,
                    vec![(xt, y.lo), (xt, y.hi)],
                )
                .width(1)
                .stroke(Stroke::Dotted),
            );
        }
        Err(why) => title.push_str(&format!(" (no dip estimate: {why})")),
    }
    // The kinks, at the wheel's height there.
    let z_at = |x: f64| {
        g.rows
            .iter()
            .min_by(|a, b| (a.x_m - x).abs().total_cmp(&(b.x_m - x).abs()))
            .map_or(f64::NAN, |r| mm(r.wheel_z_m))
    };
    for (i, k) in g.kinks.iter().enumerate() {
        let label = if i == 0 {
            let list: Vec<String> = g
                .kinks
                .iter()
                .map(|k| format!("{:+.1} at {:.2} m", k.slope_change_mrad, k.x_m))
                .collect();
            format!("kinks (mrad): {}", list.join(", "))
        } else {
            String::new()
        };
        lines.push(
            Line::new(label, style::ALERT, vec![(k.x_m, z_at(k.x_m))])
                .width(1)
                .marker(Marker::Circle(5)),
        );
    }
    let kn = |f: f64| f / 1e3;
    let forces = vec![
        Line::new(
            "wing rail",
            wing_c,
            g.rows.iter().map(|r| (r.x_m, kn(r.wing_force_n))).collect(),
        ),
        Line::new(
            "crossing nose",
            nose_c,
            g.rows.iter().map(|r| (r.x_m, kn(r.nose_force_n))).collect(),
        ),
    ];
    let f0 = kn(g.static_load_n);
    let x = Axis::linear(
        "Wheel position x from the theoretical crossing point (m)",
        (x0, x1),
        style::X_TICKS,
    );
    Ok(LineFigure {
        title,
        size: style::TRAJECTORY_SIZE,
        layout: Layout::Column(vec![62, 38]),
        panels: vec![
            Panel {
                caption: "Running-surface heights and wheel trajectory".into(),
                x: x.clone(),
                y,
                lines,
            },
            Panel {
                caption: format!("Static load F0 = {} kN shared by the rails", num(f0)),
                x,
                y: Axis::linear("Contact force (kN)", (0.0, f0 * 1.08), style::Y_TICKS),
                lines: forces,
            },
        ],
    })
}
