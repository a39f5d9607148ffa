//! Contact tables (docs/model.md §5, tier 2): the NORM force of each rail as a function of the
//! wheel position and that rail's own approach, T_k(x, δ_k), tabulated once per geometry
//! and cached; interpolated in the time loop.
//!
//! **Why per rail.** The time loop advances the wheel in small steps; the rapid load
//! transfer between wing rail and nose is carried by the exact rigid-touch heights Z_k(x)
//! ([`crate::geometry::trajectory`], sampled finely), and at datum height Z each rail's
//! approach is δ_k = Z_k(x) − Z. The force of rail k is then a smooth monotone function of
//! δ_k at fixed x, slowly varying in x, and the total is F = Σ_k T_k(x, δ_k). Each rail's
//! table is built from a NORM problem with only that rail ([`ContactGeometry::problem`]
//! with one rail included, gap zero at its own Z_k): the elastic interaction between wing
//! rail and nose is left out. Separated by the flangeway they are ≥ 20 mm apart, where it
//! changes a patch's force by about −k₂F₁/(π E* d) (a few per cent while both are loaded,
//! see [`super::gap`]); `contact.per_step = true` solves both rails together at every
//! step and keeps it whenever their grids are merged. Patches of one rail (a slices file's
//! nose and wing in one section) are solved together, interaction included.
//!
//! **Nodes.** Positions x_j = x_lo + j·s (s = [`TableSettings::spacing_m`], 10 mm) over
//! the surface's x range. At each position and rail: the rigid touch Z_k, the onset
//! δ_c = min h (≈ 0: the approach at which the first cell touches; up to slope × Δy/2
//! on steep flange contacts, where the lattice misses the continuous touching point), and
//! N + 1 approaches δ_i = δ_c + (δ_top − δ_c)(i/N)^{1.5} ([`NODE_GRADING`]), where δ_top
//! carries [`TableSettings::max_load_factor`]·F0 (5 F0). Stored per node: approach,
//! force, area, pressure centroid (x, y) and peak pressure.
//!
//! **Interpolation in δ** (at one position). q = F^{2/3} is interpolated by the monotone
//! piecewise-cubic Hermite with Fritsch–Butland tangents (Brodlie's weighted harmonic mean
//! of the adjacent secants; one-sided at the ends; Fritsch & Butland, SIAM J. Sci. Stat.
//! Comput. 5, 1984): C¹, monotone, and exact when q is linear in δ, i.e. for Hertz
//! (F = C_H (δ − δ_c)^{3/2}). Then F = q^{3/2} and
//! dF/dδ = (3/2) q^{1/2} dq/dδ, continuous; F = 0 for δ ≤ δ_c. Beyond δ_N, q continues
//! linearly with the end tangent (Hertzian extrapolation), area as q and peak pressure as
//! q^{1/2} (their Hertz scalings), centroid held. Between nodes, area, centroid and peak
//! pressure are linear in δ (area is exactly linear for Hertz).
//!
//! **Interpolation in x**: linear at fixed δ_k between the two neighbouring positions
//! (a convex combination of monotone functions: monotone in δ); where the rail is present
//! at only one of them, that one is used; constant beyond the first and last positions.
//! The zero of each δ_k follows the exact rigid heights, so what is interpolated is only
//! the shape of F_k(δ_k); features of the surface shorter than the contact length (a kink
//! in a rail's longitudinal profile, the nose tip) change that shape over ≈ 10–20 mm and
//! are resolved at the table spacing only.
//!
//! **Build**: positions in parallel (rayon, results in position order; each position is
//! computed from its own inputs only, so the table does not depend on the thread count),
//! warm starts along δ within a position. Storage: little-endian, f64, versioned
//! ([`TABLE_FORMAT_VERSION`]).

use super::gap::{ContactGeometry, GeometrySettings, RailLoad};
use super::halfspace::ElasticPair;
use super::hertz_ref::hertz_ellipse;
use super::norm::{NormParams, Prescribed};
use super::uniform::profile_fingerprint;
use crate::cache::codec::{Reader, Writer};
use crate::cache::{Cache, CacheKey, Outcome};
use crate::geometry::crossing::CrossingSurface;
use crate::geometry::trajectory::RigidTouch;
use crate::geometry::Profile;
use crate::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Grading of the approach nodes: δ_i = δ_c + (δ_top − δ_c)·(i/N)^1.5, denser at small
/// approaches, where few cells are loaded and the discrete F(δ) departs most from the
/// Hertzian form that the interpolation reproduces exactly.
pub const NODE_GRADING: f64 = 1.5;

