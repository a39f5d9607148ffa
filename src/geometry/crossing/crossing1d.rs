//! The 1-D crossing (`crossing.kind = "profile-1d"`, docs/model.md §6 last item): two
//! running-surface height functions, z_wing(x) and z_nose(x) (m, positive up, as seen by
//! the wheel: the height of the wheel's lowest point when it rests rigidly on that rail),
//! each absent (`None`) where that rail cannot carry the wheel. The wheel is carried by
//! the higher one; where both are present (the two-contact zone) both may carry it.
//!
//! Both kinds are stored as one table, linear between rows:
//! - a rail is present on [x_i, x_{i+1}] when it is present at both rows (so a rail
//!   present from row a to row b is present on [x_a, x_b]), and takes the linearly
//!   interpolated height there;
//! - beyond the first and last rows each rail keeps its end row's value (level track,
//!   or absent).
//!
//! **Generic pair** from the dip angle α (rad), the transition x_t, the wing's share s of
//! the slope change (0 < s < 1) and the two-contact length L2. Far from x_t both rails lie
//! at z = 0; the wing descends with slope −sα from x_w0 = x_t − D_w, the nose rises with
//! slope (1 − s)α up to x_n0 = x_t + D_n, and level beyond:
//!
//! $$ z_{wing}(x) = -s\alpha\,\max(x - x_{w0}, 0) \quad (x \le x_t + L_2/2),\qquad
//!    z_{nose}(x) = -(1-s)\alpha\,\max(x_{n0} - x, 0) \quad (x \ge x_t - L_2/2). $$
//!
//! The two lines cross exactly at x_t when s·D_w = (1 − s)·D_n = d, the depth of the dip.
//! With a fixed total ramp length L_V = D_w + D_n = [`GENERIC_RAMP_LENGTH_M`] (A) this gives
//! D_w = (1 − s)·L_V, D_n = s·L_V, d = s(1 − s)·α·L_V (12 mrad, s = ½: ramps of 0.3 m,
//! d = 1.8 mm). The upper envelope is then a V: level, −sα on [x_w0, x_t], +(1 − s)α on
//! [x_t, x_n0], level; its slope change at x_t is exactly α (a line fitted to either side
//! close to x_t recovers it), and at the far ends the slope changes by sα and (1 − s)α
//! of the opposite sign, over the vertical curves of length L (`crossing.vertical_curve_m`,
//! 0.4 m; 0 leaves them sharp): parabolas centred on x_w0 and x_n0, tangent to both
//! gradients, as on the generic 3-D crossing (a sharp corner is an excitation of its own;
//! at 24 mrad and high speed it lifts the wheel off the rail before the dip). Around x_t the wing continues past the crossing point and the
//! nose starts before it, so both are present on [x_t − L2/2, x_t + L2/2]; the lower
//! one's height is below the envelope by α·|x − x_t|, at most α·L2/2 (0.24 mm for the
//! reference case, about twice the static Hertz approach: the second contact is only
//! loaded close to x_t). s = 0 or 1 would make the V flat (d = 0) and is refused.
//!
//! **Table**: CSV with a header naming the columns `x_m, wing_z_m, nose_z_m` (any order),
//! one row per position, x strictly increasing, an empty cell where that rail is absent;
//! blank lines and lines starting with `#` are skipped. Path relative to the study file's
//! folder. Errors name the file, the line and the column.
//!
//! Facing runs towards +x, trailing towards −x over the same geometry.

use std::path::Path;

use super::{NOSE, WING};
use crate::io::csv::{self, Column, Spec};
use crate::study::CrossingConfig;
use crate::{Error, Result};

/// The columns of a crossing table: x (every row), the heights (empty where absent).
const TABLE_SPEC: Spec = Spec::new(
    &[
        Column::required("x_m"),
        Column::required("wing_z_m"),
        Column::required("nose_z_m"),
    ],
    2,
);

