//! How the rail section and the sleepers vary through the crossing panel (docs/model.md §2).
//!
//! The equivalent rail (crossing rail + wing rails lumped into one beam) has
//! $A(x) = a(x) A_{ref}$, $I(x) = a(x) I_{ref}$. The source shows $a(x)$ only as a figure
//! (between 4 and 2 over the panel, 1 outside); the default shape (A) is piecewise linear
//! through the knots of [`DEFAULT_PANEL_SHAPE`], constant beyond its ends. A study may give
//! its own table instead (`track.section_table`, CSV `x_m, factor`).
//!
//! Half-sleeper masses: `sleeper_mass_kg` except a linear increase from sleeper
//! `panel_first_sleeper` (nominal mass) to `panel_last_sleeper` (`panel_sleeper_mass_kg`).
//! Ballast stiffness and damping scale in proportion to the sleeper mass (a sleeper's mass
//! is taken ∝ its length, on a uniform bed modulus).

use crate::io::csv::{self, Column, Spec};
use crate::study::TrackConfig;
use crate::{Error, Result};
use std::path::Path;

/// Knots (x in m from the TCP, factor a) of the default crossing-panel shape (A),
/// docs/model.md §2: 1 up to −5.4 m, linear to 4 at −1.2 m, 4 to +1.8 m, linear to 2 at
/// +12.0 m, then 1 (a step: two knots at the same x).
pub const DEFAULT_PANEL_SHAPE: [(f64, f64); 5] = [
    (-5.4, 1.0),
    (-1.2, 4.0),
    (1.8, 4.0),
    (12.0, 2.0),
    (12.0, 1.0),
];

/// A piecewise-linear section factor a(x), constant beyond the first and last knots.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionShape {
    knots: Vec<(f64, f64)>,
}

impl SectionShape {
    /// a(x) = 1 everywhere (the nominal track).
    pub fn uniform() -> Self {
        Self {
            knots: vec![(0.0, 1.0)],
        }
    }

    /// The default crossing-panel shape.
    pub fn default_panel() -> Self {
        Self {
            knots: DEFAULT_PANEL_SHAPE.to_vec(),
        }
    }

    /// The shape a track configuration asks for; `study_dir` resolves a relative table path.
    ///
    /// `track.panel_section_scale` s scales the change: a_s(x) = 1 + s·(a(x) − 1); it must
    /// be ≥ 0 and keep every factor positive.
    pub fn from_config(cfg: &TrackConfig, study_dir: &Path, origin: &str) -> Result<Self> {
        let shape = match (&cfg.section_table, cfg.crossing_panel) {
            (Some(p), _) => Self::from_csv(&study_dir.join(p), origin)?,
            (None, true) => Self::default_panel(),
            (None, false) => Self::uniform(),
        };
        shape.scaled(cfg.panel_section_scale, origin)
    }

    /// The shape with its change from the nominal section scaled by `s` (see
    /// [`Self::from_config`]).
    pub fn scaled(self, s: f64, origin: &str) -> Result<Self> {
        const FIELD: &str = "track.panel_section_scale";
        if !(s.is_finite() && s >= 0.0) {
            return Err(Error::input(
                origin,
                FIELD,
                format!("must be ≥ 0, found {s}"),
            ));
        }
        if s == 1.0 {
            return Ok(self);
        }
        let knots: Vec<(f64, f64)> = self
            .knots
            .iter()
            .map(|&(x, a)| (x, 1.0 + s * (a - 1.0)))
            .collect();
        if let Some(&(x, a)) = knots.iter().find(|k| k.1 <= 0.0) {
            return Err(Error::input(
                origin,
                FIELD,
                format!("{s} makes the section factor {a} ≤ 0 at x = {x} m"),
            ));
        }
        Ok(Self { knots })
    }

    /// Reads a CSV table with a header naming `x_m` and `factor` (other columns are
    /// skipped; format in [`crate::io::csv`]): x strictly increasing, factors positive.
    pub fn from_csv(path: &Path, origin: &str) -> Result<Self> {
        const SPEC: Spec = Spec::new(&[Column::required("x_m"), Column::required("factor")], 1)
            .other_columns_skipped();
        let t = csv::read(path, origin, "track.section_table", &SPEC)?;
        let (x, a) = (t.values("x_m")?, t.values("factor")?);
        if let Some(i) = a.iter().position(|&a| a <= 0.0) {
            return Err(t.error(i, "factor", format!("factor {} must be > 0", a[i])));
        }
        if let Some(i) = (1..x.len()).find(|&i| x[i] <= x[i - 1]) {
            return Err(t.error(
                i,
                "x_m",
                format!("x_m must increase ({} after {})", x[i], x[i - 1]),
            ));
        }
        Ok(Self {
            knots: x.into_iter().zip(a).collect(),
        })
    }

    /// a(x) (at a step, the value on the left).
    pub fn factor(&self, x: f64) -> f64 {
        self.factor_side(x, false)
    }