/// Cache kind of contact tables.
pub const CACHE_KIND: &str = "contact";

/// Version of the table's byte layout and of its contents for the same inputs.
pub const TABLE_FORMAT_VERSION: u32 = 1;

/// Everything that determines a contact table besides the surface and the wheel profile
/// (SI units). Part of the cache key.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSettings {
    /// Young's modulus of wheel and rail (Pa). Default 210 GPa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio of wheel and rail. Default 0.3.
    pub poisson_ratio: f64,
    /// Static wheel load F0 (N). Default 100 kN.
    pub static_load_n: f64,
    /// The approaches reach the one carrying this multiple of F0. Default 5.
    pub max_load_factor: f64,
    /// Spacing of the table positions (m). Default 10 mm (the profile spacing).
    pub spacing_m: f64,
    /// Approach intervals N per position (N + 1 nodes). Default 16.
    pub approaches: usize,
    /// NORM tolerance ([`NormParams::tol`]). Default 1e-6.
    pub norm_tol: f64,
    /// NORM iteration limit. Default 2000.
    pub norm_max_iter: usize,
    /// Wheel radius, lateral shift, cells, merge distance.
    pub geometry: GeometrySettings,
}

impl Default for TableSettings {
    fn default() -> Self {
        let n = NormParams::default();
        Self {
            youngs_modulus_pa: 210e9,
            poisson_ratio: 0.3,
            static_load_n: 100e3,
            max_load_factor: 5.0,
            spacing_m: 0.01,
            approaches: 16,
            norm_tol: n.tol,
            norm_max_iter: n.max_iter,
            geometry: GeometrySettings::default(),
        }
    }
}

impl TableSettings {
    /// Wheel and rail of the same steel.
    pub fn pair(&self) -> ElasticPair {
        ElasticPair::same(self.youngs_modulus_pa, self.poisson_ratio)
    }

    pub fn params(&self) -> NormParams {
        NormParams {
            tol: self.norm_tol,
            max_iter: self.norm_max_iter,
        }
    }

    /// Checks ranges; errors name `file` and the field.
    pub fn validate(&self, file: &str) -> Result<()> {
        let bad = |field: &str, reason: String| Err(Error::input(file, field, reason));
        if !(self.youngs_modulus_pa.is_finite() && self.youngs_modulus_pa > 0.0) {
            return bad(
                "youngs_modulus_pa",
                format!("must be positive, found {}", self.youngs_modulus_pa),
            );
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return bad(
                "poisson_ratio",
                format!("must lie in (−1, 0.5), found {}", self.poisson_ratio),
            );
        }
        if !(self.static_load_n.is_finite() && self.static_load_n > 0.0) {
            return bad(
                "static_load_n",
                format!("must be positive, found {} N", self.static_load_n),
            );
        }
        if !(self.max_load_factor.is_finite() && self.max_load_factor >= 1.0) {
            return bad(
                "max_load_factor",
                format!("must be ≥ 1, found {}", self.max_load_factor),
            );
        }
        if !(self.spacing_m.is_finite() && self.spacing_m > 0.0) {
            return bad(
                "spacing_m",
                format!("must be positive, found {} m", self.spacing_m),
            );
        }
        if !(2..=1000).contains(&self.approaches) {
            return bad(
                "approaches",
                format!("must be 2 … 1000, found {}", self.approaches),
            );
        }
        if !(self.norm_tol > 0.0 && self.norm_tol < 0.1 && self.norm_max_iter > 0) {
            return bad(
                "norm_tol",
                format!(
                    "tolerance {} must lie in (0, 0.1) and the iteration limit {} be positive",
                    self.norm_tol, self.norm_max_iter
                ),
            );
        }
        self.geometry.validate(file)
    }
}

