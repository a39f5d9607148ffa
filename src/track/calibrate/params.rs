//! The `[track]` fields a calibration may fit, their bounds, and the map between the
//! solver's unbounded variables and the fields.
//!
//! Each field is fitted on its logarithm q = ln p (the fields are positive scale
//! quantities: a stiffness is as uncertain by a factor as by an amount). Bounds
//! [p_lo, p_hi] are kept by the transformation of MINUIT (F. James, *MINUIT Reference
//! Manual*, CERN D506, §1.3): with q_lo = ln p_lo, q_hi = ln p_hi and u unbounded,
//!
//! $$ q(u) = q_{lo} + (q_{hi} - q_{lo})\,\frac{1 + \sin u}{2}, $$
//!
//! so every u gives a value inside the bounds; the start u₀ = asin(2(q₀ − q_lo)/(q_hi −
//! q_lo) − 1). The standard errors are computed on q at the optimum, not on u (whose
//! derivative vanishes at a bound).

use crate::study::{TrackConfig, TrackKind};
use crate::{Error, Result};

/// A fittable field: its name in `[track]`, how to read and write it, which track kind
/// uses it, and its default bounds as factors of the start value.
pub struct Field {
    pub name: &'static str,
    pub get: fn(&TrackConfig) -> f64,
    pub set: fn(&mut TrackConfig, f64),
    /// The track kind whose response depends on it.
    pub kind: TrackKind,
}

macro_rules! field {
    ($name:ident, $kind:expr) => {
        Field {
            name: stringify!($name),
            get: |c| c.$name,
            set: |c, v| c.$name = v,
            kind: $kind,
        }
    };
}

/// The fields a calibration may fit (positive numbers of `[track]`; the mesh, the panel's
/// sleeper numbers and the section table are not fitted).
pub const FIELDS: [Field; 15] = [
    field!(pad_stiffness_kn_per_mm, TrackKind::Fe),
    field!(pad_damping_ns_per_mm, TrackKind::Fe),
    field!(ballast_stiffness_kn_per_mm, TrackKind::Fe),
    field!(ballast_damping_ns_per_mm, TrackKind::Fe),
    field!(sleeper_mass_kg, TrackKind::Fe),
    field!(panel_sleeper_mass_kg, TrackKind::Fe),
    field!(rail_youngs_modulus_gpa, TrackKind::Fe),
    field!(rail_density_kg_per_m3, TrackKind::Fe),
    field!(rail_shear_coefficient, TrackKind::Fe),
    field!(rail_area_m2, TrackKind::Fe),
    field!(rail_second_moment_m4, TrackKind::Fe),
    field!(panel_section_scale, TrackKind::Fe),
    field!(lumped_mass_kg, TrackKind::Lumped),
    field!(lumped_stiffness_mn_per_m, TrackKind::Lumped),
    field!(lumped_damping_kns_per_m, TrackKind::Lumped),
];

/// Default fitted fields of each kind.
pub fn default_fields(kind: TrackKind) -> Vec<&'static str> {
    match kind {
        TrackKind::Fe => vec![
            "pad_stiffness_kn_per_mm",
            "pad_damping_ns_per_mm",
            "ballast_stiffness_kn_per_mm",
            "ballast_damping_ns_per_mm",
        ],
        TrackKind::Lumped => vec![
            "lumped_mass_kg",
            "lumped_stiffness_mn_per_m",
            "lumped_damping_kns_per_m",
        ],
    }
}

/// Default bounds: the start value divided and multiplied by this.
pub const DEFAULT_BOUND_FACTOR: f64 = 100.0;

/// One fitted field with its bounds and start value.
#[derive(Debug, Clone, Copy)]
pub struct Param {
    pub field: &'static Field,
    pub start: f64,
    pub lo: f64,
    pub hi: f64,
}

impl std::fmt::Debug for Field {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name)
    }
}

/// Looks a field up by name; the error names `option` and suggests the nearest name.
pub fn field(name: &str, option: &str) -> Result<&'static Field> {
    FIELDS.iter().find(|f| f.name == name).ok_or_else(|| {
        let nearest = FIELDS
            .iter()
            .min_by(|a, b| {
                strsim::levenshtein(a.name, name).cmp(&strsim::levenshtein(b.name, name))
            })
            .map(|f| f.name)
            .unwrap_or("");
        let all: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
        Error::input(
            "command line",
            option,
            format!(
                "`{name}` is not a fittable [track] field (did you mean `{nearest}`?); \
                 fittable: {}",
                all.join(", ")
            ),
        )
    })
}