    /// a(x⁻) or, with `right`, a(x⁺): the two sides of a step.
    fn factor_side(&self, x: f64, right: bool) -> f64 {
        let k = &self.knots;
        if x < k[0].0 || (x == k[0].0 && !right) {
            return k[0].1;
        }
        for w in k.windows(2) {
            let ((x0, a0), (x1, a1)) = (w[0], w[1]);
            if x1 > x0 && (x < x1 || (x == x1 && !right)) {
                return a0 + (a1 - a0) * (x - x0) / (x1 - x0);
            }
        }
        k[k.len() - 1].1
    }

    /// Mean of a(x) over [x0, x1]: exact for the piecewise-linear shape, by Simpson's rule
    /// on sub-intervals split at the knots (one-sided values at steps).
    pub fn mean_factor(&self, x0: f64, x1: f64) -> f64 {
        let mut pts = vec![x0];
        pts.extend(self.knots.iter().map(|k| k.0).filter(|&x| x > x0 && x < x1));
        pts.push(x1);
        pts.dedup();
        let mut s = 0.0;
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            s += (b - a)
                * (self.factor_side(a, true)
                    + 4.0 * self.factor(0.5 * (a + b))
                    + self.factor_side(b, false))
                / 6.0;
        }
        s / (x1 - x0)
    }
}

/// Half-sleeper mass of sleeper k (1-based) in kg, as configured.
pub fn sleeper_mass_kg(cfg: &TrackConfig, k: usize) -> f64 {
    if !cfg.crossing_panel {
        return cfg.sleeper_mass_kg;
    }
    let (k0, k1) = (cfg.panel_first_sleeper, cfg.panel_last_sleeper);
    if k < k0 || k > k1 {
        cfg.sleeper_mass_kg
    } else {
        let s = (k - k0) as f64 / (k1 - k0) as f64;
        cfg.sleeper_mass_kg + s * (cfg.panel_sleeper_mass_kg - cfg.sleeper_mass_kg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_panel_scale_scales_the_change_from_the_nominal_section() {
        let panel = SectionShape::default_panel();
        let xs: Vec<f64> = (0..200).map(|i| -6.0 + 0.06 * i as f64).collect();
        let same = panel.clone().scaled(1.0, "t").unwrap();
        let flat = panel.clone().scaled(0.0, "t").unwrap();
        let twice = panel.clone().scaled(2.0, "t").unwrap();
        for &x in &xs {
            let a = panel.factor(x);
            assert_eq!(same.factor(x), a);
            assert_eq!(flat.factor(x), 1.0);
            assert!((twice.factor(x) - (2.0 * a - 1.0)).abs() < 1e-12, "x = {x}");
        }
        for bad in [-0.1, f64::NAN] {
            let e = panel.clone().scaled(bad, "s.toml").unwrap_err().to_string();
            assert!(e.starts_with("s.toml: track.panel_section_scale"), "{e}");
        }
        // A shape below the nominal section may not be scaled through zero.
        let thin = SectionShape {
            knots: vec![(0.0, 1.0), (1.0, 0.5)],
        };
        assert!(thin.clone().scaled(1.9, "t").is_ok());
        assert!(thin.scaled(2.0, "t").is_err());
    }

    #[test]
    fn default_shape_values() {
        let s = SectionShape::default_panel();
        assert_eq!(s.factor(-10.0), 1.0);
        assert_eq!(s.factor(-5.4), 1.0);
        assert!((s.factor(-3.3) - 2.5).abs() < 1e-12);
        assert_eq!(s.factor(0.0), 4.0);
        assert!((s.factor(6.9) - 3.0).abs() < 1e-12);
        assert_eq!(s.factor(20.0), 1.0);
        assert_eq!(s.factor(12.0), 2.0);
        assert_eq!(s.factor(12.0 + 1e-9), 1.0);
        // [11, 12]: linear from a(11) to 2; [12, 13]: 1.
        let a11 = 4.0 - 2.0 * (11.0 - 1.8) / 10.2;
        assert!((s.mean_factor(11.0, 13.0) - 0.5 * (0.5 * (a11 + 2.0) + 1.0)).abs() < 1e-12);
        assert!((s.mean_factor(-1.2, 1.8) - 4.0).abs() < 1e-12);
        assert!((s.mean_factor(1.8, 12.0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn sleeper_masses_through_the_panel() {
        let c = TrackConfig::default();
        assert_eq!(sleeper_mass_kg(&c, 1), 150.0);
        assert_eq!(sleeper_mass_kg(&c, 61), 150.0);
        assert_eq!(sleeper_mass_kg(&c, 90), 300.0);
        assert_eq!(sleeper_mass_kg(&c, 91), 150.0);
        assert!(sleeper_mass_kg(&c, 75) > 150.0 && sleeper_mass_kg(&c, 75) < 300.0);
    }
}