/// A first guess of the approach (m) carrying `force` (N): 1.5 × Hertz for a 460 mm wheel
/// on a 300 mm crown. Only sizes the first potential contact area (grown if too small).
pub fn approach_guess(force: f64, pair: &ElasticPair) -> f64 {
    hertz_ellipse(0.5 / 0.46, 0.5 / 0.3, force.max(1.0), pair.e_star())
        .map(|h| 1.5 * h.approach)
        .unwrap_or(3e-4)
}

/// The nodes of one rail at one position.
#[derive(Debug, Clone, PartialEq)]
pub struct RailNodes {
    /// The rigid first touch: the zero of this rail's approach.
    pub touch: RigidTouch,
    /// Onset δ_c (m): the smallest undeformed gap of the grid (= `delta_m[0]`).
    pub onset_m: f64,
    /// Per node: approach δ_i (m, increasing), force (N), area (m²), centroid x, y (m),
    /// peak pressure (Pa).
    pub delta_m: Vec<f64>,
    pub force_n: Vec<f64>,
    pub area_m2: Vec<f64>,
    pub x_m: Vec<f64>,
    pub y_m: Vec<f64>,
    pub p_max_pa: Vec<f64>,
    /// q = F^{2/3} and its Fritsch–Butland tangents dq/dδ (derived).
    q: Vec<f64>,
    tangent: Vec<f64>,
}

/// What a rail carries at one (x, δ): interpolated from the table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RailPatch {
    pub force_n: f64,
    /// dF/dδ (N/m).
    pub stiffness_n_per_m: f64,
    pub area_m2: f64,
    /// Pressure centroid (m, track frame).
    pub x_m: f64,
    pub y_m: f64,
    pub p_max_pa: f64,
}

impl RailNodes {
    /// Nodes from their columns `[δ, F, area, x, y, p_max]`; derives q and the tangents.
    fn new(touch: RigidTouch, cols: [Vec<f64>; 6]) -> Self {
        let [delta_m, force_n, area_m2, x_m, y_m, p_max_pa] = cols;
        let q: Vec<f64> = force_n.iter().map(|f| f.max(0.0).powf(2.0 / 3.0)).collect();
        let n = q.len();
        let h: Vec<f64> = delta_m.windows(2).map(|w| w[1] - w[0]).collect();
        let secant: Vec<f64> = q
            .windows(2)
            .zip(&h)
            .map(|(w, h)| (w[1] - w[0]) / h)
            .collect();
        // Fritsch–Butland tangents on a non-uniform grid (Brodlie's weights; the harmonic
        // mean of the secants for equal steps), one-sided at the ends.
        let tangent = (0..n)
            .map(
                |i| match (i.checked_sub(1).map(|j| secant[j]), secant.get(i)) {
                    (Some(a), Some(&b)) if a * b > 0.0 => {
                        let (h0, h1) = (h[i - 1], h[i]);
                        3.0 * (h0 + h1) / ((2.0 * h1 + h0) / a + (h1 + 2.0 * h0) / b)
                    }
                    (Some(_), Some(_)) => 0.0,
                    (Some(a), None) | (None, Some(&a)) => a,
                    (None, None) => 0.0,
                },
            )
            .collect();
        Self {
            touch,
            onset_m: delta_m[0],
            delta_m,
            force_n,
            area_m2,
            x_m,
            y_m,
            p_max_pa,
            q,
            tangent,
        }
    }

    /// Highest node index N.
    fn last(&self) -> usize {
        self.q.len() - 1
    }

    /// The interval [δ_i, δ_{i+1}] holding δ and the position t ∈ [0, 1) in it; `None`
    /// at or below the onset, `Some((N, ·))` beyond the last node.
    fn interval(&self, delta: f64) -> Option<(usize, f64)> {
        let d = &self.delta_m;
        let n = self.last();
        if delta.is_nan() || delta <= d[0] {
            return None;
        }
        if delta >= d[n] {
            return Some((n, 0.0));
        }
        let i = (d.partition_point(|&v| v <= delta) - 1).min(n - 1);
        Some((i, (delta - d[i]) / (d[i + 1] - d[i])))
    }

