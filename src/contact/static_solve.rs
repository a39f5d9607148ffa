//! NORM at one wheel position, both rails together: the per-step solver of
//! `contact.per_step = true` ([`PerStepSolver`], [`solve_at`]) and the library side of
//! `railimpact contact solve` ([`solve_static`]).
//!
//! Both rails are in one problem ([`ContactGeometry::problem`] with both included): the gap
//! zero is the envelope's rigid first touch Z_env = max_k Z_k(x), the approach
//! δ_env = Z_env − Z; every region of potential contact gets its grid, regions closer than
//! the merge distance share one (module docs of [`super::gap`]).
//!
//! **Stiffness.** The time loop's Newton iteration needs dF/dδ_env: a backward difference
//! (F(δ) − F(δ − ε))/ε with ε = 10⁻³ (δ − δ_c) (δ_c the onset), solved on the same grids
//! warm started from the first solution (a few iterations). For Hertz
//! (F ∝ (δ − δ_c)^{3/2}) its truncation error is ε/(4(δ − δ_c)) = 2.5·10⁻⁴ relative.
//!
//! **Reuse between calls** ([`PerStepSolver`]): influence kernels by grid size, the rigid
//! touches and the gap field of the last x (the time loop's Newton iteration evaluates
//! several approaches at one x), and each solve is warm started from the previous call's
//! pressures by lattice point (the lattices are fixed to the touching points, so they move
//! with the contact).

use super::gap::{ContactGeometry, GapField, LatticePressure, RailLoad};
use super::halfspace::ElasticPair;
use super::norm::{NormInfo, NormParams, Prescribed};
use super::summary::regions;
use super::table::{approach_guess, TableSettings};
use super::uniform::{SlicedRail, UniformRail};
use crate::geometry::crossing::CrossingSurface;
use crate::geometry::touch::RigidTouch;
use crate::geometry::{load_slices, profile_by_name_or_file, Profile, ProfileKind};
use crate::{Error, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The result of one per-step solve.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSolution {
    /// Envelope approach δ_env = Z_env − Z (m).
    pub approach_m: f64,
    /// Total force (N).
    pub force_n: f64,
    /// dF/dδ_env (N/m), module docs.
    pub stiffness_n_per_m: f64,
    /// Per rail `[wing, nose]`: force, area, centroid, peak pressure.
    pub rails: [RailLoad; 2],
    /// The rigid touch of each rail at x.
    pub touches: [Option<RigidTouch>; 2],
    /// Envelope rigid-touch height Z_env (m); NaN when no rail can touch.
    pub z_env_m: f64,
    pub info: NormInfo,
    /// Cells over all grids.
    pub cells: usize,
}

/// NORM at every time step with reused caches and warm starts (module docs).
pub struct PerStepSolver<'a> {
    geom: ContactGeometry<'a>,
    pair: ElasticPair,
    warm: Option<LatticePressure>,
    last_approach: Option<f64>,
    /// The rigid touches of the last x asked (the time loop's Newton iteration evaluates
    /// several approaches at one x).
    last_touch: Option<(f64, [Option<RigidTouch>; 2])>,
    /// The gap field of the last x.
    field: Option<GapField>,
}

impl<'a> PerStepSolver<'a> {
    /// A solver for `wheel` over `surface` with the contact settings of the table
    /// (material, cells, wheel radius, lateral shift, tolerance).
    pub fn new(
        surface: &'a dyn CrossingSurface,
        wheel: &Profile,
        settings: &TableSettings,
        file: &str,
    ) -> Result<Self> {
        settings.validate(file)?;
        let pair = settings.pair();
        Ok(Self {
            geom: ContactGeometry::new(
                surface,
                wheel,
                &settings.geometry,
                pair,
                settings.params(),
                file,
            )?,
            pair,
            warm: None,
            last_approach: None,
            last_touch: None,
            field: None,
        })
    }

