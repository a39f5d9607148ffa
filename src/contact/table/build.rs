//! Building a table: per position and rail, the rigid touch, the onset and the NORM
//! solves at the graded approaches ([`super`] docs, "Nodes" and "Build").

use super::settings::approach_guess;
use super::{ContactTable, RailNodes, TableInfo, TableSettings};
use crate::contact::gap::{ContactGeometry, LatticePressure, RailLoad};
use crate::contact::norm::{PatchesSolution, Prescribed};
use crate::geometry::crossing::CrossingSurface;
use crate::geometry::touch::RigidTouch;
use crate::geometry::Profile;
use crate::{Error, Result};
use rayon::prelude::*;

/// Grading of the approach nodes: δ_i = δ_c + (δ_top − δ_c)·(i/N)^1.5, denser at small
/// approaches, where few cells are loaded and the discrete F(δ) departs most from the
/// Hertzian form that the interpolation reproduces exactly.
pub const NODE_GRADING: f64 = 1.5;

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
    fn add(&mut self, s: &PatchesSolution) {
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

/// The nodes of one rail at x ([`super`] docs, "Nodes").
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
    let mut warm: Option<LatticePressure> = None;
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
    /// Builds the table ([`super`] docs). `file` names the study for error messages.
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
}