    /// q and dq/dδ at δ (module docs).
    fn q_at(&self, delta: f64) -> (f64, f64) {
        let n = self.last();
        let Some((i, t)) = self.interval(delta) else {
            return (0.0, 0.0);
        };
        if i == n {
            let m = self.tangent[n];
            return (self.q[n] + m * (delta - self.delta_m[n]), m);
        }
        let h = self.delta_m[i + 1] - self.delta_m[i];
        let (q0, q1, m0, m1) = (
            self.q[i],
            self.q[i + 1],
            self.tangent[i],
            self.tangent[i + 1],
        );
        let (t2, t3) = (t * t, t * t * t);
        let q = (2.0 * t3 - 3.0 * t2 + 1.0) * q0
            + (t3 - 2.0 * t2 + t) * h * m0
            + (-2.0 * t3 + 3.0 * t2) * q1
            + (t3 - t2) * h * m1;
        let dq = ((6.0 * t2 - 6.0 * t) * q0
            + (3.0 * t2 - 4.0 * t + 1.0) * h * m0
            + (-6.0 * t2 + 6.0 * t) * q1
            + (3.0 * t2 - 2.0 * t) * h * m1)
            / h;
        (q, dq)
    }

    /// Force (N) and dF/dδ (N/m) at approach δ (m).
    pub fn force(&self, delta: f64) -> (f64, f64) {
        let (q, dq) = self.q_at(delta);
        if q <= 0.0 {
            return (0.0, 0.0);
        }
        (q * q.sqrt(), 1.5 * q.sqrt() * dq)
    }

    /// Force, stiffness, area, centroid and peak pressure at δ.
    pub fn patch(&self, delta: f64) -> RailPatch {
        let (force_n, stiffness_n_per_m) = self.force(delta);
        let n = self.last();
        let (i, t) = self.interval(delta).unwrap_or((0, 0.0));
        let (area, x, y, p) = if i == n {
            let (q, _) = self.q_at(delta);
            let r = if self.q[n] > 0.0 { q / self.q[n] } else { 1.0 };
            (
                self.area_m2[n] * r,
                self.x_m[n],
                self.y_m[n],
                self.p_max_pa[n] * r.sqrt(),
            )
        } else {
            let lin = |v: &[f64]| v[i] + t * (v[i + 1] - v[i]);
            (
                lin(&self.area_m2),
                lin(&self.x_m),
                lin(&self.y_m),
                lin(&self.p_max_pa),
            )
        };
        RailPatch {
            force_n,
            stiffness_n_per_m,
            area_m2: area,
            x_m: x,
            y_m: y,
            p_max_pa: p,
        }
    }
}

/// How the table was computed (deterministic: no wall times).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TableInfo {
    /// NORM solves and their conjugate-gradient iterations.
    pub solves: u64,
    pub iterations: u64,
    /// Largest final residual and complementarity error (m) of the solves.
    pub max_residual: f64,
    pub max_gap_error_m: f64,
    /// Largest number of cells of one position's problem.
    pub max_cells: usize,
    /// Nodes whose force fell below the previous node's (within the tolerance), raised to it.
    pub monotone_fixes: u64,
}

/// The per-rail contact table of one surface, wheel and settings (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactTable {
    pub settings: TableSettings,
    /// The surface's one-line description.
    pub surface: String,
    /// First position (m) and spacing (m).
    pub x0: f64,
    pub spacing: f64,
    /// Per rail (`[wing, nose]`), per position: the nodes, `None` where the rail cannot
    /// touch the wheel.
    pub rails: [Vec<Option<RailNodes>>; 2],
    pub info: TableInfo,
}

/// Statistics of one position's solves.
#[derive(Default, Clone, Copy)]
struct Stats {
    solves: u64,
    iterations: u64,
    max_residual: f64,
    max_gap_error: f64,
    max_cells: usize,
    fixes: u64,
}

impl Stats {
    fn add(&mut self, s: &super::norm::PatchesSolution) {
        self.solves += 1;
        self.iterations += s.info.iterations as u64;
        self.max_residual = self.max_residual.max(s.info.residual);
        self.max_gap_error = self.max_gap_error.max(s.info.gap_error);
    }
    fn merge(&mut self, o: &Stats) {
        self.solves += o.solves;
        self.iterations += o.iterations;
        self.max_residual = self.max_residual.max(o.max_residual);
        self.max_gap_error = self.max_gap_error.max(o.max_gap_error);
        self.max_cells = self.max_cells.max(o.max_cells);
        self.fixes += o.fixes;
    }
}