/// The fitted parameters: names from `fit`, start values from `cfg` (the study file
/// `origin`), bounds from `bounds` (name, lo, hi) or the default factor. Errors: an unknown
/// or repeated name, a start value ≤ 0 (the logarithm is fitted), bounds not
/// 0 < lo < hi, a start value outside its bounds.
pub fn params(
    cfg: &TrackConfig,
    origin: &str,
    fit: &[String],
    bounds: &[(String, f64, f64)],
) -> Result<Vec<Param>> {
    let mut out: Vec<Param> = Vec::new();
    for name in fit {
        let f = field(name, "--fit")?;
        if out.iter().any(|p| p.field.name == f.name) {
            return Err(Error::input(
                "command line",
                "--fit",
                format!("{name} is named twice"),
            ));
        }
        let start = (f.get)(cfg);
        if !(start > 0.0 && start.is_finite()) {
            return Err(Error::input(
                origin,
                format!("track.{name}"),
                format!("start value {start} must be > 0 to be fitted (its logarithm is fitted)"),
            ));
        }
        out.push(Param {
            field: f,
            start,
            lo: start / DEFAULT_BOUND_FACTOR,
            hi: start * DEFAULT_BOUND_FACTOR,
        });
    }
    for (name, lo, hi) in bounds {
        let f = field(name, "--bound")?;
        let Some(p) = out.iter_mut().find(|p| p.field.name == f.name) else {
            return Err(Error::input(
                "command line",
                "--bound",
                format!("{name} has bounds but is not fitted (add it to --fit)"),
            ));
        };
        if !(*lo > 0.0 && hi > lo && hi.is_finite()) {
            return Err(Error::input(
                "command line",
                format!("--bound {name}"),
                format!("bounds {lo}:{hi} must satisfy 0 < lo < hi"),
            ));
        }
        if !(*lo..=*hi).contains(&p.start) {
            return Err(Error::input(
                origin,
                format!("track.{name}"),
                format!(
                    "start value {} is outside its bounds {lo} … {hi} (--bound {name}={lo}:{hi})",
                    p.start
                ),
            ));
        }
        (p.lo, p.hi) = (*lo, *hi);
    }
    Ok(out)
}

impl Param {
    /// q(u) = ln p.
    pub fn q_of_u(&self, u: f64) -> f64 {
        let (a, b) = (self.lo.ln(), self.hi.ln());
        a + (b - a) * 0.5 * (1.0 + u.sin())
    }

    /// dq/du.
    pub fn dq_du(&self, u: f64) -> f64 {
        let (a, b) = (self.lo.ln(), self.hi.ln());
        (b - a) * 0.5 * u.cos()
    }

    /// The u of a value inside the bounds (a value on a bound is moved inside by 10⁻⁶ of
    /// the log range, where dq/du ≠ 0).
    pub fn u_of(&self, p: f64) -> f64 {
        let (a, b) = (self.lo.ln(), self.hi.ln());
        let s = (2.0 * (p.ln() - a) / (b - a) - 1.0).clamp(-1.0 + 1e-6, 1.0 - 1e-6);
        s.asin()
    }

    /// Whether `p` lies within 10⁻³ of the log range of a bound.
    pub fn at_bound(&self, p: f64) -> bool {
        let (a, b) = (self.lo.ln(), self.hi.ln());
        let s = (p.ln() - a) / (b - a);
        !(1e-3..=1.0 - 1e-3).contains(&s)
    }
}

/// `cfg` with the fields of `params` set to exp(q).
pub fn apply(cfg: &TrackConfig, params: &[Param], q: &[f64]) -> TrackConfig {
    let mut c = cfg.clone();
    for (p, &q) in params.iter().zip(q) {
        (p.field.set)(&mut c, q.exp());
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transform_stays_inside_the_bounds_and_inverts() {
        let p = Param {
            field: &FIELDS[0],
            start: 60.0,
            lo: 10.0,
            hi: 500.0,
        };
        for u in [-10.0, -1.0, 0.0, 0.3, 2.0, 7.0] {
            let v = p.q_of_u(u).exp();
            assert!((10.0 - 1e-9..=500.0 + 1e-9).contains(&v));
        }
        for v in [11.0, 60.0, 499.0] {
            assert!((p.q_of_u(p.u_of(v)).exp() / v - 1.0).abs() < 1e-12);
        }
        let u = 0.4;
        let d = (p.q_of_u(u + 1e-6) - p.q_of_u(u - 1e-6)) / 2e-6;
        assert!((d - p.dq_du(u)).abs() < 1e-8);
    }

    #[test]
    fn a_start_value_outside_its_bounds_is_refused() {
        let cfg = TrackConfig::default();
        let e = params(
            &cfg,
            "s.toml",
            &["pad_stiffness_kn_per_mm".into()],
            &[("pad_stiffness_kn_per_mm".into(), 100.0, 200.0)],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("s.toml: track.pad_stiffness_kn_per_mm"), "{e}");
        assert!(e.contains("outside its bounds 100 … 200"), "{e}");
        let e = params(&cfg, "s.toml", &["pad_stifness_kn_per_mm".into()], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean `pad_stiffness_kn_per_mm`"), "{e}");
    }
}