/// Total length D_w + D_n of the generic pair's two ramps (m), an assumption (A): about
/// one sleeper bay, so that the wheel drops over ≈0.3 m before the transition and rises
/// over ≈0.3 m after it (s = ½).
pub const GENERIC_RAMP_LENGTH_M: f64 = 0.6;

/// What the time loop needs from a crossing: the running-surface heights (m, up) of the
/// wing rail and the crossing nose under the wheel at `x` (indexed by [`WING`] and
/// [`NOSE`]), `None` where absent.
pub trait RailHeights: Send + Sync {
    fn heights(&self, x: f64) -> [Option<f64>; 2];

    /// The height of the rail that carries the wheel rigidly: the higher one.
    fn envelope(&self, x: f64) -> Option<f64> {
        match self.heights(x) {
            [Some(a), Some(b)] => Some(a.max(b)),
            [a, b] => a.or(b),
        }
    }
}

/// Parameters of the generic wing/nose pair (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenericPair {
    /// Dip angle α (rad).
    pub dip_angle: f64,
    /// Transition x_t (m from the TCP).
    pub transition_x: f64,
    /// Share s of α taken by the wing's downward slope, 0 < s < 1.
    pub wing_slope_share: f64,
    /// Two-contact length L2 (m).
    pub two_contact_length: f64,
    /// Total ramp length L_V = D_w + D_n (m); [`GENERIC_RAMP_LENGTH_M`] by default.
    pub ramp_length: f64,
    /// Length L of the parabolic vertical curves rounding the V's outer corners at x_w0
    /// and x_n0 (m, 0: sharp), `crossing.vertical_curve_m` as for the 3-D crossing.
    pub vertical_curve: f64,
}

/// A 1-D crossing: wing and nose heights tabulated against x.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing1d {
    /// Row positions (m), strictly increasing, at least two.
    pub x: Vec<f64>,
    /// `z[WING][i]`, `z[NOSE][i]`: heights at row i (m, up), `None` where absent.
    pub z: [Vec<Option<f64>>; 2],
}

impl Crossing1d {
    /// The generic pair (see the module doc).
    pub fn generic(p: &GenericPair) -> Result<Self> {
        let bad = |field: &str, reason: String| Err(Error::input("crossing", field, reason));
        let s = p.wing_slope_share;
        if !(p.dip_angle.is_finite() && p.dip_angle >= 0.0) {
            return bad(
                "crossing.dip_angle_mrad",
                format!("must be ≥ 0, found {} rad", p.dip_angle),
            );
        }
        if !(s > 0.0 && s < 1.0) {
            return bad(
                "crossing.wing_slope_share",
                format!("the generic profile-1d pair needs 0 < share < 1 (both rails sloped, so that the V returns to level), found {s}"),
            );
        }
        if !(p.two_contact_length.is_finite() && p.two_contact_length > 0.0) {
            return bad(
                "crossing.two_contact_length_mm",
                format!("must be positive, found {} m", p.two_contact_length),
            );
        }
        if !(p.ramp_length.is_finite() && p.ramp_length > 0.0 && p.transition_x.is_finite()) {
            return bad(
                "crossing",
                format!(
                    "ramp length {} m and transition {} m must be finite, the length positive",
                    p.ramp_length, p.transition_x
                ),
            );
        }
        let (a, xt, half) = (p.dip_angle, p.transition_x, 0.5 * p.two_contact_length);
        let xw0 = xt - (1.0 - s) * p.ramp_length;
        let xn0 = xt + s * p.ramp_length;
        let l = p.vertical_curve;
        let room = (xt - half - xw0).min(xn0 - xt - half);
        if !(l.is_finite() && l >= 0.0 && 0.5 * l <= room) {
            return bad(
                "crossing.vertical_curve_m",
                format!(
                    "the 1-D pair's vertical curves must be ≥ 0 and reach at most to the \
                     two-contact zone, L ≤ {:.3} m here (ramps of {:.3} and {:.3} m), found {l} m",
                    2.0 * room.max(0.0),
                    xt - xw0,
                    xn0 - xt
                ),
            );
        }
        // The descent and the rise, each rounded at its outer corner by a parabola of
        // length L centred on it (tangent to both gradients).
        let round = |u: f64, slope: f64| -> f64 {
            // u: distance from the outer corner into the ramp (< 0 outside it).
            if l == 0.0 || u >= 0.5 * l {
                slope * u.max(0.0)
            } else if u <= -0.5 * l {
                0.0
            } else {
                slope * (u + 0.5 * l).powi(2) / (2.0 * l)
            }
        };
        let wing = move |x: f64| (x <= xt + half).then(|| -round(x - xw0, s * a));
        let nose = move |x: f64| (x >= xt - half).then(|| -round(xn0 - x, (1.0 - s) * a));
        let mut xs = vec![xw0, xt - half, xt + half, xn0];
        if l > 0.0 {
            // Rows every 1 mm over the curves (the table is linear between rows: a chord
            // error of κ·(1 mm)²/8 ≤ 0.1 nm for the reference case).
            let n = (l / 1e-3).ceil() as usize;
            for c in [xw0, xn0] {
                xs.extend((0..=n).map(|i| c - 0.5 * l + l * i as f64 / n as f64));
            }
        }
        xs.sort_by(f64::total_cmp);
        xs.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        // Sentinel rows so that the constant extension beyond the ends is right.
        let (first, last) = (xs[0] - 1.0, xs[xs.len() - 1] + 1.0);
        xs.insert(0, first);
        xs.push(last);
        let z = [
            xs.iter().map(|&x| wing(x)).collect(),
            xs.iter().map(|&x| nose(x)).collect(),
        ];
        Ok(Self { x: xs, z })
    }