/// The nodes of one rail at x (module docs, "Nodes").
fn build_rail(
    geom: &ContactGeometry<'_>,
    x: f64,
    touches: &[Option<RigidTouch>; 2],
    rail: usize,
    s: &TableSettings,
    stats: &mut Stats,
) -> Result<Option<RailNodes>> {
    let Some(touch) = touches[rail] else {
        return Ok(None);
    };
    let mut mask = [false; 2];
    mask[rail] = true;
    let f_top = s.max_load_factor * s.static_load_n;
    let guess = approach_guess(f_top, geom.pair());
    let mut field = None;
    let Some((problem, top)) = geom.solve_growing_cached(
        x,
        touches,
        mask,
        Prescribed::Force(f_top),
        guess,
        None,
        &mut field,
    )?
    else {
        return Ok(None);
    };
    let field = field.expect("the rail touches");
    stats.add(&top);
    stats.max_cells = stats.max_cells.max(problem.cells());
    let onset = problem.onset();
    let n = s.approaches;
    if top.approach.is_nan() || top.approach <= onset {
        return Err(Error::Numerical(format!(
            "contact table at x = {x} m, rail {rail}: approach {} m at {f_top} N not above the onset {onset} m",
            top.approach
        )));
    }
    let span = top.approach - onset;
    let node = |i: usize| onset + span * (i as f64 / n as f64).powf(NODE_GRADING);
    // Columns δ, F, area, x, y, p_max.
    let mut cols: [Vec<f64>; 6] = Default::default();
    let push = |d: f64, l: &RailLoad, cols: &mut [Vec<f64>; 6]| {
        for (c, v) in cols
            .iter_mut()
            .zip([d, l.force_n, l.area_m2, l.x_m, l.y_m, l.p_max_pa])
        {
            c.push(v);
        }
    };
    let start = RailLoad {
        x_m: x + touch.xi_m,
        y_m: touch.y_m,
        ..RailLoad::default()
    };
    push(onset, &start, &mut cols);
    // Each node on its own grid, cut from the same gap field: the discrete solution at δ_i
    // is the same on any grid holding {h < δ_i} plus a ring, and smaller grids are cheaper.
    let mut warm: Option<super::gap::LatticePressure> = None;
    for i in 1..n {
        let delta = node(i);
        let p = geom.problem_from(&field, delta * (1.0 + 1e-9))?;
        let sol = p.solve(Prescribed::Approach(delta), warm.as_ref(), geom.params())?;
        if sol.info.touches_border {
            return Err(Error::Numerical(format!(
                "contact table at x = {x} m: a loaded cell on the grid border below δ_grid"
            )));
        }
        stats.add(&sol);
        push(delta, &p.rail_loads(&sol)[rail], &mut cols);
        warm = Some(p.lattice_pressure(&sol));
    }
    push(top.approach, &problem.rail_loads(&top)[rail], &mut cols);
    // Monotone forces (a node below its predecessor only by the solver's tolerance).
    for i in 1..cols[1].len() {
        if cols[1][i] < cols[1][i - 1] {
            cols[1][i] = cols[1][i - 1];
            stats.fixes += 1;
        }
    }
    Ok(Some(RailNodes::new(touch, cols)))
}

