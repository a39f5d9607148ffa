//! Reading a table: the neighbouring positions of x and the rails' force, stiffness and
//! patch at (x, δ_k) ([`super`] docs, "Interpolation in x").

use super::{ContactTable, RailNodes, RailPatch};

impl ContactTable {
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

    /// Combines a per-node quantity between the neighbouring positions ([`super`] docs).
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

    /// The approach range tabulated for `rail` at position j: (δ_c, δ_N) (m).
    pub fn approach_range(&self, rail: usize, j: usize) -> Option<(f64, f64)> {
        let n = self.nodes(rail, j)?;
        Some((n.onset_m, n.delta_m[n.last()]))
    }
}