    /// Reads a table `x_m, wing_z_m, nose_z_m`; `origin_file` (the study file) is named
    /// when the table cannot be read at all.
    pub fn from_csv(path: &Path, origin_file: &str) -> Result<Self> {
        Self::from_table(csv::read(path, origin_file, "crossing.table", &TABLE_SPEC)?)
    }

    /// Parses CSV text; `file` names it in errors.
    pub fn parse_csv(text: &str, file: &str) -> Result<Self> {
        Self::from_table(csv::parse(text, file, &TABLE_SPEC)?)
    }

    fn from_table(t: csv::Table) -> Result<Self> {
        let x = t.values("x_m")?;
        for (i, w) in x.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(t.error(
                    i + 1,
                    "x_m",
                    format!(
                        "x_m = {} does not exceed the previous row's {}: rows must be sorted by increasing x, without repeats",
                        w[1], w[0]
                    ),
                ));
            }
        }
        let column = |name: &str| t.column(name).expect("a required column").to_vec();
        Ok(Self {
            x,
            z: [column("wing_z_m"), column("nose_z_m")],
        })
    }

    /// The crossing of a study's `[crossing]` table: the CSV `table` when given (relative to
    /// `study_dir`), else the generic pair. `origin_file` names the study file in errors.
    pub fn from_config(c: &CrossingConfig, study_dir: &Path, origin_file: &str) -> Result<Self> {
        match &c.table {
            Some(t) => Self::from_csv(&study_dir.join(t), origin_file),
            None => Self::generic(&GenericPair {
                dip_angle: c.dip_angle_mrad * 1e-3,
                transition_x: c.transition_x_m,
                wing_slope_share: c.wing_slope_share,
                two_contact_length: c.two_contact_length_mm * 1e-3,
                ramp_length: GENERIC_RAMP_LENGTH_M,
                vertical_curve: c.vertical_curve_m,
            })
            .map_err(|e| e.in_file(origin_file)),
        }
    }
}