impl ContactTable {
    /// Builds the table (module docs). `file` names the study for error messages.
    pub fn build(
        surface: &dyn CrossingSurface,
        wheel: &Profile,
        settings: &TableSettings,
        file: &str,
    ) -> Result<Self> {
        settings.validate(file)?;
        let geom = ContactGeometry::new(
            surface,
            wheel,
            &settings.geometry,
            settings.pair(),
            settings.params(),
            file,
        )?;
        let (lo, hi) = surface.x_range();
        if !(lo.is_finite() && hi.is_finite() && hi >= lo) {
            return Err(Error::input(
                file,
                "crossing",
                format!("surface x range [{lo}, {hi}] m"),
            ));
        }
        let spacing = settings.spacing_m;
        let n = ((hi - lo) / spacing - 1e-9).ceil().max(0.0) as usize + 1;
        let xs: Vec<f64> = (0..n).map(|j| lo + j as f64 * spacing).collect();
        let per_position: Vec<Result<([Option<RailNodes>; 2], Stats)>> = xs
            .par_iter()
            .map(|&x| {
                let touches = geom.touch(x);
                let mut stats = Stats::default();
                let wing = build_rail(&geom, x, &touches, 0, settings, &mut stats)?;
                let nose = build_rail(&geom, x, &touches, 1, settings, &mut stats)?;
                Ok(([wing, nose], stats))
            })
            .collect();
        let mut rails: [Vec<Option<RailNodes>>; 2] = [Vec::with_capacity(n), Vec::with_capacity(n)];
        let mut stats = Stats::default();
        for r in per_position {
            let ([w, no], s) = r?;
            rails[0].push(w);
            rails[1].push(no);
            stats.merge(&s);
        }
        Ok(Self {
            settings: *settings,
            surface: surface.describe(),
            x0: lo,
            spacing,
            rails,
            info: TableInfo {
                solves: stats.solves,
                iterations: stats.iterations,
                max_residual: stats.max_residual,
                max_gap_error_m: stats.max_gap_error,
                max_cells: stats.max_cells,
                monotone_fixes: stats.fixes,
            },
        })
    }

    /// Number of positions.
    pub fn positions(&self) -> usize {
        self.rails[0].len()
    }

    /// Position j (m).
    pub fn position(&self, j: usize) -> f64 {
        self.x0 + j as f64 * self.spacing
    }

    /// The nodes of `rail` at position j.
    pub fn nodes(&self, rail: usize, j: usize) -> Option<&RailNodes> {
        self.rails.get(rail)?.get(j)?.as_ref()
    }

    /// The neighbouring positions of x and the weight of the second: (j, t), x between
    /// positions j and j + 1 (t = 0 at or beyond the ends).
    fn locate(&self, x: f64) -> (usize, f64) {
        let n = self.positions();
        let u = (x - self.x0) / self.spacing;
        if n < 2 || u.is_nan() || u <= 0.0 {
            return (0, 0.0);
        }
        if u >= (n - 1) as f64 {
            return (n - 1, 0.0);
        }
        let j = (u.floor() as usize).min(n - 2);
        (j, u - j as f64)
    }

    /// Combines a per-node quantity between the neighbouring positions (module docs).
    fn combine<T>(
        &self,
        rail: usize,
        x: f64,
        f: impl Fn(&RailNodes) -> T,
        mix: impl Fn(T, T, f64) -> T,
    ) -> Option<T> {
        let r = self.rails.get(rail)?;
        let (j, t) = self.locate(x);
        let a = r.get(j).and_then(|v| v.as_ref());
        let b = if t > 0.0 {
            r.get(j + 1).and_then(|v| v.as_ref())
        } else {
            None
        };
        match (a, b) {
            (Some(a), Some(b)) => Some(mix(f(a), f(b), t)),
            (Some(a), None) => Some(f(a)),
            (None, Some(b)) => Some(f(b)),
            (None, None) => None,
        }
    }