    /// The contact geometry (for its rigid touches and problems).
    pub fn geometry(&self) -> &ContactGeometry<'a> {
        &self.geom
    }

    /// The rigid touch of each rail at x ([`ContactGeometry::touch`]), remembered for the
    /// last x asked.
    pub fn touches(&mut self, x: f64) -> [Option<RigidTouch>; 2] {
        match self.last_touch {
            Some((lx, t)) if lx.to_bits() == x.to_bits() => t,
            _ => {
                let t = self.geom.touch(x);
                self.last_touch = Some((x, t));
                t
            }
        }
    }

    /// The envelope's rigid-touch height Z_env(x) = max_k Z_k(x) (m); `None` where no rail
    /// can touch.
    pub fn envelope_height(&mut self, x: f64) -> Option<f64> {
        envelope_of(&self.touches(x))
    }

    /// Solves at x with the wheel's tread-datum height Z (m) given: the envelope approach
    /// is δ_env = Z_env(x) − Z (the time loop's wheel height, without computing Z_env
    /// itself). With no rail present: zero force.
    pub fn solve_datum_height(&mut self, x: f64, datum_height_m: f64) -> Result<StepSolution> {
        let z_env = self.envelope_height(x).unwrap_or(datum_height_m);
        self.solve(x, Prescribed::Approach(z_env - datum_height_m))
    }

    /// Solves at wheel position x (m) for the envelope approach (`Prescribed::Approach`,
    /// m) or the total force (`Prescribed::Force`, N).
    pub fn solve(&mut self, x: f64, load: Prescribed) -> Result<StepSolution> {
        let touches = self.touches(x);
        let z_env = envelope_of(&touches).unwrap_or(f64::NEG_INFINITY);
        let empty = |approach: f64| StepSolution {
            approach_m: approach,
            force_n: 0.0,
            stiffness_n_per_m: 0.0,
            rails: [RailLoad::default(); 2],
            touches,
            z_env_m: if z_env.is_finite() { z_env } else { f64::NAN },
            info: NormInfo::default(),
            cells: 0,
        };
        let guess = match (load, self.last_approach) {
            (Prescribed::Force(_), Some(d)) if d > 0.0 => 1.2 * d,
            (Prescribed::Force(f), _) => approach_guess(f, &self.pair),
            (Prescribed::Approach(d), _) => d,
        };
        if let Prescribed::Approach(d) = load {
            if !d.is_finite() {
                return Err(Error::input("contact", "approach", format!("{d} m")));
            }
        }
        let solved = self.geom.solve_growing_cached(
            x,
            &touches,
            [true, true],
            load,
            guess,
            self.warm.as_ref(),
            &mut self.field,
        )?;
        let Some((problem, sol)) = solved else {
            return match load {
                Prescribed::Force(f) if f > 0.0 => Err(Error::Numerical(format!(
                    "contact at x = {x} m: no rail can carry {f} N"
                ))),
                Prescribed::Force(_) => Ok(empty(0.0)),
                Prescribed::Approach(d) => Ok(empty(d)),
            };
        };
        let onset = problem.onset();
        let stiffness = if sol.force > 0.0 && sol.approach > onset {
            let eps = 1e-3 * (sol.approach - onset);
            let warm = problem.lattice_pressure(&sol);
            let below = problem.solve(
                Prescribed::Approach(sol.approach - eps),
                Some(&warm),
                self.geom.params(),
            )?;
            (sol.force - below.force) / eps
        } else {
            0.0
        };
        self.warm = Some(problem.lattice_pressure(&sol));
        self.last_approach = Some(sol.approach);
        Ok(StepSolution {
            approach_m: sol.approach,
            force_n: sol.force,
            stiffness_n_per_m: stiffness,
            rails: problem.rail_loads(&sol),
            touches,
            z_env_m: z_env,
            info: sol.info,
            cells: problem.cells(),
        })
    }
}

fn envelope_of(touches: &[Option<RigidTouch>; 2]) -> Option<f64> {
    touches
        .iter()
        .flatten()
        .map(|t| t.height_m)
        .reduce(f64::max)
}

/// One per-step solve without reuse: wheel `wheel` (radius R0 `wheel_radius_m`, lateral
/// shift `lateral_shift_m`) at x over `surface`, envelope approach or total force given;
/// the other contact settings from `settings`.
pub fn solve_at(
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    wheel_radius_m: f64,
    lateral_shift_m: f64,
    x: f64,
    load: Prescribed,
    settings: &TableSettings,
) -> Result<StepSolution> {
    let mut s = *settings;
    s.geometry.wheel_radius_m = wheel_radius_m;
    s.geometry.lateral_shift_m = lateral_shift_m;
    PerStepSolver::new(surface, wheel, &s, "contact")?.solve(x, load)
}