impl RailHeights for Crossing1d {
    fn heights(&self, x: f64) -> [Option<f64>; 2] {
        let n = self.x.len();
        if x <= self.x[0] {
            return [self.z[WING][0], self.z[NOSE][0]];
        }
        if x >= self.x[n - 1] {
            return [self.z[WING][n - 1], self.z[NOSE][n - 1]];
        }
        // x[i] ≤ x < x[i+1]
        let i = self.x.partition_point(|&xi| xi <= x) - 1;
        let w = (x - self.x[i]) / (self.x[i + 1] - self.x[i]);
        let h = |r: &Vec<Option<f64>>| match (r[i], r[i + 1]) {
            (Some(a), Some(b)) => Some(a + w * (b - a)),
            (Some(a), None) if w == 0.0 => Some(a),
            _ => None,
        };
        [h(&self.z[WING]), h(&self.z[NOSE])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(alpha: f64, s: f64) -> GenericPair {
        GenericPair {
            dip_angle: alpha,
            transition_x: 0.3,
            wing_slope_share: s,
            two_contact_length: 0.04,
            ramp_length: GENERIC_RAMP_LENGTH_M,
            vertical_curve: 0.0,
        }
    }

    #[test]
    fn vertical_curves_round_the_outer_corners_only() {
        let sharp = Crossing1d::generic(&pair(0.012, 0.5)).unwrap();
        let round = Crossing1d::generic(&GenericPair {
            vertical_curve: 0.4,
            ..pair(0.012, 0.5)
        })
        .unwrap();
        let env = |c: &Crossing1d, x: f64| c.envelope(x).unwrap();
        // Unchanged from 0.2 m after each corner (x_w0 = 0, x_n0 = 0.6) to the transition.
        for x in [0.2, 0.25, 0.3, 0.35, 0.4] {
            assert!((env(&sharp, x) - env(&round, x)).abs() < 1e-12, "{x}");
        }
        // At a corner the parabola lies L·a/8 above the sharp V; the slope is continuous.
        assert!((env(&round, 0.0) - (-0.006 * 0.4 / 8.0)).abs() < 1e-12);
        assert!((env(&round, 0.6) - (-0.006 * 0.4 / 8.0)).abs() < 1e-12);
        let slope = |x: f64| (env(&round, x + 1e-4) - env(&round, x - 1e-4)) / 2e-4;
        for x in [-0.25, 0.25, 0.35, 0.85] {
            let expect = if !(0.0..=0.6).contains(&x) {
                0.0
            } else if x < 0.3 {
                -0.006
            } else {
                0.006
            };
            assert!((slope(x) - expect).abs() < 1e-6, "{x}: {}", slope(x));
        }
        assert!((slope(0.0) + 0.003).abs() < 1e-6);
        // Too long for the ramps: refused, naming the field.
        let e = Crossing1d::generic(&GenericPair {
            vertical_curve: 0.6,
            ..pair(0.012, 0.5)
        })
        .unwrap_err();
        assert!(e.to_string().contains("crossing.vertical_curve_m"), "{e}");
    }

    #[test]
    fn generic_envelope_is_a_v_with_the_dip_angle_at_the_transition() {
        for &(a, s) in &[(0.012, 0.5), (0.024, 0.3), (0.006, 0.8)] {
            let c = Crossing1d::generic(&pair(a, s)).unwrap();
            let env = |x: f64| c.envelope(x).unwrap();
            let xt = 0.3;
            let e = 0.01;
            let left = (env(xt) - env(xt - e)) / e;
            let right = (env(xt + e) - env(xt)) / e;
            assert!((left + s * a).abs() < 1e-12, "left slope {left}");
            assert!((right - (1.0 - s) * a).abs() < 1e-12, "right slope {right}");
            assert!((right - left - a).abs() < 1e-12);
            // depth d = s(1 − s)·α·L_V, level far away on both sides
            let d = s * (1.0 - s) * a * GENERIC_RAMP_LENGTH_M;
            assert!((env(xt) + d).abs() < 1e-15);
            assert_eq!(c.heights(-5.0), [Some(0.0), None]);
            assert_eq!(c.heights(5.0), [None, Some(0.0)]);
            // the two lines cross at x_t; both present only within L2/2 of it
            let [w, n] = c.heights(xt);
            assert!((w.unwrap() - n.unwrap()).abs() < 1e-15);
            assert!(c.heights(xt - 0.021)[NOSE].is_none() && c.heights(xt - 0.019)[NOSE].is_some());
            assert!(c.heights(xt + 0.021)[WING].is_none() && c.heights(xt + 0.019)[WING].is_some());
            // before x_t the wing is the higher, after it the nose
            let [w, n] = c.heights(xt - 0.01);
            assert!(w.unwrap() > n.unwrap());
            let [w, n] = c.heights(xt + 0.01);
            assert!(w.unwrap() < n.unwrap());
        }
    }

    #[test]
    fn generic_refuses_a_share_at_the_ends() {
        assert!(Crossing1d::generic(&pair(0.012, 0.0))
            .unwrap_err()
            .is_input());
        assert!(Crossing1d::generic(&pair(0.012, 1.0))
            .unwrap_err()
            .is_input());
    }

    #[test]
    fn table_interpolates_linearly_and_handles_absent_rails() {
        let text = "# comment\nx_m, wing_z_m, nose_z_m\n-1.0, 0.0,\n0.0, -0.001, -0.003\n0.5, , 0.0\n\n1.0,,0.0\n";
        let c = Crossing1d::parse_csv(text, "t.csv").unwrap();
        assert_eq!(c.x, vec![-1.0, 0.0, 0.5, 1.0]);
        assert_eq!(c.heights(-2.0), [Some(0.0), None]);
        let [w, n] = c.heights(-0.5);
        assert!((w.unwrap() + 0.0005).abs() < 1e-15 && n.is_none());
        let [w, n] = c.heights(0.0);
        assert_eq!(w, Some(-0.001));
        assert_eq!(n, Some(-0.003));
        let [w, n] = c.heights(0.25);
        assert!(w.is_none() && (n.unwrap() + 0.0015).abs() < 1e-15);
        assert_eq!(c.heights(3.0), [None, Some(0.0)]);
        // columns may come in any order
        let c2 = Crossing1d::parse_csv("nose_z_m,x_m,wing_z_m\n,0,0\n1,1,\n", "t.csv").unwrap();
        assert_eq!(c2.z[NOSE], vec![None, Some(1.0)]);
        assert_eq!(c2.z[WING], vec![Some(0.0), None]);
    }

    #[test]
    fn table_errors_name_file_line_and_column() {
        let err = |t: &str| match Crossing1d::parse_csv(t, "geo.csv").unwrap_err() {
            Error::Input {
                file,
                field,
                reason,
            } => (file, field, reason),
            e => panic!("{e}"),
        };
        let (f, field, r) = err("x_m,wing_z_m,nose_z_m\n0,0,\n1,abc,0\n");
        assert_eq!(f, "geo.csv");
        assert_eq!(field, "line 3, column 2 (wing_z_m)");
        assert!(r.contains("abc"), "{r}");
        let (_, field, r) = err("x_m,wing_z_m,nose_z_m\n0,0,\n2,0,0\n1,0,0\n");
        assert_eq!(field, "line 4, column 1 (x_m)");
        assert!(r.contains("sorted"), "{r}");
        let (_, field, _) = err("x_m,wing_z_m\n0,0\n1,0\n");
        assert_eq!(field, "line 1");
        let (_, field, _) = err("x_m,wing_z_m,nose_z_m\n0,0,\n1,0\n");
        assert_eq!(field, "line 3");
        let (_, field, _) = err("x_m,wing_z_m,nose_z_m\n0,0,\n,0,0\n");
        assert_eq!(field, "line 3, column 1 (x_m)");
        let (_, field, r) = err("x_m,wing_z_m,nose_z_m\n0,inf,\n1,0,0\n");
        assert_eq!(field, "line 2, column 2 (wing_z_m)");
        assert!(r.contains("finite"));
    }
}