    /// Force F_k (N) and dF_k/dδ_k (N/m) of `rail` (0 wing, 1 nose) at wheel position x (m)
    /// and that rail's own approach δ_k = Z_k(x) − Z (m); `None` where the rail is absent.
    pub fn rail_force(&self, rail: usize, x: f64, delta: f64) -> Option<(f64, f64)> {
        self.combine(
            rail,
            x,
            |n| n.force(delta),
            |a, b, t| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)),
        )
    }

    /// Force, stiffness, area, centroid and peak pressure of `rail` at (x, δ_k).
    pub fn rail_patch(&self, rail: usize, x: f64, delta: f64) -> Option<RailPatch> {
        self.combine(
            rail,
            x,
            |n| n.patch(delta),
            |a, b, t| {
                let l = |p: f64, q: f64| p + t * (q - p);
                RailPatch {
                    force_n: l(a.force_n, b.force_n),
                    stiffness_n_per_m: l(a.stiffness_n_per_m, b.stiffness_n_per_m),
                    area_m2: l(a.area_m2, b.area_m2),
                    x_m: l(a.x_m, b.x_m),
                    y_m: l(a.y_m, b.y_m),
                    p_max_pa: l(a.p_max_pa, b.p_max_pa),
                }
            },
        )
    }

    /// The rigid-touch height Z_k (m) of `rail` at x, linear between the table positions
    /// (coarse: the time loop should use the finely sampled heights of the trajectory).
    pub fn touch_height(&self, rail: usize, x: f64) -> Option<f64> {
        self.combine(rail, x, |n| n.touch.height_m, |a, b, t| a + t * (b - a))
    }

    /// Both rails' force and stiffness at datum height Z (m), with the approaches from
    /// [`Self::touch_height`]: δ_k = Z_k(x) − Z.
    pub fn forces_at_height(&self, x: f64, datum_height_m: f64) -> [Option<(f64, f64)>; 2] {
        [0, 1].map(|r| {
            let z = self.touch_height(r, x)?;
            self.rail_force(r, x, z - datum_height_m)
        })
    }

    /// The approach range tabulated for `rail` at position j: (δ_c, δ_N) (m).
    pub fn approach_range(&self, rail: usize, j: usize) -> Option<(f64, f64)> {
        let n = self.nodes(rail, j)?;
        Some((n.onset_m, n.delta_m[n.last()]))
    }

    /// Serialises the table (little endian, module docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::default();
        w.u32(TABLE_FORMAT_VERSION);
        w.json(&self.settings);
        w.sized_bytes(self.surface.as_bytes());
        w.f64(self.x0);
        w.f64(self.spacing);
        w.usize(self.positions());
        for rail in &self.rails {
            for node in rail {
                match node {
                    None => w.u8(0),
                    Some(n) => {
                        w.u8(1);
                        w.u32(n.force_n.len() as u32);
                        w.f64s(&[n.touch.height_m, n.touch.y_m, n.touch.xi_m]);
                        for col in [
                            &n.delta_m,
                            &n.force_n,
                            &n.area_m2,
                            &n.x_m,
                            &n.y_m,
                            &n.p_max_pa,
                        ] {
                            w.f64s(col);
                        }
                    }
                }
            }
        }
        w.json(&self.info);
        w.into_bytes()
    }

    /// Reads a table written by [`Self::to_bytes`]; every length is checked.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let mut r = Reader::new(bytes, "contact table");
        r.version(TABLE_FORMAT_VERSION)?;
        let settings: TableSettings = r.json()?;
        let surface = String::from_utf8(r.sized_bytes()?.to_vec())
            .map_err(|_| r.error("surface name is not UTF-8"))?;
        let (x0, spacing) = (r.f64()?, r.f64()?);
        // Each position takes at least its presence byte on each rail.
        let n = r.count(2)?;
        let mut rails: [Vec<Option<RailNodes>>; 2] = [Vec::with_capacity(n), Vec::with_capacity(n)];
        for rail in rails.iter_mut() {
            for _ in 0..n {
                if r.u8()? == 0 {
                    rail.push(None);
                    continue;
                }
                let m = r.u32()? as usize;
                if !(2..=r.remaining() / 48).contains(&m) {
                    return Err(r.error(format_args!("bad node count {m}")));
                }
                let touch = RigidTouch {
                    height_m: r.f64()?,
                    y_m: r.f64()?,
                    xi_m: r.f64()?,
                };
                let mut cols: [Vec<f64>; 6] = Default::default();
                for c in cols.iter_mut() {
                    *c = r.f64s(m)?;
                }
                if !cols[0].windows(2).all(|w| w[1] > w[0]) {
                    return Err(r.error("approaches not increasing"));
                }
                rail.push(Some(RailNodes::new(touch, cols)));
            }
        }
        let info: TableInfo = r.json()?;
        r.finish()?;
        Ok(Self {
            settings,
            surface,
            x0,
            spacing,
            rails,
            info,
        })
    }
}

/// The inputs that determine a table, as the cache key's readable JSON: the surface's own
/// inputs, the wheel profile's fingerprint and the settings (wheel radius, lateral shift,
/// material, cells, tolerance, load range).
pub fn cache_inputs(
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    settings: &TableSettings,
) -> serde_json::Value {
    serde_json::json!({
        "surface": surface.cache_inputs(),
        "wheel": profile_fingerprint(wheel),
        "settings": settings,
    })
}