/// `railimpact contact solve`: what to solve (SI units; the binary converts its flags).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticRequest {
    /// `--wheel`: a built-in name (S1002) or a profile file.
    pub wheel: String,
    /// `--rail`: a built-in name (60E1), a profile file, or a slices file (`.slcs`, then
    /// `x_m` is the position along the slices).
    pub rail: String,
    /// Folder against which relative file names are resolved.
    pub base_dir: PathBuf,
    /// `--x-m`: wheel position (m). Default 0.
    pub x_m: f64,
    /// `--lateral-mm` / 1000: lateral shift of the wheel (m, + field side). Default 0.
    pub lateral_shift_m: f64,
    /// `--force-kn` × 1000 (N) or `--approach-um` × 10⁻⁶ (m, from the rigid touch).
    pub load: Prescribed,
    /// `--dx-mm` / 1000: square cells (m). Default 0.5 mm.
    pub cell_m: f64,
    /// `--wheel-radius-mm` / 1000: R0 (m). Default 0.46.
    pub wheel_radius_m: f64,
    /// Young's modulus (Pa) and Poisson's ratio of both bodies. Defaults 210 GPa, 0.3.
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub params: NormParams,
}

impl StaticRequest {
    /// A request with the defaults of the command line.
    pub fn new(wheel: &str, rail: &str, load: Prescribed) -> Self {
        let t = TableSettings::default();
        Self {
            wheel: wheel.into(),
            rail: rail.into(),
            base_dir: PathBuf::from("."),
            x_m: 0.0,
            lateral_shift_m: 0.0,
            load,
            cell_m: t.geometry.cell_x_m,
            wheel_radius_m: t.geometry.wheel_radius_m,
            youngs_modulus_pa: t.youngs_modulus_pa,
            poisson_ratio: t.poisson_ratio,
            params: t.params(),
        }
    }
}

/// One contact patch of a static solve (units as named).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StaticPatch {
    pub force_n: f64,
    pub area_mm2: f64,
    pub pmax_mpa: f64,
    /// Pressure centroid: track x (mm from the TCP; the wheel centre is at `--x-m`).
    pub x_mm: f64,
    /// Pressure centroid: lateral y (mm, the rail's frame, + field side).
    pub y_mm: f64,
}

/// One cell of the pressure map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PressureCell {
    pub x_mm: f64,
    pub y_mm: f64,
    pub pressure_mpa: f64,
}

/// The answer of `railimpact contact solve`: serialises to exactly
/// `{"approach_um": …, "patches": [{"force_n", "area_mm2", "pmax_mpa", "x_mm", "y_mm"}]}`
/// (patches: the separate loaded regions, ordered by y then x); the pressure map (every
/// cell of every grid, loaded or not) and the solver's info are kept beside it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticResult {
    /// Approach from the envelope's rigid first touch (µm).
    pub approach_um: f64,
    pub patches: Vec<StaticPatch>,
    #[serde(skip)]
    pub pressure: Vec<PressureCell>,
    #[serde(skip)]
    pub info: NormInfo,
}

const CLI: &str = "contact solve";

/// Reads a profile by name or file, refusing a SIMPACK file of the other kind.
fn read_profile(spec: &str, dir: &Path, kind: ProfileKind, field: &str) -> Result<Profile> {
    let p = profile_by_name_or_file(spec, dir).map_err(|e| match e {
        Error::Io { path, source } => Error::input(
            path.display().to_string(),
            field,
            format!("cannot read: {source}"),
        ),
        Error::Input { file, reason, .. } => Error::input(file, field, reason),
        other => other,
    })?;
    let ext = Path::new(spec)
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let wrong = match kind {
        ProfileKind::Wheel => ext == "prr",
        ProfileKind::Rail => ext == "prw",
    };
    if wrong {
        return Err(Error::input(
            spec,
            field,
            format!("a SIMPACK .{ext} file is not a {kind} profile"),
        ));
    }
    Ok(p.with_kind(kind))
}

