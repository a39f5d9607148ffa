//! Kinks of a trajectory: the places where its slope changes abruptly (docs/model.md §6),
//! each one an excitation of its own besides the dip.

use serde::Serialize;

use super::quasi_static::TrajectoryRow;
use crate::geometry::line_fit::fit_line;

/// Length (m) of the two lines [`kinks`] fits on either side of each row.
pub const KINK_WINDOW_M: f64 = 0.05;
/// Slope change (rad) above which [`kinks`] reports a place.
pub const KINK_THRESHOLD_RAD: f64 = 0.5e-3;

/// A place where the trajectory's slope changes abruptly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Kink {
    /// Where the change is largest (m from the TCP).
    pub x_m: f64,
    /// The slope after minus the slope before (mrad; positive for a dip, negative for a
    /// crest).
    pub slope_change_mrad: f64,
}

/// The places where the slope of a trajectory (rows sorted by x, spacing well below
/// [`KINK_WINDOW_M`]) changes by more than [`KINK_THRESHOLD_RAD`] within 50 mm: at each row
/// the slope change Δs(x) = s₊(x) − s₋(x) between the least-squares lines on the
/// [`KINK_WINDOW_M`] after x and the one before it (both windows complete and every height
/// in them finite). A slope discontinuity of size Δ gives Δs = Δ at its place; a smooth
/// bend of curvature κ gives Δs = κ·50 mm, a vertical curve of length L over a gradient
/// change Δ gives Δ·0.05/L. Each run of consecutive rows above the threshold (of one sign)
/// is one kink: its largest Δs, at the centre of the run weighted by |Δs| − threshold.
pub fn kinks(rows: &[TrajectoryRow]) -> Vec<Kink> {
    let n = rows.len();
    let mut out = Vec::new();
    if n < 7 {
        return out;
    }
    let finite: Vec<bool> = rows.iter().map(|r| r.wheel_z_m.is_finite()).collect();
    let w = KINK_WINDOW_M * (1.0 + 1e-9);
    // A run: rows above the threshold with one sign; its kink is at the |Δs|-weighted
    // centre of the part above the threshold (the place of a discontinuity, the middle of
    // a curve's plateau) with the run's largest Δs.
    struct Run {
        best: f64,
        wsum: f64,
        wx: f64,
    }
    let mut run: Option<Run> = None;
    let close = |run: &mut Option<Run>, out: &mut Vec<Kink>| {
        if let Some(r) = run.take() {
            out.push(Kink {
                x_m: r.wx / r.wsum,
                slope_change_mrad: r.best * 1e3,
            });
        }
    };
    let (mut lo, mut hi) = (0usize, 0usize);
    for i in 0..n {
        let x = rows[i].x_m;
        while rows[lo].x_m < x - w {
            lo += 1;
        }
        while hi + 1 < n && rows[hi + 1].x_m <= x + w {
            hi += 1;
        }
        let complete = x - rows[0].x_m >= KINK_WINDOW_M && rows[n - 1].x_m - x >= KINK_WINDOW_M;
        let slope = |a: usize, b: usize| -> Option<f64> {
            if !finite[a..=b].iter().all(|f| *f) {
                return None;
            }
            let pts: Vec<(f64, f64)> = rows[a..=b]
                .iter()
                .map(|r| (r.x_m - x, r.wheel_z_m))
                .collect();
            fit_line(&pts).map(|l| l.slope)
        };
        let d = if complete {
            match (slope(lo, i), slope(i, hi)) {
                (Some(l), Some(r)) => Some(r - l),
                _ => None,
            }
        } else {
            None
        };
        match d {
            Some(d) if d.abs() > KINK_THRESHOLD_RAD => {
                if run.as_ref().is_some_and(|r| r.best.signum() != d.signum()) {
                    close(&mut run, &mut out);
                }
                let r = run.get_or_insert(Run {
                    best: d,
                    wsum: 0.0,
                    wx: 0.0,
                });
                if d.abs() > r.best.abs() {
                    r.best = d;
                }
                let w = d.abs() - KINK_THRESHOLD_RAD;
                r.wsum += w;
                r.wx += w * x;
            }
            _ => close(&mut run, &mut out),
        }
    }
    close(&mut run, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(f: impl Fn(f64) -> f64, x0: f64, x1: f64) -> Vec<TrajectoryRow> {
        let n = ((x1 - x0) / 1e-3).round() as usize;
        (0..=n)
            .map(|i| {
                let x = x0 + i as f64 * 1e-3;
                TrajectoryRow {
                    x_m: x,
                    wheel_z_m: f(x),
                    wing_force_n: 1e5,
                    nose_force_n: 0.0,
                }
            })
            .collect()
    }

    #[test]
    fn kinks_are_slope_discontinuities_and_sharp_bends_only() {
        // A crest of 3 mrad at x = 0.2: one kink, exactly its size (the fitted lines lie on
        // straight stretches), at its place.
        let k = kinks(&rows(|x| -3e-3 * (x - 0.2).max(0.0), -0.5, 0.5));
        assert_eq!(k.len(), 1, "{k:?}");
        assert!((k[0].x_m - 0.2).abs() < 1e-9, "{k:?}");
        assert!((k[0].slope_change_mrad + 3.0).abs() < 1e-9, "{k:?}");
        // A dip (positive) and a crest, 0.3 m apart: two kinks of opposite sign.
        let k = kinks(&rows(
            |x| -6e-3 * x.clamp(0.0, 0.3) + 6e-3 * (x - 0.3).max(0.0) * 0.0,
            -0.5,
            0.8,
        ));
        assert_eq!(k.len(), 2, "{k:?}");
        assert!(
            k[0].slope_change_mrad < -5.9 && k[1].slope_change_mrad > 5.9,
            "{k:?}"
        );
        // A vertical curve of length L over a 12 mrad change: Δs = 12·0.05/L on its
        // plateau, reported at its middle for L = 0.4 m, not at all for L = 2 m.
        let curve = |l: f64| {
            move |x: f64| {
                if x < -l / 2.0 {
                    0.0
                } else if x < l / 2.0 {
                    -12e-3 * (x + l / 2.0).powi(2) / (2.0 * l)
                } else {
                    -12e-3 * x
                }
            }
        };
        let k = kinks(&rows(curve(0.4), -1.0, 1.0));
        assert_eq!(k.len(), 1, "{k:?}");
        assert!((k[0].slope_change_mrad + 1.5).abs() < 1e-6, "{k:?}");
        assert!(k[0].x_m.abs() < 1e-6, "{k:?}");
        assert!(kinks(&rows(curve(2.0), -2.0, 2.0)).is_empty());
        // A sub-micrometre ripple is not a kink; absent rows are skipped.
        let mut r = rows(|x| 1e-7 * (x * 628.0).sin(), -0.5, 0.5);
        assert!(kinks(&r).is_empty());
        r[500].wheel_z_m = f64::NAN;
        assert!(kinks(&r).is_empty());
    }
}