/// The table of a surface and wheel, from the cache or built (and then stored).
pub fn load_or_build(
    cache: &Cache,
    surface: &dyn CrossingSurface,
    wheel: &Profile,
    settings: &TableSettings,
    file: &str,
) -> Result<(Arc<ContactTable>, Outcome)> {
    settings.validate(file)?;
    let key = CacheKey::new(
        CACHE_KIND,
        TABLE_FORMAT_VERSION,
        cache_inputs(surface, wheel, settings),
    );
    let (bytes, outcome) = cache.get_or_build(&key, || {
        Ok(ContactTable::build(surface, wheel, settings, file)?.to_bytes())
    })?;
    Ok((Arc::new(ContactTable::from_bytes(&bytes)?), outcome))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOUCH: RigidTouch = RigidTouch {
        height_m: 0.0,
        y_m: 0.0,
        xi_m: 0.0,
    };

    fn nodes_of(delta: Vec<f64>, force: Vec<f64>) -> RailNodes {
        let z = vec![0.0; delta.len()];
        RailNodes::new(TOUCH, [delta, force, z.clone(), z.clone(), z.clone(), z])
    }

    /// Hertz nodes on the graded approaches.
    fn hertz_nodes(c: f64, onset: f64, span: f64, n: usize) -> RailNodes {
        let d: Vec<f64> = (0..=n)
            .map(|i| onset + span * (i as f64 / n as f64).powf(NODE_GRADING))
            .collect();
        let f = d.iter().map(|v| c * (v - onset).powf(1.5)).collect();
        nodes_of(d, f)
    }

    #[test]
    fn interpolation_is_exact_for_hertz_inside_and_beyond_the_nodes() {
        let (c, onset) = (9.4e10, 2e-7);
        let nodes = hertz_nodes(c, onset, 1.6e-4, 8);
        for k in 0..200 {
            let d = onset + k as f64 * 1.37e-6;
            let s = d - onset;
            let (f, df) = nodes.force(d);
            let (fe, dfe) = (c * s.powf(1.5), 1.5 * c * s.sqrt());
            assert!((f - fe).abs() <= 1e-9 * fe.max(1.0), "{d}: {f} vs {fe}");
            assert!(
                (df - dfe).abs() <= 1e-9 * dfe.max(1.0),
                "{d}: {df} vs {dfe}"
            );
        }
        assert_eq!(nodes.force(onset - 1e-6), (0.0, 0.0));
    }

    #[test]
    fn interpolation_is_monotone_and_c1_on_non_hertzian_data() {
        // A force with a kink (a second patch joining at node 3) and a flat stretch.
        let f = vec![0.0, 1e3, 3e3, 3e3, 9e3, 2e4, 2.2e4];
        let d = vec![0.0, 0.5e-5, 1.5e-5, 2e-5, 3.5e-5, 5e-5, 6e-5];
        let nodes = nodes_of(d.clone(), f);
        let mut last = 0.0;
        for k in 1..=700 {
            let x = k as f64 * 1e-7 + 3e-9;
            let (f, df) = nodes.force(x);
            assert!(
                f >= last - 1e-9 && df >= 0.0,
                "{x}: {f} < {last} or {df} < 0"
            );
            // The derivative agrees with a central difference between nodes (F'' jumps
            // at a node, where a central difference is off by O(h)).
            let h = 1e-10;
            let fd = (nodes.force(x + h).0 - nodes.force(x - h).0) / (2.0 * h);
            assert!((fd - df).abs() <= 1e-4 * df.max(1e6), "{x}: {fd} vs {df}");
            last = f;
        }
        // C¹: no jump of dF/dδ across the interior nodes (the slopes are ~ F/Δδ ≈ 1e9 N/m;
        // 1e-13 m either side moves dF/dδ by F''·1e-13 ≲ 1e2 N/m).
        let scale = 2.2e4 / 5e-6;
        for &n in &d[1..] {
            let (a, b) = (nodes.force(n - 1e-13).1, nodes.force(n + 1e-13).1);
            assert!((a - b).abs() <= 1e-6 * scale, "at {n}: {a} vs {b}");
        }
    }
}