/// Solves NORM for one wheel on one rail (module docs; [`StaticRequest`] for the inputs).
pub fn solve_static(req: &StaticRequest) -> Result<StaticResult> {
    match req.load {
        Prescribed::Force(f) if !(f.is_finite() && f >= 0.0) => {
            return Err(Error::input(
                CLI,
                "--force-kn",
                format!("must be finite and ≥ 0, found {} kN", f * 1e-3),
            ))
        }
        Prescribed::Approach(d) if !d.is_finite() => {
            return Err(Error::input(
                CLI,
                "--approach-um",
                format!("must be finite, found {d}"),
            ))
        }
        _ => {}
    }
    for (v, field) in [(req.x_m, "--x-m"), (req.lateral_shift_m, "--lateral-mm")] {
        if !v.is_finite() {
            return Err(Error::input(
                CLI,
                field,
                format!("must be finite, found {v}"),
            ));
        }
    }
    if !(req.cell_m.is_finite() && req.cell_m > 0.0 && req.cell_m <= 0.01) {
        return Err(Error::input(
            CLI,
            "--dx-mm",
            format!("must lie in (0, 10] mm, found {} mm", req.cell_m * 1e3),
        ));
    }
    if !(req.wheel_radius_m.is_finite() && req.wheel_radius_m > 0.0) {
        return Err(Error::input(
            CLI,
            "--wheel-radius-mm",
            format!("must be positive, found {} mm", req.wheel_radius_m * 1e3),
        ));
    }
    let wheel = read_profile(&req.wheel, &req.base_dir, ProfileKind::Wheel, "--wheel")?;
    let surface: Box<dyn CrossingSurface> = if req.rail.to_ascii_lowercase().ends_with(".slcs") {
        let path = req.base_dir.join(&req.rail);
        if !path.is_file() {
            return Err(Error::input(
                &req.rail,
                "--rail",
                format!("no such slices file {}", path.display()),
            ));
        }
        Box::new(SlicedRail::new(load_slices(&path)?))
    } else {
        Box::new(UniformRail::new(read_profile(
            &req.rail,
            &req.base_dir,
            ProfileKind::Rail,
            "--rail",
        )?))
    };
    let mut settings = TableSettings {
        youngs_modulus_pa: req.youngs_modulus_pa,
        poisson_ratio: req.poisson_ratio,
        norm_tol: req.params.tol,
        norm_max_iter: req.params.max_iter,
        ..TableSettings::default()
    };
    settings.geometry.cell_x_m = req.cell_m;
    settings.geometry.cell_y_m = req.cell_m;
    settings.geometry.wheel_radius_m = req.wheel_radius_m;
    settings.geometry.lateral_shift_m = req.lateral_shift_m;
    settings.validate(CLI)?;
    let geom = ContactGeometry::new(
        surface.as_ref(),
        &wheel,
        &settings.geometry,
        settings.pair(),
        settings.params(),
        CLI,
    )?;
    let touches = geom.touch(req.x_m);
    let guess = match req.load {
        Prescribed::Force(f) => approach_guess(f, &settings.pair()),
        Prescribed::Approach(d) => d,
    };
    let Some((problem, sol)) =
        geom.solve_growing(req.x_m, &touches, [true, true], req.load, guess, None)?
    else {
        return Err(Error::input(
            &req.rail,
            "--rail",
            format!(
                "the wheel {} does not overlap the rail laterally at x = {} m",
                wheel.source, req.x_m
            ),
        ));
    };
    let mut patches = Vec::new();
    let mut pressure = Vec::new();
    for (grid, s) in problem.patches.iter().zip(&sol.patches) {
        let spec = grid.grid.spec();
        for r in regions(spec, &s.pressure) {
            patches.push(StaticPatch {
                force_n: r.force,
                area_mm2: r.area * 1e6,
                pmax_mpa: r.p_max * 1e-6,
                x_mm: r.x * 1e3,
                y_mm: r.y * 1e3,
            });
        }
        for (i, &p) in s.pressure.iter().enumerate() {
            pressure.push(PressureCell {
                x_mm: spec.x(i % spec.nx) * 1e3,
                y_mm: spec.y(i / spec.nx) * 1e3,
                pressure_mpa: p * 1e-6,
            });
        }
    }
    patches.sort_by(|a, b| a.y_mm.total_cmp(&b.y_mm).then(a.x_mm.total_cmp(&b.x_mm)));
    Ok(StaticResult {
        approach_um: sol.approach * 1e6,
        patches,
        pressure,
        info: sol.info,
    })
}
