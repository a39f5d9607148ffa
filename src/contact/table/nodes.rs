//! The nodes of one rail at one position and their interpolation in δ: q = F^{2/3} by the
//! monotone Fritsch–Butland Hermite cubic ([`super`] docs, "Nodes" and "Interpolation in
//! δ").

use crate::geometry::touch::RigidTouch;
use serde::Serialize;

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
    pub(super) fn new(touch: RigidTouch, cols: [Vec<f64>; 6]) -> Self {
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
    pub(super) fn last(&self) -> usize {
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

    /// q and dq/dδ at δ ([`super`] docs).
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

#[cfg(test)]
mod tests {
    use super::super::NODE_GRADING;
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
